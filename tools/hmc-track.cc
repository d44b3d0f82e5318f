// hmc-track: the real-time upper-body motion-capture tracker (DESIGN.md "Command-line
// contracts").
//
//   hmc-track --config FILE (--replay DIR | --live --rig FILE) --out DIR
//             [--filter NAME] [--particles N] [--cues ed,sd,3d,c] [--threads N] [--seed S]
//             [--every-frame | --realtime] [--max-frames N] [--trace FILE] [--overlay FILE]
//             [--publish udp://H:P] [--http ADDR] [--record DIR] [--no-ptu]
//             [--set key.path=value]...
//   hmc-track --print-config [--format yaml|markdown] [--config FILE] [--set key.path=value]...
//
// Live (--live --rig FILE): the rig's cameras through Aravis; when the rig's `ptu:` section
// names a `port`, the pan-tilt unit is opened too (drivers/ptu/ptu_rig.h): each frame carries
// the head's measured angles at exposure time and the gaze stage steers the head. --no-ptu
// runs without it (a warning). --record DIR writes every frame the source delivers, with its
// timestamps and pan/tilt, in the recording format (drivers/recording/recording_source.h).
// summary.json gains "source" (the source's counters and per-camera statistics) and "ptu".
// --http ADDR serves a read-only live view (overlay stream, status, /status.json) on ADDR; a
// bare port binds 127.0.0.1, another interface must be named (pipeline/live_view/live_view.h).
//
// --print-config prints the effective config (the in-class defaults, then --config FILE, the
// --set overrides and the other options) and exits: commented YAML that --config loads back,
// each key with its doc line (units) and its range or allowed names, or with --format markdown
// the reference docs/config.md is generated from (pipeline/tracker/config_docs.h).
//
// Exit codes: 0 done (also after SIGINT/SIGTERM, which end the run cleanly and still write
// summary.json); 1 run-time failure; 2 bad command line or config; 3 unreadable input or a
// device that cannot be opened.
#include <fcntl.h>
#include <fmt/core.h>
#include <signal.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "cli.h"
#include "core/config.h"
#include "core/data_dir.h"
#include "core/logging.h"
#include "cues/combined/cues_config.h"
#include "drivers/aravis/aravis_stereo.h"
#include "drivers/ptu/flir_ptu.h"
#include "drivers/ptu/ptu_rig.h"
#include "drivers/recording/recording_source.h"
#include "drivers/recording/replay_source.h"
#include "pf/filters/filter_config.h"
#include "pipeline/live_view/live_view.h"
#include "pipeline/tracker/config_docs.h"
#include "pipeline/tracker/tracker.h"
#include "pipeline/tracker/tracker_config.h"

namespace {

namespace fs = std::filesystem;

using hmc::cli::kExitInput;
using hmc::cli::kExitRuntime;
using hmc::cli::kExitUsage;

// The write end of the self-pipe; the signal handler may only write one byte to it.
int g_signal_pipe_write = -1;

void on_signal(int) {
  const char byte = 's';
  [[maybe_unused]] const auto n = ::write(g_signal_pipe_write, &byte, 1);
}

/// Blocks on the self-pipe; a signal byte stops the tracker, a 'q' byte ends the watcher.
class SignalWatcher {
 public:
  SignalWatcher() {
    if (::pipe2(fds_, O_CLOEXEC) != 0) throw std::runtime_error("cannot create the signal pipe");
    g_signal_pipe_write = fds_[1];
    struct sigaction sa {};
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = SA_RESTART;
    sigaction(SIGINT, &sa, nullptr);
    sigaction(SIGTERM, &sa, nullptr);
  }
  ~SignalWatcher() {
    stop_watching();
    ::close(fds_[0]);
    ::close(fds_[1]);
  }
  void watch(hmc::pipeline::Tracker& tracker) {
    thread_ = std::thread([this, &tracker] {
      char byte = 0;
      while (true) {
        const auto n = ::read(fds_[0], &byte, 1);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0 || byte == 'q') return;
        spdlog::warn("signal received: stopping, frames in flight finish");
        tracker.stop();
      }
    });
  }
  /// Ends the watcher thread; call before the tracker it watches is destroyed.
  void stop_watching() {
    if (!thread_.joinable()) return;
    const char byte = 'q';
    [[maybe_unused]] const auto n = ::write(fds_[1], &byte, 1);
    thread_.join();
  }

 private:
  int fds_[2] = {-1, -1};
  std::thread thread_;
};

struct Args {
  std::string config_file;
  std::string replay;
  bool live = false;
  std::string rig;
  std::string out;
  std::string filter;
  int particles = 0;
  std::string cues;
  int threads = -1;
  int64_t seed = -1;
  bool every_frame = false;
  bool realtime = false;
  int max_frames = -1;
  std::string trace;
  std::string overlay;
  std::string publish;
  std::string http;
  std::string record;
  std::string record_format = "png";
  bool no_ptu = false;
  std::vector<std::string> sets;
  bool print_config = false;
  std::string format = "yaml";
};

/// What --print-config writes: the effective config as commented YAML or as the Markdown
/// reference (docs/config.md).
std::string config_text(const Args& a, const hmc::pipeline::TrackerConfig& config) {
  const std::vector<hmc::config::KeyInfo> keys = hmc::pipeline::describe_tracker_config(config);
  if (a.format == "markdown") {
    const bool defaults = a.config_file.empty() && a.sets.empty() && a.filter.empty() &&
                          a.particles == 0 && a.cues.empty() && a.threads < 0 && a.seed < 0 &&
                          a.max_frames < 0 && !a.realtime && !a.every_frame && !a.live;
    std::string intro =
        "Every key of `hmc-track`'s config. This page is generated from the config structs "
        "themselves: the defaults are their in-class defaults, the descriptions their `///` "
        "doc lines (with the unit), the ranges and names those the strict loader checks. Do "
        "not edit it; regenerate it from the repository root with\n\n"
        "```sh\nbuild/release/tools/hmc-track --print-config --format markdown > "
        "docs/config.md\n```\n\n"
        "(a test fails while it is stale).\n\n"
        "A key is set in a config file (`--config FILE`: YAML, loaded strictly, so an unknown "
        "or misspelt key is an error naming the key and the file) or on the command line "
        "(`--set key.path=value`, e.g. `--set filter.particles=400`). The in-class defaults "
        "are the shipped settings; `config/default.yaml` repeats only the few keys a user is "
        "expected to edit. `hmc-track --print-config [--config FILE] [--set key.path=value]` "
        "prints the effective config as commented YAML that `--config` loads back.\n\n"
        "To add a key: declare the field with its default and a `///` line giving its unit in "
        "its module's config struct, name it in the struct's `serialize` (with its range or "
        "names), and regenerate this page. A key without a `///` line fails "
        "`ConfigDoc.EveryKeyOfTheTrackerConfigHasADocLine`.";
    if (!defaults) {
      intro += "\n\nValues: the effective config of `" +
               (a.config_file.empty() ? std::string("the defaults") : a.config_file) + "` with " +
               std::to_string(a.sets.size()) + " `--set` override(s) and the other options.";
    }
    return hmc::config::format_markdown(keys, "Configuration reference", intro,
                                        defaults ? "default" : "value");
  }
  return hmc::config::format_yaml(
      keys,
      {"hmc-track's effective config (hmc-track --print-config): every key with its doc line",
       "(units) above it and its range or allowed names after it. --config FILE loads it back;",
       "docs/config.md describes every key."});
}

/// Adds the source's and the pan-tilt unit's counters to summary.json (written by the tracker).
void add_device_stats(const fs::path& summary_file, const hmc::drivers::SourceStats& source,
                      const hmc::drivers::PanTilt* ptu, uint64_t gaze_commands) {
  nlohmann::json j;
  {
    std::ifstream in(summary_file);
    if (!in) return;
    j = nlohmann::json::parse(in, nullptr, false);
    if (j.is_discarded()) return;
  }
  j["source"] = {{"frames_out", source.frames_out},
                 {"frames_dropped", source.frames_dropped},
                 {"frames_damaged", source.frames_damaged},
                 {"reconnects", source.reconnects},
                 {"detail", source.detail}};
  if (ptu != nullptr) {
    const hmc::drivers::PanTiltStats p = ptu->stats();
    const hmc::drivers::PanTiltState st = ptu->state();
    j["ptu"] = {{"connected", st.connected},
                {"gaze_commands", gaze_commands},
                {"commands_queued", p.commands_queued},
                {"commands_sent", p.commands_sent},
                {"commands_refused", p.commands_refused},
                {"commands_failed", p.commands_failed},
                {"timeouts", p.timeouts},
                {"disconnects", p.disconnects},
                {"polls", p.polls},
                {"pan_rad", st.pan_rad},
                {"tilt_rad", st.tilt_rad}};
  } else {
    j["ptu"] = nullptr;
  }
  std::ofstream out(summary_file, std::ios::trunc);
  out << j.dump(2) << "\n";
  if (!out) spdlog::warn("cannot add the device statistics to {}", summary_file.string());
}

/// Applies the command-line options over the loaded config.
void apply_args(const Args& a, hmc::pipeline::TrackerConfig& c) {
  using hmc::config::ConfigError;
  if (!a.filter.empty()) {
    c.filter.filter = hmc::config::parse_enum(a.filter, hmc::pf::kFilterNames, "--filter");
  }
  if (a.particles > 0) {
    c.filter.particles = a.particles;
    c.filter.budget = 0;
  }
  if (!a.cues.empty()) {
    try {
      c.cues.cues.clear();
      const hmc::cues::CueSet set = hmc::cues::parse_cue_set(a.cues);
      for (int i = 0; i < hmc::cues::kCueCount; ++i) {
        if (set.on[i]) c.cues.cues.emplace_back(hmc::cues::kCueNames[i]);
      }
    } catch (const std::invalid_argument& e) {
      throw ConfigError(std::string("--cues: ") + e.what());
    }
  }
  if (a.threads >= 0) c.run.threads = a.threads;
  if (a.seed >= 0) c.filter.seed = static_cast<uint64_t>(a.seed);
  if (a.max_frames >= 0) c.run.max_frames = a.max_frames;
  if (a.realtime || a.live) c.run.mode = hmc::pipeline::RunMode::kRealtime;
  if (a.every_frame) c.run.mode = hmc::pipeline::RunMode::kEveryFrame;
  c.replay.realtime = c.run.mode == hmc::pipeline::RunMode::kRealtime;
  c.filter.validate();
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"hmc-track: real-time 3D upper-body motion capture from a stereo head"};
  Args a;
  app.add_option("--config", a.config_file,
                 "tracker config YAML (config/default.yaml; installed: /etc/hmc/tracker.yaml); "
                 "required unless --print-config");
  auto* input = app.add_option_group("input", "where the frames come from");
  input->add_option("--replay", a.replay, "recording directory");
  input->add_flag("--live", a.live, "live cameras named in --rig");
  input->require_option(0, 1);
  app.add_option("--rig", a.rig, "rig.yaml with calibration and camera sources (--live)");
  app.add_option("--out", a.out, "output directory (created); required unless --print-config");
  app.add_option("--filter", a.filter,
                 "sir | qrs | partitioned | qrs-partitioned | partitioned-qrs | apf")
      ->check(hmc::cli::non_empty("sir"));
  app.add_option("--particles", a.particles, "particles per layer")
      ->check(hmc::cli::integer(2, 1000000));
  app.add_option("--cues", a.cues, "cues combined, e.g. ed,sd,3d,c")
      ->check(hmc::cli::non_empty("ed,sd,3d"));
  app.add_option("--threads", a.threads, "TBB worker threads (0: all cores)")
      ->check(hmc::cli::integer(0, 256));
  app.add_option("--seed", a.seed, "seed of the filter's random streams")
      ->check(hmc::cli::integer(0));
  auto* every = app.add_flag("--every-frame", a.every_frame,
                             "process every frame, deterministic (replay default)");
  app.add_flag("--realtime", a.realtime, "pace replay by its timestamps, drop stale frames")
      ->excludes(every);
  app.add_option("--max-frames", a.max_frames, "stop after N frames")
      ->check(hmc::cli::integer(0, std::numeric_limits<int>::max()));
  app.add_option("--trace", a.trace, "write a Chrome trace / Perfetto JSON file");
  app.add_option("--overlay", a.overlay, "overlay video (.avi/.mp4) or PNG directory");
  app.add_option("--publish", a.publish, "send each pose as a UDP datagram to udp://HOST:PORT");
  app.add_option(
      "--http", a.http,
      "serve a read-only live view on PORT (127.0.0.1) or HOST:PORT (e.g. 0.0.0.0:8080)");
  app.add_option("--record", a.record,
                 "write every frame the source delivers to this recording directory (new)");
  app.add_option("--record-format", a.record_format,
                 "--record: image format, png or raw.zst (lossless, several times faster to "
                 "decode; hmc-track and hmc-fake-rig replay both)")
      ->check(CLI::IsMember({"png", "raw.zst"}));
  app.add_flag("--no-ptu", a.no_ptu, "--live: do not open the rig's pan-tilt unit (no gaze)");
  app.add_option("--set", a.sets, "config override key.path=value (repeatable)");
  auto* print_config =
      app.add_flag("--print-config", a.print_config,
                   "print the effective config (every key with its doc line, unit and range) "
                   "as YAML that --config loads back, and exit");
  app.add_option("--format", a.format,
                 "--print-config: yaml (default) or markdown (the docs/config.md reference)")
      ->check(CLI::IsMember({"yaml", "markdown"}))
      ->needs(print_config);
  hmc::cli::exit_codes(app, {{0, "done (also after SIGINT or SIGTERM; summary.json is written)"},
                             {1, "run-time failure (also an output that cannot be written)"},
                             {2, "bad command line or config"},
                             {3, "unreadable input or a device that cannot be opened"}});
  if (const auto rc = hmc::cli::parse(app, argc, argv)) return *rc;

  if (a.print_config) {
    try {
      hmc::pipeline::TrackerConfig config =
          hmc::pipeline::load_tracker_config(a.config_file, a.sets);
      apply_args(a, config);
      std::fputs(config_text(a, config).c_str(), stdout);
    } catch (const hmc::config::ConfigError& e) {
      std::fprintf(stderr, "hmc-track: bad config: %s\n", e.what());
      return kExitUsage;
    }
    return std::fflush(stdout) == 0 ? 0 : kExitRuntime;
  }
  for (const auto& [given, what] :
       {std::pair{!a.config_file.empty(), "--config FILE"},
        std::pair{!a.replay.empty() || a.live, "--replay DIR or --live"},
        std::pair{!a.out.empty(), "--out DIR"}}) {
    if (!given) {
      std::fprintf(stderr, "hmc-track: %s is required (see --help)\n", what);
      return kExitUsage;
    }
  }

  if (a.live && a.rig.empty()) {
    std::fprintf(stderr, "hmc-track: --live needs --rig FILE naming the cameras\n");
    return kExitUsage;
  }
  if (!a.http.empty()) {
    try {
      hmc::pipeline::LiveViewAddress::parse(a.http);
    } catch (const std::invalid_argument& e) {
      std::fprintf(stderr, "hmc-track: %s\n", e.what());
      return kExitUsage;
    }
  }

  hmc::pipeline::TrackerConfig config;
  try {
    config = hmc::pipeline::load_tracker_config(a.config_file, a.sets);
    apply_args(a, config);
  } catch (const hmc::config::ConfigError& e) {
    std::fprintf(stderr, "hmc-track: bad config: %s\n", e.what());
    return kExitUsage;
  }

  // A config in a directory of its own (/etc/hmc/tracker.yaml) takes the files it names but
  // does not hold (the skin model) from the shared data: <exe dir>/../share/hmc/config when
  // installed, the source tree's config/ for a build-tree binary.
  fs::path config_dir = fs::path(a.config_file).parent_path();
  if (config_dir.empty()) config_dir = ".";
  fs::path data_dir;
  std::string data_dir_error;
  try {
    data_dir = hmc::find_config_dir(hmc::running_executable(), HMC_SOURCE_CONFIG_DIR);
  } catch (const std::runtime_error& e) {
    data_dir_error = e.what();
  }
  hmc::cues::resolve_skin_model(config.cues, config_dir, data_dir);

  const fs::path out_dir(a.out);
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec || !fs::is_directory(out_dir)) {
    std::fprintf(stderr, "hmc-track: cannot create the output directory %s: %s\n", out_dir.c_str(),
                 ec.message().c_str());
    return kExitInput;
  }
  if (config.log.file.empty()) config.log.file = (out_dir / "hmc-track.log").string();
  hmc::LoggingSession logging(config.log, "hmc-track");
  if (data_dir_error.empty()) {
    spdlog::info("shared data {}", data_dir.string());
  } else {
    spdlog::warn("{}", data_dir_error);
  }
  spdlog::info("effective config ({} with {} override(s)):\n{}", a.config_file, a.sets.size(),
               hmc::config::dump(config));

  // The pan-tilt unit outlives the tracker and the sources that read it.
  std::unique_ptr<hmc::drivers::FlirPtu> ptu;
  std::optional<hmc::drivers::PtuConfig> ptu_config;
  if (a.live) {
    try {
      ptu_config = hmc::drivers::load_ptu_rig(a.rig);
    } catch (const hmc::config::ConfigError& e) {
      std::fprintf(stderr, "hmc-track: bad rig file: %s\n", e.what());
      return kExitUsage;
    }
    if (ptu_config && a.no_ptu) {
      spdlog::warn(
          "--no-ptu: the pan-tilt unit on {} is not opened; the head will not be steered "
          "and frames carry pan = tilt = 0",
          ptu_config->port);
    } else if (ptu_config) {
      try {
        ptu = std::make_unique<hmc::drivers::FlirPtu>(*ptu_config);
      } catch (const std::exception& e) {
        std::fprintf(stderr,
                     "hmc-track: cannot open the pan-tilt unit of %s: %s\n(fix ptu.port in the "
                     "rig, or run without the unit with --no-ptu)\n",
                     a.rig.c_str(), e.what());
        return kExitInput;
      }
    } else {
      spdlog::info("{} names no ptu.port: running without a pan-tilt unit", a.rig);
    }
  }

  std::unique_ptr<hmc::drivers::StereoSource> source;
  const std::vector<hmc::drivers::TruthRow>* truth = nullptr;
  hmc::drivers::RecordingSource* recording = nullptr;
  try {
    if (a.live) {
      source = hmc::drivers::AravisStereo::open_rig_file(a.rig);
      if (ptu) {
        source = std::make_unique<hmc::drivers::PanTiltStampedSource>(std::move(source), *ptu);
      }
    } else {
      auto replay = std::make_unique<hmc::drivers::ReplaySource>(a.replay, config.replay);
      spdlog::info("replay {}: {} frames{}", a.replay, replay->frame_count(),
                   replay->has_truth() ? ", with truth.csv" : "");
      if (replay->has_truth()) truth = &replay->truth();
      source = std::move(replay);
    }
    if (!a.record.empty()) {
      hmc::drivers::RecordingSourceConfig rc;
      // Live: never hold the cameras back (skipped frames are counted); replay in
      // every-frame mode: record all of it.
      rc.block_when_full = !a.live && config.run.mode == hmc::pipeline::RunMode::kEveryFrame;
      rc.recorder.image_format = a.record_format;
      auto rec = std::make_unique<hmc::drivers::RecordingSource>(std::move(source), a.record, rc);
      recording = rec.get();
      source = std::move(rec);
    }
  } catch (const hmc::config::ConfigError& e) {
    std::fprintf(stderr, "hmc-track: bad rig file: %s\n", e.what());
    return kExitUsage;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hmc-track: cannot open the input: %s\n", e.what());
    return kExitInput;
  }
  hmc::drivers::StereoSource* outer_source = source.get();
  if (const auto& floor = outer_source->calibration().floor) {
    const double min_pelvis_m = config.cues.floor.min_pelvis_height_m;
    spdlog::info("floor {:.2f} m below W's origin: {}", floor->height_of(Eigen::Vector3d::Zero()),
                 min_pelvis_m > 0 ? fmt::format("the pelvis is kept {:.2f} m above it (cues.floor)",
                                                min_pelvis_m)
                                  : std::string("unused (cues.floor.min_pelvis_height_m is 0)"));
  } else {
    spdlog::info("the rig gives no floor: the pelvis height is not bounded (rig.yaml `floor:`)");
  }

  hmc::pipeline::TrackerOptions options;
  options.out_dir = out_dir;
  options.config_dir = config_dir;
  options.trace_file = a.trace;
  options.overlay = a.overlay;
  options.publish_url = a.publish;
  options.http_address = a.http;
  options.input_name = a.live ? a.rig : a.replay;
  options.pan_tilt = ptu.get();
  options.mode_name = a.live                                                 ? "live"
                      : config.run.mode == hmc::pipeline::RunMode::kRealtime ? "realtime"
                                                                             : "every-frame";
  int rc = 0;
  try {
    // Truth rows live in the replay source, which the tracker owns from here on.
    hmc::pipeline::Tracker tracker(config, std::move(source), options, truth);
    // Declared after the tracker so that it is destroyed (its thread joined) first.
    SignalWatcher signals;
    signals.watch(tracker);
    const hmc::pipeline::RunSummary summary = tracker.run();
    signals.stop_watching();
    if (recording != nullptr) recording->close();  // writes what is still queued
    const hmc::drivers::SourceStats source_stats = outer_source->stats();
    add_device_stats(out_dir / "summary.json", source_stats, ptu.get(), tracker.gaze_commands());
    std::fputs(hmc::pipeline::format_table(summary).c_str(), stdout);
    std::printf("  source: %llu frames out, %llu dropped, %llu damaged, %llu reconnects%s%s\n",
                static_cast<unsigned long long>(source_stats.frames_out),
                static_cast<unsigned long long>(source_stats.frames_dropped),
                static_cast<unsigned long long>(source_stats.frames_damaged),
                static_cast<unsigned long long>(source_stats.reconnects),
                source_stats.detail.empty() ? "" : "\n  ", source_stats.detail.c_str());
    if (ptu) {
      std::printf("  ptu %s: %llu gaze commands, %llu sent to the unit\n", ptu_config->port.c_str(),
                  static_cast<unsigned long long>(tracker.gaze_commands()),
                  static_cast<unsigned long long>(ptu->stats().commands_sent));
    }
    std::printf("  outputs: %s/poses.jsonl, %s/summary.json%s%s\n", out_dir.c_str(),
                out_dir.c_str(), a.overlay.empty() ? "" : ", overlay ", a.overlay.c_str());
    if (!tracker.source_error().empty()) {
      std::fprintf(stderr, "hmc-track: the input failed: %s\n", tracker.source_error().c_str());
      rc = kExitInput;
    }
  } catch (const hmc::config::ConfigError& e) {
    std::fprintf(stderr, "hmc-track: bad config: %s\n", e.what());
    return kExitUsage;
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "hmc-track: %s\n", e.what());
    return kExitUsage;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hmc-track: %s\n", e.what());
    return kExitRuntime;
  }
  return rc;
}
