// FlirPtu against the PTU-D46 simulator on a real pseudo-terminal: start-up handshake, moves
// read back in radians, limit refusal, garbage, silence, unit resets and USB unplug/replug.
// The simulator runs its motion 20x faster than real time so moves take milliseconds.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <string>

#include "drivers/ptu/flir_ptu.h"
#include "sim/ptu/ptu_simulator.h"

namespace hmc::drivers {
namespace {

using namespace std::chrono_literals;
using sim::PtuSimConfig;
using sim::PtuSimulator;

constexpr double kRes = 185.1428 * M_PI / (180.0 * 3600.0);  // rad per position

class FlirPtuTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("hmc_ptu_test_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(dir_);
    sim_config_.link_path = (dir_ / "ttyPTU").string();
    sim_config_.time_scale = 20.0;
    sim_config_.reset_duration_s = 0.2;
  }
  void TearDown() override {
    ptu_.reset();
    sim_.reset();
    std::filesystem::remove_all(dir_);
  }

  void start_sim() { sim_ = std::make_unique<PtuSimulator>(sim_config_); }

  PtuConfig driver_config() const {
    PtuConfig c;
    c.port = sim_config_.link_path;
    c.reply_timeout_ms = 100;
    c.retries = 1;
    c.quiet_ms = 10;
    c.startup_timeout_ms = 500;
    c.poll_period_ms = 10;
    c.reopen_period_ms = 20;
    c.max_consecutive_failures = 2;
    return c;
  }

  void start() {
    start_sim();
    ptu_ = std::make_unique<FlirPtu>(driver_config());
  }

  bool wait_stats(const std::function<bool(const PanTiltStats&)>& pred,
                  std::chrono::milliseconds timeout = 3s) {
    return ptu_->wait_for([&](const PanTiltState&, const PanTiltStats& s) { return pred(s); },
                          timeout);
  }

  bool wait_at(double pan, double tilt, std::chrono::milliseconds timeout = 3s) {
    return ptu_->wait_for(
        [&](const PanTiltState& s, const PanTiltStats&) {
          return s.valid && std::abs(s.pan_rad - pan) < 1.5 * kRes &&
                 std::abs(s.tilt_rad - tilt) < 1.5 * kRes;
        },
        timeout);
  }

  std::filesystem::path dir_;
  PtuSimConfig sim_config_;
  std::unique_ptr<PtuSimulator> sim_;
  std::unique_ptr<FlirPtu> ptu_;
};

TEST_F(FlirPtuTest, StartUpHandshakeConfiguresTheUnitAndReadsItsLimits) {
  start();
  // ED, FT took effect on the unit; the line is 9600 8N1 raw.
  EXPECT_FALSE(sim_->echo_enabled());
  EXPECT_TRUE(sim_->terse_feedback());
  const sim::SimLineSettings line = sim_->line_settings();
  EXPECT_EQ(line.baud, 9600);
  EXPECT_EQ(line.data_bits, 8);
  EXPECT_EQ(line.parity, 'N');
  EXPECT_EQ(line.stop_bits, 1);
  EXPECT_TRUE(line.raw);

  const PanTiltLimits l = ptu_->limits();
  EXPECT_NEAR(l.pan_resolution_rad, kRes, 1e-12);
  EXPECT_NEAR(l.tilt_resolution_rad, kRes, 1e-12);
  EXPECT_NEAR(l.pan_max_rad, 3090 * kRes, 1e-9);
  EXPECT_NEAR(l.pan_min_rad, -3090 * kRes, 1e-9);
  EXPECT_NEAR(l.tilt_max_rad, 604 * kRes, 1e-9);
  EXPECT_NEAR(l.tilt_min_rad, -907 * kRes, 1e-9);
  EXPECT_NEAR(l.pan_speed_max_rad_s, 2902 * kRes, 1e-9);

  const PanTiltState s = ptu_->state();
  EXPECT_TRUE(s.connected);
  EXPECT_NEAR(s.pan_speed_rad_s, 1000 * kRes, 1e-9);
  ASSERT_TRUE(wait_stats([](const PanTiltStats& st) { return st.polls >= 2; }));
  EXPECT_EQ(ptu_->stats().error_replies, 0u);
  EXPECT_EQ(sim_->counters().error_replies, 0u);
}

TEST_F(FlirPtuTest, MovesAndReadsBackInRadians) {
  start();
  ASSERT_EQ(ptu_->move_to(0.3, -0.1), CommandResult::kQueued);
  ASSERT_TRUE(wait_at(0.3, -0.1)) << ptu_->state().pan_rad << " " << ptu_->state().tilt_rad;
  const sim::SimAngles a = sim_->angles();
  EXPECT_EQ(a.pan_pos, std::lround(0.3 / kRes));
  EXPECT_EQ(a.tilt_pos, std::lround(-0.1 / kRes));
  EXPECT_NEAR(ptu_->state().pan_target_rad, a.pan_pos * kRes, 1e-12);

  // Relative moves are relative to the last target.
  ASSERT_EQ(ptu_->move_by(-0.1, 0.05), CommandResult::kQueued);
  ASSERT_TRUE(wait_at(0.2, -0.05));

  ASSERT_EQ(ptu_->set_speed(0.5, 0.25), CommandResult::kQueued);
  ASSERT_EQ(ptu_->command(PanTiltCommand::acceleration(1.0, 2.0)), CommandResult::kQueued);
  ASSERT_TRUE(ptu_->wait_idle(2s));
  EXPECT_NEAR(ptu_->state().pan_speed_rad_s, std::lround(0.5 / kRes) * kRes, 1e-12);
  EXPECT_NEAR(ptu_->state().tilt_speed_rad_s, std::lround(0.25 / kRes) * kRes, 1e-12);
  EXPECT_EQ(sim_->axis(0).speed, std::lround(0.5 / kRes));
  EXPECT_EQ(sim_->axis(1).speed, std::lround(0.25 / kRes));
  EXPECT_EQ(sim_->axis(0).acceleration, std::lround(1.0 / kRes));
  EXPECT_EQ(sim_->axis(1).acceleration, std::lround(2.0 / kRes));
  EXPECT_EQ(ptu_->command(PanTiltCommand::acceleration(-1.0, 2.0)), CommandResult::kRefused);
}

TEST_F(FlirPtuTest, PositionHistoryTracksTheMotion) {
  start();
  // A position measured at home first: on a loaded machine the driver can send the move before
  // its first poll, and the history would then start on the way.
  ASSERT_TRUE(ptu_->wait_for(
      [](const PanTiltState& st, const PanTiltStats&) { return st.measurements > 0; }, 2s));
  ASSERT_EQ(ptu_->move_to(0.5, 0.0), CommandResult::kQueued);
  ASSERT_TRUE(wait_at(0.5, 0.0));
  const PanTiltState s = ptu_->state();
  const auto now = ptu_->pan_tilt_at(s.t_ns);
  ASSERT_TRUE(now.has_value());
  EXPECT_NEAR(now->pan_rad, 0.5, 1.5 * kRes);
  // Long ago the head was at home (the history holds the oldest sample).
  const auto before = ptu_->pan_tilt_at(0);
  ASSERT_TRUE(before.has_value());
  EXPECT_NEAR(before->pan_rad, 0.0, 1.5 * kRes);
}

TEST_F(FlirPtuTest, RefusesCommandsBeyondTheLimitsBeforeSending) {
  start();
  ASSERT_TRUE(ptu_->wait_idle(2s));
  const uint64_t sim_commands = sim_->counters().commands;
  const PanTiltLimits l = ptu_->limits();
  EXPECT_EQ(ptu_->move_to(l.pan_max_rad + 2 * kRes, 0.0), CommandResult::kRefused);
  EXPECT_EQ(ptu_->move_to(0.0, l.tilt_min_rad - 2 * kRes), CommandResult::kRefused);
  EXPECT_EQ(ptu_->move_to(std::nan(""), 0.0), CommandResult::kRefused);
  EXPECT_EQ(ptu_->set_speed(l.pan_speed_max_rad_s * 2, 0.1), CommandResult::kRefused);
  EXPECT_EQ(ptu_->move_by(l.pan_max_rad * 3, 0.0), CommandResult::kRefused);
  EXPECT_EQ(ptu_->stats().commands_refused, 5u);
  EXPECT_EQ(ptu_->stats().commands_queued, 0u);
  // Exactly at the limit is allowed.
  EXPECT_EQ(ptu_->move_to(l.pan_max_rad, l.tilt_max_rad), CommandResult::kQueued);
  ASSERT_TRUE(wait_at(l.pan_max_rad, l.tilt_max_rad));
  EXPECT_EQ(sim_->counters().error_replies, 0u);
  EXPECT_GT(sim_->counters().commands, sim_commands);
}

TEST_F(FlirPtuTest, ErrorRepliesAreCountedAndSurvived) {
  start();
  // The unit's acceleration ceiling is not something the driver can read, so this goes out
  // and comes back as "! Maximum allowable Pan acceleration is 100000".
  ASSERT_EQ(ptu_->command(PanTiltCommand::acceleration(1000.0, 1000.0)), CommandResult::kQueued);
  ASSERT_TRUE(wait_stats([](const PanTiltStats& s) { return s.error_replies >= 1; }));
  ASSERT_TRUE(ptu_->wait_idle(2s));
  EXPECT_EQ(ptu_->stats().commands_failed, 1u);
  EXPECT_GE(sim_->counters().error_replies, 1u);
  EXPECT_EQ(sim_->axis(0).acceleration, 2000);  // unchanged
  ASSERT_EQ(ptu_->move_to(0.1, 0.0), CommandResult::kQueued);
  ASSERT_TRUE(wait_at(0.1, 0.0));
  EXPECT_EQ(ptu_->stats().disconnects, 0u);
}

TEST_F(FlirPtuTest, NewestCommandWinsWhileTheUnitIsBusy) {
  start();
  sim_->set_silent(true);  // the worker is stuck waiting for replies
  for (int i = 1; i <= 20; ++i) ptu_->move_to(0.01 * i, 0.0);
  EXPECT_EQ(ptu_->stats().commands_queued, 20u);
  EXPECT_GE(ptu_->stats().commands_superseded, 18u);
  sim_->set_silent(false);
  ASSERT_TRUE(wait_at(0.2, 0.0, 5s));
}

TEST_F(FlirPtuTest, ResynchronisesAfterGarbage) {
  start();
  ASSERT_TRUE(wait_stats([](const PanTiltStats& s) { return s.polls >= 1; }));
  sim_->inject_output("\x01\x7f#noise#\r\n");
  sim_->inject_output("zzz");  // no line end: glued to the front of the next reply
  ASSERT_TRUE(wait_stats([](const PanTiltStats& s) { return s.garbage_bytes >= 10; }));
  const uint64_t polls = ptu_->stats().polls;
  ASSERT_TRUE(wait_stats([&](const PanTiltStats& s) { return s.polls >= polls + 3; }));
  ASSERT_EQ(ptu_->move_to(-0.2, 0.1), CommandResult::kQueued);
  ASSERT_TRUE(wait_at(-0.2, 0.1));
  EXPECT_EQ(ptu_->stats().disconnects, 0u);
}

TEST_F(FlirPtuTest, LostBytesTimeOutAndAreRetried) {
  start();
  ASSERT_TRUE(wait_stats([](const PanTiltStats& s) { return s.polls >= 1; }));
  sim_->drop_output_bytes(3);  // loses the CR LF of one reply: no line, so a timeout
  ASSERT_TRUE(wait_stats([](const PanTiltStats& s) { return s.retries >= 1; }));
  const uint64_t polls = ptu_->stats().polls;
  ASSERT_TRUE(wait_stats([&](const PanTiltStats& s) { return s.polls >= polls + 3; }));
  EXPECT_GE(ptu_->stats().timeouts, 1u);
}

TEST_F(FlirPtuTest, SilenceIsCountedAndSurvived) {
  start();
  ASSERT_TRUE(wait_stats([](const PanTiltStats& s) { return s.polls >= 1; }));
  sim_->set_silent(true);
  ASSERT_TRUE(wait_stats([](const PanTiltStats& s) { return s.timeouts >= 4; }));
  EXPECT_TRUE(
      ptu_->wait_for([](const PanTiltState& s, const PanTiltStats&) { return !s.connected; }, 3s));
  sim_->set_silent(false);
  ASSERT_TRUE(
      ptu_->wait_for([](const PanTiltState& s, const PanTiltStats&) { return s.connected; }, 3s));
  const uint64_t polls = ptu_->stats().polls;
  ASSERT_TRUE(wait_stats([&](const PanTiltStats& s) { return s.polls >= polls + 2; }));
  EXPECT_GE(ptu_->stats().retries, 1u);
  EXPECT_GE(ptu_->stats().reopens, 1u);
  ASSERT_EQ(ptu_->move_to(0.1, 0.1), CommandResult::kQueued);
  ASSERT_TRUE(wait_at(0.1, 0.1));
}

// A reply that takes longer than the driver's 100 ms read slices (and many poll periods) but
// less than its timeout is waited for, not counted as a timeout or retried. The margin is the
// point: a 40 ms delay against a 100 ms timeout turned into a timeout whenever a loaded machine
// held the simulator's thread for 60 ms; 250 ms against 5 s does only in a hang.
TEST_F(FlirPtuTest, DelayedRepliesWithinTheTimeoutAreFine) {
  start_sim();
  PtuConfig c = driver_config();
  c.reply_timeout_ms = 5000;
  ptu_ = std::make_unique<FlirPtu>(c);
  sim_->set_reply_delay_ms(250);
  const uint64_t sent = ptu_->stats().commands_sent;
  ASSERT_EQ(ptu_->move_to(0.05, 0.0), CommandResult::kQueued);
  ASSERT_TRUE(wait_at(0.05, 0.0, 30s));
  EXPECT_EQ(ptu_->stats().timeouts, 0u);
  EXPECT_EQ(ptu_->stats().retries, 0u);
  EXPECT_GT(ptu_->stats().commands_sent, sent + 1);  // the move and polls, all answered late
}

TEST_F(FlirPtuTest, ReopensAfterUnplugAndReplug) {
  start();
  ASSERT_TRUE(wait_stats([](const PanTiltStats& s) { return s.polls >= 1; }));
  sim_->unplug();
  ASSERT_TRUE(wait_stats([](const PanTiltStats& s) { return s.disconnects >= 1; }));
  EXPECT_FALSE(ptu_->state().connected);
  // Commands are still accepted (limits known) and go out once the unit is back.
  EXPECT_EQ(ptu_->move_to(-0.25, 0.0), CommandResult::kQueued);
  sim_->replug();
  ASSERT_TRUE(wait_stats([](const PanTiltStats& s) { return s.reopens >= 1; }));
  EXPECT_TRUE(ptu_->state().connected);
  ASSERT_TRUE(wait_at(-0.25, 0.0));
  EXPECT_EQ(sim_->counters().opens, 2u);
}

TEST_F(FlirPtuTest, ReinitialisesAfterTheUnitResetsItself) {
  start();
  ASSERT_TRUE(wait_stats([](const PanTiltStats& s) { return s.polls >= 1; }));
  sim_->power_cycle();  // banner, echo on, verbose feedback again
  ASSERT_TRUE(wait_stats([](const PanTiltStats& s) { return s.resets_seen >= 1; }));
  ASSERT_TRUE(ptu_->wait_for(
      [&](const PanTiltState&, const PanTiltStats&) { return !sim_->echo_enabled(); }, 3s));
  ASSERT_EQ(ptu_->move_to(0.15, 0.05), CommandResult::kQueued);
  ASSERT_TRUE(wait_at(0.15, 0.05));
  EXPECT_TRUE(sim_->terse_feedback());
}

TEST_F(FlirPtuTest, ToleratesAStartUpBanner) {
  sim_config_.reset_on_start = true;
  start();
  EXPECT_TRUE(ptu_->state().connected);
  ASSERT_EQ(ptu_->move_to(0.1, 0.0), CommandResult::kQueued);
  ASSERT_TRUE(wait_at(0.1, 0.0));
}

TEST_F(FlirPtuTest, CommandedResetHomesTheUnit) {
  start();
  ASSERT_EQ(ptu_->move_to(0.2, 0.0), CommandResult::kQueued);
  ASSERT_TRUE(wait_at(0.2, 0.0));
  ASSERT_EQ(ptu_->command(PanTiltCommand::reset()), CommandResult::kQueued);
  ASSERT_TRUE(wait_stats([](const PanTiltStats& s) { return s.resets_seen >= 1; }));
  ASSERT_TRUE(wait_at(0.0, 0.0));
  EXPECT_EQ(sim_->counters().resets, 1u);
  EXPECT_GE(ptu_->stats().limit_hits, 4u);  // the reset's !T!T!P!P
}

TEST_F(FlirPtuTest, HaltStopsShortOfTheTarget) {
  sim_config_.time_scale = 1.0;  // slow enough to halt midway
  start();
  ASSERT_EQ(ptu_->move_to(0.8, 0.0), CommandResult::kQueued);
  ASSERT_TRUE(ptu_->wait_for(
      [](const PanTiltState& s, const PanTiltStats&) { return s.pan_rad > 0.05; }, 3s));
  ASSERT_EQ(ptu_->command(PanTiltCommand::halt()), CommandResult::kQueued);
  ASSERT_TRUE(ptu_->wait_idle(2s));
  ASSERT_TRUE(sim_->wait_for_angles([](const sim::SimAngles& a) { return !a.moving; }, 3000));
  EXPECT_LT(sim_->angles().pan_rad, 0.7);
}

TEST_F(FlirPtuTest, MissingPortIsAnActionableError) {
  PtuConfig c = driver_config();
  c.port = (dir_ / "nonexistent").string();
  try {
    FlirPtu ptu(c);
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(c.port), std::string::npos) << what;
    EXPECT_NE(what.find("check"), std::string::npos) << what;
  }
}

TEST_F(FlirPtuTest, SilentUnitAtStartUpIsAnActionableError) {
  start_sim();
  sim_->set_silent(true);
  try {
    FlirPtu ptu(driver_config());
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("does not answer"), std::string::npos) << what;
    EXPECT_NE(what.find("baud"), std::string::npos) << what;
  }
}

TEST(PtuConfig, ValidationNamesTheField) {
  try {
    config::load_string<PtuConfig>("baud: 12345\n", "rig.yaml");
    FAIL() << "expected an error";
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("baud"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("rig.yaml"), std::string::npos) << e.what();
  }
  EXPECT_THROW(config::load_string<PtuConfig>("port: ''\n"), config::ConfigError);
  EXPECT_THROW(config::load_string<PtuConfig>("prot: /dev/ttyS0\n"), config::ConfigError);
  const PtuConfig c = config::load_string<PtuConfig>("port: /dev/ttyS1\nbaud: 19200\n");
  EXPECT_EQ(c.port, "/dev/ttyS1");
  EXPECT_EQ(c.baud, 19200);
}

}  // namespace
}  // namespace hmc::drivers
