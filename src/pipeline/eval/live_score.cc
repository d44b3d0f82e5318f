#include "pipeline/eval/live_score.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>

#include "core/files.h"
#include "drivers/recording/csv.h"
#include "drivers/recording/frames_csv.h"
#include "drivers/recording/truth_csv.h"
#include "pipeline/eval/pose_reader.h"

namespace hmc::pipeline {

namespace fs = std::filesystem;

namespace {

// |a - b| for any two int64 times: the difference reaches 2^64 - 1, beyond int64 (where the
// plain difference overflowed, and in practice wrapped: times 2^64 ns apart matched).
uint64_t abs_diff(int64_t a, int64_t b) {
  return a >= b ? static_cast<uint64_t>(a) - static_cast<uint64_t>(b)
                : static_cast<uint64_t>(b) - static_cast<uint64_t>(a);
}

}  // namespace

std::vector<ServedFill> read_served_log(const fs::path& file) {
  std::istringstream in(read_file(file, "served log"));
  const std::string header = "t_mono_ns,camera,frame,index,t_device_ns,pan_rad,tilt_rad";
  std::string line;
  if (!std::getline(in, line) || line != header) {
    throw std::runtime_error(
        fmt::format("{}:1: expected the header '{}' (hmc-fake-rig "
                    "--served-log writes it)",
                    file.string(), header));
  }
  std::vector<ServedFill> out;
  std::vector<std::string_view> fields;
  for (int number = 2; std::getline(in, line); ++number) {
    if (line.empty()) continue;
    drivers::csv::split(line, fields);
    ServedFill f;
    int64_t camera = 0;
    uint64_t index = 0;
    if (fields.size() != 7 || !drivers::csv::parse(fields[0], f.t_mono_ns) ||
        !drivers::csv::parse(fields[1], camera) || !drivers::csv::parse(fields[2], f.frame) ||
        !drivers::csv::parse(fields[3], index) || !drivers::csv::parse(fields[4], f.t_device_ns) ||
        !drivers::csv::parse(fields[5], f.pan_rad) || !drivers::csv::parse(fields[6], f.tilt_rad) ||
        !std::isfinite(f.pan_rad) || !std::isfinite(f.tilt_rad) || (camera != 0 && camera != 1)) {
      throw std::runtime_error(fmt::format("{}:{}: malformed line '{}' (7 fields: {})",
                                           file.string(), number, line, header));
    }
    f.camera = static_cast<int>(camera);
    f.index = static_cast<std::size_t>(index);
    out.push_back(f);
  }
  return out;
}

bool in_left_view(const model::StereoCalibration& served, const Eigen::Vector3d& p_W,
                  double pan_rad, double tilt_rad) {
  // Without a mount W is the left camera (model/stereo_rig.h) and the angles do not apply.
  const Eigen::Vector3d p_cam =
      served.ptu ? served.ptu->T_W_cam(pan_rad, tilt_rad).inverse() * p_W : p_W;
  if (!(p_cam.z() > 0.0)) return false;
  const Eigen::Vector3d uv = served.left.K * (p_cam / p_cam.z());
  return uv.x() >= 0.0 && uv.x() < served.left.width && uv.y() >= 0.0 &&
         uv.y() < served.left.height;
}

LiveScore score_live_run(const fs::path& recording, const fs::path& served_log,
                         const fs::path& poses_jsonl, const model::StereoCalibration& served,
                         const LiveScoreOptions& options) {
  const std::vector<drivers::FrameRow> rows = drivers::read_frames_csv(recording / "frames.csv");
  const fs::path truth_file = recording / "truth.csv";
  if (!fs::exists(truth_file)) {
    throw std::runtime_error(truth_file.string() +
                             " does not exist: a live run is scored against a synthetic "
                             "recording's ground truth (hmc-synth writes it)");
  }
  const std::vector<drivers::TruthRow> truth = drivers::read_truth_csv(truth_file);
  // The truth of recording frame `index`, or null when that frame has none.
  auto truth_of = [&](std::size_t index) -> const drivers::TruthRow* {
    if (index >= rows.size()) return nullptr;
    const std::ptrdiff_t row = drivers::find_truth(truth, rows[index].seq);
    return row >= 0 ? &truth[static_cast<std::size_t>(row)] : nullptr;
  };

  std::vector<ServedFill> left;
  for (const ServedFill& f : read_served_log(served_log)) {
    if (f.index >= rows.size()) {
      throw std::runtime_error(fmt::format(
          "{}: fill {} of camera {} served recording frame {}, but {} has {} frames: the log "
          "is of another recording",
          served_log.string(), f.frame, f.camera, f.index, (recording / "frames.csv").string(),
          rows.size()));
    }
    if (f.camera == 0) left.push_back(f);
  }
  std::sort(left.begin(), left.end(),
            [](const ServedFill& a, const ServedFill& b) { return a.t_mono_ns < b.t_mono_ns; });
  // A fill's moment is its device stamp (the tick the fake camera stamps, on the real-time
  // clock the rig's cameras share), not the logged moment it was filled: a loaded machine
  // fills up to a period late, and poses (device time mapped to the host clock) then matched
  // the neighbouring fill or none. The clocks' offset is taken from the fill least late.
  // Logs whose device stamps do not increase (hand-made ones) keep the fill times.
  const bool stamped =
      std::adjacent_find(left.begin(), left.end(), [](const ServedFill& a, const ServedFill& b) {
        return b.t_device_ns <= a.t_device_ns;
      }) == left.end();
  if (stamped && !left.empty()) {
    const auto unrelated = [&] {
      return std::runtime_error(fmt::format(
          "{}: the left fills' t_device_ns and t_mono_ns are 2^63 ns or more apart, so no "
          "clock offset relates them (hmc-fake-rig logs both from the host's clocks)",
          served_log.string()));
    };
    int64_t device_ahead_ns = std::numeric_limits<int64_t>::min();
    for (const ServedFill& f : left) {
      int64_t ahead = 0;
      if (__builtin_sub_overflow(f.t_device_ns, f.t_mono_ns, &ahead)) throw unrelated();
      device_ahead_ns = std::max(device_ahead_ns, ahead);
    }
    for (ServedFill& f : left) {
      if (__builtin_sub_overflow(f.t_device_ns, device_ahead_ns, &f.t_mono_ns)) throw unrelated();
    }
  }

  const uint64_t tolerance_ns =
      static_cast<uint64_t>(std::max<int64_t>(0, options.match_tolerance_ns));
  LiveScore score;
  JointRmsAccumulator rms;
  int64_t first_t = 0, last_t = 0;
  for (const PoseLine& pose : read_poses(poses_jsonl)) {
    ++score.poses;
    const int64_t t = pose.t_device_ns;
    if (score.poses == 1) first_t = t;
    first_t = std::min(first_t, t);
    last_t = std::max(last_t, t);
    // The left fill nearest the pose's frame time.
    auto it = std::lower_bound(left.begin(), left.end(), t,
                               [](const ServedFill& f, int64_t v) { return f.t_mono_ns < v; });
    const ServedFill* best = nullptr;
    for (auto c : {it, it == left.begin() ? it : std::prev(it)}) {
      if (c == left.end()) continue;
      if (best == nullptr || abs_diff(c->t_mono_ns, t) < abs_diff(best->t_mono_ns, t)) {
        best = &*c;
      }
    }
    if (best == nullptr || abs_diff(best->t_mono_ns, t) > tolerance_ns) continue;
    ++score.matched;
    score.frames.push_back(best->index);
    const bool tracking = pose.status == pf::TrackStatus::kTracking;
    if (tracking) ++score.tracking;
    if (options.tracking_only && !tracking) continue;
    const drivers::TruthRow* true_pose = truth_of(best->index);
    if (true_pose == nullptr) continue;
    rms.add(pose.joints, true_pose->joints_W);
  }
  score.rms = rms.report();

  const std::size_t head = static_cast<std::size_t>(
      std::find(model::kJointNames.begin(), model::kJointNames.end(), "head") -
      model::kJointNames.begin());
  for (const ServedFill& f : left) {
    if (score.poses == 0 ||
        (f.t_mono_ns < first_t && abs_diff(f.t_mono_ns, first_t) > tolerance_ns) ||
        (f.t_mono_ns > last_t && abs_diff(f.t_mono_ns, last_t) > tolerance_ns)) {
      continue;
    }
    const drivers::TruthRow* true_pose = truth_of(f.index);
    if (true_pose == nullptr || head >= model::kJointCount) continue;
    ++score.fills;
    if (in_left_view(served, true_pose->joints_W[head], f.pan_rad, f.tilt_rad)) {
      ++score.head_in_view;
    }
  }
  return score;
}

}  // namespace hmc::pipeline
