// truth.csv of a recording (DESIGN.md): `seq` then `<joint>_x,<joint>_y,<joint>_z` for the
// scored joints in model::kJointNames order; metres in W. Thread-safety: reentrant, no state.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "model/body_model.h"

namespace hmc::drivers {

/// Ground truth of one frame: the scored joints in W, metres. A NaN coordinate means the
/// joint is unknown in that frame.
struct TruthRow {
  uint64_t seq = 0;
  std::array<Eigen::Vector3d, model::kJointCount> joints_W;
};

/// The header line of truth.csv, without the newline.
std::string truth_csv_header();

/// Reads and checks truth.csv: exact header, 1 + 3 * kJointCount fields per row, numbers
/// parse (no infinities), seq strictly increasing. Throws std::runtime_error naming the file
/// and line ("truth.csv:7: ...").
std::vector<TruthRow> read_truth_csv(const std::filesystem::path& file);

/// Writes truth.csv (header and rows, shortest round-trip digits, NaN for unknown joints).
/// Rows must have strictly increasing seq and no infinite coordinate: throws
/// std::invalid_argument otherwise, std::runtime_error naming the file if it cannot be written.
void write_truth_csv(const std::filesystem::path& file, const std::vector<TruthRow>& rows);

/// One truth.csv row as text, without the newline, appended to `line` (no allocation once
/// `line` has grown). Shared by write_truth_csv and Recorder.
void append_truth_row(const TruthRow& row, std::string& line);

/// Index of the row with `seq` in rows sorted by seq (as read_truth_csv returns them), or -1.
std::ptrdiff_t find_truth(const std::vector<TruthRow>& rows, uint64_t seq);

}  // namespace hmc::drivers
