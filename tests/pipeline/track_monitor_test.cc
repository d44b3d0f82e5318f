// The track monitor (issue 26, item 5): an estimate whose upper body lies on a person region of
// the depth map is on the person; one on the wall behind is not, and a tracking filter that
// stays there off_person_frames frames is declared lost; too few points in view say nothing.
#include "pipeline/tracker/track_monitor.h"

#include <gtest/gtest.h>

namespace hmc::pipeline {
namespace {

constexpr double kF = 277.0, kCx = 160.0, kCy = 120.0;

// A 320 x 240 depth map: a wall at 4.5 m, and a person-sized region (label 1) at 2.5 m
// covering x in [-0.3, 0.3] m and y in [-0.9, 0.6] m (C: y down) at that depth.
cues::PersonMeasurement scene() {
  cues::PersonMeasurement m;
  m.fx = m.fy = kF;
  m.cx = kCx;
  m.cy = kCy;
  m.labels = cv::Mat::zeros(240, 320, CV_8U);
  m.depth = cv::Mat(240, 320, CV_32F, cv::Scalar(4.5f));
  const auto px = [](double x, double z) { return static_cast<int>(kF * x / z + kCx); };
  const auto py = [](double y, double z) { return static_cast<int>(kF * y / z + kCy); };
  const cv::Rect box(cv::Point(px(-0.3, 2.5), py(-0.9, 2.5)),
                     cv::Point(px(0.3, 2.5), py(0.6, 2.5)));
  m.labels(box).setTo(1);
  m.depth(box).setTo(2.5f);
  cues::PersonCandidate c;
  c.label = 1;
  c.box = box;
  c.score = 0.8;
  c.top_C = Eigen::Vector3d(0.0, -0.9, 2.5);
  m.candidates.push_back(c);
  return m;
}

// The estimate's joints (W = C here) of an upright body whose pelvis is at `pelvis`.
std::array<Eigen::Vector3d, model::kJointCount> body_at(const Eigen::Vector3d& pelvis) {
  std::array<Eigen::Vector3d, model::kJointCount> j;
  j.fill(pelvis);
  j[model::kHeadJoint] = pelvis + Eigen::Vector3d(0, -0.7, 0);
  j[model::kShoulderL] = pelvis + Eigen::Vector3d(0.18, -0.5, 0);
  j[model::kShoulderR] = pelvis + Eigen::Vector3d(-0.18, -0.5, 0);
  j[model::kTorsoJoint] = pelvis;
  return j;
}

TEST(TrackMonitor, AnEstimateOnThePersonIsOnAndOneOnTheWallIsOff) {
  const TrackMonitor monitor(TrackMonitorConfig{});
  const cues::PersonMeasurement m = scene();
  const Eigen::Isometry3d I = Eigen::Isometry3d::Identity();
  EXPECT_EQ(monitor.judge(m, body_at({0.0, 0.3, 2.6}), I), PersonVerdict::kOnPerson);
  // The same place in the image, but on the wall's depth 2 m behind.
  EXPECT_EQ(monitor.judge(m, body_at({0.0, 0.54, 4.5}), I), PersonVerdict::kOffPerson);
  // Beside the person on the wall.
  EXPECT_EQ(monitor.judge(m, body_at({1.2, 0.3, 4.4}), I), PersonVerdict::kOffPerson);
  // Out of the image: nothing to judge.
  EXPECT_EQ(monitor.judge(m, body_at({8.0, 0.3, 2.5}), I), PersonVerdict::kUnknown);
  // No depth map: nothing to judge.
  EXPECT_EQ(monitor.judge(cues::PersonMeasurement{}, body_at({0.0, 0.3, 2.6}), I),
            PersonVerdict::kUnknown);
  // A region scoring under min_person_score is no person, and where the detector sees no person
  // the monitor has no evidence either way.
  cues::PersonMeasurement weak = scene();
  weak.candidates[0].score = 0.1;
  EXPECT_EQ(monitor.judge(weak, body_at({1.2, 0.3, 4.4}), I), PersonVerdict::kUnknown);
  cues::PersonMeasurement none = scene();
  none.candidates.clear();
  EXPECT_EQ(monitor.judge(none, body_at({1.2, 0.3, 4.4}), I), PersonVerdict::kUnknown);
}

TEST(TrackMonitor, SaysWhichPersonTheEstimateIsOn) {
  const TrackMonitor monitor(TrackMonitorConfig{});
  const Eigen::Isometry3d I = Eigen::Isometry3d::Identity();
  // A second, lower-scoring person (label 2) 1.1 m to the left of the first, at 3 m.
  cues::PersonMeasurement m = scene();
  const auto px = [](double x, double z) { return static_cast<int>(kF * x / z + kCx); };
  const auto py = [](double y, double z) { return static_cast<int>(kF * y / z + kCy); };
  const cv::Rect box(cv::Point(px(-1.4, 3.0), py(-0.9, 3.0)),
                     cv::Point(px(-0.8, 3.0), py(0.6, 3.0)));
  m.labels(box).setTo(2);
  m.depth(box).setTo(3.0f);
  cues::PersonCandidate other = m.candidates.front();
  other.label = 2;
  other.box = box;
  other.score = 0.6;
  m.candidates.push_back(other);
  int on = -1;
  EXPECT_EQ(monitor.judge(m, body_at({-1.1, 0.3, 3.1}), I, &on), PersonVerdict::kOnPerson);
  EXPECT_EQ(on, 1);
  EXPECT_EQ(monitor.judge(m, body_at({0.0, 0.3, 2.6}), I, &on), PersonVerdict::kOnPerson);
  EXPECT_EQ(on, 0);
  // Off every person, the index is left alone.
  on = -1;
  EXPECT_EQ(monitor.judge(m, body_at({1.2, 0.3, 4.4}), I, &on), PersonVerdict::kOffPerson);
  EXPECT_EQ(on, -1);
}

TEST(TrackMonitor, TheCameraPoseTakesTheJointsIntoTheCameraFrame) {
  const TrackMonitor monitor(TrackMonitorConfig{});
  // W is C shifted 1 m to the right: a body at x = 1 in W is at x = 0 in C.
  Eigen::Isometry3d T_C_W = Eigen::Isometry3d::Identity();
  T_C_W.translation() = Eigen::Vector3d(-1.0, 0, 0);
  EXPECT_EQ(monitor.judge(scene(), body_at({1.0, 0.3, 2.6}), T_C_W), PersonVerdict::kOnPerson);
}

// A filter estimate the lock test takes at once: likely (above lock_log_likelihood) and tight.
pf::Estimate locking_estimate() {
  pf::Estimate e;
  e.mean_log_likelihood = 0.0;
  e.position_spread = 0.05;
  return e;
}

TEST(TrackMonitor, LocksByTheLikelihoodAndLosesAnEstimateOffThePerson) {
  TrackMonitorConfig config;
  config.off_person_frames = 3;
  TrackMonitor monitor(config);
  EXPECT_EQ(monitor.status(), pf::TrackStatus::kSearching);
  // Not tracking: off-person frames do not count.
  EXPECT_FALSE(monitor.update_person(PersonVerdict::kOffPerson));
  EXPECT_EQ(monitor.off_frames(), 0);
  pf::Estimate vague = locking_estimate();
  vague.position_spread = 1.0;
  EXPECT_EQ(monitor.update_likelihood(vague), pf::TrackStatus::kSearching) << "too wide to lock";
  EXPECT_EQ(monitor.update_likelihood(locking_estimate()), pf::TrackStatus::kTracking);
  EXPECT_FALSE(monitor.update_person(PersonVerdict::kOffPerson));
  EXPECT_FALSE(monitor.update_person(PersonVerdict::kOffPerson));
  // An unknown frame neither counts nor clears the count.
  EXPECT_FALSE(monitor.update_person(PersonVerdict::kUnknown));
  EXPECT_TRUE(monitor.update_person(PersonVerdict::kOffPerson));
  EXPECT_EQ(monitor.status(), pf::TrackStatus::kLost);
  EXPECT_EQ(monitor.off_frames(), 0);
  // Locked again: a frame on the person clears the count, and so does a frame not tracking.
  EXPECT_EQ(monitor.update_likelihood(locking_estimate()), pf::TrackStatus::kTracking);
  EXPECT_FALSE(monitor.update_person(PersonVerdict::kOffPerson));
  EXPECT_FALSE(monitor.update_person(PersonVerdict::kOnPerson));
  EXPECT_FALSE(monitor.update_person(PersonVerdict::kOffPerson));
  EXPECT_EQ(monitor.off_frames(), 1);
  EXPECT_EQ(monitor.status(), pf::TrackStatus::kTracking);
  // The likelihood alone loses it: lost_frames frames far too wide.
  for (int i = 0; i < config.likelihood.lost_frames; ++i) monitor.update_likelihood(vague);
  EXPECT_EQ(monitor.status(), pf::TrackStatus::kLost);
  EXPECT_FALSE(monitor.update_person(PersonVerdict::kOffPerson));
  EXPECT_EQ(monitor.off_frames(), 0);
  // Switched off, the person verdicts never declare a loss.
  config.enabled = false;
  TrackMonitor off(config);
  off.update_likelihood(locking_estimate());
  for (int i = 0; i < 10; ++i) EXPECT_FALSE(off.update_person(PersonVerdict::kOffPerson));
  EXPECT_EQ(off.status(), pf::TrackStatus::kTracking);
}

TEST(TrackMonitor, RejectsAnInvalidLockTest) {
  TrackMonitorConfig config;
  config.likelihood.lost_spread_m = 0.1;  // below lock_spread_m
  EXPECT_THROW(TrackMonitor{config}, config::ConfigError);
}

TEST(TrackMonitor, TheFaceOfARegionIsBelowItsTop) {
  const cues::PersonMeasurement m = scene();
  const Eigen::Vector3d face =
      face_of(m.candidates[0], TrackMonitorConfig{}, Eigen::Isometry3d::Identity());
  EXPECT_NEAR(face.y(), -0.9 + TrackMonitorConfig{}.face_below_top_m, 1e-12);
  EXPECT_NEAR(face.z(), 2.5, 1e-12);
}

}  // namespace
}  // namespace hmc::pipeline
