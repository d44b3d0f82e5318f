// hmc-score-live: scores a live run against the ground truth of the recording the fake rig
// served (src/pipeline/eval/live_score.h): joint RMS of the run's poses, and how often the true
// head was in the left image (the gaze loop's figure).
//
//   hmc-score-live --recording REC --served-log FILE --poses OUT/poses.jsonl --rig RIG
//                  [--json FILE] [--all-poses]
//
// REC is what hmc-fake-rig --recording served, FILE its --served-log, RIG the rig.yaml it
// wrote (--write-rig) and the tracker used. Exit codes: 0 done; 2 bad command line; 3
// unreadable input.
#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "cli.h"
#include "core/files.h"
#include "model/calibration.h"
#include "pipeline/eval/live_score.h"

int main(int argc, char** argv) {
  CLI::App app{"hmc-score-live: a live run against the served recording's ground truth"};
  std::string recording, served_log, poses, rig, json_file;
  bool all_poses = false;
  app.add_option("--recording", recording, "the recording hmc-fake-rig served")->required();
  app.add_option("--served-log", served_log, "hmc-fake-rig --served-log FILE")->required();
  app.add_option("--poses", poses, "poses.jsonl of the hmc-track --live run")->required();
  app.add_option("--rig", rig, "the rig.yaml the fake rig wrote and the run used")->required();
  app.add_option("--json", json_file, "also write the figures as JSON");
  app.add_flag("--all-poses", all_poses, "score every pose, not only those tracking");
  hmc::cli::exit_codes(app, {{0, "done"}, {2, "bad command line"}, {3, "unreadable input"}});
  if (const auto rc = hmc::cli::parse(app, argc, argv)) return *rc;
  try {
    if (!json_file.empty()) hmc::check_writable(json_file, "--json file");
    const hmc::model::StereoCalibration served = hmc::model::load_stereo_calibration(rig);
    hmc::pipeline::LiveScoreOptions options;
    options.tracking_only = !all_poses;
    const hmc::pipeline::LiveScore s =
        hmc::pipeline::score_live_run(recording, served_log, poses, served, options);
    std::printf("poses %lld, matched to served frames %lld, tracking %lld\n",
                static_cast<long long>(s.poses), static_cast<long long>(s.matched),
                static_cast<long long>(s.tracking));
    std::printf("RMS per joint (mean over joints, %lld frames): %.1f cm (X %.1f, Y %.1f, Z %.1f)\n",
                static_cast<long long>(s.rms.frames), 100.0 * s.rms.mean_rms_m,
                100.0 * s.rms.mean_axis_rms_m[0], 100.0 * s.rms.mean_axis_rms_m[1],
                100.0 * s.rms.mean_axis_rms_m[2]);
    std::printf("head in the left image: %lld of %lld served frames (%.1f %%)\n",
                static_cast<long long>(s.head_in_view), static_cast<long long>(s.fills),
                100.0 * s.in_view_fraction());
    if (!json_file.empty()) {
      nlohmann::json j;
      j["poses"] = s.poses;
      j["matched"] = s.matched;
      j["tracking"] = s.tracking;
      j["rms_frames"] = s.rms.frames;
      j["mean_rms_m"] = s.rms.mean_rms_m;
      j["mean_axis_rms_m"] = s.rms.mean_axis_rms_m;
      j["served_frames"] = s.fills;
      j["head_in_view"] = s.head_in_view;
      j["in_view_fraction"] = s.in_view_fraction();
      std::ofstream json(json_file);
      json << j.dump(2) << "\n";
      if (!json.flush()) throw std::runtime_error(json_file + ": writing the figures failed");
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hmc-score-live: %s\n", e.what());
    return hmc::cli::kExitInput;
  }
  return 0;
}
