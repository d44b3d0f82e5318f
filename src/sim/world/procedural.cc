#include "sim/world/procedural.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <stdexcept>

namespace hmc::sim {
namespace {

// Joint indices of the hmc_* skeleton, in the depth-first order of kJoints.
enum J : int {
  kPelvis,
  kSpine,
  kChest,
  kNeck,
  kHead,
  kClavicleL,
  kUpperArmL,
  kForearmL,
  kHandL,
  kClavicleR,
  kUpperArmR,
  kForearmR,
  kHandR,
  kThighL,
  kShinL,
  kFootL,
  kThighR,
  kShinR,
  kFootR,
  kJointTotal
};

struct JointSpec {
  const char* name;
  int parent;
  double x, y, z;  // OFFSET, cm
  bool end_site;
  double ex, ey, ez;  // End Site offset, cm
};

// A 1.75 m person standing with the arms hanging: shoulders at 1.43 m, ankles at 5 cm.
constexpr JointSpec kJoints[kJointTotal] = {
    {"hmc_pelvis", -1, 0, 95, 0, false, 0, 0, 0},
    {"hmc_spine", kPelvis, 0, 10, 0, false, 0, 0, 0},
    {"hmc_chest", kSpine, 0, 20, 0, false, 0, 0, 0},
    {"hmc_neck", kChest, 0, 22, 0, false, 0, 0, 0},
    {"hmc_head", kNeck, 0, 10, 0, true, 0, 20, 0},
    {"hmc_clavicle_l", kChest, 2, 18, 0, false, 0, 0, 0},
    {"hmc_upperarm_l", kClavicleL, 16, 0, 0, false, 0, 0, 0},
    {"hmc_forearm_l", kUpperArmL, 0, -29, 0, false, 0, 0, 0},
    {"hmc_hand_l", kForearmL, 0, -26, 0, true, 0, -18, 0},
    {"hmc_clavicle_r", kChest, -2, 18, 0, false, 0, 0, 0},
    {"hmc_upperarm_r", kClavicleR, -16, 0, 0, false, 0, 0, 0},
    {"hmc_forearm_r", kUpperArmR, 0, -29, 0, false, 0, 0, 0},
    {"hmc_hand_r", kForearmR, 0, -26, 0, true, 0, -18, 0},
    {"hmc_thigh_l", kPelvis, 9, -5, 0, false, 0, 0, 0},
    {"hmc_shin_l", kThighL, 0, -43, 0, false, 0, 0, 0},
    {"hmc_foot_l", kShinL, 0, -42, 0, true, 0, -1, 13},
    {"hmc_thigh_r", kPelvis, -9, -5, 0, false, 0, 0, 0},
    {"hmc_shin_r", kThighR, 0, -43, 0, false, 0, 0, 0},
    {"hmc_foot_r", kShinR, 0, -42, 0, true, 0, -1, 13},
};

// One frame of a procedural pose: root displacement (cm) and per-joint Z, X, Y angles (deg),
// applied in that order (Rz * Rx * Ry). On the hanging arm, -X raises it forwards, +Z raises
// the left arm sideways (-Z the right one); on the elbow -X flexes the forearm forwards.
struct Pose {
  double root_x = 0, root_y = 0, root_z = 0;
  double zxy[kJointTotal][3] = {};
  void rot(int j, double z, double x, double y) {
    zxy[j][0] = z;
    zxy[j][1] = x;
    zxy[j][2] = y;
  }
};

constexpr double kTwoPi = 2.0 * M_PI;

double smoothstep(double t) {
  t = std::clamp(t, 0.0, 1.0);
  return t * t * (3.0 - 2.0 * t);
}

// Arms hanging slightly away from the body, elbows a little bent.
void rest(Pose& p) {
  p.rot(kUpperArmL, 8, 0, 0);
  p.rot(kUpperArmR, -8, 0, 0);
  p.rot(kForearmL, 0, -10, 0);
  p.rot(kForearmR, 0, -10, 0);
}

void wave(double t, Pose& p) {
  rest(p);
  const double in = smoothstep(t / 1.0);  // raise the arm during the first second
  const double w = std::sin(kTwoPi * 1.2 * t);
  // Right upper arm out sideways and a little up, forearm upright, waving side to side.
  p.rot(kUpperArmR, -8 - in * (80 + 5 * std::sin(kTwoPi * 0.2 * t)), -10 * in, 0);
  p.rot(kForearmR, -in * (85 + 30 * w), -10, 0);
  p.rot(kHandR, -in * 10 * w, 0, 0);
  p.rot(kSpine, 3 * std::sin(kTwoPi * 0.25 * t), 0, 0);
  p.rot(kNeck, 0, 0, 10 * std::sin(kTwoPi * 0.15 * t));
}

void reach(double t, Pose& p) {
  rest(p);
  const double phase = std::fmod(t, 4.0);
  const double right = phase < 2.0 ? std::pow(std::sin(M_PI * phase / 2.0), 2) : 0.0;
  const double left = phase >= 2.0 ? std::pow(std::sin(M_PI * (phase - 2.0) / 2.0), 2) : 0.0;
  // Hands held in front at rest (forearm forward); a reach straightens the arm forwards.
  p.rot(kUpperArmL, 8, -(15 + 70 * left), 0);
  p.rot(kForearmL, 0, -(80 - 70 * left), 0);
  p.rot(kUpperArmR, -8, -(15 + 70 * right), 0);
  p.rot(kForearmR, 0, -(80 - 70 * right), 0);
  p.rot(kSpine, 4 * (left - right), 8 * std::max(left, right), 0);
  p.rot(kChest, 0, 0, 10 * (right - left));
}

void exercise(double t, Pose& p) {
  rest(p);
  // 3 s cycles alternating lateral raises and forward raises; each starts and ends at rest.
  const double amount = 0.5 - 0.5 * std::cos(kTwoPi * t / 3.0);
  const bool lateral = static_cast<int>(std::floor(t / 3.0)) % 2 == 0;
  if (lateral) {
    p.rot(kUpperArmL, 8 + 150 * amount, 0, 0);
    p.rot(kUpperArmR, -8 - 150 * amount, 0, 0);
  } else {
    p.rot(kUpperArmL, 8, -150 * amount, 0);
    p.rot(kUpperArmR, -8, -150 * amount, 0);
  }
  p.rot(kClavicleL, 10 * amount, 0, 0);
  p.rot(kClavicleR, -10 * amount, 0, 0);
  // A shallow knee bend with each raise.
  p.root_y = -4 * amount;
  for (const auto& [thigh, shin] : {std::pair{kThighL, kShinL}, std::pair{kThighR, kShinR}}) {
    p.rot(thigh, 0, -15 * amount, 0);
    p.rot(shin, 0, 30 * amount, 0);
  }
  p.rot(kFootL, 0, -15 * amount, 0);
  p.rot(kFootR, 0, -15 * amount, 0);
}

void steps(double t, Pose& p) {
  rest(p);
  // Side to side by +-25 cm every 6 s, turning +-35 degrees every 9 s.
  p.root_x = 25 * std::sin(kTwoPi * t / 6.0);
  p.root_y = -1.5 * std::abs(std::sin(kTwoPi * t / 1.5));
  p.rot(kPelvis, 0, 0, 35 * std::sin(kTwoPi * t / 9.0));
  // Alternate leg lifts (1.5 s per step pair) and the arms swinging against them.
  const double step = std::sin(kTwoPi * t / 1.5);
  const double lift_l = std::max(0.0, step);
  const double lift_r = std::max(0.0, -step);
  p.rot(kThighL, 0, -20 * lift_l, 0);
  p.rot(kShinL, 0, 35 * lift_l, 0);
  p.rot(kThighR, 0, -20 * lift_r, 0);
  p.rot(kShinR, 0, 35 * lift_r, 0);
  p.rot(kUpperArmL, 8, 15 * step, 0);
  p.rot(kUpperArmR, -8, -15 * step, 0);
  p.rot(kForearmL, 0, -15, 0);
  p.rot(kForearmR, 0, -15, 0);
}

void crossing(double t, Pose& p) {
  rest(p);
  // Walks sideways across the room and back, +-1 m every 8 s (up to 0.8 m/s), stepping once a
  // second, facing the rig and gesturing with the right hand now and then.
  p.root_x = 100 * std::sin(kTwoPi * t / 8.0);
  p.root_y = -1.5 * std::abs(std::sin(kTwoPi * t / 1.0));
  const double step = std::sin(kTwoPi * t / 1.0);
  const double lift_l = std::max(0.0, step);
  const double lift_r = std::max(0.0, -step);
  p.rot(kThighL, 0, -15 * lift_l, 8 * lift_l);
  p.rot(kShinL, 0, 30 * lift_l, 0);
  p.rot(kThighR, 0, -15 * lift_r, -8 * lift_r);
  p.rot(kShinR, 0, 30 * lift_r, 0);
  const double gesture = std::max(0.0, std::sin(kTwoPi * t / 5.0));
  p.rot(kUpperArmL, 10, 10 * step, 0);
  p.rot(kUpperArmR, -10 - 50 * gesture, -10 * step - 30 * gesture, 0);
  p.rot(kForearmL, 0, -15, 0);
  p.rot(kForearmR, 0, -15 - 60 * gesture, 0);
}

using PoseFunction = void (*)(double, Pose&);

struct Named {
  const char* name;
  PoseFunction pose;
};
constexpr Named kMotions[] = {{"wave", wave},
                              {"reach", reach},
                              {"exercise", exercise},
                              {"steps", steps},
                              {"crossing", crossing}};

}  // namespace

std::vector<std::string> procedural_motion_names() {
  std::vector<std::string> names;
  for (const auto& m : kMotions) names.emplace_back(m.name);
  return names;
}

Bvh make_procedural_motion(const std::string& name, double duration_s, double fps) {
  PoseFunction pose = nullptr;
  std::string known;
  for (const auto& m : kMotions) {
    if (name == m.name) pose = m.pose;
    known += (known.empty() ? "" : ", ") + std::string(m.name);
  }
  if (pose == nullptr) {
    throw std::invalid_argument("unknown procedural motion '" + name + "'; use one of: " + known);
  }
  if (!(duration_s > 0) || !(fps > 0)) {
    throw std::invalid_argument("procedural motion '" + name +
                                "': duration and frame rate must be positive");
  }
  std::vector<BvhJoint> joints(kJointTotal);
  const auto root_channels =
      parse_channels("Xposition Yposition Zposition Zrotation Xrotation Yrotation");
  const auto joint_channels = parse_channels("Zrotation Xrotation Yrotation");
  for (int j = 0; j < kJointTotal; ++j) {
    const JointSpec& s = kJoints[j];
    joints[j].name = s.name;
    joints[j].parent = s.parent;
    joints[j].offset = Eigen::Vector3d(s.x, s.y, s.z);
    joints[j].channels = j == kPelvis ? root_channels : joint_channels;
    joints[j].has_end_site = s.end_site;
    joints[j].end_site = Eigen::Vector3d(s.ex, s.ey, s.ez);
  }
  const int n = static_cast<int>(std::floor(duration_s * fps + 1e-9)) + 1;
  std::vector<std::vector<double>> frames(n);
  for (int i = 0; i < n; ++i) {
    Pose p;
    pose(i / fps, p);
    std::vector<double>& f = frames[i];
    f.reserve(3 + 3 * kJointTotal);
    f.insert(f.end(), {p.root_x, p.root_y, p.root_z});
    for (int j = 0; j < kJointTotal; ++j)
      f.insert(f.end(), {p.zxy[j][0], p.zxy[j][1], p.zxy[j][2]});
  }
  return Bvh(std::move(joints), 1.0 / fps, std::move(frames), "procedural:" + name);
}

}  // namespace hmc::sim
