#include "pipeline/eval/report.h"

#include <fmt/format.h>

#include <cmath>
#include <fstream>
#include <map>
#include <stdexcept>

namespace hmc::pipeline {
namespace {

// Averages cells over recordings; NaN RMS (a cell that never locked) is skipped.
StudyRow average(const std::string& label, const std::vector<const CellResult*>& cells) {
  StudyRow row;
  row.label = label;
  row.recordings = static_cast<int>(cells.size());
  if (cells.empty()) return row;
  int rms_cells = 0;
  int locked_cells = 0;
  CellMetrics& m = row.mean;
  m.rms_mean_m = m.rms_std_m = 0.0;
  for (const CellResult* c : cells) {
    const CellMetrics& x = c->record.cell;
    m.runs += x.runs;
    if (!std::isnan(x.rms_mean_m)) {
      ++rms_cells;
      m.rms_mean_m += x.rms_mean_m;
      m.rms_std_m += x.rms_std_m;
      m.rms_xyz_mean_m += x.rms_xyz_mean_m;
      for (int j = 0; j < kJointCount; ++j) m.rms_joint_mean_m[j] += x.rms_joint_mean_m[j];
      m.dispersion_m += x.dispersion_m;
    }
    m.tracked_share_mean += x.tracked_share_mean / cells.size();
    // Lock time only over cells where some run locked (-1 marks "none did").
    if (x.frames_to_lock_mean >= 0.0) {
      ++locked_cells;
      m.frames_to_lock_mean += x.frames_to_lock_mean;
    }
    m.runs_never_locked += x.runs_never_locked;
    m.mean_recovery_frames += x.mean_recovery_frames / cells.size();
    m.fps_mean += x.fps_mean / cells.size();
    m.ms_per_frame_mean += x.ms_per_frame_mean / cells.size();
  }
  m.frames_to_lock_mean = locked_cells == 0 ? -1.0 : m.frames_to_lock_mean / locked_cells;
  if (rms_cells == 0) {
    m.rms_mean_m = m.rms_std_m = m.dispersion_m = std::nan("");
    m.rms_xyz_mean_m.setConstant(std::nan(""));
    m.rms_joint_mean_m.fill(std::nan(""));
  } else {
    m.rms_mean_m /= rms_cells;
    m.rms_std_m /= rms_cells;
    m.rms_xyz_mean_m /= rms_cells;
    for (double& v : m.rms_joint_mean_m) v /= rms_cells;
    m.dispersion_m /= rms_cells;
  }
  return row;
}

std::vector<const CellResult*> matching(const std::vector<CellResult>& results,
                                        const std::string& cues, const std::string& filter,
                                        int particles) {
  std::vector<const CellResult*> out;
  for (const CellResult& r : results) {
    if (r.cell.cues == cues && r.cell.filter == filter && r.cell.particles == particles) {
      out.push_back(&r);
    }
  }
  return out;
}

std::string cm(double metres) {
  return std::isnan(metres) ? std::string("—") : fmt::format("{:.1f}", 100.0 * metres);
}

void table(std::ostream& out, const std::string& first_column, const std::vector<StudyRow>& rows) {
  out << "| " << first_column
      << " | RMS (cm) | ± over runs | X | Y | Z | dispersion (cm) | tracked | lock (frames) "
         "| runs never locked | recovery (frames) | fps | rec. |\n";
  out << "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const StudyRow& r : rows) {
    const CellMetrics& m = r.mean;
    const std::string lock = m.frames_to_lock_mean < 0.0
                                 ? std::string("never")
                                 : fmt::format("{:.1f}", m.frames_to_lock_mean);
    out << fmt::format(
        "| {} | {} | {} | {} | {} | {} | {} | {:.0f}% | {} | {}/{} | {:.1f} | {:.1f} | {} |\n",
        r.label, cm(m.rms_mean_m), cm(m.rms_std_m), cm(m.rms_xyz_mean_m.x()),
        cm(m.rms_xyz_mean_m.y()), cm(m.rms_xyz_mean_m.z()), cm(m.dispersion_m),
        100.0 * m.tracked_share_mean, lock, m.runs_never_locked, m.runs, m.mean_recovery_frames,
        m.fps_mean, r.recordings);
  }
}

/// One row of studies.csv: a study's row with the configuration it averaged.
void study_csv_row(std::ostream& out, const std::string& study, const std::string& cues,
                   const std::string& filter, int particles, const StudyRow& r) {
  const CellMetrics& m = r.mean;
  out << fmt::format("{},\"{}\",\"{}\",{},{},{},{},{},{},{},{},{}\n", study, r.label, cues, filter,
                     particles, r.recordings, m.runs, m.rms_mean_m, m.rms_std_m, m.dispersion_m,
                     m.tracked_share_mean, m.fps_mean);
}

}  // namespace

std::vector<StudyRow> cue_study(const GridConfig& grid, const std::vector<CellResult>& results) {
  std::vector<StudyRow> rows;
  for (const std::string& cues : grid.cue_sets) {
    rows.push_back(
        average(cues, matching(results, cues, grid.cue_study_filter, grid.cue_study_particles)));
  }
  return rows;
}

std::vector<StudyRow> filter_study(const GridConfig& grid, const std::vector<CellResult>& results) {
  std::vector<StudyRow> rows;
  for (const std::string& f : grid.filters) {
    rows.push_back(
        average(f, matching(results, grid.filter_study_cues, f, grid.filter_study_particles)));
  }
  return rows;
}

std::vector<StudyRow> budget_study(const GridConfig& grid, const std::vector<CellResult>& results) {
  std::vector<StudyRow> rows;
  for (const std::string& f : grid.budget_study_filters) {
    for (int n : grid.budgets) {
      rows.push_back(
          average(fmt::format("{}@{}", f, n), matching(results, grid.budget_study_cues, f, n)));
    }
  }
  return rows;
}

std::filesystem::path write_report(const std::filesystem::path& dir, const GridConfig& grid,
                                   const std::vector<CellResult>& results,
                                   const std::string& title_note) {
  std::filesystem::create_directories(dir);
  {
    std::ofstream csv(dir / "runs.csv");
    csv << "recording,cues,filter,particles,run,seed,rms_m,rms_x_m,rms_y_m,rms_z_m";
    for (const auto& name : kJointNames) csv << ",rms_" << name << "_m";
    csv << ",tracked_share,frames_to_lock,recoveries,mean_recovery_frames,fps\n";
    for (const CellResult& r : results) {
      for (size_t k = 0; k < r.record.runs.size(); ++k) {
        const RunMetrics& m = r.record.runs[k];
        csv << fmt::format("{},\"{}\",{},{},{},{},{},{},{},{}", r.cell.recording, r.cell.cues,
                           r.cell.filter, r.cell.particles, k, r.cell.base_seed + k, m.rms_m,
                           m.rms_xyz_m.x(), m.rms_xyz_m.y(), m.rms_xyz_m.z());
        for (double v : m.rms_joint_m) csv << ',' << v;
        csv << fmt::format(",{},{},{},{},{}\n", m.tracked_share, m.frames_to_lock, m.recoveries,
                           m.mean_recovery_frames, m.fps);
      }
    }
    if (!csv) throw std::runtime_error("cannot write " + (dir / "runs.csv").string());
  }
  const std::vector<StudyRow> cues = cue_study(grid, results);
  const std::vector<StudyRow> filters = filter_study(grid, results);
  const std::vector<StudyRow> budgets = budget_study(grid, results);
  {
    // What tools/plot-study.py draws the figures from.
    std::ofstream csv(dir / "studies.csv");
    csv << "study,label,cues,filter,particles,recordings,runs,rms_m,rms_sd_m,dispersion_m,"
           "tracked_share,fps\n";
    for (const StudyRow& r : cues) {
      study_csv_row(csv, "cues", r.label, grid.cue_study_filter, grid.cue_study_particles, r);
    }
    for (const StudyRow& r : filters) {
      study_csv_row(csv, "filters", grid.filter_study_cues, r.label, grid.filter_study_particles,
                    r);
    }
    std::size_t k = 0;  // budget_study's rows: filters outer, budgets inner
    for (const std::string& f : grid.budget_study_filters) {
      for (int n : grid.budgets)
        study_csv_row(csv, "budgets", grid.budget_study_cues, f, n, budgets[k++]);
    }
    if (!csv) throw std::runtime_error("cannot write " + (dir / "studies.csv").string());
  }

  const std::filesystem::path md = dir / "report.md";
  std::ofstream out(md);
  out << "# hmc-eval report\n\n" << title_note << "\n\n";
  out << "RMS: per-joint Euclidean error, RMS over the frames from the first lock on, averaged "
         "over the 8 scored joints; X/Y/Z split likewise. Dispersion: spread of the estimated "
         "joints over the seeded runs. ± is the standard deviation of the run RMS over runs. "
         "rec. = recordings averaged.\n\n";
  out << fmt::format("## Cues ({} filter, {} particles)\n\n", grid.cue_study_filter,
                     grid.cue_study_particles);
  table(out, "cues", cues);
  out << "\n![RMS and dispersion per cue set](fig_cues.png)\n";
  out << fmt::format("\n## Filters (cues {}, {} likelihood evaluations per frame)\n\n",
                     grid.filter_study_cues, grid.filter_study_particles);
  table(out, "filter", filters);
  out << "\n![RMS and dispersion per filter](fig_filters.png)\n";
  out << fmt::format("\n## Budgets (cues {})\n\n", grid.budget_study_cues);
  table(out, "filter@particles", budgets);
  out << "\n![RMS vs particles](fig_budgets.png)\n";
  out << "\n## Per joint (filter study, cm)\n\n| filter |";
  for (const auto& name : kJointNames) out << ' ' << name << " |";
  out << "\n|---|";
  for (int j = 0; j < kJointCount; ++j) out << "---|";
  out << '\n';
  for (const StudyRow& r : filters) {
    out << "| " << r.label << " |";
    for (double v : r.mean.rms_joint_mean_m) out << ' ' << cm(v) << " |";
    out << '\n';
  }
  if (!out) throw std::runtime_error("cannot write " + md.string());
  return md;
}

}  // namespace hmc::pipeline
