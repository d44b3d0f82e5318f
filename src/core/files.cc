#include "core/files.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace hmc {

namespace {

std::runtime_error read_error(const std::string& text, std::string_view hint) {
  return std::runtime_error(hint.empty() ? text : text + " (" + std::string(hint) + ")");
}

}  // namespace

std::string read_file(const std::filesystem::path& file, std::string_view what,
                      std::string_view hint) {
  const std::string name = file.string() + ": " + std::string(what);
  const int fd = ::open(file.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) {
    const int err = errno;
    throw read_error(name + " cannot be opened: " + std::strerror(err) +
                         (err == ENOENT && hint.empty() ? "; check the path" : ""),
                     hint);
  }
  struct stat st {};
  const bool stat_ok = ::fstat(fd, &st) == 0;
  if (stat_ok && S_ISDIR(st.st_mode)) {
    ::close(fd);
    throw read_error(name + " is a directory; name the file itself", hint);
  }
  // A device (/dev/zero) would be read forever; a pipe (<(cmd)) ends and is allowed.
  if (stat_ok && !S_ISREG(st.st_mode) && !S_ISFIFO(st.st_mode)) {
    ::close(fd);
    throw read_error(name + " is not a regular file; name the file itself", hint);
  }
  std::string bytes;
  if (S_ISREG(st.st_mode)) bytes.reserve(static_cast<std::size_t>(st.st_size));
  char buf[1 << 16];
  while (true) {
    const ssize_t n = ::read(fd, buf, sizeof(buf));
    if (n == 0) break;
    if (n < 0) {
      if (errno == EINTR) continue;
      const int err = errno;
      ::close(fd);
      throw read_error(name + " cannot be read: " + std::strerror(err), hint);
    }
    bytes.append(buf, static_cast<std::size_t>(n));
  }
  ::close(fd);
  return bytes;
}

void check_writable(const std::filesystem::path& file, std::string_view what) {
  const int fd = ::open(file.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) {
    const int err = errno;
    throw std::runtime_error(file.string() + ": cannot write the " + std::string(what) + ": " +
                             std::strerror(err) +
                             "; name a file in a directory that exists and is writable");
  }
  ::close(fd);
}

}  // namespace hmc
