// The `ptu:` driver section of a live rig.yaml, and frames stamped with the head's angles by
// PanTiltStampedSource against the PTU-D46 simulator on a pseudo-terminal.
#include "drivers/ptu/ptu_rig.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <string>

#include "core/clock.h"
#include "core/config.h"
#include "drivers/ptu/flir_ptu.h"
#include "model/calibration.h"
#include "sim/ptu/ptu_simulator.h"

namespace hmc::drivers {
namespace {

using namespace std::chrono_literals;

constexpr const char* kCalibration = R"(
left:  {width: 64, height: 48, K: [50, 0, 32, 0, 50, 24, 0, 0, 1], D: []}
right: {width: 64, height: 48, K: [50, 0, 32, 0, 50, 24, 0, 0, 1], D: []}
R: [1, 0, 0, 0, 1, 0, 0, 0, 1]
T: [-0.12, 0, 0]
)";

std::string expect_error(const std::string& yaml) {
  try {
    parse_ptu_rig(std::string(kCalibration) + yaml, "live-rig.yaml");
  } catch (const config::ConfigError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no error for:\n" << yaml;
  return {};
}

TEST(PtuRig, NoSectionOrMountOnlyMeansNoDriver) {
  EXPECT_FALSE(parse_ptu_rig(kCalibration, "rig.yaml").has_value());
  EXPECT_FALSE(parse_ptu_rig(std::string(kCalibration) + R"(
ptu:
  T_W_base: {R: [1, 0, 0, 0, 1, 0, 0, 0, 1], T: [0, 0, 0]}
  T_tilt_C: {R: [1, 0, 0, 0, 1, 0, 0, 0, 1], T: [0, -0.05, 0]}
)",
                             "rig.yaml")
                   .has_value());
}

TEST(PtuRig, ReadsDriverKeysBesideTheMount) {
  const auto c = parse_ptu_rig(std::string(kCalibration) + R"(
ptu:
  port: /dev/ttyUSB3
  baud: 19200
  parity: even
  reply_timeout_ms: 400
  poll_period_ms: 20
  T_W_base: {R: [1, 0, 0, 0, 1, 0, 0, 0, 1], T: [0, 0, 0]}
  T_tilt_C: {R: [1, 0, 0, 0, 1, 0, 0, 0, 1], T: [0, -0.05, 0]}
)",
                               "rig.yaml");
  ASSERT_TRUE(c.has_value());
  EXPECT_EQ(c->port, "/dev/ttyUSB3");
  EXPECT_EQ(c->baud, 19200);
  EXPECT_EQ(c->parity, Parity::kEven);
  EXPECT_EQ(c->reply_timeout_ms, 400);
  EXPECT_EQ(c->poll_period_ms, 20);
  EXPECT_EQ(c->retries, PtuConfig{}.retries);  // untouched keys keep their defaults
}

TEST(PtuRig, UnknownKeyIsAnErrorNamingKeyAndFile) {
  const std::string e = expect_error("ptu: {port: /dev/ttyUSB0, bauds: 9600}\n");
  EXPECT_NE(e.find("live-rig.yaml"), std::string::npos) << e;
  EXPECT_NE(e.find("ptu.bauds"), std::string::npos) << e;
  EXPECT_NE(e.find("baud"), std::string::npos) << e;  // the allowed keys are listed
}

TEST(PtuRig, BadValuesAreErrorsNamingTheField) {
  std::string e = expect_error("ptu: {port: /dev/ttyUSB0, baud: 12345}\n");
  EXPECT_NE(e.find("live-rig.yaml"), std::string::npos) << e;
  EXPECT_NE(e.find("ptu.baud"), std::string::npos) << e;
  e = expect_error("ptu: {port: \"\"}\n");
  EXPECT_NE(e.find("ptu.port"), std::string::npos) << e;
  e = expect_error("ptu: {port: /dev/ttyUSB0, parity: mark}\n");
  EXPECT_NE(e.find("ptu.parity"), std::string::npos) << e;
  e = expect_error("ptu: {port: /dev/ttyUSB0, T_W_base: {R: [1, 0, 0], T: [0, 0, 0]}}\n");
  EXPECT_NE(e.find("ptu.T_W_base.R"), std::string::npos) << e;
  e = expect_error("ptu: /dev/ttyUSB0\n");
  EXPECT_NE(e.find("ptu"), std::string::npos) << e;
}

TEST(PtuRig, ShippedExampleRigLoads) {
  const std::filesystem::path file =
      std::filesystem::path(HMC_SOURCE_DIR) / "config/rigs/bumblebee-like-ptu.yaml";
  const auto c = load_ptu_rig(file);
  ASSERT_TRUE(c.has_value());
  EXPECT_EQ(c->port, "/dev/ttyUSB0");
  EXPECT_EQ(c->baud, 9600);
  const model::StereoCalibration calib = model::load_stereo_calibration(file);
  ASSERT_TRUE(calib.ptu.has_value());
  EXPECT_NEAR(calib.ptu->T_tilt_cam.translation().y(), -0.05, 1e-12);
  EXPECT_THROW(load_ptu_rig("/nonexistent/rig.yaml"), config::ConfigError);
}

/// Frames of one size with the host time as exposure time; a fixed angle the stamp overrides.
class ClockSource final : public StereoSource {
 public:
  bool next(StereoFrame& out) override {
    if (stopped_ || seq_ >= 5) return false;
    out.seq = seq_++;
    out.t_capture_ns = monotonic_now_ns();
    out.t_left_ns = out.t_right_ns = out.t_capture_ns - 1'000'000;
    out.pan_rad = out.tilt_rad = -9.0;
    out.left.create(48, 64, CV_8UC3);
    out.right.create(48, 64, CV_8UC3);
    return true;
  }
  void stop() override { stopped_ = true; }
  SourceStats stats() const override {
    SourceStats s;
    s.frames_out = seq_;
    s.detail = "clock source";
    return s;
  }
  const model::StereoCalibration& calibration() const override { return calib_; }

 private:
  model::StereoCalibration calib_ = model::default_stereo_calibration();
  uint64_t seq_ = 0;
  bool stopped_ = false;
};

TEST(PanTiltStampedSource, FramesCarryTheMeasuredAnglesOfTheSimulatedHead) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("hmc_ptu_rig_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  sim::PtuSimConfig sim_config;
  sim_config.link_path = (dir / "ttyPTU").string();
  sim::PtuSimulator unit(sim_config);
  const auto c = parse_ptu_rig(
      std::string(kCalibration) + "ptu: {port: " + sim_config.link_path + ", poll_period_ms: 10}\n",
      "rig.yaml");
  ASSERT_TRUE(c.has_value());
  FlirPtu ptu(*c);
  ASSERT_EQ(ptu.move_to(0.2, -0.1), CommandResult::kQueued);
  ASSERT_TRUE(unit.wait_for_angles(
      [](const sim::SimAngles& a) {
        return !a.moving && std::abs(a.pan_rad - 0.2) < 0.01 && std::abs(a.tilt_rad + 0.1) < 0.01;
      },
      5000));
  // Wait for a measurement taken after the head stopped.
  const int64_t stopped_ns = monotonic_now_ns();
  ASSERT_TRUE(ptu.wait_for(
      [&](const PanTiltState& s, const PanTiltStats&) { return s.valid && s.t_ns > stopped_ns; },
      2s));

  PanTiltStampedSource source(std::make_unique<ClockSource>(), ptu);
  StereoFrame f;
  int frames = 0;
  while (source.next(f)) {
    ++frames;
    EXPECT_NEAR(f.pan_rad, 0.2, unit.resolution_rad() * 2) << f.seq;
    EXPECT_NEAR(f.tilt_rad, -0.1, unit.resolution_rad() * 2) << f.seq;
  }
  EXPECT_EQ(frames, 5);
  EXPECT_EQ(source.unstamped(), 0u);
  const SourceStats s = source.stats();
  EXPECT_EQ(s.frames_out, 5u);
  EXPECT_NE(s.detail.find("clock source"), std::string::npos) << s.detail;
  EXPECT_NE(s.detail.find("5 frames stamped"), std::string::npos) << s.detail;
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace hmc::drivers
