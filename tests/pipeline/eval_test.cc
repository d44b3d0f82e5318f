#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "pipeline/eval/grid.h"
#include "pipeline/eval/metrics.h"
#include "pipeline/eval/report.h"

namespace hmc::pipeline {
namespace {

// A run over `n` frames whose truth is the origin for every joint and whose estimate is
// offset by `error` on every joint, with the given statuses ('s' searching, 't' tracking,
// 'l' lost).
RunResult make_run(const std::string& statuses, const Eigen::Vector3d& error) {
  RunResult run;
  for (size_t i = 0; i < statuses.size(); ++i) {
    FrameResult f;
    f.seq = static_cast<int64_t>(i);
    f.status = statuses[i] == 't'   ? pf::TrackStatus::kTracking
               : statuses[i] == 'l' ? pf::TrackStatus::kLost
                                    : pf::TrackStatus::kSearching;
    f.has_truth = true;
    for (int j = 0; j < kJointCount; ++j) {
      f.truth[j] = Eigen::Vector3d::Zero();
      f.estimate[j] = error;
    }
    run.frames.push_back(f);
  }
  run.wall_seconds = 0.5;
  return run;
}

TEST(EvalMetrics, RmsAveragesJointsAndSplitsAxes) {
  // Joints 1..7 are off by (3, 4, 0) cm in every frame; joint 0 by 10 cm in z in two frames.
  RunResult run = make_run("tttt", {0.03, 0.04, 0.0});
  run.frames[0].estimate[0] = {0.0, 0.0, 0.1};
  run.frames[1].estimate[0] = {0.0, 0.0, 0.1};
  run.frames[2].estimate[0] = {0.0, 0.0, 0.0};
  run.frames[3].estimate[0] = {0.0, 0.0, 0.0};
  const RunMetrics m = score_run(run);
  EXPECT_EQ(m.scored_frames, 4);
  // Joint 0: sqrt((0.01 + 0.01 + 0 + 0) / 4) = sqrt(0.005).
  EXPECT_NEAR(m.rms_joint_m[0], std::sqrt(0.005), 1e-12);
  for (int j = 1; j < kJointCount; ++j) EXPECT_NEAR(m.rms_joint_m[j], 0.05, 1e-12);
  EXPECT_NEAR(m.rms_m, (std::sqrt(0.005) + 7 * 0.05) / 8, 1e-12);
  EXPECT_NEAR(m.rms_xyz_m.x(), 7 * 0.03 / 8, 1e-12);
  EXPECT_NEAR(m.rms_xyz_m.y(), 7 * 0.04 / 8, 1e-12);
  EXPECT_NEAR(m.rms_xyz_m.z(), std::sqrt(0.005) / 8, 1e-12);
  EXPECT_NEAR(m.fps, 8.0, 1e-12);
  EXPECT_NEAR(m.ms_per_frame, 125.0, 1e-12);
}

TEST(EvalMetrics, LockAndRecoveryTimes) {
  // Locks at frame 2; lost at 4, back at 7 (3 frames); lost at 9, back at 10 (1 frame);
  // lost at 11 for good.
  const RunMetrics m =
      score_run(make_run("ssttlsstt"
                         "ltlsss",
                         {0.1, 0, 0}));
  EXPECT_EQ(m.frames_to_lock, 2);
  EXPECT_EQ(m.recoveries, 2);
  EXPECT_NEAR(m.mean_recovery_frames, 2.0, 1e-12);
  EXPECT_EQ(m.unrecovered, 1);
  EXPECT_NEAR(m.tracked_share, 5.0 / 15.0, 1e-12);
  // Frames before the lock are not scored; all later ones are.
  EXPECT_EQ(m.scored_frames, 13);
}

TEST(EvalMetrics, NeverLockedHasNoRmsAndNoTruthIsAnError) {
  const RunMetrics m = score_run(make_run("ssss", {0.1, 0, 0}));
  EXPECT_EQ(m.frames_to_lock, -1);
  EXPECT_TRUE(std::isnan(m.rms_m));
  RunResult no_truth = make_run("tt", {0, 0, 0});
  for (FrameResult& f : no_truth.frames) f.has_truth = false;
  EXPECT_THROW(score_run(no_truth), std::invalid_argument);
}

// Truth that scores nothing (all NaN, or of other seqs than frames.csv's) is refused naming
// truth.csv; rows all NaN among finite ones (the person out of view) are only not counted.
TEST(EvalMetrics, TruthThatScoresNothingIsRefusedNamingTheFile) {
  std::vector<drivers::FrameRow> frames(3);
  std::vector<drivers::TruthRow> truth(3);
  for (int i = 0; i < 3; ++i) {
    frames[static_cast<std::size_t>(i)].seq = static_cast<uint64_t>(10 + i);
    truth[static_cast<std::size_t>(i)].seq = static_cast<uint64_t>(10 + i);
    for (Eigen::Vector3d& p : truth[static_cast<std::size_t>(i)].joints_W) p.setOnes();
  }
  for (Eigen::Vector3d& p : truth[1].joints_W) p.setConstant(std::nan(""));
  truth[2].joints_W[0].x() = std::nan("");  // one unknown coordinate: still scored
  EXPECT_EQ(scorable_truth_rows(truth, frames), 2u);
  EXPECT_NO_THROW(require_scorable_truth(truth, frames, "rec/truth.csv"));
  const auto error = [&] {
    try {
      require_scorable_truth(truth, frames, "rec/truth.csv");
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  for (drivers::TruthRow& t : truth) t.seq += 100;
  EXPECT_EQ(scorable_truth_rows(truth, frames), 0u);
  EXPECT_EQ(error().rfind("rec/truth.csv: none of its 2 finite truth rows is of a frame", 0), 0u)
      << error();
  for (drivers::TruthRow& t : truth) {
    t.seq -= 100;
    for (Eigen::Vector3d& p : t.joints_W) p.setConstant(std::nan(""));
  }
  EXPECT_EQ(error().rfind("rec/truth.csv: no finite truth rows (all 3 rows NaN)", 0), 0u)
      << error();
}

TEST(EvalMetrics, DispersionIsTheSpreadOfEstimatesOverRuns) {
  // Two runs whose estimates differ by 2 cm in x: each is 1 cm from the mean, so the
  // population variance is 1e-4 m^2 and the dispersion 1 cm, whatever the truth.
  std::vector<RunResult> runs{make_run("tttt", {0.05, 0, 0}), make_run("tttt", {0.07, 0, 0})};
  std::vector<RunMetrics> metrics{score_run(runs[0]), score_run(runs[1])};
  const CellMetrics c = aggregate(runs, metrics);
  EXPECT_EQ(c.runs, 2);
  EXPECT_NEAR(c.dispersion_m, 0.01, 1e-12);
  EXPECT_NEAR(c.rms_mean_m, 0.06, 1e-12);
  // Sample std of {0.05, 0.07}.
  EXPECT_NEAR(c.rms_std_m, std::sqrt(2 * 0.01 * 0.01), 1e-12);
  EXPECT_NEAR(c.frames_to_lock_mean, 0.0, 1e-12);

  runs[1].frames.pop_back();
  metrics[1] = score_run(runs[1]);
  EXPECT_THROW(aggregate(runs, metrics), std::invalid_argument);
}

TEST(EvalMetrics, CellWithARunThatNeverLocked) {
  std::vector<RunResult> runs{make_run("tttt", {0.05, 0, 0}), make_run("ssss", {0.07, 0, 0})};
  std::vector<RunMetrics> metrics{score_run(runs[0]), score_run(runs[1])};
  const CellMetrics c = aggregate(runs, metrics);
  EXPECT_EQ(c.runs_never_locked, 1);
  EXPECT_NEAR(c.rms_mean_m, 0.05, 1e-12);  // over the runs that have an RMS
  EXPECT_NEAR(c.tracked_share_mean, 0.5, 1e-12);
  EXPECT_EQ(c.dispersion_m, 0.0);  // no frames scored by every run
}

TEST(EvalGrid, StudiesShareCellsAndShardsPartitionThem) {
  GridConfig g;
  g.cue_sets = {"ed", "ed,sd,3d"};
  g.cue_study_filter = "sir";
  g.cue_study_particles = 500;
  g.filters = {"sir", "apf"};
  g.filter_study_cues = "ed,sd,3d";
  g.filter_study_particles = 500;
  g.budgets = {100, 500};
  g.budget_study_filters = {"sir"};
  g.budget_study_cues = "ed,sd,3d";
  const auto cells = build_grid(g, {"a", "b"}, "cfg");
  // Per recording: cue study 2, filter study 2 of which (ed,sd,3d / sir / 500) repeats the
  // cue study, budget study 2 of which (sir / 500) repeats it again: 2 + 1 + 1 = 4.
  ASSERT_EQ(cells.size(), 8u);
  std::set<std::string> hashes;
  for (const Cell& c : cells) hashes.insert(cell_hash(c));
  EXPECT_EQ(hashes.size(), cells.size());

  const Shard s0 = Shard::parse("0/3"), s1 = Shard::parse("1/3"), s2 = Shard::parse("2/3");
  for (size_t i = 0; i < cells.size(); ++i) {
    EXPECT_EQ(s0.owns(i) + s1.owns(i) + s2.owns(i), 1) << i;
  }
  for (const char* bad : {"3/3", "1", "-1/2", "a/b", "1/0", "1/2x"}) {
    EXPECT_THROW(Shard::parse(bad), std::invalid_argument) << bad;
  }
}

TEST(EvalGrid, HashFollowsEveryField) {
  const Cell base{"rec", "ed", "sir", 500, 30, 1, "cfg"};
  const std::string h = cell_hash(base);
  EXPECT_EQ(h.size(), 16u);
  EXPECT_EQ(cell_hash(base), h);
  Cell c = base;
  c.config_text = "cfg2";
  EXPECT_NE(cell_hash(c), h);
  c = base;
  c.particles = 501;
  EXPECT_NE(cell_hash(c), h);
  c = base;
  c.base_seed = 2;
  EXPECT_NE(cell_hash(c), h);
}

TEST(EvalCache, StoresLoadsAndRejectsForeignOrDamagedFiles) {
  const auto dir = std::filesystem::temp_directory_path() / "hmc_eval_cache_test";
  std::filesystem::remove_all(dir);
  const CellCache cache(dir);
  const Cell cell{"rec", "ed", "sir", 500, 2, 1, "cfg"};
  EXPECT_FALSE(cache.load(cell).has_value());

  std::vector<RunResult> runs{make_run("sttt", {0.05, 0, 0}), make_run("ssss", {0.07, 0, 0})};
  CellRecord record;
  record.runs = {score_run(runs[0]), score_run(runs[1])};
  record.cell = aggregate(runs, record.runs);
  cache.store(cell, record);
  const auto loaded = cache.load(cell);
  ASSERT_TRUE(loaded.has_value());
  EXPECT_EQ(loaded->runs.size(), 2u);
  EXPECT_NEAR(loaded->cell.rms_mean_m, record.cell.rms_mean_m, 1e-15);
  EXPECT_EQ(loaded->runs[0].frames_to_lock, 1);
  EXPECT_TRUE(std::isnan(loaded->runs[1].rms_m));  // NaN survives as null

  // Another cell never reads this one's file, even if it were renamed onto its hash.
  Cell other = cell;
  other.particles = 1000;
  std::filesystem::copy_file(cache.path_of(cell), cache.path_of(other));
  EXPECT_FALSE(cache.load(other).has_value());

  // A truncated file means "not run yet", never a crash.
  std::ofstream(cache.path_of(cell), std::ios::trunc) << "{\"key\": ";
  EXPECT_FALSE(cache.load(cell).has_value());
  std::filesystem::remove_all(dir);
}

TEST(EvalCache, KeysParseBackAndLoadAllListsEveryCell) {
  const Cell cell{"dir/rec", "ed,sd", "apf", 250, 3, 7, "run:\n  threads: 1\nfilter=x\n"};
  const auto parsed = parse_cell_key(cell_key(cell));
  ASSERT_TRUE(parsed.has_value());
  EXPECT_EQ(cell_key(*parsed), cell_key(cell));
  EXPECT_EQ(parsed->particles, 250);
  EXPECT_EQ(parsed->base_seed, 7u);
  EXPECT_EQ(parsed->config_text, cell.config_text);
  EXPECT_FALSE(parse_cell_key("recording=a\ncues=ed\n").has_value());
  EXPECT_FALSE(parse_cell_key("nothing").has_value());

  const auto dir = std::filesystem::temp_directory_path() / "hmc_eval_cache_all_test";
  std::filesystem::remove_all(dir);
  const CellCache cache(dir);
  std::vector<RunResult> runs{make_run("tttt", {0.05, 0, 0})};
  CellRecord record;
  record.runs = {score_run(runs[0])};
  record.cell = aggregate(runs, record.runs);
  Cell other = cell;
  other.config_text = "another config";
  cache.store(cell, record);
  cache.store(other, record);
  std::ofstream(dir / "0000000000000000.json") << "{\"key\": ";  // damaged: skipped
  const auto all = cache.load_all();
  ASSERT_EQ(all.size(), 2u);
  std::set<std::string> configs{all[0].first.config_text, all[1].first.config_text};
  EXPECT_EQ(configs, (std::set<std::string>{cell.config_text, other.config_text}));
  EXPECT_NEAR(all[0].second.cell.rms_mean_m, 0.05, 1e-12);
  std::filesystem::remove_all(dir);
}

TEST(EvalReport, StudiesAverageOverRecordingsAndTheReportIsWritten) {
  GridConfig g;
  g.cue_sets = {"ed", "ed,sd"};
  g.cue_study_filter = "sir";
  g.cue_study_particles = 100;
  g.filters = {"sir"};
  g.filter_study_cues = "ed,sd";
  g.filter_study_particles = 100;
  g.budgets = {100};
  g.budget_study_filters = {"sir"};
  g.budget_study_cues = "ed,sd";
  g.runs = 1;
  const auto cells = build_grid(g, {"a", "b"}, "cfg");
  ASSERT_EQ(cells.size(), 4u);
  std::vector<CellResult> results;
  for (const Cell& c : cells) {
    // Recording a is off by 4 cm, b by 8 cm; adding skin halves the error.
    const double error = (c.recording == "a" ? 0.04 : 0.08) / (c.cues == "ed" ? 1.0 : 2.0);
    std::vector<RunResult> runs{make_run("tt", {error, 0, 0})};
    CellRecord record;
    record.runs = {score_run(runs[0])};
    record.cell = aggregate(runs, record.runs);
    results.push_back({c, record});
  }
  const auto cue_rows = cue_study(g, results);
  ASSERT_EQ(cue_rows.size(), 2u);
  EXPECT_EQ(cue_rows[0].recordings, 2);
  EXPECT_NEAR(cue_rows[0].mean.rms_mean_m, 0.06, 1e-12);
  EXPECT_NEAR(cue_rows[1].mean.rms_mean_m, 0.03, 1e-12);
  // The filter and budget rows are the (ed,sd / sir / 100) cells again.
  EXPECT_NEAR(filter_study(g, results)[0].mean.rms_mean_m, 0.03, 1e-12);
  EXPECT_NEAR(budget_study(g, results)[0].mean.rms_mean_m, 0.03, 1e-12);
  // A shard holding only recording a averages only that.
  std::vector<CellResult> only_a;
  for (const CellResult& r : results) {
    if (r.cell.recording == "a") only_a.push_back(r);
  }
  EXPECT_NEAR(cue_study(g, only_a)[0].mean.rms_mean_m, 0.04, 1e-12);

  const auto dir = std::filesystem::temp_directory_path() / "hmc_eval_report_test";
  std::filesystem::remove_all(dir);
  const auto md = write_report(dir, g, results, "tiny grid");
  std::ifstream in(md);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("| ed | 6.0 |"), std::string::npos) << text;
  EXPECT_NE(text.find("| ed,sd | 3.0 |"), std::string::npos) << text;
  EXPECT_NE(text.find("](fig_filters.png)"), std::string::npos) << text;
  // The studies' rows, for tools/plot-study.py: header, two cue sets, one filter, one budget.
  std::ifstream studies(dir / "studies.csv");
  std::vector<std::string> rows;
  for (std::string line; std::getline(studies, line);) rows.push_back(line);
  ASSERT_EQ(rows.size(), 5u);
  EXPECT_EQ(rows[0].rfind("study,label,cues,filter,particles,recordings,runs,rms_m,", 0), 0u);
  EXPECT_EQ(rows[1].rfind("cues,\"ed\",\"ed\",sir,100,2,2,0.06", 0), 0u) << rows[1];
  EXPECT_EQ(rows[3].rfind("filters,\"sir\",\"ed,sd\",sir,100,2,2,0.03", 0), 0u) << rows[3];
  EXPECT_EQ(rows[4].rfind("budgets,\"sir@100\",\"ed,sd\",sir,100,2,2,0.03", 0), 0u) << rows[4];
  std::ifstream csv(dir / "runs.csv");
  int lines = 0;
  for (std::string line; std::getline(csv, line);) ++lines;
  EXPECT_EQ(lines, 1 + 4);  // header + one run per cell
  std::filesystem::remove_all(dir);
}

TEST(EvalReport, NeverLockedCellsAreShownAsSuchAndLeftOutOfTheLockTime) {
  GridConfig g;
  g.cue_sets = {"ed", "ed,sd"};
  g.cue_study_filter = "sir";
  g.cue_study_particles = 100;
  g.filters = {"sir"};
  g.filter_study_cues = "ed,sd";
  g.filter_study_particles = 100;
  g.budgets = {100};
  g.budget_study_filters = {"sir"};
  g.budget_study_cues = "ed,sd";
  g.runs = 1;
  std::vector<CellResult> results;
  for (const Cell& c : build_grid(g, {"a", "b"}, "cfg")) {
    // ed never locks anywhere; ed,sd locks after 1 frame on a and 3 frames on b.
    const std::string statuses = c.cues == "ed" ? "ssss" : (c.recording == "a" ? "sttt" : "ssst");
    std::vector<RunResult> runs{make_run(statuses, {0.02, 0, 0})};
    CellRecord record;
    record.runs = {score_run(runs[0])};
    record.cell = aggregate(runs, record.runs);
    results.push_back({c, record});
  }
  const auto rows = cue_study(g, results);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].mean.frames_to_lock_mean, -1.0);
  EXPECT_TRUE(std::isnan(rows[0].mean.rms_xyz_mean_m.x()));
  EXPECT_EQ(rows[0].mean.runs_never_locked, 2);
  EXPECT_NEAR(rows[1].mean.frames_to_lock_mean, 2.0, 1e-12);  // (1 + 3) / 2

  const auto dir = std::filesystem::temp_directory_path() / "hmc_eval_report_never_test";
  std::filesystem::remove_all(dir);
  const auto md = write_report(dir, g, results, "never locked");
  std::ifstream in(md);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("| ed | — | — | — | — | — | — | 0% | never | 2/2 |"), std::string::npos)
      << text;
  EXPECT_NE(text.find("| ed,sd | 2.0 |"), std::string::npos) << text;
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace hmc::pipeline
