#include "drivers/recording/truth_csv.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iterator>
#include <sstream>
#include <stdexcept>

#include "drivers/recording/csv.h"

namespace hmc::drivers {

std::string truth_csv_header() {
  std::string h = "seq";
  for (const auto name : model::kJointNames) {
    for (const char axis : {'x', 'y', 'z'}) {
      h += ',';
      h += name;
      h += '_';
      h += axis;
    }
  }
  return h;
}

std::vector<TruthRow> read_truth_csv(const std::filesystem::path& file) {
  constexpr double kMaxCoordinateM = 1000.0;
  std::istringstream in(csv::read_text(file, "truth.csv"));
  const std::string header = truth_csv_header();
  constexpr std::size_t kFields = 1 + 3 * model::kJointCount;
  std::vector<TruthRow> rows;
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
      if (line != header) {
        throw std::runtime_error(at + ": header must be '" + header + "', got '" + line + "'");
      }
      header_seen = true;
      continue;
    }
    csv::split(line, fields);
    if (fields.size() != kFields) {
      throw std::runtime_error(at + ": expected " + std::to_string(kFields) +
                               " comma-separated fields (seq and x,y,z of " +
                               std::to_string(model::kJointCount) + " joints), got " +
                               std::to_string(fields.size()));
    }
    TruthRow row;
    if (!csv::parse(fields[0], row.seq)) {
      throw std::runtime_error(at + ": field 'seq' is not a valid unsigned integer: '" +
                               std::string(fields[0]) + "'");
    }
    for (int j = 0; j < model::kJointCount; ++j) {
      for (int k = 0; k < 3; ++k) {
        const std::string_view f = fields[1 + 3 * j + k];
        double v = 0.0;
        if (!csv::parse(f, v) || std::isinf(v)) {
          throw std::runtime_error(at + ": field '" + std::string(model::kJointNames[j]) + "_" +
                                   "xyz"[k] + "' is not a valid number: '" + std::string(f) + "'");
        }
        // Squared in the RMS, 1e300 would print inf; no joint is a kilometre from the rig.
        if (std::abs(v) > kMaxCoordinateM) {
          throw std::runtime_error(at + ": field '" + std::string(model::kJointNames[j]) + "_" +
                                   "xyz"[k] + "' = " + std::string(f) +
                                   " m is more than 1 km from the rig's origin (NaN marks an "
                                   "unknown joint)");
        }
        row.joints_W[j][k] = v;
      }
    }
    if (!rows.empty() && row.seq <= rows.back().seq) {
      throw std::runtime_error(at + ": seq " + std::to_string(row.seq) +
                               " does not increase (previous row has " +
                               std::to_string(rows.back().seq) + ")");
    }
    rows.push_back(row);
  }
  if (!header_seen) {
    throw std::runtime_error(file.string() + ": empty file; expected the header '" + header + "'");
  }
  return rows;
}

void append_truth_row(const TruthRow& row, std::string& line) {
  fmt::format_to(std::back_inserter(line), "{}", row.seq);
  for (const auto& p : row.joints_W) {
    fmt::format_to(std::back_inserter(line), ",{},{},{}", p.x(), p.y(), p.z());
  }
}

void write_truth_csv(const std::filesystem::path& file, const std::vector<TruthRow>& rows) {
  for (std::size_t i = 0; i < rows.size(); ++i) {
    if (i > 0 && rows[i].seq <= rows[i - 1].seq) {
      throw std::invalid_argument("write_truth_csv: seq " + std::to_string(rows[i].seq) +
                                  " does not increase (previous row has " +
                                  std::to_string(rows[i - 1].seq) + ")");
    }
    for (const auto& p : rows[i].joints_W) {
      if (p.array().isInf().any()) {
        throw std::invalid_argument("write_truth_csv: seq " + std::to_string(rows[i].seq) +
                                    " has an infinite joint coordinate");
      }
    }
  }
  std::ofstream out(file, std::ios::out | std::ios::trunc);
  if (!out) throw std::runtime_error(file.string() + ": cannot write truth.csv");
  out << truth_csv_header() << '\n';
  std::string line;
  for (const TruthRow& r : rows) {
    line.clear();
    append_truth_row(r, line);
    line += '\n';
    out << line;
  }
  out.close();
  if (!out) throw std::runtime_error(file.string() + ": writing truth.csv failed (disk full?)");
}

std::ptrdiff_t find_truth(const std::vector<TruthRow>& rows, uint64_t seq) {
  const auto it = std::lower_bound(rows.begin(), rows.end(), seq,
                                   [](const TruthRow& r, uint64_t s) { return r.seq < s; });
  if (it == rows.end() || it->seq != seq) return -1;
  return it - rows.begin();
}

}  // namespace hmc::drivers
