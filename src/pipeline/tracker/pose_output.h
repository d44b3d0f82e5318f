// The per-frame pose output: one JSON object per processed frame (DESIGN.md "Outputs"),
// written as a line of poses.jsonl and optionally sent as one UDP datagram (--publish).
//
//   {"seq":..,"t_device_ns":..,"t_capture_ns":..,"t_estimate_ns":..,"status":"tracking",
//    "state":[14 numbers],"joints":{"head":[x,y,z],...},"spread":{"head":m,...},"ess":..,
//    "pan":..,"tilt":..}
// Units: ns, metres and radians in W. Non-finite numbers are written as null.
// Thread-safety: thread-compatible (the tracker's pose-writer stage). The text buffer grows to
// the size of one line on the first frame and is reused, so steady state allocates nothing.
#pragma once

#include <fmt/format.h>

#include <array>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>
#include <string_view>

#include "model/body_model.h"
#include "model/state.h"
#include "pf/core/track_status.h"

namespace hmc::pipeline {

struct PoseRecord {
  uint64_t seq = 0;
  int64_t t_device_ns = 0;
  int64_t t_capture_ns = 0;
  int64_t t_estimate_ns = 0;
  pf::TrackStatus status = pf::TrackStatus::kSearching;
  model::State state = model::State::Zero();
  std::array<Eigen::Vector3d, model::kJointCount> joints{};
  std::array<double, model::kJointCount> spread{};
  double ess = 0.0;
  double pan_rad = 0.0;
  double tilt_rad = 0.0;
};

/// Formats `r` as one JSON object (no newline) into `out` (cleared first).
void format_pose_json(const PoseRecord& r, fmt::memory_buffer& out);

/// Appends lines to poses.jsonl.
class PoseFileWriter {
 public:
  /// Throws std::runtime_error naming the file when it cannot be created.
  explicit PoseFileWriter(const std::filesystem::path& file);
  ~PoseFileWriter();
  PoseFileWriter(const PoseFileWriter&) = delete;
  PoseFileWriter& operator=(const PoseFileWriter&) = delete;

  void write(const fmt::memory_buffer& json_line);
  /// Flushes; throws std::runtime_error if any write failed.
  void close();

 private:
  std::filesystem::path path_;
  std::FILE* file_ = nullptr;
  bool failed_ = false;
};

/// Sends each pose as one UDP datagram to udp://HOST:PORT.
class UdpPublisher {
 public:
  /// Throws std::invalid_argument for a malformed URL and std::runtime_error when the host
  /// does not resolve or no socket can be opened.
  explicit UdpPublisher(std::string_view url);
  ~UdpPublisher();
  UdpPublisher(const UdpPublisher&) = delete;
  UdpPublisher& operator=(const UdpPublisher&) = delete;

  /// Sends without blocking; a failed send (no listener, full buffer) is counted, not thrown.
  void send(const fmt::memory_buffer& json);
  uint64_t sent() const { return sent_; }
  uint64_t failed() const { return failed_; }

 private:
  int fd_ = -1;
  std::array<unsigned char, 128> address_{};  ///< sockaddr storage of the destination
  unsigned address_len_ = 0;
  uint64_t sent_ = 0;
  uint64_t failed_ = 0;
};

}  // namespace hmc::pipeline
