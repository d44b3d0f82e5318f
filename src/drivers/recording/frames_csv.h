// frames.csv of a recording (DESIGN.md): `seq,t_left_ns,t_right_ns,pan_rad,tilt_rad,left,right`,
// image paths relative to the recording directory. Thread-safety: reentrant, no state.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace hmc::drivers {

/// The header line of frames.csv, without the newline.
inline constexpr std::string_view kFramesCsvHeader =
    "seq,t_left_ns,t_right_ns,pan_rad,tilt_rad,left,right";

/// One row of frames.csv.
struct FrameRow {
  uint64_t seq = 0;        ///< strictly increasing
  int64_t t_left_ns = 0;   ///< left exposure time, ns (recording clock)
  int64_t t_right_ns = 0;  ///< right exposure time, ns
  double pan_rad = 0.0;    ///< pan angle at capture, rad
  double tilt_rad = 0.0;   ///< tilt angle at capture, rad
  std::string left;        ///< left image path relative to the recording directory
  std::string right;       ///< right image path relative to the recording directory
};

/// Reads and checks frames.csv: exact header (after an optional UTF-8 byte-order mark), 7 fields
/// per row, numbers parse, seq strictly increasing, t_left_ns non-decreasing, t_right_ns within
/// 1 s of t_left_ns, |pan_rad| and |tilt_rad| at most 2 pi, non-empty image paths. Blank lines
/// are ignored.
/// Throws std::runtime_error naming the file and line ("frames.csv:12: ...").
std::vector<FrameRow> read_frames_csv(const std::filesystem::path& file);

}  // namespace hmc::drivers
