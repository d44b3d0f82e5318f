// hmc-eval as a process on a tiny grid over a 20-frame generated recording: the report and
// runs.csv, the cache re-used by a second invocation, shards covering the grid exactly once
// (the same numbers with one or two runs at a time), and the error for a recording without truth.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "../common/run_tool.h"
#include "../common/synthetic_recording.h"

namespace {

namespace fs = std::filesystem;

const fs::path kRoot = fs::path(::testing::TempDir()) / "hmc_eval_tool_test";
const std::string kEval = std::string(HMC_BINARY_DIR) + "/tools/hmc-eval";

const fs::path& recording() {
  static const fs::path dir =
      hmc::test_support::synthesize(kRoot / "wave20", "--procedural wave --frames 20 --seed 3");
  return dir;
}

using Result = hmc::test_support::ToolOutput;
using hmc::test_support::slurp;

Result run_eval(const std::vector<std::string>& args) {
  return hmc::test_support::run_tool(kEval, args, kRoot);
}

// The tiny grid: cue study {ed, ed+sd} with sir@60, filter study {sir, apf}@60 on ed,sd,3d,
// budget study sir@{30, 60} on ed,sd,3d. Distinct cells: ed/sir/60, ed,sd/sir/60,
// ed,sd,3d/sir/60 (shared by the filter and budget studies), ed,sd,3d/apf/60,
// ed,sd,3d/sir/30 = 5, times 2 runs = 10 rows of runs.csv.
constexpr int kCells = 5;
constexpr int kRuns = 2;

std::vector<std::string> tiny_grid(const fs::path& out) {
  return {recording().string(),
          "--out",
          out.string(),
          "--runs",
          std::to_string(kRuns),
          "--cue-set",
          "ed",
          "--cue-set",
          "ed,sd",
          "--cue-particles",
          "60",
          "--filters",
          "sir,apf",
          "--filter-particles",
          "60",
          "--budget-filters",
          "sir",
          "--budgets",
          "30,60"};
}

std::vector<std::string> lines_of(const fs::path& file) {
  std::vector<std::string> lines;
  std::ifstream in(file);
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty()) lines.push_back(line);
  }
  return lines;
}

/// runs.csv rows without the last column (fps, the only figure that depends on timing).
std::vector<std::string> rows_without_fps(const fs::path& file) {
  std::vector<std::string> rows = lines_of(file);
  for (std::string& r : rows) r = r.substr(0, r.rfind(','));
  return rows;
}

std::set<int> cells_ran(const std::string& out) {
  std::set<int> cells;
  const std::regex re("cell ([0-9]+) ran");
  for (auto it = std::sregex_iterator(out.begin(), out.end(), re); it != std::sregex_iterator();
       ++it) {
    cells.insert(std::stoi((*it)[1]));
  }
  return cells;
}

std::map<fs::path, fs::file_time_type> cache_files(const fs::path& dir) {
  std::map<fs::path, fs::file_time_type> files;
  for (const auto& e : fs::directory_iterator(dir / "cache")) files[e.path()] = e.last_write_time();
  return files;
}

TEST(EvalTool, WritesTheReportAndReusesTheCache) {
  ASSERT_FALSE(recording().empty()) << "hmc-synth could not generate a sequence";
  const fs::path out = kRoot / "one";
  fs::remove_all(out);
  std::vector<std::string> args = tiny_grid(out);
  args.insert(args.end(), {"--jobs", "2"});
  Result r = run_eval(args);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_EQ(cells_ran(r.out).size(), static_cast<size_t>(kCells)) << r.out;
  EXPECT_TRUE(fs::exists(out / "report.md"));
  // The figures, drawn by tools/plot-study.py from studies.csv.
  EXPECT_TRUE(fs::exists(out / "studies.csv"));
  EXPECT_TRUE(fs::exists(out / "fig_cues.png")) << r.err;
  EXPECT_TRUE(fs::exists(out / "fig_filters.png")) << r.err;
  EXPECT_TRUE(fs::exists(out / "fig_budgets.png")) << r.err;
  const std::vector<std::string> rows = lines_of(out / "runs.csv");
  ASSERT_EQ(rows.size(), 1u + kCells * kRuns) << slurp(out / "runs.csv");
  EXPECT_EQ(rows[0].rfind("recording,cues,filter,particles,run,seed", 0), 0u) << rows[0];
  const auto before = cache_files(out);
  EXPECT_EQ(before.size(), static_cast<size_t>(kCells));
  const std::string report = slurp(out / "report.md");
  EXPECT_NE(report.find("apf"), std::string::npos);

  // Again: every cell comes from the cache, nothing is rewritten, the report is the same.
  r = run_eval(args);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_TRUE(cells_ran(r.out).empty()) << r.out;
  EXPECT_NE(r.out.find("(5 cached, 0 to run)"), std::string::npos) << r.out;
  EXPECT_EQ(cache_files(out), before);
  EXPECT_EQ(lines_of(out / "runs.csv"), rows);

  // Another tracker config misses the cache; --report-only still reports the cached cells
  // (computed with the old config) and says so, running nothing.
  std::vector<std::string> changed = args;
  changed.insert(changed.end(), {"--set", "monitor.likelihood.lock_frames=4", "--report-only"});
  r = run_eval(changed);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("(0 cached, 5 to run)"), std::string::npos) << r.out;
  EXPECT_TRUE(cells_ran(r.out).empty()) << r.out;
  EXPECT_EQ(cache_files(out), before);
  EXPECT_EQ(lines_of(out / "runs.csv"), rows);
  EXPECT_NE(slurp(out / "report.md").find("other than the current one"), std::string::npos);
}

TEST(EvalTool, TwoShardsCoverTheGridOnceWithTheSameNumbers) {
  ASSERT_FALSE(recording().empty()) << "hmc-synth could not generate a sequence";
  const fs::path out = kRoot / "shards";
  fs::remove_all(out);
  std::vector<std::string> args = tiny_grid(out);
  args.insert(args.end(), {"--jobs", "1", "--shard", "0/2"});
  const Result r0 = run_eval(args);
  ASSERT_EQ(r0.exit_code, 0) << r0.out << r0.err;
  args.back() = "1/2";
  const Result r1 = run_eval(args);
  ASSERT_EQ(r1.exit_code, 0) << r1.out << r1.err;
  const std::set<int> s0 = cells_ran(r0.out), s1 = cells_ran(r1.out);
  EXPECT_EQ(s0, (std::set<int>{0, 2, 4}));
  EXPECT_EQ(s1, (std::set<int>{1, 3}));
  // The second shard's report holds the whole grid (the first shard's cells from the cache).
  const std::vector<std::string> rows = rows_without_fps(out / "runs.csv");
  EXPECT_EQ(rows.size(), 1u + kCells * kRuns);
  // Deterministic for the seeds whatever the scheduling: shard 0/2 again, two runs at once,
  // gives the same rows as one run at a time.
  const fs::path again = kRoot / "shards_jobs2";
  fs::remove_all(again);
  args = tiny_grid(again);
  args.insert(args.end(), {"--jobs", "2", "--shard", "0/2"});
  const Result r2 = run_eval(args);
  ASSERT_EQ(r2.exit_code, 0) << r2.out << r2.err;
  const std::vector<std::string> rows2 = rows_without_fps(again / "runs.csv");
  EXPECT_EQ(rows2.size(), 1u + 3 * kRuns);
  const std::set<std::string> all(rows.begin(), rows.end());
  for (const std::string& row : rows2) EXPECT_TRUE(all.count(row)) << row;
}

TEST(EvalTool, RecordingWithoutTruthIsNamed) {
  ASSERT_FALSE(recording().empty()) << "hmc-synth could not generate a sequence";
  const fs::path bare = kRoot / "no_truth";
  fs::remove_all(bare);
  fs::copy(recording(), bare, fs::copy_options::recursive);
  fs::remove(bare / "truth.csv");
  const Result r = run_eval({bare.string(), "--out", (kRoot / "o_bare").string()});
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_NE(r.err.find("no_truth"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("truth.csv"), std::string::npos) << r.err;
}

TEST(EvalTool, BadShardIsAUsageError) {
  const Result r =
      run_eval({"/nonexistent", "--out", (kRoot / "o_shard").string(), "--shard", "2/2"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--shard"), std::string::npos) << r.err;
}

// The CI smoke of the randomised benchmark (issue 25): two dev clips of 20 frames rendered with
// hmc-synth --random-world, tracked, scored and summarised; a second invocation takes every run
// from the cache and prints the same figures.
TEST(EvalTool, BenchmarkSmokeOfTwoClips) {
  const fs::path out = kRoot / "o_bench";
  fs::remove_all(out);
  const std::vector<std::string> args = {"--benchmark", "dev",    "--clips", "2",     "--frames",
                                         "20",          "--jobs", "2",       "--out", out.string()};
  const Result r = run_eval(args);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  const std::regex last(
      "benchmark dev: mean RMS [0-9.]+ cm, median [0-9.]+ cm, p90 [0-9.]+ cm, gross [0-9.]+ %, "
      "false-confident [0-9.]+ % over 2 clips\n$");
  EXPECT_TRUE(std::regex_search(r.out, last)) << r.out;
  for (const std::string clip : {"dev-1001", "dev-1002"}) {
    EXPECT_TRUE(fs::exists(out / "recordings" / (clip + "-f20") / "truth.csv")) << clip;
    EXPECT_NE(r.out.find(clip), std::string::npos) << r.out;
  }
  for (const std::string factor : {"skin type", "distance", "room", "occlusion", "bystander"}) {
    EXPECT_NE(r.out.find(factor), std::string::npos) << factor;
  }
  std::ifstream csv(out / "benchmark-dev.csv");
  std::string line;
  int lines = 0;
  while (std::getline(csv, line)) ++lines;
  EXPECT_EQ(lines, 3);
  const Result again = run_eval(args);
  ASSERT_EQ(again.exit_code, 0) << again.out << again.err;
  EXPECT_NE(again.out.find("cached"), std::string::npos) << again.out;
  EXPECT_EQ(again.out.find("rendered"), std::string::npos) << again.out;
  EXPECT_EQ(r.out.substr(r.out.rfind("benchmark dev:")),
            again.out.substr(again.out.rfind("benchmark dev:")));
}

TEST(EvalTool, UnknownBenchmarkSplitIsAUsageError) {
  const Result r = run_eval({"--benchmark", "nosuch", "--out", (kRoot / "o_nosuch").string()});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("dev, test"), std::string::npos) << r.err;
}

}  // namespace
