// hmc-oracle: tells whether the tracker's error on a recording with truth.csv comes from the body
// model (the floor of a least-squares fit of the model to the truth joints), the likelihood (it
// scores the fitted truth below the tracker's estimate) or the search (it scores the truth fit
// higher, but the filter did not find it). See src/pipeline/eval/oracle.h.
//
//   hmc-oracle --config config/default.yaml --replay REC [--poses OUT/poses.jsonl]
//              [--json FILE] [--frames-csv FILE]
#include <fmt/core.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "cli.h"
#include "core/config.h"
#include "core/data_dir.h"
#include "cues/combined/cues_config.h"
#include "pipeline/eval/oracle.h"
#include "pipeline/tracker/tracker_config.h"

namespace {

namespace fs = std::filesystem;
using hmc::pipeline::OracleReport;

nlohmann::json rms_json(const hmc::pipeline::RmsReport& r) {
  nlohmann::json j;
  for (int k = 0; k < hmc::model::kJointCount; ++k) {
    j[std::string(hmc::model::kJointNames[k])] = r.joints[k].rms_m;
  }
  j["mean"] = r.mean_rms_m;
  return j;
}

void write_json(const OracleReport& r, const fs::path& file) {
  nlohmann::json j;
  j["recording"] = r.recording;
  j["frames"] = r.frames;
  j["frames_with_estimate"] = r.frames_with_estimate;
  j["floor_rms_m"] = rms_json(r.floor);
  j["estimate_rms_m"] = rms_json(r.estimate);
  j["truth_fit_higher"] = r.truth_fit_higher;
  j["truth_fit_lower"] = r.truth_fit_lower;
  j["bad_margin_m"] = r.bad_margin_m;
  j["bad_frames"] = r.bad_frames;
  j["bad_truth_fit_higher"] = r.bad_truth_fit_higher;
  std::ofstream out(file);
  out << j.dump(2) << "\n";
  if (!out) throw std::runtime_error(file.string() + ": cannot write");
}

void write_frames_csv(const OracleReport& r, const fs::path& file) {
  std::ofstream out(file);
  out << "seq,fit_rms_m,fit_error_m,estimate_error_m,fit_log_l,estimate_log_l,fit_torso_log_l,"
         "estimate_torso_log_l";
  for (const std::string_view c : hmc::cues::kCueNames) {
    out << ",fit_d_" << c << ",estimate_d_" << c;
  }
  out << ",gap_head,gap_hand_l,gap_hand_r,cand_gap_head,cand_gap_hand_l,cand_gap_hand_r,"
         "head_blob_dx,head_blob_dy,head_blob_dz,fit_prior,estimate_prior,"
         "fit_sd_head_px,fit_sd_hand_l_px,fit_sd_hand_r_px,estimate_sd_head_px,"
         "estimate_sd_hand_l_px,estimate_sd_hand_r_px,skin_adapted,fit_silhouette_m,"
         "estimate_silhouette_m,person_distance_m,fit_chest_depth_m,estimate_chest_depth_m";
  for (const std::string_view n : hmc::model::kStateNames) out << ",fit_" << n;
  out << "\n";
  for (const hmc::pipeline::OracleFrame& f : r.per_frame) {
    out << fmt::format("{},{:.5f},{:.5f},{:.5f},{:.4f},{:.4f}", f.seq, f.truth_fit.rms_m,
                       f.fit_error_m, f.has_estimate ? f.estimate_error_m : 0.0,
                       f.fit_terms.log_likelihood,
                       f.has_estimate ? f.estimate_terms.log_likelihood : 0.0);
    out << fmt::format(",{:.4f},{:.4f}", f.fit_torso_log_l, f.estimate_torso_log_l);
    for (int c = 0; c < hmc::cues::kCueCount; ++c) {
      out << fmt::format(",{:.5f},{:.5f}", f.fit_terms.distance[c],
                         f.has_estimate ? f.estimate_terms.distance[c] : 0.0f);
    }
    for (const double g : f.blob_gap_m) out << fmt::format(",{:.4f}", g);
    for (const double g : f.candidate_gap_m) out << fmt::format(",{:.4f}", g);
    for (int a = 0; a < 3; ++a) out << fmt::format(",{:.4f}", f.head_blob_offset_W[a]);
    out << fmt::format(",{:.4f},{:.4f}", f.fit_prior, f.estimate_prior);
    for (const double d : f.skin_distance_fit_px) out << fmt::format(",{:.2f}", d);
    for (const double d : f.skin_distance_estimate_px) out << fmt::format(",{:.2f}", d);
    out << (f.skin_adapted ? ",1" : ",0");
    const auto silhouette = [](const hmc::cues::CueTerms& t) {
      return t.silhouette_present ? static_cast<double>(t.silhouette_m) : std::nan("");
    };
    out << fmt::format(",{:.4f},{:.4f},{:.3f},{:.3f},{:.3f}", silhouette(f.fit_terms),
                       f.has_estimate ? silhouette(f.estimate_terms) : std::nan(""),
                       f.person_distance_m, f.fit_chest_depth_m, f.estimate_chest_depth_m);
    for (int i = 0; i < hmc::model::kStateDim; ++i) {
      out << fmt::format(",{:.5f}", f.truth_fit.state[i]);
    }
    out << "\n";
  }
  if (!out) throw std::runtime_error(file.string() + ": cannot write");
}

/// Writes the dump's images as DIR/SEQ_NAME.png and prints its lines.
void write_dump(const hmc::pipeline::OracleDump& dump, const fs::path& dir) {
  for (const auto& [name, image] : dump.images) {
    const fs::path file = dir / fmt::format("{:06d}_{}.png", dump.seq, name);
    if (!cv::imwrite(file.string(), image)) {
      throw std::runtime_error(file.string() + ": cannot write");
    }
  }
  for (const std::string& line : dump.lines) std::printf("%s\n", line.c_str());
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"hmc-oracle: model floor, likelihood or search? (issue 6)"};
  std::string config_file;
  std::string replay;
  std::string poses;
  std::string json_file;
  std::string frames_csv;
  std::vector<std::string> sets;
  std::string dump_dir;
  uint64_t dump_seq = 0;
  app.add_option("--config", config_file, "tracker config YAML (config/default.yaml)")->required();
  app.add_option("--replay", replay, "recording directory with truth.csv")->required();
  app.add_option("--poses", poses, "poses.jsonl of an hmc-track run on the recording");
  app.add_option("--json", json_file, "write the figures as JSON");
  app.add_option("--frames-csv", frames_csv, "write the per-frame figures as CSV");
  app.add_option("--set", sets, "config override key.path=value (repeatable)");
  CLI::Option* dump_dir_option =
      app.add_option("--dump-dir", dump_dir, "write the 3d cue's masks of frame --dump-seq here");
  app.add_option("--dump-seq", dump_seq, "the frame --dump-dir dumps (default 0)")
      ->check(hmc::cli::integer(0))
      ->needs(dump_dir_option);
  hmc::cli::exit_codes(app, {{0, "done"},
                             {1,
                              "failure (an input that cannot be read or does not fit the "
                              "recording)"},
                             {2, "bad command line or config"}});
  if (const auto rc = hmc::cli::parse(app, argc, argv)) return *rc;
  spdlog::set_level(spdlog::level::warn);
  try {
    hmc::pipeline::TrackerConfig config = hmc::pipeline::load_tracker_config(config_file, sets);
    fs::path config_dir = fs::path(config_file).parent_path();
    if (config_dir.empty()) config_dir = ".";
    // /etc/hmc/tracker.yaml takes its skin model from the shared data (cues_config.h).
    fs::path shared;
    try {
      shared = hmc::find_config_dir(hmc::running_executable(), HMC_SOURCE_CONFIG_DIR);
    } catch (const std::runtime_error&) {
      // Only a config naming a skin model it does not hold needs it; loading says so then.
    }
    hmc::cues::resolve_skin_model(config.cues, config_dir, shared);
    hmc::pipeline::TrackedPoses estimates;
    if (!poses.empty()) estimates = hmc::pipeline::read_tracked_poses(poses);
    const OracleReport report = hmc::pipeline::run_oracle(
        config, config_dir, replay, estimates,
        dump_dir.empty() ? std::nullopt : std::optional<uint64_t>(dump_seq));
    if (report.dump) write_dump(*report.dump, dump_dir);
    std::fputs(hmc::pipeline::format_oracle_report(report).c_str(), stdout);
    if (!json_file.empty()) write_json(report, json_file);
    if (!frames_csv.empty()) write_frames_csv(report, frames_csv);
  } catch (const hmc::config::ConfigError& e) {
    std::fprintf(stderr, "hmc-oracle: bad config: %s\n", e.what());
    return hmc::cli::kExitUsage;
  } catch (const hmc::pipeline::OracleDumpError& e) {
    std::fprintf(stderr, "hmc-oracle: --dump-seq %llu: %s\n",
                 static_cast<unsigned long long>(dump_seq), e.what());
    return hmc::cli::kExitUsage;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hmc-oracle: %s\n", e.what());
    return hmc::cli::kExitRuntime;
  }
  return 0;
}
