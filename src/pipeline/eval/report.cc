#include "pipeline/eval/report.h"

#include <fmt/format.h>

#include <cmath>
#include <fstream>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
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

// A small plotting canvas: data coordinates to pixels, axes with ticks.
struct Plot {
  cv::Mat img;
  cv::Rect area;
  double x0, x1, y0, y1;
  bool log_x;
  Plot(const std::string& title, const std::string& y_label, double x_min, double x_max,
       double y_max, bool logarithmic_x)
      : img(480, 720, CV_8UC3, cv::Scalar(255, 255, 255)),
        area(80, 50, 600, 360),
        x0(logarithmic_x ? std::log10(x_min) : x_min),
        x1(logarithmic_x ? std::log10(x_max) : x_max),
        y0(0.0),
        y1(y_max),
        log_x(logarithmic_x) {
    cv::rectangle(img, area, cv::Scalar(0, 0, 0), 1);
    cv::putText(img, title, {80, 30}, cv::FONT_HERSHEY_SIMPLEX, 0.6, {0, 0, 0}, 1, cv::LINE_AA);
    cv::putText(img, y_label, {5, 30}, cv::FONT_HERSHEY_SIMPLEX, 0.45, {0, 0, 0}, 1, cv::LINE_AA);
    for (int i = 0; i <= 5; ++i) {
      const double y = y0 + (y1 - y0) * i / 5;
      const cv::Point p = to_px(x_min, y);
      cv::line(img, {area.x - 5, p.y}, {area.x, p.y}, {0, 0, 0});
      cv::putText(img, fmt::format("{:.1f}", y), {area.x - 55, p.y + 5}, cv::FONT_HERSHEY_SIMPLEX,
                  0.4, {0, 0, 0}, 1, cv::LINE_AA);
    }
  }
  cv::Point to_px(double x, double y) const {
    const double xv = log_x ? std::log10(x) : x;
    const double u = area.x + area.width * (xv - x0) / (x1 - x0);
    const double v = area.y + area.height * (1.0 - (y - y0) / (y1 - y0));
    return {static_cast<int>(std::lround(u)), static_cast<int>(std::lround(v))};
  }
  void x_tick(double x, const std::string& label) {
    const cv::Point p = to_px(x, y0);
    cv::line(img, p, {p.x, p.y + 5}, {0, 0, 0});
    cv::putText(img, label, {p.x - 25, p.y + 20}, cv::FONT_HERSHEY_SIMPLEX, 0.4, {0, 0, 0}, 1,
                cv::LINE_AA);
  }
};

const std::array<cv::Scalar, 6> kColours{cv::Scalar(200, 80, 30),  cv::Scalar(30, 30, 200),
                                         cv::Scalar(40, 150, 40),  cv::Scalar(160, 40, 160),
                                         cv::Scalar(20, 140, 200), cv::Scalar(90, 90, 90)};

double max_value(const std::vector<StudyRow>& rows) {
  double m = 0.01;
  for (const StudyRow& r : rows) {
    if (!std::isnan(r.mean.rms_mean_m))
      m = std::max(m, 100.0 * (r.mean.rms_mean_m + r.mean.rms_std_m));
  }
  return m * 1.15;
}

void plot_filters(const std::filesystem::path& file, const std::vector<StudyRow>& rows) {
  const int n = static_cast<int>(rows.size());
  Plot plot("RMS (bars, +-1 sd over runs), dispersion (dots)", "cm", 0.0, std::max(n, 1),
            max_value(rows), false);
  for (int i = 0; i < n; ++i) {
    const CellMetrics& m = rows[i].mean;
    const double x = i + 0.5;
    plot.x_tick(x, rows[i].label);
    if (std::isnan(m.rms_mean_m)) continue;
    const cv::Point top = plot.to_px(x - 0.3, 100.0 * m.rms_mean_m);
    const cv::Point bottom = plot.to_px(x + 0.3, 0.0);
    cv::rectangle(plot.img, top, bottom, kColours[i % kColours.size()], cv::FILLED);
    const cv::Point hi = plot.to_px(x, 100.0 * (m.rms_mean_m + m.rms_std_m));
    const cv::Point lo = plot.to_px(x, 100.0 * std::max(0.0, m.rms_mean_m - m.rms_std_m));
    cv::line(plot.img, hi, lo, {0, 0, 0}, 2);
    cv::circle(plot.img, plot.to_px(x, 100.0 * m.dispersion_m), 6, {0, 0, 0}, cv::FILLED);
  }
  cv::imwrite(file.string(), plot.img);
}

void plot_budgets(const std::filesystem::path& file, const GridConfig& grid,
                  const std::vector<CellResult>& results) {
  if (grid.budgets.empty()) return;
  std::vector<StudyRow> all;
  std::map<std::string, std::vector<std::pair<int, StudyRow>>> lines;
  for (const std::string& f : grid.budget_study_filters) {
    for (int n : grid.budgets) {
      StudyRow row = average(f, matching(results, grid.budget_study_cues, f, n));
      if (row.recordings == 0) continue;
      all.push_back(row);
      lines[f].emplace_back(n, row);
    }
  }
  const auto [lo, hi] = std::minmax_element(grid.budgets.begin(), grid.budgets.end());
  Plot plot("RMS error vs particles per frame (equal likelihood evaluations)", "cm", *lo * 0.8,
            *hi * 1.25, max_value(all), true);
  for (int n : grid.budgets) plot.x_tick(n, std::to_string(n));
  int colour = 0;
  for (const std::string& f : grid.budget_study_filters) {
    const cv::Scalar c = kColours[colour++ % kColours.size()];
    cv::Point previous(-1, -1);
    for (const auto& [n, row] : lines[f]) {
      if (std::isnan(row.mean.rms_mean_m)) continue;
      const cv::Point p = plot.to_px(n, 100.0 * row.mean.rms_mean_m);
      if (previous.x >= 0) cv::line(plot.img, previous, p, c, 2, cv::LINE_AA);
      cv::circle(plot.img, p, 4, c, cv::FILLED);
      previous = p;
    }
    cv::putText(plot.img, f, {plot.area.x + 10, plot.area.y + 20 * colour},
                cv::FONT_HERSHEY_SIMPLEX, 0.5, c, 1, cv::LINE_AA);
  }
  cv::imwrite(file.string(), plot.img);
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
  const std::vector<StudyRow> filters = filter_study(grid, results);
  plot_filters(dir / "fig_filters.png", filters);
  plot_budgets(dir / "fig_budgets.png", grid, results);

  const std::filesystem::path md = dir / "report.md";
  std::ofstream out(md);
  out << "# hmc-eval report\n\n" << title_note << "\n\n";
  out << "RMS: per-joint Euclidean error, RMS over the frames from the first lock on, averaged "
         "over the 8 scored joints; X/Y/Z split likewise. Dispersion: spread of the estimated "
         "joints over the seeded runs. ± is the standard deviation of the run RMS over runs. "
         "rec. = recordings averaged.\n\n";
  out << fmt::format("## Cues ({} filter, {} particles)\n\n", grid.cue_study_filter,
                     grid.cue_study_particles);
  table(out, "cues", cue_study(grid, results));
  out << fmt::format("\n## Filters (cues {}, {} likelihood evaluations per frame)\n\n",
                     grid.filter_study_cues, grid.filter_study_particles);
  table(out, "filter", filters);
  out << "\n![RMS and dispersion per filter](fig_filters.png)\n";
  out << fmt::format("\n## Budgets (cues {})\n\n", grid.budget_study_cues);
  table(out, "filter@particles", budget_study(grid, results));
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
