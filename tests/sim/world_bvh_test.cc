// BVH reader and forward kinematics on small hand-written files whose answers are worked out
// by hand in the comments.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

#include "sim/world/bvh.h"

namespace hmc::sim {
namespace {

namespace fs = std::filesystem;

fs::path fixture(const std::string& name) {
  return fs::path(HMC_SOURCE_DIR) / "tests/sim/data" / name;
}

std::string read_text(const fs::path& file) {
  std::ifstream in(file);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string error_of_text(const std::string& text) {
  try {
    parse_bvh(text, "bad.bvh");
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

void replace_first(std::string& text, const std::string& from, const std::string& to) {
  const std::size_t at = text.find(from);
  ASSERT_NE(at, std::string::npos) << from;
  text.replace(at, from.size(), to);
}

void expect_near(const Eigen::Vector3d& got, const Eigen::Vector3d& want, double tol = 1e-9) {
  EXPECT_LT((got - want).norm(), tol) << "got " << got.transpose() << " want " << want.transpose();
}

TEST(Bvh, ParsesHierarchyChannelsFramesAndFrameTime) {
  const Bvh b = load_bvh(fixture("order.bvh"));
  ASSERT_EQ(b.joint_count(), 2);
  EXPECT_EQ(b.joints()[0].name, "base");
  EXPECT_EQ(b.joints()[1].name, "arm");
  EXPECT_EQ(b.joints()[1].parent, 0);
  EXPECT_EQ(b.channel_count(), 9);
  EXPECT_EQ(b.joints()[1].channel_begin, 6);
  EXPECT_EQ(b.joints()[0].channels, parse_channels("Zrotation Xrotation Yrotation Xposition "
                                                   "Yposition Zposition"));
  EXPECT_TRUE(b.joints()[1].has_end_site);
  expect_near(b.joints()[1].end_site, {0, 1, 0});
  EXPECT_EQ(b.frame_count(), 3);
  EXPECT_DOUBLE_EQ(b.frame_time_s(), 0.0083333);
  EXPECT_EQ(b.find("arm"), 1);
  EXPECT_EQ(b.find("leg"), -1);
}

TEST(Bvh, RotationsApplyInTheListedChannelOrder) {
  const Bvh b = load_bvh(fixture("order.bvh"));
  std::vector<Eigen::Isometry3d> T;
  // Frame 0: base R = Rz(90) Rx(90), at (5, 0, 0). Rx(90) takes the arm offset (0, 1, 0) to
  // (0, 0, 1), which Rz(90) leaves alone: arm at (5, 0, 1); the end site one further along
  // (0, 0, 1). (Rx Rz would give (-1, 0, 0) instead.)
  b.forward_kinematics(0, 1.0, T);
  ASSERT_EQ(T.size(), 2u);
  expect_near(T[0].translation(), {5, 0, 0});
  expect_near(T[1].translation(), {5, 0, 1});
  expect_near(T[1] * Eigen::Vector3d(0, 1, 0), {5, 0, 2});
  // Frame 1: the arm's channels are Y X Z = 90 90 0, R = Ry(90) Rx(90): (0, 1, 0) -> (0, 0, 1)
  // -> (1, 0, 0). The end site is at (0, 1, 0) + (1, 0, 0).
  b.forward_kinematics(1, 1.0, T);
  expect_near(T[1].translation(), {0, 1, 0});
  expect_near(T[1] * Eigen::Vector3d(0, 1, 0), {1, 1, 0});
}

TEST(Bvh, RotationsMatchEigenAngleAxisProductsForEveryOrder) {
  std::mt19937 gen(11);
  std::uniform_real_distribution<double> deg(-180.0, 180.0);
  const char* kOrders[] = {"Xrotation Yrotation Zrotation", "Xrotation Zrotation Yrotation",
                           "Yrotation Xrotation Zrotation", "Yrotation Zrotation Xrotation",
                           "Zrotation Xrotation Yrotation", "Zrotation Yrotation Xrotation"};
  for (const char* order : kOrders) {
    SCOPED_TRACE(order);
    BvhJoint j;
    j.name = "only";
    j.channels = parse_channels(order);
    std::vector<std::vector<double>> frames(5, std::vector<double>(3));
    for (auto& f : frames) {
      for (double& v : f) v = deg(gen);
    }
    const Bvh b({j}, 0.1, frames, "memory");
    std::vector<Eigen::Isometry3d> T;
    for (int i = 0; i < b.frame_count(); ++i) {
      Eigen::Matrix3d want = Eigen::Matrix3d::Identity();
      for (int k = 0; k < 3; ++k) {
        const int axis = static_cast<int>(j.channels[k]) - 3;  // Xrot, Yrot, Zrot follow Xpos..
        want = want *
               Eigen::AngleAxisd(frames[i][k] * M_PI / 180.0, Eigen::Vector3d::Unit(axis)).matrix();
      }
      b.forward_kinematics(i, 1.0, T);
      EXPECT_TRUE(T[0].linear().isApprox(want, 1e-12)) << i;
    }
  }
}

TEST(Bvh, RootTranslationAddsToTheOffsetAndUnitScaleApplies) {
  const Bvh b = load_bvh(fixture("chain.bvh"));
  EXPECT_FALSE(b.positions_absolute(0));
  std::vector<Eigen::Isometry3d> T;
  b.forward_kinematics(0, 0.01, T);  // centimetres to metres
  expect_near(T[0].translation(), {0, 1.00, 0});
  expect_near(T[1].translation(), {0, 1.10, 0});
  expect_near(T[2].translation(), {0.10, 1.00, 0});
  // Frame 1: hips at (0, 100, 0) + (1, 2, 3), turned Rz(90): the spine offset (0, 10, 0)
  // becomes (-10, 0, 0), the leg offset (10, 0, 0) becomes (0, 10, 0). The spine's Rx(90)
  // turns its end site (0, 5, 0) into (0, 0, 5), which Rz(90) keeps; the leg's end site
  // (0, -40, 0) becomes (40, 0, 0).
  b.forward_kinematics(1, 0.01, T);
  expect_near(T[0].translation(), {0.01, 1.02, 0.03});
  expect_near(T[1].translation(), {-0.09, 1.02, 0.03});
  expect_near(T[1] * Eigen::Vector3d(0, 0.05, 0), {-0.09, 1.02, 0.08});
  expect_near(T[2].translation(), {0.01, 1.12, 0.03});
  expect_near(T[2] * Eigen::Vector3d(0, -0.40, 0), {0.41, 1.12, 0.03});
  // Scale 1 keeps file units.
  b.forward_kinematics(1, 1.0, T);
  expect_near(T[2].translation(), {1, 112, 3});
}

TEST(Bvh, PositionChannelsOnEveryJointAreAbsolute) {
  // Bandai Namco style: each joint's position channels repeat its OFFSET.
  const Bvh b = load_bvh(fixture("absolute.bvh"));
  EXPECT_FALSE(b.positions_absolute(0));  // OFFSET 0: nothing to tell apart, added
  EXPECT_TRUE(b.positions_absolute(1));
  EXPECT_TRUE(b.positions_absolute(2));
  std::vector<Eigen::Isometry3d> T;
  b.forward_kinematics(0, 1.0, T);
  expect_near(T[1].translation(), {0, 50, 0});  // not (0, 100, 0)
  expect_near(T[2].translation(), {30, 50, 0});
  // Frame 1: root moved by (7, 0, 0), Upper turned Rz(90): Lower at (7, 50, 0) + (0, 30, 0),
  // its end site (10, 0, 0) along +y again.
  b.forward_kinematics(1, 1.0, T);
  expect_near(T[1].translation(), {7, 50, 0});
  expect_near(T[2].translation(), {7, 80, 0});
  expect_near(T[2] * Eigen::Vector3d(10, 0, 0), {7, 90, 0});
}

TEST(Bvh, TextRoundTripKeepsTheMotion) {
  const Bvh a = load_bvh(fixture("chain.bvh"));
  const Bvh b = parse_bvh(a.to_text(), "round_trip.bvh");
  ASSERT_EQ(b.joint_count(), a.joint_count());
  ASSERT_EQ(b.frame_count(), a.frame_count());
  EXPECT_DOUBLE_EQ(b.frame_time_s(), a.frame_time_s());
  std::vector<Eigen::Isometry3d> ta, tb;
  for (int i = 0; i < a.frame_count(); ++i) {
    a.forward_kinematics(i, 1.0, ta);
    b.forward_kinematics(i, 1.0, tb);
    for (int j = 0; j < a.joint_count(); ++j) {
      EXPECT_EQ(b.joints()[j].name, a.joints()[j].name);
      EXPECT_TRUE(tb[j].isApprox(ta[j], 1e-9)) << i << " " << j;
    }
  }
}

TEST(Bvh, JointNamesMayContainKeywordsAndLinesMayEndInCrLf) {
  const std::string text =
      "HIERARCHY\r\nROOT LOCOMOTION root\r\n{\r\n OFFSET 0 0 0\r\n CHANNELS 3 Xposition "
      "Yposition Zposition\r\n End Site\r\n {\r\n  OFFSET 0 1 0\r\n }\r\n}\r\n"
      "MOTION\r\nFrames: 1\r\nFrame Time: 0.5\r\n1 2 3\r\n";
  const Bvh b = parse_bvh(text, "crlf.bvh");
  ASSERT_EQ(b.joint_count(), 1);
  EXPECT_EQ(b.joints()[0].name, "LOCOMOTION root");
  EXPECT_EQ(b.frame_count(), 1);
  EXPECT_DOUBLE_EQ(b.frame_time_s(), 0.5);
  std::vector<Eigen::Isometry3d> T;
  b.forward_kinematics(0, 1.0, T);
  expect_near(T[0].translation(), {1, 2, 3});
}

// Values that parse but cannot be a person: the room rendered empty with all truth at z = 0.
TEST(Bvh, OffsetNoBoneHasIsNamedWithItsLine) {
  std::string text = read_text(fixture("chain.bvh"));
  replace_first(text, "OFFSET 0 10 0", "OFFSET 0 1e30 0");
  const std::string e = error_of_text(text);
  EXPECT_NE(e.find("bad.bvh:8: OFFSET component"), std::string::npos) << e;
}

// A frame count the file cannot hold fails before memory for it is taken (100000000 frames in
// a small file took 2.4 GB).
TEST(Bvh, FrameCountBeyondTheFileIsAnErrorBeforeAllocating) {
  std::string text = read_text(fixture("chain.bvh"));
  replace_first(text, "Frames: 2", "Frames: 100000000");
  const std::string e = error_of_text(text);
  EXPECT_NE(e.find("declares 100000000 frames of 12 channels, more than the rest of the file"),
            std::string::npos)
      << e;
  // Found by fuzz/fuzz_bvh.cc: a count beyond a long was cast to one for the message (UBSan).
  text = read_text(fixture("chain.bvh"));
  replace_first(text, "Frames: 2", "Frames: 1e31");
  const std::string huge = error_of_text(text);
  EXPECT_NE(huge.find("declares 9999999999999999635896294965248 frames of 12 channels"),
            std::string::npos)
      << huge;
}

// A root that declares 3 channels where the rows hold 6 was blamed on the file's last line
// ("more motion data than the declared frame count"); the first row and the root's CHANNELS
// line are the ones to look at.
TEST(Bvh, RowThatDisagreesWithTheChannelsNamesTheRowAndTheRoot) {
  std::string text = read_text(fixture("chain.bvh"));
  replace_first(text, "CHANNELS 6 Xposition Yposition Zposition ", "CHANNELS 3 ");
  const std::string e = error_of_text(text);
  EXPECT_NE(e.find("bad.bvh:28: the frame has more than 9 values but the HIERARCHY declares 9 "
                   "channels (ROOT 'hips' 3 at line 5)"),
            std::string::npos)
      << e;
  // And a row with too few values names the row, not the end of the file.
  std::string short_row = read_text(fixture("chain.bvh"));
  replace_first(short_row, "1 2 3 90 0 0 0 90 0 0 0 0", "1 2 3 90 0 0 0 90 0 0 0");
  short_row += "0\n";
  const std::string e2 = error_of_text(short_row);
  EXPECT_NE(e2.find("bad.bvh:29: the frame has 11 values"), std::string::npos) << e2;
}

TEST(Bvh, ErrorsNameTheFileAndLine) {
  const std::string good = read_text(fixture("chain.bvh"));
  EXPECT_NE(error_of_text("HIERARCHY\nROOT a\n{\n OFFSET 0 0 0\n}\n").find("no MOTION"),
            std::string::npos);
  // Drop the last value of the last frame: the data ends early.
  std::string truncated = good.substr(0, good.rfind(' '));
  std::string e = error_of_text(truncated);
  EXPECT_NE(e.find("bad.bvh:"), std::string::npos) << e;
  EXPECT_NE(e.find("ends inside the motion data"), std::string::npos) << e;
  // A misspelt channel on line 5.
  std::string misspelt = good;
  misspelt.replace(misspelt.find("Xrotation"), 9, "Xrotaton");
  e = error_of_text(misspelt);
  EXPECT_NE(e.find("bad.bvh:5"), std::string::npos) << e;
  EXPECT_NE(e.find("Xrotaton"), std::string::npos) << e;
  // More frames than declared.
  e = error_of_text(good + "0 0 0 0 0 0 0 0 0 0 0 0\n");
  EXPECT_NE(e.find("more motion data"), std::string::npos) << e;
  // A non-numeric frame time.
  std::string bad_time = good;
  bad_time.replace(bad_time.find("0.04"), 4, "fast");
  EXPECT_NE(error_of_text(bad_time).find("frame time"), std::string::npos);
  try {
    load_bvh(fixture("does_not_exist.bvh"));
    FAIL() << "expected a throw";
  } catch (const std::runtime_error& ex) {
    EXPECT_NE(std::string(ex.what()).find("does_not_exist.bvh"), std::string::npos);
  }
}

}  // namespace
}  // namespace hmc::sim
