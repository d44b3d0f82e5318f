#include "drivers/ptu/serial_port.h"

#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>

namespace hmc::drivers {
namespace {

speed_t to_speed(int baud) {
  switch (baud) {
    case 300:
      return B300;
    case 600:
      return B600;
    case 1200:
      return B1200;
    case 2400:
      return B2400;
    case 4800:
      return B4800;
    case 9600:
      return B9600;
    case 19200:
      return B19200;
    case 38400:
      return B38400;
    case 57600:
      return B57600;
    case 115200:
      return B115200;
    case 230400:
      return B230400;
    default:
      return B0;
  }
}

std::string errno_text(int err) { return std::strerror(err); }

bool is_gone(int err) { return err == EIO || err == ENODEV || err == ENXIO || err == EBADF; }

}  // namespace

bool is_supported_baud(int baud) { return to_speed(baud) != B0; }

SerialPort::SerialPort(const std::string& path, const SerialSettings& s) : path_(path) {
  if (!is_supported_baud(s.baud)) {
    throw SerialError("serial port " + path + ": " + std::to_string(s.baud) +
                      " baud is not a standard rate; use 9600 (the PTU default) or another "
                      "rate the unit is set to");
  }
  fd_ = ::open(path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd_ < 0) {
    const int err = errno;
    std::string hint = "check the cable and the port name (ptu.port)";
    if (err == EACCES) hint = "add the user to the dialout group or fix the device permissions";
    throw SerialError("cannot open serial port " + path + ": " + errno_text(err) + "; " + hint);
  }
  termios tio{};
  if (::tcgetattr(fd_, &tio) != 0) {
    const int err = errno;
    ::close(fd_);
    fd_ = -1;
    throw SerialError("serial port " + path + " is not a terminal (" + errno_text(err) +
                      "); point ptu.port at the PTU's serial device");
  }
  ::cfmakeraw(&tio);
  tio.c_cflag |= CLOCAL | CREAD;
  tio.c_cflag &= ~(CSIZE | PARENB | PARODD | CSTOPB | CRTSCTS);
  switch (s.data_bits) {
    case 5:
      tio.c_cflag |= CS5;
      break;
    case 6:
      tio.c_cflag |= CS6;
      break;
    case 7:
      tio.c_cflag |= CS7;
      break;
    default:
      tio.c_cflag |= CS8;
      break;
  }
  if (s.parity != Parity::kNone) tio.c_cflag |= PARENB;
  if (s.parity == Parity::kOdd) tio.c_cflag |= PARODD;
  if (s.stop_bits == 2) tio.c_cflag |= CSTOPB;
  tio.c_iflag &= ~(IXON | IXOFF | IXANY);
  tio.c_cc[VMIN] = 0;
  tio.c_cc[VTIME] = 0;
  ::cfsetispeed(&tio, to_speed(s.baud));
  ::cfsetospeed(&tio, to_speed(s.baud));
  if (::tcsetattr(fd_, TCSANOW, &tio) != 0) {
    const int err = errno;
    ::close(fd_);
    fd_ = -1;
    throw SerialError("cannot configure serial port " + path + ": " + errno_text(err));
  }
  ::tcflush(fd_, TCIOFLUSH);
}

SerialPort::~SerialPort() {
  if (fd_ >= 0) ::close(fd_);
}

void SerialPort::write_all(std::string_view data, int timeout_ms) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  while (!data.empty()) {
    const ssize_t n = ::write(fd_, data.data(), data.size());
    if (n > 0) {
      data.remove_prefix(static_cast<std::size_t>(n));
      continue;
    }
    const int err = errno;
    if (n < 0 && err == EINTR) continue;
    if (n < 0 && err != EAGAIN) {
      throw SerialError("serial port " + path_ + " write failed: " + errno_text(err) +
                        (is_gone(err) ? " (device unplugged?)" : ""));
    }
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) throw SerialError("serial port " + path_ + ": write timed out");
    pollfd p{fd_, POLLOUT, 0};
    ::poll(&p, 1, static_cast<int>(left.count()));
    if (p.revents & (POLLHUP | POLLERR | POLLNVAL)) {
      throw SerialError("serial port " + path_ + " hung up (device unplugged?)");
    }
  }
}

std::size_t SerialPort::read_some(char* buffer, std::size_t size, int timeout_ms) {
  pollfd p{fd_, POLLIN, 0};
  int rc;
  do {
    rc = ::poll(&p, 1, timeout_ms < 0 ? 0 : timeout_ms);
  } while (rc < 0 && errno == EINTR);
  if (rc < 0) throw SerialError("serial port " + path_ + " poll failed: " + errno_text(errno));
  if (rc == 0) return 0;
  if (p.revents & POLLIN) {
    const ssize_t n = ::read(fd_, buffer, size);
    if (n > 0) return static_cast<std::size_t>(n);
    if (n < 0 && (errno == EAGAIN || errno == EINTR)) return 0;
    const int err = n < 0 ? errno : EIO;
    throw SerialError("serial port " + path_ + " read failed: " + errno_text(err) +
                      " (device unplugged?)");
  }
  if (p.revents & (POLLHUP | POLLERR | POLLNVAL)) {
    throw SerialError("serial port " + path_ + " hung up (device unplugged?)");
  }
  return 0;
}

void SerialPort::flush_input() { ::tcflush(fd_, TCIFLUSH); }

}  // namespace hmc::drivers
