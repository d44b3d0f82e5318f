#include "pipeline/tracker/pose_output.h"

#include <netdb.h>
#include <sys/socket.h>
#include <unistd.h>

#include <charconv>
#include <cmath>
#include <cstring>
#include <iterator>
#include <stdexcept>
#include <system_error>

namespace hmc::pipeline {

namespace {

void number(fmt::memory_buffer& out, double v) {
  if (std::isfinite(v)) {
    fmt::format_to(std::back_inserter(out), "{:.6g}", v);
  } else {
    fmt::format_to(std::back_inserter(out), "null");
  }
}

}  // namespace

void format_pose_json(const PoseRecord& r, fmt::memory_buffer& out) {
  out.clear();
  auto it = std::back_inserter(out);
  fmt::format_to(it,
                 "{{\"seq\":{},\"t_device_ns\":{},\"t_capture_ns\":{},\"t_estimate_ns\":{},"
                 "\"status\":\"{}\",\"state\":[",
                 r.seq, r.t_device_ns, r.t_capture_ns, r.t_estimate_ns,
                 pf::track_status_name(r.status));
  for (int i = 0; i < model::kStateDim; ++i) {
    if (i) out.push_back(',');
    number(out, r.state[i]);
  }
  fmt::format_to(it, "],\"joints\":{{");
  for (int j = 0; j < model::kJointCount; ++j) {
    if (j) out.push_back(',');
    fmt::format_to(it, "\"{}\":[", model::kJointNames[j]);
    for (int a = 0; a < 3; ++a) {
      if (a) out.push_back(',');
      number(out, r.joints[j][a]);
    }
    out.push_back(']');
  }
  fmt::format_to(it, "}},\"spread\":{{");
  for (int j = 0; j < model::kJointCount; ++j) {
    if (j) out.push_back(',');
    fmt::format_to(it, "\"{}\":", model::kJointNames[j]);
    number(out, r.spread[j]);
  }
  fmt::format_to(it, "}},\"ess\":");
  number(out, r.ess);
  fmt::format_to(it, ",\"pan\":");
  number(out, r.pan_rad);
  fmt::format_to(it, ",\"tilt\":");
  number(out, r.tilt_rad);
  out.push_back('}');
}

PoseFileWriter::PoseFileWriter(const std::filesystem::path& file) : path_(file) {
  file_ = std::fopen(file.c_str(), "w");
  if (file_ == nullptr) {
    throw std::runtime_error("cannot create " + file.string() + ": " + std::strerror(errno) +
                             "; check --out");
  }
}

PoseFileWriter::~PoseFileWriter() {
  if (file_ != nullptr) std::fclose(file_);
}

void PoseFileWriter::write(const fmt::memory_buffer& json_line) {
  if (file_ == nullptr) return;
  if (std::fwrite(json_line.data(), 1, json_line.size(), file_) != json_line.size() ||
      std::fputc('\n', file_) == EOF) {
    failed_ = true;
  }
}

void PoseFileWriter::close() {
  if (file_ == nullptr) return;
  const bool flush_failed = std::fclose(file_) != 0;
  file_ = nullptr;
  if (failed_ || flush_failed) throw std::runtime_error("error while writing " + path_.string());
}

UdpPublisher::UdpPublisher(std::string_view url) {
  constexpr std::string_view kScheme = "udp://";
  const auto colon = url.rfind(':');
  if (url.substr(0, kScheme.size()) != kScheme || colon == std::string_view::npos ||
      colon < kScheme.size() + 1 || colon + 1 >= url.size()) {
    throw std::invalid_argument("--publish: '" + std::string(url) +
                                "' is not of the form udp://HOST:PORT");
  }
  const std::string host(url.substr(kScheme.size(), colon - kScheme.size()));
  const std::string port(url.substr(colon + 1));
  // getaddrinfo takes "99999" and sends to port 99999 mod 65536 (34463) without a word.
  int port_number = 0;
  const auto [end, ec] = std::from_chars(port.data(), port.data() + port.size(), port_number);
  if (ec != std::errc() || end != port.data() + port.size() || port_number < 1 ||
      port_number > 65535) {
    throw std::invalid_argument("--publish: '" + std::string(url) + "': the port '" + port +
                                "' is not a number in [1, 65535]");
  }
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_DGRAM;
  addrinfo* found = nullptr;
  if (const int rc = getaddrinfo(host.c_str(), port.c_str(), &hints, &found); rc != 0) {
    throw std::runtime_error("--publish: cannot resolve " + host + ":" + port + ": " +
                             gai_strerror(rc));
  }
  fd_ = socket(found->ai_family, found->ai_socktype | SOCK_NONBLOCK | SOCK_CLOEXEC,
               found->ai_protocol);
  if (fd_ < 0 || found->ai_addrlen > address_.size()) {
    freeaddrinfo(found);
    throw std::runtime_error("--publish: cannot open a UDP socket: " +
                             std::string(std::strerror(errno)));
  }
  std::memcpy(address_.data(), found->ai_addr, found->ai_addrlen);
  address_len_ = found->ai_addrlen;
  freeaddrinfo(found);
}

UdpPublisher::~UdpPublisher() {
  if (fd_ >= 0) ::close(fd_);
}

void UdpPublisher::send(const fmt::memory_buffer& json) {
  const auto n = ::sendto(fd_, json.data(), json.size(), MSG_DONTWAIT,
                          reinterpret_cast<const sockaddr*>(address_.data()), address_len_);
  if (n == static_cast<ssize_t>(json.size())) {
    ++sent_;
  } else {
    ++failed_;
  }
}

}  // namespace hmc::pipeline
