// The evaluation grid of hmc-eval: cells (recording x cue set x filter x particle budget),
// their content hash for the result cache, sharding across machines, and the cache itself.
// Thread-safety: Grid functions are pure; CellCache writes each cell's file atomically, so
// several processes (shards) may share one cache directory.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "pipeline/eval/metrics.h"

namespace hmc::pipeline {

/// One configuration evaluated on one recording with `runs` seeded runs.
struct Cell {
  std::string recording;  ///< recording directory as given
  std::string cues;       ///< e.g. "ed,sd,3d"
  std::string filter;     ///< sir | qrs | partitioned | qrs-partitioned | partitioned-qrs | apf
  int particles = 0;      ///< likelihood-evaluation budget per frame, in particles
  int runs = 0;
  uint64_t base_seed = 0;  ///< run r uses seed base_seed + r
  /// The effective tracker configuration (YAML text) every run starts from; part of the hash
  /// so a changed default never reuses stale results.
  std::string config_text;
};

/// The canonical text a cell is identified by (every field, in a fixed order).
std::string cell_key(const Cell& cell);
/// 64-bit FNV-1a of `text`, as 16 lowercase hex digits.
std::string fnv1a_hex(std::string_view text);
/// fnv1a_hex of cell_key.
std::string cell_hash(const Cell& cell);
/// The Cell whose cell_key is `key`, or nullopt if `key` is not such a text.
std::optional<Cell> parse_cell_key(const std::string& key);

/// Which part of the grid this process runs: cells whose index i satisfies i % count == index.
struct Shard {
  int index = 0;
  int count = 1;
  /// Parses "i/n" with 0 <= i < n; throws std::invalid_argument naming the text otherwise.
  static Shard parse(std::string_view text);
  bool owns(size_t cell_index) const {
    return static_cast<int>(cell_index % static_cast<size_t>(count)) == index;
  }
};

/// The three studies of the paper's Fig. 3: cue sets at a fixed filter and budget, filters at
/// equal budget, and budgets per filter.
struct GridConfig {
  std::vector<std::string> cue_sets{"ed", "ed,sd", "ed,sd,3d", "ed,sd,3d,c"};
  /// Filter and budget of the cue study (the paper: 1000 particles).
  std::string cue_study_filter = "sir";
  int cue_study_particles = 1000;
  std::vector<std::string> filters{
      "sir", "qrs", "partitioned", "qrs-partitioned", "partitioned-qrs", "apf"};
  /// Cues and budget of the filter study.
  std::string filter_study_cues = "ed,sd,3d";
  int filter_study_particles = 500;
  std::vector<int> budgets{100, 250, 500, 1000, 2000, 4000};
  std::vector<std::string> budget_study_filters{"sir", "partitioned", "apf"};
  std::string budget_study_cues = "ed,sd,3d";
  int runs = 30;
  uint64_t base_seed = 1;
};

/// All distinct cells of the three studies for every recording, in a deterministic order
/// (by recording, then study order); a cell shared by two studies appears once.
std::vector<Cell> build_grid(const GridConfig& grid, const std::vector<std::string>& recordings,
                             const std::string& config_text);

/// What the cache holds per cell.
struct CellRecord {
  CellMetrics cell;
  std::vector<RunMetrics> runs;
};

class CellCache {
 public:
  /// Creates `dir` if needed; throws std::runtime_error naming it if that fails.
  explicit CellCache(std::filesystem::path dir);
  /// The stored record of this cell, or nullopt if it has not been run (or its file is
  /// unreadable, which is logged by the caller as a re-run).
  std::optional<CellRecord> load(const Cell& cell) const;
  void store(const Cell& cell, const CellRecord& record) const;
  /// Every readable cell in the cache (by file name), whatever its tracker config: for
  /// reporting results computed with another build or config.
  std::vector<std::pair<Cell, CellRecord>> load_all() const;
  std::filesystem::path path_of(const Cell& cell) const;

 private:
  std::filesystem::path dir_;
};

}  // namespace hmc::pipeline
