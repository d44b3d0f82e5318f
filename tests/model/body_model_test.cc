#include "model/body_model.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>

namespace hmc::model {
namespace {

constexpr double kTol = 1e-9;

void expect_near(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double tol = kTol) {
  EXPECT_LT((a - b).norm(), tol) << "got " << a.transpose() << " want " << b.transpose();
}

class BodyModelTest : public ::testing::Test {
 protected:
  BodyModel model_;
  const BodyShape& s_ = model_.config().shape;
  /// A state drawn uniformly within the joint limits.
  State random_state(std::mt19937& rng) const {
    std::uniform_real_distribution<double> u(0.0, 1.0);
    State x;
    for (int i = 0; i < kStateDim; ++i) {
      x[i] = model_.limits().min[i] + u(rng) * (model_.limits().max[i] - model_.limits().min[i]);
    }
    return x;
  }
  State at(double z) const {
    State x = State::Zero();
    x[kTorsoZ] = z;
    return x;
  }
};

TEST_F(BodyModelTest, ZeroPoseHangsArmsUnderShoulders) {
  const Pose p = model_.pose(at(2.0));
  const double sh_y = -s_.pelvis_to_shoulder;
  expect_near(p.joints[kTorsoJoint], {0, 0, 2});
  expect_near(p.joints[kShoulderL], {s_.shoulder_half_width, sh_y, 2});
  expect_near(p.joints[kShoulderR], {-s_.shoulder_half_width, sh_y, 2});
  expect_near(p.joints[kElbowLJoint], {s_.shoulder_half_width, sh_y + s_.upper_arm_length, 2});
  expect_near(p.joints[kWristR],
              {-s_.shoulder_half_width, sh_y + s_.upper_arm_length + s_.forearm_length, 2});
  expect_near(p.joints[kHeadJoint], {0, -s_.pelvis_to_neck - s_.neck_to_head_centre, 2});
  // The palm centres hang under the wrists, palm_centre_fraction of the hand down.
  const double palm = s_.palm_centre_fraction * s_.hand_length;
  EXPECT_GT(palm, 0.02);
  expect_near(p.hand_centre_l, p.joints[kWristL] + Eigen::Vector3d(0, palm, 0));
  expect_near(p.hand_centre_r, p.joints[kWristR] + Eigen::Vector3d(0, palm, 0));
  BodyModelConfig open_hand;
  open_hand.shape.palm_centre_fraction = 0.5;
  expect_near(BodyModel(open_hand).pose(at(2.0)).hand_centre_l,
              p.joints[kWristL] + Eigen::Vector3d(0, 0.5 * s_.hand_length, 0));
}

TEST_F(BodyModelTest, FaceSkinSitsBelowAndInFrontOfTheHeadCentreAndTurnsWithTheHead) {
  BodyModelConfig config;
  config.shape.face_skin_down = 0.05;
  config.shape.face_skin_forward = 0.06;
  const BodyModel model(config);
  State x = at(2.0);
  Pose p = model.pose(x);
  // Facing the camera (-z in W, y down): lower and nearer the camera than the head centre.
  expect_near(p.face_skin - p.joints[kHeadJoint], {0.0, 0.05, -0.06});
  // Bent over by 90 degrees the face looks at the floor: its skin is under the head centre by
  // the forward offset and back towards the pelvis (+z) by the downward one.
  x[kTorsoPitch] = M_PI / 2;
  p = model.pose(x);
  expect_near(p.face_skin - p.joints[kHeadJoint], {0.0, 0.06, 0.05});
  // Turned to face +x (FacingYawTurnsTheChestToTheCamera), the skin moves to that side.
  x = at(2.0);
  x[kTorsoYaw] = -M_PI / 2;
  p = model.pose(x);
  expect_near(p.face_skin - p.joints[kHeadJoint], {0.06, 0.05, 0.0});
}

TEST_F(BodyModelTest, FlexionRaisesForwardAbductionSideways) {
  State x = at(2.0);
  x[kShoulderLFlex] = M_PI / 2;  // left arm straight forward: towards -z
  x[kShoulderRAbd] = M_PI / 2;   // right arm straight out: towards -x
  const Pose p = model_.pose(x);
  const double sh_y = -s_.pelvis_to_shoulder;
  expect_near(p.joints[kElbowLJoint], {s_.shoulder_half_width, sh_y, 2 - s_.upper_arm_length});
  expect_near(p.joints[kElbowRJoint], {-s_.shoulder_half_width - s_.upper_arm_length, sh_y, 2});
  State y = at(2.0);
  y[kShoulderLAbd] = M_PI / 2;
  expect_near(model_.pose(y).joints[kElbowLJoint],
              {s_.shoulder_half_width + s_.upper_arm_length, sh_y, 2});
}

TEST_F(BodyModelTest, ElbowFlexesForwardAndInternalRotationTurnsInwards) {
  State x = at(2.0);
  x[kElbowL] = M_PI / 2;
  x[kElbowR] = M_PI / 2;
  Pose p = model_.pose(x);
  expect_near(p.joints[kWristL] - p.joints[kElbowLJoint], {0, 0, -s_.forearm_length});
  x[kShoulderLRot] = M_PI / 2;
  x[kShoulderRRot] = M_PI / 2;
  p = model_.pose(x);
  // Internal rotation swings both forearms towards the midline (x = 0).
  expect_near(p.joints[kWristL] - p.joints[kElbowLJoint], {-s_.forearm_length, 0, 0});
  expect_near(p.joints[kWristR] - p.joints[kElbowRJoint], {s_.forearm_length, 0, 0});
}

TEST_F(BodyModelTest, TorsoYawTurnsTheBodyAboutVertical) {
  State x = at(2.0);
  x[kTorsoYaw] = M_PI / 2;
  const Pose p = model_.pose(x);
  // Ry(90deg) maps the person's left (+x) to -z.
  expect_near(p.joints[kShoulderL], {0, -s_.pelvis_to_shoulder, 2 - s_.shoulder_half_width});
  State lean = at(2.0);
  lean[kTorsoPitch] = 0.3;  // leaning forward brings the head towards the camera (-z)
  EXPECT_LT(model_.pose(lean).joints[kHeadJoint].z(), 2.0 - 0.1);
}

TEST_F(BodyModelTest, LeanKeepingHeadPivotsTheTorsoAboutTheHead) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int trial = 0; trial < 100; ++trial) {
    State x;
    for (int i = 0; i < kStateDim; ++i) {
      x[i] = model_.limits().min[i] + u(rng) * (model_.limits().max[i] - model_.limits().min[i]);
    }
    const double lean = -0.6 + 1.2 * u(rng);
    const State y = model_.lean_keeping_head(x, lean);
    const Pose before = model_.pose(x), after = model_.pose(y);
    expect_near(after.joints[kHeadJoint], before.joints[kHeadJoint], 1e-9);
    EXPECT_NEAR(y[kTorsoPitch], x[kTorsoPitch] + lean, 1e-12);
    for (int i = kTorsoYaw; i < kStateDim; ++i) {
      if (i != kTorsoPitch) {
        EXPECT_EQ(y[i], x[i]) << "component " << i;
      }
    }
    // The pelvis swings on a circle of the pelvis-to-head distance around the head.
    EXPECT_NEAR((after.joints[kTorsoJoint] - after.joints[kHeadJoint]).norm(),
                (before.joints[kTorsoJoint] - before.joints[kHeadJoint]).norm(), 1e-9);
  }
  // Bending forward about the head raises the pelvis behind it, away from the camera.
  const State upright = at(2.0);
  const State bent = model_.lean_keeping_head(upright, 1.2);
  EXPECT_GT(bent[kTorsoZ], upright[kTorsoZ] + 0.4);
  EXPECT_LT(bent[kTorsoY], upright[kTorsoY] - 0.2);
}

TEST_F(BodyModelTest, TurnKeepingHeadTurnsTheTorsoAboutTheHead) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const JointLimits& limits = model_.limits();
  for (int trial = 0; trial < 100; ++trial) {
    State x;
    for (int i = 0; i < kStateDim; ++i)
      x[i] = limits.min[i] + u(rng) * (limits.max[i] - limits.min[i]);
    const double yaw =
        limits.min[kTorsoYaw] + u(rng) * (limits.max[kTorsoYaw] - limits.min[kTorsoYaw]);
    const State y = model_.turn_keeping_head(x, yaw);
    const Pose before = model_.pose(x), after = model_.pose(y);
    expect_near(after.joints[kHeadJoint], before.joints[kHeadJoint], 1e-9);
    EXPECT_EQ(y[kTorsoYaw], yaw);
    for (int i = kTorsoPitch; i < kStateDim; ++i) EXPECT_EQ(y[i], x[i]) << "component " << i;
    // A turn about the vertical keeps the pelvis' height under the head and its distance.
    EXPECT_NEAR(after.joints[kTorsoJoint].y() - after.joints[kHeadJoint].y(),
                before.joints[kTorsoJoint].y() - before.joints[kHeadJoint].y(), 1e-9);
    EXPECT_NEAR((after.joints[kTorsoJoint] - after.joints[kHeadJoint]).norm(),
                (before.joints[kTorsoJoint] - before.joints[kHeadJoint]).norm(), 1e-9);
  }
}

TEST_F(BodyModelTest, FacingYawTurnsTheChestToTheCamera) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> side(-1.5, 1.5), depth(1.0, 4.0);
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Vector3d camera_W(side(rng), -0.3 * side(rng), 0.2 * side(rng));
    State x = at(depth(rng));
    x[kTorsoX] = side(rng);
    const Eigen::Vector3d head_W = model_.pose(x).joints[kHeadJoint];
    x = model_.turn_keeping_head(x, BodyModel::facing_yaw(head_W, camera_W));
    const Pose p = model_.pose(x);
    // The shoulders are equally far from the camera and the chest (B's -z) points at it.
    EXPECT_NEAR((p.joints[kShoulderL] - camera_W).norm(), (p.joints[kShoulderR] - camera_W).norm(),
                1e-3);
    // R_W_B = Ry(yaw) at zero pitch and roll (state.h); the chest faces B's -z.
    const Eigen::Vector3d forward_W =
        Eigen::AngleAxisd(x[kTorsoYaw], Eigen::Vector3d::UnitY()) * Eigen::Vector3d(0, 0, -1);
    Eigen::Vector3d to_camera = camera_W - head_W;
    to_camera.y() = 0.0;
    EXPECT_GT(forward_W.dot(to_camera.normalized()), 1.0 - 1e-9);
  }
  // Straight ahead of the camera, facing it is yaw 0.
  EXPECT_NEAR(BodyModel::facing_yaw(Eigen::Vector3d(0.0, -0.3, 2.5), Eigen::Vector3d::Zero()), 0.0,
              1e-12);
}

TEST_F(BodyModelTest, SegmentLengthsHoldForRandomPoses) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 200; ++trial) {
    const State x = random_state(rng);
    const Pose p = model_.pose(x);
    EXPECT_NEAR((p.joints[kElbowLJoint] - p.joints[kShoulderL]).norm(), s_.upper_arm_length, 1e-9);
    EXPECT_NEAR((p.joints[kWristR] - p.joints[kElbowRJoint]).norm(), s_.forearm_length, 1e-9);
    EXPECT_NEAR((p.joints[kShoulderL] - p.joints[kShoulderR]).norm(), 2 * s_.shoulder_half_width,
                1e-9);
    EXPECT_NEAR(p.T_W_S[kHandL].linear().determinant(), 1.0, 1e-9);
  }
}

// The one-arm chain the arm solver uses gives exactly pose()'s palm centres and torso frame.
TEST_F(BodyModelTest, HandCentreOfOneArmIsPosesToTheBit) {
  std::mt19937 rng(3);
  for (int trial = 0; trial < 200; ++trial) {
    const State x = random_state(rng);
    const Pose p = model_.pose(x);
    const Eigen::Isometry3d T_W_B = model_.torso_frame(x);
    ASSERT_EQ(T_W_B.matrix(), p.T_W_S[kTorsoSeg].matrix());
    ASSERT_EQ(model_.hand_centre(T_W_B, x, Arm::kLeft), p.hand_centre_l);
    ASSERT_EQ(model_.hand_centre(T_W_B, x, Arm::kRight), p.hand_centre_r);
  }
}

// A point fixed in segment `seg`'s frame, in W, for the state x.
Eigen::Vector3d point_on(const BodyModel& model, const State& x, Segment seg,
                         const Eigen::Vector3d& p_S) {
  return model.pose(x).T_W_S[seg] * p_S;
}

// Central differences of pose(): the closed-form Jacobian must match them to the truncation
// error (about h^2 times the third derivative, here well under a micrometre per radian).
TEST_F(BodyModelTest, PointJacobianMatchesFiniteDifferencesOnEverySegment) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> offset(-0.2, 0.2);
  constexpr double h = 1e-6;
  double largest = 0.0;
  for (int trial = 0; trial < 100; ++trial) {
    const State x = random_state(rng);
    const Pose pose = model_.pose(x);
    for (int seg = 0; seg < kSegmentCount; ++seg) {
      const Eigen::Vector3d p_S(offset(rng), offset(rng), offset(rng));
      const auto segment = static_cast<Segment>(seg);
      PointJacobian J;
      model_.point_jacobian(x, pose, segment, pose.T_W_S[seg] * p_S, J);
      for (int k = 0; k < kStateDim; ++k) {
        State plus = x;
        State minus = x;
        plus[k] += h;
        minus[k] -= h;
        const Eigen::Vector3d numeric =
            (point_on(model_, plus, segment, p_S) - point_on(model_, minus, segment, p_S)) /
            (2 * h);
        largest = std::max(largest, numeric.norm());
        ASSERT_LT((J.col(k) - numeric).norm(), 1e-7)
            << "segment " << kSegmentNames[seg] << ", column " << kStateNames[k];
      }
    }
  }
  // Not a match of zeros: a turn of the torso moves a hand by more than its distance, 0.5 m.
  EXPECT_GT(largest, 0.5);
}

TEST_F(BodyModelTest, PointJacobianOfTheHeadAndTorsoIgnoresTheArms) {
  std::mt19937 rng(5);
  const State x = random_state(rng);
  const Pose pose = model_.pose(x);
  PointJacobian J;
  model_.point_jacobian(x, pose, kHeadSeg, pose.joints[kHeadJoint], J);
  EXPECT_TRUE(J.rightCols<kStateDim - kArmsPartitionBegin>().isZero());
  EXPECT_TRUE(J.leftCols<3>().isIdentity());
  // The head centre is not on the pelvis, so the torso's turns move it.
  EXPECT_GT(J.col(kTorsoYaw).norm() + J.col(kTorsoPitch).norm(), 0.3);
}

TEST(JointLimits, ClampContainsValidate) {
  JointLimits limits;
  State x = State::Zero();
  x[kTorsoZ] = 2.0;
  EXPECT_TRUE(limits.contains(x));
  x[kElbowL] = -0.5;
  x[kShoulderRFlex] = 10.0;
  EXPECT_FALSE(limits.contains(x));
  limits.clamp(x);
  EXPECT_TRUE(limits.contains(x));
  EXPECT_DOUBLE_EQ(x[kElbowL], limits.min[kElbowL]);
  EXPECT_DOUBLE_EQ(x[kShoulderRFlex], limits.max[kShoulderRFlex]);
  limits.min[3] = 2.0;
  EXPECT_THROW(limits.validate(), config::ConfigError);
}

TEST(BodyModelConfig, AverageBodyFileLoadsAndRoundTrips) {
  const std::filesystem::path file =
      std::filesystem::path(HMC_SOURCE_DIR) / "config/body/average.yaml";
  const BodyModelConfig c = config::load<BodyModelConfig>(file);
  EXPECT_GT(c.shape.upper_arm_length, 0.2);
  EXPECT_LT(c.shape.upper_arm_length, 0.4);
  const BodyModelConfig back = config::load_string<BodyModelConfig>(config::dump(c));
  EXPECT_DOUBLE_EQ(back.shape.forearm_length, c.shape.forearm_length);
  EXPECT_EQ(back.limits.max, c.limits.max);
}

TEST(BodyModelConfig, BadKeysAndValuesNameTheField) {
  try {
    config::load_string<BodyModelConfig>("shape: {upper_arm_lenght: 0.3}", "body.yaml");
    FAIL();
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("shape.upper_arm_lenght"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("upper_arm_length"), std::string::npos) << e.what();
  }
  EXPECT_THROW(config::load_string<BodyModelConfig>("shape: {forearm_length: -1}"),
               config::ConfigError);
  EXPECT_THROW(config::load_string<BodyModelConfig>("limits: {min: [0, 1]}"), config::ConfigError);
  EXPECT_THROW(
      config::load_string<BodyModelConfig>("shape: {pelvis_to_shoulder: 0.6, pelvis_to_neck: 0.5}"),
      config::ConfigError);
}

}  // namespace
}  // namespace hmc::model
