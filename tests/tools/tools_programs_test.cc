// Tools as programs on real input: hmc-learn-skin learns from a recording hmc-synth makes,
// hmc-score-live scores a pose file made from that recording's truth with known errors, and
// hmc-oracle scores an hmc-track run on it. Each
// is run as the binary, its outputs read back and checked against figures computed here, and
// bad input must fail naming the file.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "../common/run_tool.h"
#include "../common/synthetic_recording.h"
#include "../common/temp_dir.h"
#include "cues/skin/skin_model.h"
#include "drivers/recording/frames_csv.h"
#include "drivers/recording/truth_csv.h"
#include "model/body_model.h"
#include "model/calibration.h"
#include "pipeline/tracker/pose_output.h"

namespace {

namespace fs = std::filesystem;
using Output = hmc::test_support::ToolOutput;

class ToolsPrograms : public ::testing::Test {
 protected:
  hmc::test_support::TempDir tmp_{"hmc_tools_programs_"};
  Output run(const std::string& tool, const std::vector<std::string>& args) {
    return hmc::test_support::run_tool(std::string(HMC_BINARY_DIR) + "/tools/" + tool, args,
                                       tmp_.path());
  }
  /// Three frames of a person waving before a plain wall (no skin-coloured distractors).
  static fs::path recording() {
    return hmc::test_support::synthesize(fs::temp_directory_path() / "hmc_tools_programs_wave",
                                         "--procedural wave --frames 3 --scene plain");
  }
};

// The pixel where the left camera sees p (W is the left camera without a PTU mount); pinhole
// only: the head is near the image centre, where the lens distortion moves it under a pixel.
cv::Point2d project(const hmc::model::StereoCalibration& rig, const Eigen::Vector3d& p) {
  const Eigen::Vector3d uv = rig.left.K * (p / p.z());
  return {uv.x(), uv.y()};
}

double mean_where(const cv::Mat& probability, const cv::Mat& mask) {
  return cv::mean(probability, mask)[0] / 255.0;
}

// The skin mask is a disc of 5 cm around the true head centre (the face, seen from the front);
// the model must then rate the face high and the wall, floor and striped shirt low.
TEST_F(ToolsPrograms, LearnSkinLearnsAModelThatSeparatesTheFaceFromTheRoom) {
  const fs::path rec = recording();
  ASSERT_FALSE(rec.empty()) << "hmc-synth failed";
  const auto rig = hmc::model::load_stereo_calibration(rec / "rig.yaml");
  ASSERT_FALSE(rig.ptu.has_value());
  const auto rows = hmc::drivers::read_frames_csv(rec / "frames.csv");
  const auto truth = hmc::drivers::read_truth_csv(rec / "truth.csv");
  ASSERT_EQ(rows.size(), truth.size());

  std::vector<std::string> args = {"--out", (tmp_.path() / "skin.yaml").string(), "--images"};
  std::vector<std::string> masks = {"--masks"};
  std::vector<cv::Mat> images, faces, room;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const fs::path image_file = rec / rows[i].left;
    images.push_back(cv::imread(image_file.string(), cv::IMREAD_COLOR));
    ASSERT_FALSE(images.back().empty()) << image_file;
    const Eigen::Vector3d head = truth[i].joints_W[0];  // kJointNames[0] is the head
    const Eigen::Vector3d torso = truth[i].joints_W.back();
    const double px_per_m = rig.left.K(0, 0) / head.z();
    cv::Mat face(images.back().size(), CV_8U, cv::Scalar(0));
    cv::circle(face, project(rig, head), static_cast<int>(0.05 * px_per_m), 255, cv::FILLED);
    const fs::path mask_file = tmp_.path() / ("mask" + std::to_string(i) + ".png");
    ASSERT_TRUE(cv::imwrite(mask_file.string(), face));
    args.push_back(image_file.string());
    masks.push_back(mask_file.string());
    // Scored: the inner face, and the room beside the person plus the shirt on the chest.
    cv::Mat inner(face.size(), CV_8U, cv::Scalar(0));
    cv::circle(inner, project(rig, head), static_cast<int>(0.035 * px_per_m), 255, cv::FILLED);
    faces.push_back(inner);
    cv::Mat other(face.size(), CV_8U, cv::Scalar(0));
    other.colRange(0, other.cols / 4).setTo(255);
    other.colRange(3 * other.cols / 4, other.cols).setTo(255);
    cv::circle(other, project(rig, torso), static_cast<int>(0.08 * px_per_m), 255, cv::FILLED);
    room.push_back(other);
  }
  args.insert(args.end(), masks.begin(), masks.end());
  const Output r = run("hmc-learn-skin", args);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("wrote " + (tmp_.path() / "skin.yaml").string()), std::string::npos)
      << r.out;

  const hmc::cues::SkinModel model = hmc::cues::SkinModel::load(tmp_.path() / "skin.yaml");
  EXPECT_EQ(model.file().bins, 32);
  EXPECT_NE(model.file().source.find("3 images"), std::string::npos) << model.file().source;
  for (std::size_t i = 0; i < images.size(); ++i) {
    cv::Mat probability;
    model.back_project(images[i], probability);
    const double face = mean_where(probability, faces[i]);
    const double other = mean_where(probability, room[i]);
    EXPECT_GT(face, 0.5) << "frame " << i;    // measured 0.985
    EXPECT_LT(other, 0.05) << "frame " << i;  // measured 0.010
  }
}

TEST_F(ToolsPrograms, LearnSkinNamesTheFileItCannotUse) {
  const fs::path rec = recording();
  ASSERT_FALSE(rec.empty()) << "hmc-synth failed";
  const std::string image = (rec / "left" / "000000.png").string();
  const std::string out = (tmp_.path() / "skin.yaml").string();
  const fs::path garbage = tmp_.path() / "garbage.png";
  std::ofstream(garbage) << "not a PNG\n";
  const fs::path small = tmp_.path() / "small.png";
  ASSERT_TRUE(cv::imwrite(small.string(), cv::Mat(10, 10, CV_8U, cv::Scalar(255))));
  const fs::path missing = tmp_.path() / "missing.png";
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{"--images", missing.string(), "--masks", small.string()}, missing.string()},
      {{"--images", image, "--masks", garbage.string()}, garbage.string()},
      {{"--images", tmp_.path().string(), "--masks", small.string()}, tmp_.path().string()},
      {{"--images", image, "--masks", small.string()}, small.string()},  // 10x10 for 640x480
  };
  for (const auto& [args, culprit] : cases) {
    std::vector<std::string> all = args;
    all.insert(all.end(), {"--out", out});
    const Output r = run("hmc-learn-skin", all);
    EXPECT_EQ(r.exit_code, 1) << culprit << ": " << r.err;
    EXPECT_NE(r.err.find(culprit), std::string::npos) << culprit << ": " << r.err;
    EXPECT_FALSE(fs::exists(out)) << culprit;
  }
  // An output that cannot be written.
  const Output r = run("hmc-learn-skin", {"--locus", "soriano", "--out", tmp_.path().string()});
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find(tmp_.path().string()), std::string::npos) << r.err;
}

/// The fields of one CSV line.
std::vector<std::string> csv_fields(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string f;
  while (std::getline(ss, f, ',')) out.push_back(f);
  return out;
}

// hmc-oracle on the poses of an hmc-track run: the report counts every frame as estimated, the
// per-frame CSV has a row per frame with as many fields as its header, and its estimate error
// is the mean joint distance from truth.csv of the pose of the run's estimated state. Poses of
// part of the recording score that part, and the report says how many of them were scored.
TEST_F(ToolsPrograms, OracleReportsTheRunsPosesConsistently) {
  const fs::path rec = recording();
  ASSERT_FALSE(rec.empty()) << "hmc-synth failed";
  const std::string config = std::string(HMC_SOURCE_DIR) + "/config/default.yaml";
  const fs::path out = tmp_.path() / "run";
  const Output track = run("hmc-track", {"--config", config, "--replay", rec.string(), "--out",
                                         out.string(), "--every-frame"});
  ASSERT_EQ(track.exit_code, 0) << track.err;
  const std::string poses_text = hmc::test_support::slurp(out / "poses.jsonl");
  const auto truth = hmc::drivers::read_truth_csv(rec / "truth.csv");
  // Per frame, from poses.jsonl: the mean joint distance from truth of its joints and of its
  // state's own pose (what the oracle poses), and the mean distance between the two.
  std::map<uint64_t, double> mean_error, state_error, joints_from_state;
  {
    const hmc::model::BodyModel body;  // config/default.yaml keeps the default body
    std::stringstream lines(poses_text);
    std::string line;
    while (std::getline(lines, line)) {
      const nlohmann::json j = nlohmann::json::parse(line);
      const uint64_t seq = j["seq"].get<uint64_t>();
      hmc::model::State x;
      for (int k = 0; k < hmc::model::kStateDim; ++k) x[k] = j["state"][k].get<double>();
      const hmc::model::Pose pose = body.pose(x);
      double sum = 0.0, sum_state = 0.0, sum_apart = 0.0;
      for (int k = 0; k < hmc::model::kJointCount; ++k) {
        const nlohmann::json& xyz = j["joints"][std::string(hmc::model::kJointNames[k])];
        const Eigen::Vector3d p(xyz[0].get<double>(), xyz[1].get<double>(), xyz[2].get<double>());
        const std::size_t jk = static_cast<std::size_t>(k);
        sum += (p - truth[seq].joints_W[jk]).norm();
        sum_state += (pose.joints[jk] - truth[seq].joints_W[jk]).norm();
        sum_apart += (p - pose.joints[jk]).norm();
      }
      const double n = static_cast<double>(hmc::model::kJointCount);
      mean_error[seq] = sum / n;
      state_error[seq] = sum_state / n;
      joints_from_state[seq] = sum_apart / n;
    }
  }
  ASSERT_EQ(mean_error.size(), 3u);

  const fs::path csv = tmp_.path() / "frames.csv";
  const fs::path json = tmp_.path() / "oracle.json";
  const Output r = run("hmc-oracle", {"--config", config, "--replay", rec.string(), "--poses",
                                      (out / "poses.jsonl").string(), "--frames-csv", csv.string(),
                                      "--json", json.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("(3 frames, 3 with an estimate: 3 of the 3 poses given)"), std::string::npos)
      << r.out;
  const nlohmann::json j = nlohmann::json::parse(hmc::test_support::slurp(json));
  EXPECT_EQ(j["frames"], 3);
  EXPECT_EQ(j["frames_with_estimate"], 3);
  EXPECT_EQ(j["truth_fit_higher"].get<int>() + j["truth_fit_lower"].get<int>(), 3);
  std::stringstream rows(hmc::test_support::slurp(csv));
  std::string line;
  ASSERT_TRUE(std::getline(rows, line));
  const std::vector<std::string> header = csv_fields(line);
  ASSERT_GE(header.size(), 4u);
  EXPECT_EQ(header[0], "seq");
  EXPECT_EQ(header[3], "estimate_error_m");
  uint64_t expect_seq = 0;
  double mean_fit_error = 0.0;
  while (std::getline(rows, line)) {
    const std::vector<std::string> f = csv_fields(line);
    ASSERT_EQ(f.size(), header.size()) << line;
    EXPECT_EQ(std::stoull(f[0]), expect_seq);
    const double fit_rms = std::stod(f[1]);
    EXPECT_TRUE(std::isfinite(fit_rms) && fit_rms >= 0.0 && fit_rms < 0.1) << line;
    mean_fit_error += std::stod(f[2]) / 3;
    // The oracle poses the run's estimated state. poses.jsonl's joints are the particles' mean
    // (moved by the refinement), so its error differs from the state's by at most how far the
    // joints lie from the state's pose.
    EXPECT_NEAR(std::stod(f[3]), state_error[expect_seq], 1e-4) << line;
    EXPECT_LE(std::abs(std::stod(f[3]) - mean_error[expect_seq]),
              joints_from_state[expect_seq] + 1e-4)
        << line;
    EXPECT_LT(joints_from_state[expect_seq], 0.15) << line;
    ++expect_seq;
  }
  EXPECT_EQ(expect_seq, 3u);
  EXPECT_LT(mean_fit_error, 0.05);  // the model fits its own rendered truth closely

  // The poses of the first two frames only.
  const fs::path part = tmp_.path() / "part.jsonl";
  std::ofstream(part) << poses_text.substr(0, poses_text.find('\n', poses_text.find('\n') + 1) + 1);
  const Output p =
      run("hmc-oracle", {"--config", config, "--replay", rec.string(), "--poses", part.string()});
  ASSERT_EQ(p.exit_code, 0) << p.err;
  EXPECT_NE(p.out.find("(3 frames, 2 with an estimate: 2 of the 2 poses given)"), std::string::npos)
      << p.out;
}

class ScoreLive : public ToolsPrograms {
 protected:
  static constexpr int64_t kDeviceAheadNs = 1'000'000'000;  ///< device clock - host clock
  static constexpr int64_t kFirstDeviceNs = 5'000'000'000;
  static constexpr int64_t kPeriodNs = 33'333'333;

  void SetUp() override {
    rec_ = recording();
    ASSERT_FALSE(rec_.empty()) << "hmc-synth failed";
    auto rig = hmc::model::load_stereo_calibration(rec_ / "rig.yaml");
    rig.ptu = hmc::model::PtuMount{};  // W is the left camera at pan = tilt = 0
    rig_ = tmp_.path() / "rig.yaml";
    hmc::model::save_stereo_calibration(rig, rig_);
    truth_ = hmc::drivers::read_truth_csv(rec_ / "truth.csv");
    ASSERT_EQ(truth_.size(), 3u);
  }

  /// Six left fills serving recording frames 0, 1, 2, 0, 1, 2 with the head panned away
  /// (1.2 rad, beyond the 30 degree half field of view) on the last two, and a right fill.
  void write_served_log() {
    std::ofstream log(served_);
    log << "t_mono_ns,camera,frame,index,t_device_ns,pan_rad,tilt_rad\n";
    for (int k = 0; k < 6; ++k) {
      const int64_t device = kFirstDeviceNs + k * kPeriodNs;
      const int64_t lateness = k == 2 ? 4'000'000 : 0;  // a fill the loaded host made late
      log << device - kDeviceAheadNs + lateness << ",0," << k << "," << k % 3 << "," << device
          << "," << (k >= 4 ? 1.2 : 0.0) << ",0\n";
      if (k == 0) log << device - kDeviceAheadNs + 100 << ",1,0,0," << device << ",0,0\n";
    }
  }

  /// A pose at fill `k`'s time (plus 1 ms) with every joint off the served truth by `error`.
  void add_pose(int k, const Eigen::Vector3d& error, hmc::pf::TrackStatus status) {
    hmc::pipeline::PoseRecord r;
    r.seq = static_cast<uint64_t>(k);
    r.t_device_ns = kFirstDeviceNs - kDeviceAheadNs + k * kPeriodNs + 1'000'000;
    r.status = status;
    for (std::size_t j = 0; j < r.joints.size(); ++j) {
      r.joints[j] = truth_[static_cast<std::size_t>(k % 3)].joints_W[j] + error;
    }
    fmt::memory_buffer line;
    hmc::pipeline::format_pose_json(r, line);
    poses_text_ += fmt::to_string(line) + "\n";
  }

  Output score(std::vector<std::string> extra = {}) {
    std::ofstream(poses_) << poses_text_;
    std::vector<std::string> args = {"--recording",    rec_.string(), "--served-log",
                                     served_.string(), "--poses",     poses_.string(),
                                     "--rig",          rig_.string()};
    args.insert(args.end(), extra.begin(), extra.end());
    return run("hmc-score-live", args);
  }

  fs::path rec_, rig_;
  fs::path served_ = tmp_.path() / "served.csv";
  fs::path poses_ = tmp_.path() / "poses.jsonl";
  std::vector<hmc::drivers::TruthRow> truth_;
  std::string poses_text_;
};

// Four tracking poses 5 cm off (3 cm in X, -4 cm in Y) and a searching one 30 cm off in X: the
// RMS is 5.0 cm over 4 frames (X 3.0, Y 4.0, Z 0.0); with --all-poses sqrt((4*25+900)/5) =
// 14.1 cm (X sqrt((4*9+900)/5) = 13.7, Y sqrt(4*16/5) = 3.6). The run spans fills 0..4, and the
// head is in view on the four at pan 0: 4 of 5.
TEST_F(ScoreLive, PrintsAndWritesTheFiguresOfKnownErrors) {
  write_served_log();
  constexpr auto kTracking = hmc::pf::TrackStatus::kTracking;
  for (int k = 0; k < 4; ++k) add_pose(k, {0.03, -0.04, 0.0}, kTracking);
  add_pose(4, {0.30, 0.0, 0.0}, hmc::pf::TrackStatus::kSearching);
  const fs::path json = tmp_.path() / "score.json";
  const Output r = score({"--json", json.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("poses 5, matched to served frames 5, tracking 4\n"), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("(mean over joints, 4 frames): 5.0 cm (X 3.0, Y 4.0, Z 0.0)"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("head in the left image: 4 of 5 served frames (80.0 %)"), std::string::npos)
      << r.out;
  const nlohmann::json j = nlohmann::json::parse(hmc::test_support::slurp(json));
  EXPECT_EQ(j["rms_frames"], 4);
  EXPECT_NEAR(j["mean_rms_m"].get<double>(), 0.05, 1e-5);  // poses.jsonl holds joints to 10 um
  EXPECT_NEAR(j["mean_axis_rms_m"][0].get<double>(), 0.03,
              1e-5);  // poses.jsonl holds joints to 10 um
  EXPECT_NEAR(j["mean_axis_rms_m"][1].get<double>(), 0.04,
              1e-5);  // poses.jsonl holds joints to 10 um
  EXPECT_NEAR(j["mean_axis_rms_m"][2].get<double>(), 0.0,
              1e-5);  // poses.jsonl holds joints to 10 um
  EXPECT_EQ(j["served_frames"], 5);
  EXPECT_EQ(j["head_in_view"], 4);

  const Output all = score({"--all-poses", "--json", json.string()});
  ASSERT_EQ(all.exit_code, 0) << all.err;
  EXPECT_NE(all.out.find("(mean over joints, 5 frames): 14.1 cm (X 13.7, Y 3.6, Z 0.0)"),
            std::string::npos)
      << all.out;
  const nlohmann::json a = nlohmann::json::parse(hmc::test_support::slurp(json));
  EXPECT_NEAR(a["mean_rms_m"].get<double>(), std::sqrt((4 * 0.0025 + 0.09) / 5),
              1e-5);  // poses.jsonl holds joints to 10 um
}

TEST_F(ScoreLive, BadInputExits3NamingTheFile) {
  write_served_log();
  add_pose(0, {0.0, 0.0, 0.0}, hmc::pf::TrackStatus::kTracking);
  std::ofstream(poses_) << poses_text_;
  const fs::path truncated = tmp_.path() / "truncated.jsonl";
  std::ofstream(truncated) << poses_text_.substr(0, poses_text_.size() / 2);
  const fs::path bad_log = tmp_.path() / "bad-served.csv";
  std::ofstream(bad_log) << "t_mono_ns,camera,frame,index,t_device_ns,pan_rad,tilt_rad\n1,2,3\n";
  // Found by tools/bad-inputs.py: scored as if fine (a NaN angle is never in view; a frame
  // beyond the recording has no truth).
  const fs::path nan_pan = tmp_.path() / "nan-pan.csv";
  std::ofstream(nan_pan) << "t_mono_ns,camera,frame,index,t_device_ns,pan_rad,tilt_rad\n"
                            "1,0,0,0,1,nan,0\n";
  const fs::path beyond = tmp_.path() / "beyond.csv";
  std::ofstream(beyond) << "t_mono_ns,camera,frame,index,t_device_ns,pan_rad,tilt_rad\n"
                           "1,0,0,99,1,0,0\n";
  const fs::path no_truth = tmp_.path() / "no-truth";
  fs::create_directories(no_truth);
  fs::copy_file(rec_ / "frames.csv", no_truth / "frames.csv");
  const std::string rec = rec_.string(), served = served_.string(), poses = poses_.string(),
                    rig = rig_.string();
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{rec, served, truncated.string(), rig}, truncated.string() + ":1:"},
      {{rec, bad_log.string(), poses, rig}, bad_log.string() + ":2:"},
      {{no_truth.string(), served, poses, rig}, (no_truth / "truth.csv").string()},
      {{rec, served, poses, (tmp_.path() / "none.yaml").string()},
       (tmp_.path() / "none.yaml").string()},
      {{rec, served, tmp_.path().string(), rig}, tmp_.path().string()},
      {{rec, nan_pan.string(), poses, rig}, nan_pan.string() + ":2:"},
      {{rec, beyond.string(), poses, rig},
       beyond.string() + ": fill 0 of camera 0 served "
                         "recording frame 99"},
  };
  for (const auto& [files, culprit] : cases) {
    const Output r = run("hmc-score-live", {"--recording", files[0], "--served-log", files[1],
                                            "--poses", files[2], "--rig", files[3]});
    EXPECT_EQ(r.exit_code, 3) << culprit << ": " << r.err;
    EXPECT_NE(r.err.find(culprit), std::string::npos) << culprit << ": " << r.err;
  }
  // --json that cannot be written: exit 0 and no file before.
  const Output json =
      run("hmc-score-live", {"--recording", rec, "--served-log", served, "--poses", poses, "--rig",
                             rig, "--json", "/proc/hmc-no-such-dir/score.json"});
  EXPECT_EQ(json.exit_code, 3) << json.err;
  EXPECT_NE(json.err.find("/proc/hmc-no-such-dir/score.json"), std::string::npos) << json.err;
}

}  // namespace
