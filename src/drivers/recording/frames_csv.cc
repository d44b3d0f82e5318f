#include "drivers/recording/frames_csv.h"

#include <cmath>
#include <cstdlib>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "drivers/recording/csv.h"

namespace hmc::drivers {

std::vector<FrameRow> read_frames_csv(const std::filesystem::path& file) {
  std::istringstream in(csv::read_text(file, "frames.csv"));
  std::vector<FrameRow> rows;
  std::vector<std::string_view> fields;
  std::string line;
  std::size_t line_no = 0;
  bool header_seen = false;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    const std::string at = csv::where(file, line_no);
    if (!header_seen) {
      if (line != kFramesCsvHeader) {
        throw std::runtime_error(at + ": header must be '" + std::string(kFramesCsvHeader) +
                                 "', got '" + line + "'");
      }
      header_seen = true;
      continue;
    }
    csv::split(line, fields);
    if (fields.size() != 7) {
      throw std::runtime_error(at + ": expected 7 comma-separated fields (" +
                               std::string(kFramesCsvHeader) + "), got " +
                               std::to_string(fields.size()));
    }
    FrameRow row;
    const auto bad = [&](const char* name, std::string_view field) {
      return std::runtime_error(at + ": field '" + name + "' is not a valid number: '" +
                                std::string(field) + "'");
    };
    if (!csv::parse(fields[0], row.seq)) throw bad("seq", fields[0]);
    if (!csv::parse(fields[1], row.t_left_ns)) throw bad("t_left_ns", fields[1]);
    if (!csv::parse(fields[2], row.t_right_ns)) throw bad("t_right_ns", fields[2]);
    // A pan-tilt head turns less than a full turn either way; 1e300 is a broken writer.
    constexpr double kMaxAngle = 2 * std::numbers::pi;
    const auto angle = [&](const char* name, std::string_view field, double& value) {
      if (!csv::parse(field, value) || !std::isfinite(value)) throw bad(name, field);
      if (std::abs(value) > kMaxAngle) {
        throw std::runtime_error(at + ": field '" + name + "' = " + std::string(field) +
                                 " rad is beyond a full turn (|angle| <= 2 pi)");
      }
    };
    angle("pan_rad", fields[3], row.pan_rad);
    angle("tilt_rad", fields[4], row.tilt_rad);
    // Two exposures this far apart are not one stereo pair (sync.tolerance_ms is at most 1 s).
    constexpr int64_t kMaxPairSkewNs = 1'000'000'000;
    const bool skew_overflows =
        (row.t_right_ns > 0 && row.t_left_ns < 0) || (row.t_right_ns < 0 && row.t_left_ns > 0);
    if (skew_overflows || std::llabs(row.t_right_ns - row.t_left_ns) > kMaxPairSkewNs) {
      throw std::runtime_error(at + ": t_right_ns " + std::to_string(row.t_right_ns) +
                               " is more than 1 s from t_left_ns " + std::to_string(row.t_left_ns) +
                               "; the two images are not a stereo pair");
    }
    if (fields[5].empty() || fields[6].empty()) {
      throw std::runtime_error(at + ": the left and right image paths must not be empty");
    }
    row.left = std::string(fields[5]);
    row.right = std::string(fields[6]);
    if (!rows.empty()) {
      if (row.seq <= rows.back().seq) {
        throw std::runtime_error(at + ": seq " + std::to_string(row.seq) +
                                 " does not increase (previous row has " +
                                 std::to_string(rows.back().seq) + ")");
      }
      if (row.t_left_ns < rows.back().t_left_ns) {
        throw std::runtime_error(at + ": t_left_ns " + std::to_string(row.t_left_ns) +
                                 " goes backwards (previous row has " +
                                 std::to_string(rows.back().t_left_ns) + ")");
      }
    }
    rows.push_back(std::move(row));
  }
  if (!header_seen) {
    throw std::runtime_error(file.string() + ": empty file; expected the header '" +
                             std::string(kFramesCsvHeader) + "'");
  }
  return rows;
}

}  // namespace hmc::drivers
