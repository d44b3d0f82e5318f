// The hmc-eval report: Markdown tables of the three studies (cues, filters, budgets), a CSV
// of every run, and a CSV of the studies' rows that tools/plot-study.py draws as the figures
// (in the style of the paper's Fig. 3).
// Thread-safety: plain functions.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "pipeline/eval/grid.h"

namespace hmc::pipeline {

struct CellResult {
  Cell cell;
  CellRecord record;
};

/// A study's row: one configuration averaged over the recordings it ran on.
struct StudyRow {
  std::string label;
  int recordings = 0;
  CellMetrics mean;  ///< recording-averaged cell metrics (runs summed)
};

/// Rows of each study, in the order the grid lists them. Cells missing from `results`
/// (another shard's, or not run yet) are left out of the averages.
std::vector<StudyRow> cue_study(const GridConfig& grid, const std::vector<CellResult>& results);
std::vector<StudyRow> filter_study(const GridConfig& grid, const std::vector<CellResult>& results);
/// One row per (filter, budget), labelled "filter@particles".
std::vector<StudyRow> budget_study(const GridConfig& grid, const std::vector<CellResult>& results);

/// Writes report.md, runs.csv and studies.csv into `dir`, returning the path of report.md.
/// report.md shows fig_cues.png, fig_filters.png and fig_budgets.png, which
/// tools/plot-study.py draws from studies.csv. `title_note` is a paragraph put under the title
/// (what was run, where). Throws std::runtime_error naming a file that cannot be written.
std::filesystem::path write_report(const std::filesystem::path& dir, const GridConfig& grid,
                                   const std::vector<CellResult>& results,
                                   const std::string& title_note);

}  // namespace hmc::pipeline
