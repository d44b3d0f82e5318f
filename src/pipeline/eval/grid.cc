#include "pipeline/eval/grid.h"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <stdexcept>
#include <system_error>

namespace hmc::pipeline {
namespace {

using nlohmann::json;

// JSON has no NaN: a never-locked run's RMS is stored as null.
json number(double v) { return std::isnan(v) ? json(nullptr) : json(v); }
double number(const json& j) { return j.is_null() ? std::nan("") : j.get<double>(); }

json to_json(const Eigen::Vector3d& v) {
  return json::array({number(v.x()), number(v.y()), number(v.z())});
}
Eigen::Vector3d vec3(const json& j) { return {number(j.at(0)), number(j.at(1)), number(j.at(2))}; }

json to_json(const std::array<double, kJointCount>& a) {
  json out = json::array();
  for (double v : a) out.push_back(number(v));
  return out;
}
std::array<double, kJointCount> joints(const json& j) {
  std::array<double, kJointCount> out{};
  for (int i = 0; i < kJointCount; ++i) out[i] = number(j.at(i));
  return out;
}

json to_json(const RunMetrics& m) {
  return {{"rms_m", number(m.rms_m)},
          {"rms_xyz_m", to_json(m.rms_xyz_m)},
          {"rms_joint_m", to_json(m.rms_joint_m)},
          {"scored_frames", m.scored_frames},
          {"tracked_share", m.tracked_share},
          {"frames_to_lock", m.frames_to_lock},
          {"recoveries", m.recoveries},
          {"mean_recovery_frames", m.mean_recovery_frames},
          {"unrecovered", m.unrecovered},
          {"fps", m.fps},
          {"ms_per_frame", m.ms_per_frame}};
}
RunMetrics run_metrics(const json& j) {
  RunMetrics m;
  m.rms_m = number(j.at("rms_m"));
  m.rms_xyz_m = vec3(j.at("rms_xyz_m"));
  m.rms_joint_m = joints(j.at("rms_joint_m"));
  m.scored_frames = j.at("scored_frames");
  m.tracked_share = j.at("tracked_share");
  m.frames_to_lock = j.at("frames_to_lock");
  m.recoveries = j.at("recoveries");
  m.mean_recovery_frames = j.at("mean_recovery_frames");
  m.unrecovered = j.at("unrecovered");
  m.fps = j.at("fps");
  m.ms_per_frame = j.at("ms_per_frame");
  return m;
}

json to_json(const CellMetrics& c) {
  return {{"runs", c.runs},
          {"rms_mean_m", number(c.rms_mean_m)},
          {"rms_std_m", number(c.rms_std_m)},
          {"rms_xyz_mean_m", to_json(c.rms_xyz_mean_m)},
          {"rms_joint_mean_m", to_json(c.rms_joint_mean_m)},
          {"dispersion_m", c.dispersion_m},
          {"tracked_share_mean", c.tracked_share_mean},
          {"frames_to_lock_mean", c.frames_to_lock_mean},
          {"runs_never_locked", c.runs_never_locked},
          {"mean_recovery_frames", c.mean_recovery_frames},
          {"fps_mean", c.fps_mean},
          {"ms_per_frame_mean", c.ms_per_frame_mean}};
}
CellMetrics cell_metrics(const json& j) {
  CellMetrics c;
  c.runs = j.at("runs");
  c.rms_mean_m = number(j.at("rms_mean_m"));
  c.rms_std_m = number(j.at("rms_std_m"));
  c.rms_xyz_mean_m = vec3(j.at("rms_xyz_mean_m"));
  c.rms_joint_mean_m = joints(j.at("rms_joint_mean_m"));
  c.dispersion_m = j.at("dispersion_m");
  c.tracked_share_mean = j.at("tracked_share_mean");
  c.frames_to_lock_mean = j.at("frames_to_lock_mean");
  c.runs_never_locked = j.at("runs_never_locked");
  c.mean_recovery_frames = j.at("mean_recovery_frames");
  c.fps_mean = j.at("fps_mean");
  c.ms_per_frame_mean = j.at("ms_per_frame_mean");
  return c;
}

}  // namespace

std::string cell_key(const Cell& cell) {
  return fmt::format(
      "recording={}\ncues={}\nfilter={}\nparticles={}\nruns={}\nbase_seed={}\n"
      "config=\n{}",
      cell.recording, cell.cues, cell.filter, cell.particles, cell.runs, cell.base_seed,
      cell.config_text);
}

std::string fnv1a_hex(std::string_view text) {
  uint64_t h = 0xcbf29ce484222325ull;
  for (const unsigned char c : text) {
    h ^= c;
    h *= 0x100000001b3ull;
  }
  return fmt::format("{:016x}", h);
}

std::string cell_hash(const Cell& cell) { return fnv1a_hex(cell_key(cell)); }

std::optional<Cell> parse_cell_key(const std::string& key) {
  Cell c;
  size_t pos = 0;
  // Reads "<name>=<value>\n" at pos.
  const auto field = [&](std::string_view name, std::string& value) {
    if (key.compare(pos, name.size(), name) != 0 || pos + name.size() >= key.size() ||
        key[pos + name.size()] != '=') {
      return false;
    }
    const size_t begin = pos + name.size() + 1;
    const size_t end = key.find('\n', begin);
    if (end == std::string::npos) return false;
    value = key.substr(begin, end - begin);
    pos = end + 1;
    return true;
  };
  const auto number = [](const std::string& text, auto& out) {
    const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), out);
    return ec == std::errc() && ptr == text.data() + text.size();
  };
  std::string particles, runs, seed, config_marker;
  if (!field("recording", c.recording) || !field("cues", c.cues) || !field("filter", c.filter) ||
      !field("particles", particles) || !field("runs", runs) || !field("base_seed", seed) ||
      !field("config", config_marker) || !config_marker.empty()) {
    return std::nullopt;
  }
  if (!number(particles, c.particles) || !number(runs, c.runs) || !number(seed, c.base_seed)) {
    return std::nullopt;
  }
  c.config_text = key.substr(pos);
  if (cell_key(c) != key) return std::nullopt;
  return c;
}

Shard Shard::parse(std::string_view text) {
  const auto bad = [&] {
    return std::invalid_argument(fmt::format(
        "--shard '{}': expected i/n with 0 <= i < n, e.g. 0/4 for the first of four shards", text));
  };
  const size_t slash = text.find('/');
  if (slash == std::string_view::npos) throw bad();
  Shard s;
  const auto parse_int = [&](std::string_view part, int& out) {
    const auto [ptr, ec] = std::from_chars(part.data(), part.data() + part.size(), out);
    if (ec != std::errc() || ptr != part.data() + part.size()) throw bad();
  };
  parse_int(text.substr(0, slash), s.index);
  parse_int(text.substr(slash + 1), s.count);
  if (s.count < 1 || s.index < 0 || s.index >= s.count) throw bad();
  return s;
}

std::vector<Cell> build_grid(const GridConfig& grid, const std::vector<std::string>& recordings,
                             const std::string& config_text) {
  std::vector<Cell> cells;
  std::set<std::string> seen;
  const auto add = [&](const std::string& recording, const std::string& cues,
                       const std::string& filter, int particles) {
    Cell c{recording, cues, filter, particles, grid.runs, grid.base_seed, config_text};
    if (seen.insert(cell_key(c)).second) cells.push_back(std::move(c));
  };
  for (const std::string& r : recordings) {
    for (const std::string& cues : grid.cue_sets) {
      add(r, cues, grid.cue_study_filter, grid.cue_study_particles);
    }
    for (const std::string& f : grid.filters) {
      add(r, grid.filter_study_cues, f, grid.filter_study_particles);
    }
    for (const std::string& f : grid.budget_study_filters) {
      for (int n : grid.budgets) add(r, grid.budget_study_cues, f, n);
    }
  }
  return cells;
}

CellCache::CellCache(std::filesystem::path dir) : dir_(std::move(dir)) {
  std::error_code ec;
  std::filesystem::create_directories(dir_, ec);
  if (ec) {
    throw std::runtime_error(
        fmt::format("cannot create the result cache directory {}: {}; "
                    "choose a writable --out directory",
                    dir_.string(), ec.message()));
  }
}

std::filesystem::path CellCache::path_of(const Cell& cell) const {
  return dir_ / (cell_hash(cell) + ".json");
}

std::optional<CellRecord> CellCache::load(const Cell& cell) const {
  std::ifstream in(path_of(cell));
  if (!in) return std::nullopt;
  try {
    const json j = json::parse(in);
    // A hash collision or a hand-edited file must not pass for this cell.
    if (j.at("key").get<std::string>() != cell_key(cell)) return std::nullopt;
    CellRecord record;
    record.cell = cell_metrics(j.at("cell"));
    for (const json& r : j.at("runs")) record.runs.push_back(run_metrics(r));
    return record;
  } catch (const json::exception&) {
    return std::nullopt;
  }
}

std::vector<std::pair<Cell, CellRecord>> CellCache::load_all() const {
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(dir_)) {
    if (e.path().extension() == ".json") files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  std::vector<std::pair<Cell, CellRecord>> out;
  for (const auto& file : files) {
    std::ifstream in(file);
    try {
      const json j = json::parse(in);
      const std::optional<Cell> cell = parse_cell_key(j.at("key").get<std::string>());
      if (!cell || path_of(*cell) != file) continue;
      if (auto record = load(*cell)) out.emplace_back(*cell, *record);
    } catch (const json::exception&) {
      continue;
    }
  }
  return out;
}

void CellCache::store(const Cell& cell, const CellRecord& record) const {
  json j;
  j["key"] = cell_key(cell);
  j["cell"] = to_json(record.cell);
  j["runs"] = json::array();
  for (const RunMetrics& m : record.runs) j["runs"].push_back(to_json(m));
  const std::filesystem::path final_path = path_of(cell);
  std::filesystem::path tmp = final_path;
  tmp += ".tmp";
  {
    std::ofstream out(tmp);
    out << j.dump(1) << '\n';
    if (!out) {
      throw std::runtime_error(
          fmt::format("cannot write {}: disk full or not writable", tmp.string()));
    }
  }
  std::filesystem::rename(tmp, final_path);  // atomic: a shard never reads half a file
}

}  // namespace hmc::pipeline
