// hmc-eval: the comparative study of the paper's section V-A (Fig. 3) on recordings with
// ground truth (issue 7): cue sets, filters at equal likelihood budget, and particle budgets.
//
//   hmc-eval --benchmark dev|test --out DIR [--clips N] [--frames N] [--runs R] [--seed S]
//            [--jobs J] [--plot PNG] [--config FILE] [--set key.path=value]...
//     the randomised benchmark (issue 25): the split's random worlds rendered once into
//     DIR/recordings/ (again when the sampler draws another world for a seed), each tracked
//     with the config and R tracker seeds (cached in DIR/cache/ by config, world, frames and
//     seed), per-clip figures, the breakdown by factor and the closing summary line, also in
//     DIR/benchmark-SPLIT.txt and .csv.
//   hmc-eval (--standard | RECORDING...) --out DIR [--runs R] [--shard i/n] [--full]
//            [--config FILE] [--set key.path=value]... [--jobs J] [--frames N]
//            [--cue-set CUES]... [--filters LIST] [--budgets LIST] [--budget-filters LIST]
//            [--filter-particles N] [--cue-particles N] [--standard-frames N]
//
// Every run is the tracker's engine in this process (--every-frame, one TBB thread, seed
// base + r), fed from the recording's frames decoded once into memory. The runs of a cell go
// to `--jobs` worker threads; each run is deterministic for its seed, so results do not depend
// on the scheduling. Finished cells are cached in DIR/cache/ by the hash of their whole
// configuration (a rerun resumes; cached cells are not rerun), `--shard i/n` runs only the cells
// with index % n == i, and the report (report.md, runs.csv, studies.csv and the fig_*.png that
// tools/plot-study.py draws from it) is written into DIR from every cell found in the cache —
// so the last shard to finish on a shared DIR writes the whole report, and any shard can
// rewrite it later.
//
// Exit codes: 0 done; 1 a run failed (the other cells still ran and are cached); 2 bad command
// line or config; 3 unreadable input (a recording without truth.csv, hmc-synth failing).
#include <fmt/core.h>
#include <fmt/format.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "cli.h"
#include "core/clock.h"
#include "core/config.h"
#include "core/data_dir.h"
#include "core/logging.h"
#include "cues/combined/cues_config.h"
#include "drivers/recording/replay_source.h"
#include "pf/filters/filter_config.h"
#include "pipeline/eval/benchmark.h"
#include "pipeline/eval/grid.h"
#include "pipeline/eval/metrics.h"
#include "pipeline/eval/pose_reader.h"
#include "pipeline/eval/report.h"
#include "pipeline/tracker/tracker.h"
#include "pipeline/tracker/tracker_config.h"
#include "sim/synth/random_world.h"
#include "sim/synth/synthetic_world.h"

namespace {

namespace fs = std::filesystem;
namespace eval = hmc::pipeline;  // the study: src/pipeline/eval/

using hmc::cli::kExitInput;
using hmc::cli::kExitRuntime;
using hmc::cli::kExitUsage;

/// The standard set's sequence names, as hmc-synth --standard writes them.
constexpr const char* kStandardNames[] = {"arm_waving", "object_manipulation", "fitness",
                                          "gesturing"};

/// A recording decoded once, replayed from memory by every run of its cells.
struct LoadedRecording {
  std::string name;
  hmc::model::StereoCalibration calibration;
  std::vector<hmc::StereoFrame> frames;
  std::vector<hmc::drivers::TruthRow> truth;
};

/// Serves a LoadedRecording's frames (deep copies, so runs never share pixel buffers).
class MemorySource : public hmc::drivers::StereoSource {
 public:
  explicit MemorySource(const LoadedRecording& rec) : rec_(rec) {}
  bool next(hmc::StereoFrame& out) override {
    if (stopped_.load() || index_ >= rec_.frames.size()) return false;
    const hmc::StereoFrame& f = rec_.frames[index_++];
    out.seq = f.seq;
    out.t_left_ns = f.t_left_ns;
    out.t_right_ns = f.t_right_ns;
    out.pan_rad = f.pan_rad;
    out.tilt_rad = f.tilt_rad;
    f.left.copyTo(out.left);
    f.right.copyTo(out.right);
    out.stages.clear();
    out.t_capture_ns = hmc::monotonic_now_ns();
    ++stats_.frames_out;
    return true;
  }
  void stop() override { stopped_.store(true); }
  hmc::drivers::SourceStats stats() const override { return stats_; }
  const hmc::model::StereoCalibration& calibration() const override { return rec_.calibration; }

 private:
  const LoadedRecording& rec_;
  std::size_t index_ = 0;
  std::atomic<bool> stopped_{false};
  hmc::drivers::SourceStats stats_;
};

LoadedRecording load_recording(const std::string& dir, const hmc::drivers::ReplayConfig& config) {
  hmc::drivers::ReplayConfig c = config;
  c.realtime = false;
  c.loop = false;
  hmc::drivers::ReplaySource src(dir, c);
  LoadedRecording rec;
  rec.name = dir;
  rec.calibration = src.calibration();
  rec.truth = src.truth();
  while (true) {
    hmc::StereoFrame next;
    if (!src.next(next)) break;
    rec.frames.push_back(std::move(next));
  }
  return rec;
}

double number_or_nan(const nlohmann::json& j) {
  return j.is_number() ? j.get<double>() : std::nan("");
}

/// Reads the per-frame estimates of one run back from its poses.jsonl and pairs them with
/// the truth rows by seq.
eval::RunResult read_run(const fs::path& poses, const std::vector<hmc::drivers::TruthRow>& truth) {
  std::map<uint64_t, const hmc::drivers::TruthRow*> by_seq;
  for (const auto& row : truth) by_seq[row.seq] = &row;
  eval::RunResult run;
  for (const hmc::pipeline::PoseLine& p : hmc::pipeline::read_poses(poses)) {
    eval::FrameResult f;
    f.seq = static_cast<int64_t>(p.seq);
    f.status = p.status;
    f.estimate = p.joints;
    const auto t = by_seq.find(static_cast<uint64_t>(f.seq));
    if (t != by_seq.end()) {
      f.has_truth = true;
      for (int k = 0; k < eval::kJointCount; ++k) f.truth[k] = t->second->joints_W[k];
    }
    run.frames.push_back(f);
  }
  return run;
}

/// The config of run `r` of `cell`: the base config with the cell's cues, filter, budget, seed.
hmc::pipeline::TrackerConfig run_config(const hmc::pipeline::TrackerConfig& base,
                                        const eval::Cell& cell, int r) {
  hmc::pipeline::TrackerConfig c = base;
  c.filter.filter = hmc::config::parse_enum(cell.filter, hmc::pf::kFilterNames, "filter");
  // All filters compare at the same number of likelihood evaluations per frame.
  c.filter.budget = cell.particles;
  c.filter.seed = cell.base_seed + static_cast<uint64_t>(r);
  c.cues.cues.clear();
  const hmc::cues::CueSet set = hmc::cues::parse_cue_set(cell.cues);
  for (int i = 0; i < hmc::cues::kCueCount; ++i) {
    if (set.on[i]) c.cues.cues.emplace_back(hmc::cues::kCueNames[i]);
  }
  c.filter.validate();
  return c;
}

struct EvalContext {
  hmc::pipeline::TrackerConfig base;
  fs::path config_dir;
  fs::path work_dir;
  int jobs = 1;
};

/// Runs `task(0) .. task(tasks - 1)` on up to `jobs` threads (the caller's among them).
void run_parallel(int jobs, int tasks, const std::function<void(int)>& task) {
  std::atomic<int> next{0};
  const auto worker = [&] {
    for (int i = next++; i < tasks; i = next++) task(i);
  };
  std::vector<std::thread> threads;
  for (int w = 1; w < std::min(jobs, tasks); ++w) threads.emplace_back(worker);
  worker();
  for (std::thread& t : threads) t.join();
}

/// Runs the tracker once over `rec` with `config` in a scratch folder `name` under the work
/// folder, and reads its estimates back (paired with the truth). Throws on a failed run.
eval::RunResult run_tracker(const EvalContext& ctx, const hmc::pipeline::TrackerConfig& config,
                            const LoadedRecording& rec, const std::string& name) {
  const fs::path out = ctx.work_dir / name;
  fs::remove_all(out);
  fs::create_directories(out);
  hmc::pipeline::TrackerOptions options;
  options.out_dir = out;
  options.config_dir = ctx.config_dir;
  options.input_name = rec.name;
  options.mode_name = "every-frame";
  hmc::pipeline::RunSummary summary;
  {
    hmc::pipeline::Tracker tracker(config, std::make_unique<MemorySource>(rec), options,
                                   &rec.truth);
    summary = tracker.run();
    if (!tracker.source_error().empty()) throw std::runtime_error(tracker.source_error());
  }
  eval::RunResult run = read_run(out / "poses.jsonl", rec.truth);
  run.wall_seconds = summary.wall_s;
  fs::remove_all(out);
  return run;
}

/// Runs every run of `cell` (jobs at a time) and scores it. Throws on the first failed run.
eval::CellRecord run_cell(const EvalContext& ctx, const eval::Cell& cell,
                          const LoadedRecording& rec) {
  std::vector<eval::RunResult> results(static_cast<size_t>(cell.runs));
  std::vector<std::string> errors(static_cast<size_t>(cell.runs));
  run_parallel(ctx.jobs, cell.runs, [&](int r) {
    try {
      eval::RunResult run = run_tracker(ctx, run_config(ctx.base, cell, r), rec,
                                        fmt::format("{}-run{}", eval::cell_hash(cell), r));
      run.likelihood_evaluations =
          static_cast<int64_t>(cell.particles) * static_cast<int64_t>(run.frames.size());
      results[static_cast<size_t>(r)] = std::move(run);
    } catch (const std::exception& e) {
      errors[static_cast<size_t>(r)] = e.what();
    }
  });
  for (int r = 0; r < cell.runs; ++r) {
    if (!errors[static_cast<size_t>(r)].empty()) {
      throw std::runtime_error(fmt::format("run {} (seed {}): {}", r, cell.base_seed + r,
                                           errors[static_cast<size_t>(r)]));
    }
  }
  eval::CellRecord record;
  for (const eval::RunResult& run : results) record.runs.push_back(eval::score_run(run));
  record.cell = eval::aggregate(results, record.runs);
  return record;
}

std::vector<std::string> split(const std::string& text, char sep) {
  std::vector<std::string> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, sep)) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

/// The directory the running executable is in (hmc-synth is built beside hmc-eval).
fs::path self_dir() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::path(".") : exe.parent_path();
}

std::string fmt_duration(double s) {
  return s < 120 ? fmt::format("{:.1f} s", s) : fmt::format("{:.1f} min", s / 60.0);
}

// ---- The randomised benchmark (issue 25): hmc-eval --benchmark dev|test ----

struct BenchmarkRequest {
  std::string split_name;
  int clips = 0;   // 0: the split's
  int frames = 0;  // 0: the split's
  int runs = 1;
  uint64_t base_seed = 1;
  fs::path data_dir;
  fs::path config_dir_for_splits;  // the shared data's config/ (benchmark/, skeletons/)
  std::string plot;
  std::string config_file;
};

std::string read_text(const fs::path& file) {
  std::ifstream in(file);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

eval::ClipFactors factors_of(const hmc::sim::WorldConfig& w) {
  eval::ClipFactors f;
  f.skin_type = w.tags.skin_type;
  f.room = w.tags.room;
  f.occlusion = w.tags.occlusion;
  f.bystander = w.tags.bystander;
  f.person = w.tags.person;
  f.distance_m = w.placement.distance_m;
  return f;
}

nlohmann::json clip_to_json(const eval::ClipScore& c) {
  return {{"name", c.name},
          {"frames", c.frames},
          {"estimated_frames", c.estimated_frames},
          {"rms_m", c.rms_m},
          {"median_m", c.median_m},
          {"p90_m", c.p90_m},
          {"gross_frames", c.gross_frames},
          {"false_confident_frames", c.false_confident_frames},
          {"out_of_view_frames", c.out_of_view_frames},
          {"tracking_frames", c.tracking_frames},
          {"frames_to_lock", c.frames_to_lock}};
}

eval::ClipScore clip_from_json(const nlohmann::json& j, const eval::ClipFactors& factors) {
  eval::ClipScore c;
  c.name = j.at("name").get<std::string>();
  c.factors = factors;
  c.frames = j.at("frames").get<int>();
  c.estimated_frames = j.at("estimated_frames").get<int>();
  c.rms_m = number_or_nan(j.at("rms_m"));
  c.median_m = number_or_nan(j.at("median_m"));
  c.p90_m = number_or_nan(j.at("p90_m"));
  c.gross_frames = j.at("gross_frames").get<int>();
  c.false_confident_frames = j.at("false_confident_frames").get<int>();
  c.out_of_view_frames = j.value("out_of_view_frames", 0);
  c.tracking_frames = j.at("tracking_frames").get<int>();
  c.frames_to_lock = j.at("frames_to_lock").get<int>();
  return c;
}

/// Runs the tracker once on `rec` with the base config and `seed`, and scores the run.
eval::ClipScore run_clip(const EvalContext& ctx, const LoadedRecording& rec, uint64_t seed,
                         const std::string& name, const eval::ClipFactors& factors) {
  hmc::pipeline::TrackerConfig config = ctx.base;
  config.filter.seed = seed;
  eval::RunResult run = run_tracker(ctx, config, rec, fmt::format("{}-seed{}", name, seed));
  std::map<int64_t, std::pair<double, double>> pan_tilt;
  for (const hmc::StereoFrame& f : rec.frames) {
    pan_tilt[static_cast<int64_t>(f.seq)] = {f.pan_rad, f.tilt_rad};
  }
  eval::mark_out_of_view(
      rec.calibration,
      [&](int64_t seq) {
        const auto it = pan_tilt.find(seq);
        return it != pan_tilt.end() ? it->second : std::pair<double, double>{0.0, 0.0};
      },
      run);
  return eval::score_clip(run, name, factors);
}

int run_benchmark(EvalContext& ctx, const BenchmarkRequest& req, const fs::path& out_dir) {
  namespace sim = hmc::sim;
  const sim::BenchmarkSplitConfig split =
      sim::load_benchmark_split(req.config_dir_for_splits, req.split_name);
  const fs::path split_file = sim::benchmark_split_file(req.config_dir_for_splits, req.split_name);
  const std::string split_label = fs::path(req.split_name).stem().string();
  const fs::path motions = req.data_dir / "motions";
  if (!fs::is_directory(motions)) {
    std::fprintf(stderr,
                 "hmc-eval: %s does not exist; set HMC_DATA_DIR or --data-dir to the shared data "
                 "directory (with motions/*.bvh)\n",
                 motions.c_str());
    return kExitInput;
  }
  const sim::WorldPool pool = sim::make_pool(split, motions, req.config_dir_for_splits);
  const int clips = req.clips > 0 ? std::min(req.clips, split.clips) : split.clips;
  const int frames = req.frames > 0 ? req.frames : split.frames;
  ctx.base.run.max_frames = frames;

  // The clips' worlds, drawn here as hmc-synth draws them: a recording whose world.yaml is not
  // the one the sampler draws now (an older sampler) is rendered again.
  struct Clip {
    std::string name;
    fs::path dir;
    sim::WorldConfig world;
    std::string world_text;
  };
  std::vector<Clip> list;
  const sim::RandomWorldSampler sampler(pool);
  for (int k = 0; k < clips; ++k) {
    Clip c;
    const uint64_t seed = split.first_seed + static_cast<uint64_t>(k);
    c.name = fmt::format("{}-{}", split_label, seed);
    c.dir = out_dir / "recordings" / fmt::format("{}-f{}", c.name, frames);
    c.world = sampler.sample(seed);
    c.world_text = hmc::config::dump(c.world);
    list.push_back(std::move(c));
  }
  const fs::path synth = self_dir() / "hmc-synth";
  const std::string config_text = hmc::config::dump(ctx.base);
  // The tracker's code is part of a run as much as its config: a rebuilt hmc-eval runs again.
  std::string build_id = "unknown build";
  {
    std::error_code ec;
    const fs::path exe = self_dir() / "hmc-eval";
    const auto size = fs::file_size(exe, ec);
    const auto time = fs::last_write_time(exe, ec);
    if (!ec) build_id = fmt::format("{} {}", size, time.time_since_epoch().count());
  }
  const auto t0 = std::chrono::steady_clock::now();
  const auto elapsed = [&] {
    return fmt_duration(
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  };
  std::mutex print_mutex;
  std::atomic<int> failures{0};
  // 1. Render the clips that are missing or stale.
  std::atomic<int> rendered{0};
  run_parallel(ctx.jobs, clips, [&](int k) {
    const Clip& c = list[static_cast<std::size_t>(k)];
    // Fresh when rendered to the end from the world the sampler draws now (hmc-synth writes
    // the skeleton maps it resolved, which the sampler leaves to it).
    bool fresh = false;
    if (fs::exists(c.dir / ".complete") && fs::exists(c.dir / "world.yaml")) {
      try {
        sim::WorldConfig rendered = sim::load_world(c.dir);
        if (c.world.skeleton_map.empty()) rendered.skeleton_map.clear();
        for (std::size_t i = 0; i < rendered.bystanders.size() && i < c.world.bystanders.size();
             ++i) {
          if (c.world.bystanders[i].skeleton_map.empty())
            rendered.bystanders[i].skeleton_map.clear();
        }
        fresh = hmc::config::dump(rendered) == c.world_text;
      } catch (const std::exception&) {
        fresh = false;  // unreadable: render it again
      }
    }
    if (fresh) return;
    fs::remove_all(c.dir);
    fs::create_directories(c.dir.parent_path());
    const std::string cmd = fmt::format(
        "'{}' --random-world {} --split '{}' --frames {} --data-dir '{}' --out '{}' > '{}.log' "
        "2>&1",
        synth.string(), split.first_seed + static_cast<uint64_t>(k), split_file.string(), frames,
        req.data_dir.string(), c.dir.string(), c.dir.string());
    if (std::system(cmd.c_str()) != 0) {
      std::lock_guard lock(print_mutex);
      std::fprintf(stderr, "hmc-eval: hmc-synth failed rendering %s; see %s.log\n", c.name.c_str(),
                   c.dir.c_str());
      ++failures;
      return;
    }
    std::ofstream(c.dir / ".complete") << "rendered\n";
    std::lock_guard lock(print_mutex);
    fmt::print("hmc-eval: benchmark {}: rendered {} ({} of {} to render, {})\n", split_label,
               c.name, ++rendered, clips, elapsed());
    std::fflush(stdout);
  });
  if (failures > 0) return kExitInput;

  // 2. Track every clip with every seed, from the cache where the same run was done before.
  fs::create_directories(out_dir / "cache");
  const int tasks = clips * req.runs;
  std::vector<eval::ClipScore> scores(static_cast<std::size_t>(tasks));
  std::atomic<int> finished{0};
  run_parallel(ctx.jobs, tasks, [&](int t) {
    const Clip& c = list[static_cast<std::size_t>(t / req.runs)];
    const uint64_t seed = req.base_seed + static_cast<uint64_t>(t % req.runs);
    const eval::ClipFactors factors = factors_of(c.world);
    const std::string key =
        eval::fnv1a_hex(fmt::format("benchmark v2\n{}\n{}\n{}\nframes {}\nseed {}\n", build_id,
                                    config_text, c.world_text, frames, seed));
    const fs::path cached = out_dir / "cache" / fmt::format("bench-{}-{}.json", c.name, key);
    try {
      eval::ClipScore score;
      bool from_cache = false;
      if (fs::exists(cached)) {
        try {
          score = clip_from_json(nlohmann::json::parse(read_text(cached)), factors);
          from_cache = true;
        } catch (const std::exception&) {
          from_cache = false;  // unreadable: run it again
        }
      }
      if (!from_cache) {
        const LoadedRecording rec = load_recording(c.dir.string(), ctx.base.replay);
        score = run_clip(ctx, rec, seed, c.name, factors);
        const fs::path tmp = cached.string() + ".tmp";
        std::ofstream(tmp) << clip_to_json(score).dump() << "\n";
        fs::rename(tmp, cached);
      }
      scores[static_cast<std::size_t>(t)] = score;
      std::lock_guard lock(print_mutex);
      fmt::print(
          "hmc-eval: benchmark {}: {} seed {}: RMS {:.1f} cm, gross {:.0f} %{} ({} of {}, "
          "{})\n",
          split_label, c.name, seed, score.rms_m * 100, score.gross_share() * 100,
          from_cache ? ", cached" : "", ++finished, tasks, elapsed());
      std::fflush(stdout);
    } catch (const std::exception& e) {
      std::lock_guard lock(print_mutex);
      std::fprintf(stderr, "hmc-eval: benchmark %s: %s seed %llu failed: %s\n", split_label.c_str(),
                   c.name.c_str(), static_cast<unsigned long long>(seed), e.what());
      ++failures;
    }
  });
  std::error_code ignored;
  fs::remove_all(ctx.work_dir, ignored);
  if (failures > 0) {
    std::fprintf(stderr, "hmc-eval: benchmark %s: %d run(s) failed (above); no figure printed\n",
                 split_label.c_str(), failures.load());
    return kExitRuntime;
  }

  // 3. The figures: seeds of a clip merged, then the split.
  std::vector<eval::ClipScore> merged;
  for (int k = 0; k < clips; ++k) {
    const auto first = scores.begin() + k * req.runs;
    merged.push_back(eval::merge_runs(std::vector<eval::ClipScore>(first, first + req.runs)));
  }
  const eval::BenchmarkSummary summary = eval::summarize(merged);
  std::string report = eval::format_benchmark(split_label, merged, summary);
  if (req.runs > 1) {
    // Seed noise: the spread of the split's mean RMS between tracker seeds.
    std::vector<double> means;
    for (int r = 0; r < req.runs; ++r) {
      double sum = 0;
      int n = 0;
      for (int k = 0; k < clips; ++k) {
        const double v = scores[static_cast<std::size_t>(k * req.runs + r)].rms_m;
        if (std::isfinite(v)) sum += v, ++n;
      }
      means.push_back(n > 0 ? sum / n : std::nan(""));
    }
    double mean = 0, var = 0;
    for (double m : means) mean += m / req.runs;
    for (double m : means) var += (m - mean) * (m - mean) / (req.runs - 1);
    const std::string noise = fmt::format(
        "seed noise: the split's mean RMS over {} tracker seeds spreads by {:.2f} cm (sd), so "
        "its standard error is {:.2f} cm\n",
        req.runs, std::sqrt(var) * 100, std::sqrt(var / req.runs) * 100);
    report.insert(report.rfind("benchmark "), noise);
  }
  const std::string head =
      fmt::format("# benchmark {} ({}): {} clips of {} frames, tracker seeds {}..{}, config {}\n",
                  split_label, split.description, clips, frames, req.base_seed,
                  req.base_seed + req.runs - 1, req.config_file);
  std::ofstream(out_dir / fmt::format("benchmark-{}.txt", split_label)) << head << report;
  const fs::path csv = out_dir / fmt::format("benchmark-{}.csv", split_label);
  std::ofstream(csv) << eval::benchmark_csv(merged);
  fmt::print("{}\n{}", head, report);
  if (!req.plot.empty()) {
    // tools/ beside config/: the source tree's, or /usr/share/hmc/tools installed.
    const fs::path script = req.config_dir_for_splits.parent_path() / "tools" / "plot-benchmark.py";
    const std::string cmd = fmt::format("/usr/bin/python3 '{}' '{}' '{}' --title 'benchmark {}'",
                                        script.string(), csv.string(), req.plot, split_label);
    if (std::system(cmd.c_str()) != 0) {
      std::fprintf(stderr, "hmc-eval: the plot failed (command: %s); the figures above stand\n",
                   cmd.c_str());
    }
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "hmc-eval: the paper's comparative study (cues, filters, budgets) on recordings "
      "with ground truth"};
  bool standard = false;
  std::vector<std::string> recordings;
  std::string out;
  int runs = 0;
  std::string shard_text = "0/1";
  bool full = false;
  std::string config_file;  // default: the shared data's default.yaml
  std::vector<std::string> sets;
  int jobs = 0;
  int frames = -1;
  std::vector<std::string> cue_sets;
  std::string filters, budgets, budget_filters;
  int filter_particles = 0, cue_particles = 0;
  int standard_frames = -1;
  int64_t seed = -1;
  bool report_only = false;

  auto* input = app.add_option_group("input", "what to evaluate on");
  input->add_flag("--standard", standard,
                  "the standard synthetic set (DIR/recordings/, generated with hmc-synth if "
                  "missing)");
  input->add_option("recordings", recordings, "recording directories with truth.csv");
  BenchmarkRequest bench;
  CLI::Option* benchmark = input->add_option(
      "--benchmark", bench.split_name,
      "the randomised benchmark: dev or test (config/benchmark/), or a split YAML; "
      "renders its clips into DIR/recordings/ with hmc-synth --random-world, tracks "
      "each with the config, prints the figures and the breakdown");
  // The options of the benchmark alone need it: without it they would be ignored without a word.
  app.add_option("--clips", bench.clips, "with --benchmark: only the split's first N clips")
      ->check(hmc::cli::integer(1))
      ->needs(benchmark);
  std::string data_dir;
  app.add_option("--data-dir", data_dir,
                 "with --benchmark: the shared data with motions/*.bvh (default $HMC_DATA_DIR or "
                 "../shared/data)")
      ->needs(benchmark);
  app.add_option(
         "--plot", bench.plot,
         "with --benchmark: also draw RMS by factor into this PNG (tools/plot-benchmark.py, "
         "python3-matplotlib)")
      ->needs(benchmark);
  input->require_option(1);
  app.add_option("--out", out, "output directory: report, cache/, recordings/")->required();
  app.add_option("--runs", runs, "seeded runs per cell (default 5, --full 30)")
      ->check(hmc::cli::integer(1, 10000));
  app.add_option("--shard", shard_text, "run the cells with index % n == i (i/n)");
  app.add_flag("--full", full,
               "the full grid of issue 7: 30 runs, budgets 100..4000, whole standard clips");
  app.add_option("--config", config_file,
                 "base tracker config YAML (default: config/default.yaml, installed "
                 "/usr/share/hmc/config/default.yaml)");
  app.add_option("--set", sets, "tracker config override key.path=value (repeatable)");
  app.add_option("--jobs", jobs, "runs in parallel (default: cores)")
      ->check(hmc::cli::integer(1, 256));
  app.add_option("--frames", frames, "score only the first N frames of each recording (0: all)")
      ->check(hmc::cli::integer(0));
  app.add_option("--cue-set", cue_sets, "a cue set of the cue study, e.g. ed,sd (repeatable)");
  app.add_option("--filters", filters, "filters of the filter study, comma separated");
  app.add_option("--budgets", budgets, "particle budgets of the budget study, comma separated");
  app.add_option("--budget-filters", budget_filters,
                 "filters of the budget study, comma separated");
  app.add_option("--filter-particles", filter_particles,
                 "likelihood budget of the filter study (default 500)")
      ->check(hmc::cli::integer(2, 1000000));
  app.add_option("--cue-particles", cue_particles,
                 "likelihood budget of the cue study (default 1000)")
      ->check(hmc::cli::integer(2, 1000000));
  app.add_option("--standard-frames", standard_frames,
                 "frames per generated standard sequence (default 60, --full 600)")
      ->check(hmc::cli::integer(0));
  app.add_option("--seed", seed, "base seed; run r uses seed + r (default 1)")
      ->check(hmc::cli::integer(0));
  app.add_flag("--report-only", report_only, "run nothing; write the report from the cache");
  hmc::cli::exit_codes(app, {{0, "done"},
                             {1, "a run failed (the other cells still ran and are cached)"},
                             {2, "bad command line or config"},
                             {3,
                              "unreadable input (a recording without truth.csv, hmc-synth "
                              "failing)"}});
  if (const auto rc = hmc::cli::parse(app, argc, argv)) return *rc;

  // The grid: the reduced default, or the full grid.
  eval::GridConfig grid;
  if (!full) {
    grid.runs = 5;
    grid.budgets = {100, 250, 500, 1000, 2000};
  }
  if (runs > 0) grid.runs = runs;
  if (seed >= 0) grid.base_seed = static_cast<uint64_t>(seed);
  if (!cue_sets.empty()) grid.cue_sets = cue_sets;
  if (!filters.empty()) grid.filters = split(filters, ',');
  if (!budget_filters.empty()) grid.budget_study_filters = split(budget_filters, ',');
  if (filter_particles > 0) grid.filter_study_particles = filter_particles;
  if (cue_particles > 0) grid.cue_study_particles = cue_particles;
  eval::Shard shard;
  try {
    if (!budgets.empty()) {
      grid.budgets.clear();
      for (const std::string& b : split(budgets, ',')) {
        size_t used = 0;
        int n = 0;
        try {
          n = std::stoi(b, &used);
        } catch (const std::exception&) {  // not a number, or beyond int
          used = 0;
        }
        if (used != b.size() || n < 2)
          throw std::invalid_argument("--budgets: bad count '" + b + "'");
        grid.budgets.push_back(n);
      }
    }
    for (const auto& list : {grid.filters, grid.budget_study_filters}) {
      for (const std::string& f : list) {
        hmc::config::parse_enum(f, hmc::pf::kFilterNames, "--filters/--budget-filters");
      }
    }
    for (const std::string& c : grid.cue_sets) hmc::cues::parse_cue_set(c);
    shard = eval::Shard::parse(shard_text);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hmc-eval: %s\n", e.what());
    return kExitUsage;
  }

  // The shared data: the source tree's config/ for a build-tree binary, or
  // <exe dir>/../share/hmc/config installed. Needed for the default config and the splits.
  fs::path shared_config;
  try {
    shared_config = hmc::find_config_dir(hmc::running_executable(), HMC_SOURCE_CONFIG_DIR);
  } catch (const std::runtime_error& e) {
    if (config_file.empty() || !bench.split_name.empty()) {
      std::fprintf(stderr, "hmc-eval: %s\n", e.what());
      return kExitInput;
    }
  }
  if (config_file.empty()) config_file = (shared_config / "default.yaml").string();
  bench.config_dir_for_splits = shared_config;

  const fs::path out_dir(out);
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec || !fs::is_directory(out_dir)) {
    std::fprintf(stderr, "hmc-eval: cannot create the output directory %s: %s\n", out_dir.c_str(),
                 ec.message().c_str());
    return kExitInput;
  }

  // The base tracker config: every run processes every frame on one TBB thread (the
  // parallelism is across runs), logging warnings only (a status line per second from every
  // run would drown the progress lines).
  EvalContext ctx;
  try {
    ctx.base = hmc::pipeline::load_tracker_config(config_file, sets);
    ctx.base.run.mode = hmc::pipeline::RunMode::kEveryFrame;
    ctx.base.run.threads = 1;
    ctx.base.replay.realtime = false;
    if (frames >= 0) ctx.base.run.max_frames = frames;
    ctx.base.log.file.clear();
    if (ctx.base.log.level < hmc::LogLevel::kWarn) ctx.base.log.level = hmc::LogLevel::kWarn;
    ctx.base.filter.validate();
  } catch (const hmc::config::ConfigError& e) {
    std::fprintf(stderr, "hmc-eval: bad config: %s\n", e.what());
    return kExitUsage;
  }
  ctx.config_dir = fs::path(config_file).parent_path();
  if (ctx.config_dir.empty()) ctx.config_dir = ".";
  hmc::cues::resolve_skin_model(ctx.base.cues, ctx.config_dir, shared_config);
  ctx.work_dir = out_dir / "work";
  const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
  ctx.jobs = jobs > 0 ? jobs : static_cast<int>(cores);
  hmc::LogConfig log = ctx.base.log;
  log.file = (out_dir / "hmc-eval.log").string();
  hmc::LoggingSession logging(log, "hmc-eval");

  if (!bench.split_name.empty()) {
    bench.runs = runs > 0 ? runs : 1;
    bench.base_seed = seed >= 0 ? static_cast<uint64_t>(seed) : 1;
    bench.frames = frames > 0 ? frames : 0;
    bench.config_file = config_file;
    if (!sets.empty()) bench.config_file += fmt::format(" with {} --set override(s)", sets.size());
    const char* env = std::getenv("HMC_DATA_DIR");
    bench.data_dir = !data_dir.empty() ? fs::path(data_dir)
                     : env != nullptr  ? fs::path(env)
                                       : fs::path(HMC_DEFAULT_DATA_DIR);
    try {
      return run_benchmark(ctx, bench, out_dir);
    } catch (const hmc::config::ConfigError& e) {
      std::fprintf(stderr, "hmc-eval: %s\n", e.what());
      return kExitUsage;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "hmc-eval: benchmark %s: %s\n", bench.split_name.c_str(), e.what());
      return kExitInput;
    }
  }

  // The recordings.
  if (standard) {
    const fs::path dir = out_dir / "recordings";
    bool complete = true;
    for (const char* name : kStandardNames) {
      if (!fs::exists(dir / name / "truth.csv")) complete = false;
    }
    if (!complete) {
      const int n = standard_frames >= 0 ? standard_frames : (full ? 600 : 60);
      const fs::path synth = self_dir() / "hmc-synth";
      const std::string cmd = fmt::format("'{}' --standard --standard-frames {} --out '{}'",
                                          synth.string(), n, dir.string());
      fmt::print("hmc-eval: generating the standard set: {}\n", cmd);
      std::fflush(stdout);
      if (std::system(cmd.c_str()) != 0) {
        std::fprintf(stderr,
                     "hmc-eval: hmc-synth failed generating the standard set into %s (command: "
                     "%s); build hmc-synth beside hmc-eval or generate it yourself\n",
                     dir.c_str(), cmd.c_str());
        return kExitInput;
      }
    } else {
      fmt::print("hmc-eval: using the standard set in {}\n", dir.string());
    }
    for (const char* name : kStandardNames) recordings.push_back((dir / name).string());
  }
  for (const std::string& r : recordings) {
    if (!fs::is_directory(r)) {
      std::fprintf(stderr, "hmc-eval: recording %s does not exist or is not a directory\n",
                   r.c_str());
      return kExitInput;
    }
    if (!fs::exists(fs::path(r) / "truth.csv")) {
      std::fprintf(stderr,
                   "hmc-eval: recording %s has no truth.csv, so it cannot be scored; evaluate "
                   "recordings with ground truth (e.g. made by hmc-synth)\n",
                   r.c_str());
      return kExitInput;
    }
    try {
      const fs::path truth_file = fs::path(r) / "truth.csv";
      eval::require_scorable_truth(hmc::drivers::read_truth_csv(truth_file),
                                   hmc::drivers::read_frames_csv(fs::path(r) / "frames.csv"),
                                   truth_file);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "hmc-eval: recording %s: %s\n", r.c_str(), e.what());
      return kExitInput;
    }
  }

  const std::string config_text = hmc::config::dump(ctx.base);
  const std::vector<eval::Cell> cells = eval::build_grid(grid, recordings, config_text);
  eval::CellCache cache(out_dir / "cache");
  size_t owned = 0, cached = 0;
  for (size_t i = 0; i < cells.size(); ++i) {
    if (!shard.owns(i)) continue;
    ++owned;
    if (cache.load(cells[i])) ++cached;
  }
  fmt::print(
      "hmc-eval: {} cells on {} recording(s), {} runs each; shard {}/{} owns {} ({} cached, {} to "
      "run), {} jobs{}\n",
      cells.size(), recordings.size(), grid.runs, shard.index, shard.count, owned, cached,
      owned - cached, ctx.jobs,
      report_only ? "; --report-only: nothing runs, the report takes what the cache holds" : "");
  std::fflush(stdout);

  int rc = 0;
  const auto t0 = std::chrono::steady_clock::now();
  std::unique_ptr<LoadedRecording> loaded;
  size_t done = 0;
  for (size_t i = 0; i < cells.size() && !report_only; ++i) {
    if (!shard.owns(i)) continue;
    const eval::Cell& cell = cells[i];
    if (cache.load(cell)) {
      fmt::print("hmc-eval: cell {} cached: {} {} {}@{} ({})\n", i,
                 fs::path(cell.recording).filename().string(), cell.cues, cell.filter,
                 cell.particles, cache.path_of(cell).filename().string());
      continue;
    }
    try {
      if (!loaded || loaded->name != cell.recording) {
        loaded.reset();
        loaded = std::make_unique<LoadedRecording>(load_recording(cell.recording, ctx.base.replay));
      }
      const auto c0 = std::chrono::steady_clock::now();
      const eval::CellRecord record = run_cell(ctx, cell, *loaded);
      cache.store(cell, record);
      ++done;
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - c0).count();
      const double total =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      fmt::print(
          "hmc-eval: cell {} ran: {} {} {}@{}: RMS {:.1f} cm, dispersion {:.1f} cm, tracked "
          "{:.0f}% ({}, {}/{} run, {} so far)\n",
          i, fs::path(cell.recording).filename().string(), cell.cues, cell.filter, cell.particles,
          record.cell.rms_mean_m * 100, record.cell.dispersion_m * 100,
          record.cell.tracked_share_mean * 100, fmt_duration(s), done, owned - cached,
          fmt_duration(total));
    } catch (const std::exception& e) {
      std::fprintf(stderr, "hmc-eval: cell %zu (%s, cues %s, %s@%d) failed: %s\n", i,
                   cell.recording.c_str(), cell.cues.c_str(), cell.filter.c_str(), cell.particles,
                   e.what());
      rc = kExitRuntime;
    }
    std::fflush(stdout);
  }
  loaded.reset();
  std::error_code ignored;
  fs::remove(ctx.work_dir, ignored);

  // The report, from every cell in the cache (this shard's and any other's).
  std::vector<eval::CellResult> results;
  std::string report_config_note;
  if (!report_only) {
    for (const eval::Cell& cell : cells) {
      if (auto record = cache.load(cell)) results.push_back({cell, *record});
    }
  } else {
    // Report what the cache holds for this grid even if it was computed with another tracker
    // config (or a build whose config has other keys): cells match on everything but the
    // config, and all of them must share one config, or the report would mix them.
    const auto all = cache.load_all();
    std::set<std::string> configs;
    for (eval::Cell cell : cells) {
      for (const auto& [cached, record] : all) {
        cell.config_text = cached.config_text;
        if (eval::cell_key(cell) == eval::cell_key(cached)) {
          results.push_back({cached, record});
          configs.insert(cached.config_text);
        }
      }
    }
    if (configs.size() > 1) {
      std::fprintf(stderr,
                   "hmc-eval: --report-only: the cache in %s holds this grid's cells under %zu "
                   "different tracker configs; report them one at a time (a fresh --out)\n",
                   (out_dir / "cache").c_str(), configs.size());
      return kExitUsage;
    }
    if (!configs.empty() && *configs.begin() != config_text) {
      report_config_note =
          " The cells were computed with a tracker config other than the current one (the "
          "config text in every cache file under cache/ is the one used).";
    }
  }
  const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::string note = fmt::format(
      "{} grid: {} of {} cells present, {} recording(s), {} seeded runs per cell (seeds {}..{}), "
      "every frame{}, config `{}`{}. Runs used the tracker engine in-process, one TBB thread "
      "each, {} in parallel on a {}-core machine. Filters and budgets are likelihood "
      "evaluations per frame (`filter.budget`).",
      full ? "Full" : "Reduced", results.size(), cells.size(), recordings.size(), grid.runs,
      grid.base_seed, grid.base_seed + grid.runs - 1,
      frames > 0 ? fmt::format(" (first {} frames)", frames) : std::string(),
      fs::path(config_file).filename().string(),
      sets.empty() ? std::string() : fmt::format(" with {} --set override(s)", sets.size()),
      ctx.jobs, cores);
  note += report_config_note;
  try {
    const fs::path report = eval::write_report(out_dir, grid, results, note);
    fmt::print("hmc-eval: {} of {} cells in the report {} ({} ran in {})\n", results.size(),
               cells.size(), report.string(), done, fmt_duration(total));
    // The figures, from studies.csv by matplotlib (tools/ beside config/, as for --plot).
    const fs::path script = shared_config.parent_path() / "tools" / "plot-study.py";
    const std::string cmd = fmt::format("/usr/bin/python3 '{}' '{}' '{}'", script.string(),
                                        (out_dir / "studies.csv").string(), out_dir.string());
    if (shared_config.empty() || std::system(cmd.c_str()) != 0) {
      std::fprintf(stderr,
                   "hmc-eval: the figures were not drawn (command: %s); the report stands\n",
                   cmd.c_str());
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hmc-eval: cannot write the report: %s\n", e.what());
    return kExitRuntime;
  }
  return rc;
}
