#include "pipeline/tracker/track_monitor.h"

namespace hmc::pipeline {

PersonVerdict TrackMonitor::judge(const cues::PersonMeasurement& person,
                                  const std::array<Eigen::Vector3d, model::kJointCount>& joints_W,
                                  const Eigen::Isometry3d& T_C_W, int* on_candidate) const {
  if (person.depth.empty()) return PersonVerdict::kUnknown;
  // The upper body: head, both shoulders and the chest between shoulders and pelvis. The
  // pelvis itself is often behind a table or out of the frame.
  const Eigen::Vector3d shoulders =
      0.5 * (joints_W[model::kShoulderL] + joints_W[model::kShoulderR]);
  const std::array<Eigen::Vector3d, 4> points_W = {
      joints_W[model::kHeadJoint], joints_W[model::kShoulderL], joints_W[model::kShoulderR],
      0.6 * shoulders + 0.4 * joints_W[model::kTorsoJoint]};
  std::array<Eigen::Vector3d, 4> points_C;
  int in_view = 0;
  for (std::size_t i = 0; i < points_W.size(); ++i) {
    points_C[i] = T_C_W * points_W[i];
    const Eigen::Vector3d& p = points_C[i];
    if (p.z() < 0.1) continue;
    const double u = person.fx * p.x() / p.z() + person.cx;
    const double v = person.fy * p.y() / p.z() + person.cy;
    in_view += u >= 0 && v >= 0 && u < person.depth.cols && v < person.depth.rows;
  }
  if (in_view < 2) return PersonVerdict::kUnknown;
  // Off a person is evidence only where the detector sees one: it misses people whose region
  // merges with the floor or a wall, or breaks up, and then it says nothing.
  bool any_person = false;
  for (int c = 0; c < static_cast<int>(person.candidates.size()); ++c) {
    if (person.candidates[static_cast<std::size_t>(c)].score < config_.min_person_score) continue;
    any_person = true;
    int on = 0;
    for (const Eigen::Vector3d& p : points_C) {
      on += cues::on_person(person, c, p, config_.depth_tolerance_m);
    }
    if (on >= config_.min_on_share * in_view) {
      if (on_candidate != nullptr) *on_candidate = c;
      return PersonVerdict::kOnPerson;
    }
  }
  return any_person ? PersonVerdict::kOffPerson : PersonVerdict::kUnknown;
}

bool TrackMonitor::update_person(PersonVerdict verdict) {
  if (!config_.enabled || lock_.status() != pf::TrackStatus::kTracking) {
    off_frames_ = 0;
    return false;
  }
  if (verdict == PersonVerdict::kOffPerson) {
    ++off_frames_;
  } else if (verdict == PersonVerdict::kOnPerson) {
    off_frames_ = 0;
  }
  if (off_frames_ < config_.off_person_frames) return false;
  off_frames_ = 0;
  lock_.declare_lost();
  return true;
}

Eigen::Vector3d face_of(const cues::PersonCandidate& candidate, const TrackMonitorConfig& config,
                        const Eigen::Isometry3d& T_W_C) {
  // C's y points down: the face is below the region's top.
  return T_W_C * (candidate.top_C + Eigen::Vector3d(0.0, config.face_below_top_m, 0.0));
}

}  // namespace hmc::pipeline
