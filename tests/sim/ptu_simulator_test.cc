// The PTU-D46 simulator against the protocol description (issue 9): a raw client on the real
// pseudo-terminal sends command tokens and checks the replies byte for byte. Motion is checked
// with an injected clock, so no test waits for a move in real time.
#include "sim/ptu/ptu_simulator.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>

#include "core/clock.h"

namespace hmc::sim {
namespace {

/// A bare serial client on the pty slave, as a terminal program would be.
class PtyClient {
 public:
  explicit PtyClient(const std::string& path) {
    fd_ = ::open(path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
    if (fd_ < 0) return;
    termios tio{};
    ::tcgetattr(fd_, &tio);
    ::cfmakeraw(&tio);
    ::cfsetispeed(&tio, B9600);
    ::cfsetospeed(&tio, B9600);
    ::tcsetattr(fd_, TCSANOW, &tio);
  }
  ~PtyClient() {
    if (fd_ >= 0) ::close(fd_);
  }
  bool ok() const { return fd_ >= 0; }

  void send(const std::string& text) {
    ASSERT_EQ(::write(fd_, text.data(), text.size()), static_cast<ssize_t>(text.size()));
  }

  /// The next CR LF terminated line (without CR LF), or nothing within the timeout.
  std::optional<std::string> line(int timeout_ms = 1000) {
    const int64_t deadline = monotonic_now_ns() + int64_t{timeout_ms} * 1'000'000;
    while (true) {
      const auto nl = rx_.find("\r\n");
      if (nl != std::string::npos) {
        std::string out = rx_.substr(0, nl);
        rx_.erase(0, nl + 2);
        return out;
      }
      const int64_t left_ms = (deadline - monotonic_now_ns()) / 1'000'000;
      if (left_ms <= 0 || !fill(static_cast<int>(left_ms))) return std::nullopt;
    }
  }

  /// Everything that arrives until `quiet_ms` pass without a byte.
  std::string drain(int quiet_ms = 50) {
    while (fill(quiet_ms)) {
    }
    std::string out = std::move(rx_);
    rx_.clear();
    return out;
  }

  /// Sends a command and returns the reply line.
  std::string ask(const std::string& command) {
    send(command + " ");
    return line().value_or("<no reply>");
  }

  /// True when the master side has gone (read fails or the line hangs up).
  bool hung_up(int timeout_ms) {
    pollfd p{fd_, POLLIN, 0};
    if (::poll(&p, 1, timeout_ms) <= 0) return false;
    if (p.revents & (POLLHUP | POLLERR)) return true;
    char c;
    return ::read(fd_, &c, 1) < 0 && errno == EIO;
  }

 private:
  bool fill(int timeout_ms) {
    pollfd p{fd_, POLLIN, 0};
    if (::poll(&p, 1, timeout_ms) <= 0 || !(p.revents & POLLIN)) return false;
    char buf[256];
    const ssize_t n = ::read(fd_, buf, sizeof buf);
    if (n <= 0) return false;
    rx_.append(buf, static_cast<std::size_t>(n));
    return true;
  }

  int fd_ = -1;
  std::string rx_;
};

/// A clock the test moves by hand.
struct ManualClock {
  std::atomic<int64_t> now_ns{1'000'000'000};
  PtuSimulator::Clock fn() {
    return [this] { return now_ns.load(); };
  }
  void advance_s(double s) { now_ns += static_cast<int64_t>(s * 1e9); }
};

/// A unit already in terse, echo-off mode (the state a driver leaves it in).
void make_terse(PtyClient& c) {
  c.send("ED ");
  ASSERT_EQ(c.line(), "ED *");  // echoed before ED took effect
  ASSERT_EQ(c.ask("FT"), "*");
}

TEST(PtuSimulator, PowersUpEchoingWithVerboseFeedback) {
  PtuSimulator sim;
  PtyClient c(sim.port_path());
  ASSERT_TRUE(c.ok());
  EXPECT_TRUE(sim.echo_enabled());
  c.send("PR ");
  EXPECT_EQ(c.line(), "PR * 185.1428 seconds arc per Pan position");
  c.send("pp ");  // case-insensitive
  EXPECT_EQ(c.line(), "pp * Current Pan position is 0");
  c.send("TX ");
  EXPECT_EQ(c.line(), "TX * Maximum Tilt position is 604");
}

TEST(PtuSimulator, EchoOffAndTerseFeedback) {
  PtuSimulator sim;
  PtyClient c(sim.port_path());
  make_terse(c);
  EXPECT_FALSE(sim.echo_enabled());
  EXPECT_TRUE(sim.terse_feedback());
  EXPECT_EQ(c.ask("PR"), "* 185.1428");
  EXPECT_EQ(c.ask("TR"), "* 185.1428");
  EXPECT_EQ(c.ask("PN"), "* -3090");
  EXPECT_EQ(c.ask("PX"), "* 3090");
  EXPECT_EQ(c.ask("TN"), "* -907");
  EXPECT_EQ(c.ask("TX"), "* 604");
  EXPECT_EQ(c.ask("PU"), "* 2902");
  EXPECT_EQ(c.ask("PL"), "* 0");
  EXPECT_EQ(c.ask("PS"), "* 1000");
  EXPECT_EQ(c.ask("TA"), "* 2000");
  EXPECT_EQ(c.ask("CI"), "*");
  EXPECT_EQ(c.ask("I"), "*");
  EXPECT_EQ(c.ask("E"), "* Echoing OFF");
  EXPECT_EQ(c.ask("FV"), "*");
  EXPECT_EQ(c.ask("PX"), "* Maximum Pan position is 3090");
}

TEST(PtuSimulator, ErrorRepliesUseTheUnitsWording) {
  PtuSimulator sim;
  PtyClient c(sim.port_path());
  make_terse(c);
  EXPECT_EQ(c.ask("PP3091"), "! Maximum allowable Pan position is 3090");
  EXPECT_EQ(c.ask("PP-3091"), "! Minimum allowable Pan position is -3090");
  EXPECT_EQ(c.ask("TP605"), "! Maximum allowable Tilt position is 604");
  EXPECT_EQ(c.ask("TP-908"), "! Minimum allowable Tilt position is -907");
  EXPECT_EQ(c.ask("PS3000"), "! Maximum allowable Pan speed is 2902");
  EXPECT_EQ(c.ask("PA0"), "! Illegal Argument");
  EXPECT_EQ(c.ask("PP12x"), "! Illegal Argument");
  EXPECT_EQ(c.ask("XYZ"), "! Illegal Command");
  EXPECT_EQ(sim.counters().error_replies, 8u);
  // Nothing moved.
  EXPECT_EQ(c.ask("PP"), "* 0");
  EXPECT_EQ(c.ask("PO"), "* 0");
}

TEST(PtuSimulator, MovesAtTheCommandedSpeedAndAcceleration) {
  ManualClock clock;
  PtuSimulator sim({}, clock.fn());
  PtyClient c(sim.port_path());
  make_terse(c);
  ASSERT_EQ(c.ask("PS1000"), "*");
  ASSERT_EQ(c.ask("PA2000"), "*");
  ASSERT_EQ(c.ask("PP1000"), "*");
  // Trapezoid: 0.5 s ramp to 1000 pos/s covers 250, cruise to 750, 0.5 s ramp down.
  clock.advance_s(0.5);
  EXPECT_NEAR(sim.angles().pan_pos, 250, 3);
  clock.advance_s(0.25);
  EXPECT_NEAR(sim.angles().pan_pos, 500, 3);
  EXPECT_EQ(c.ask("PD"), "* 1000");
  clock.advance_s(0.25);
  EXPECT_NEAR(sim.angles().pan_pos, 750, 3);
  clock.advance_s(0.6);
  const SimAngles a = sim.angles();
  EXPECT_EQ(a.pan_pos, 1000);
  EXPECT_FALSE(a.moving);
  EXPECT_NEAR(a.pan_rad, 1000 * 185.1428 * M_PI / (180 * 3600), 1e-9);
  EXPECT_EQ(c.ask("PP"), "* 1000");
  EXPECT_EQ(a.tilt_pos, 0);
}

TEST(PtuSimulator, OffsetHaltAndAwait) {
  ManualClock clock;
  PtuSimulator sim({}, clock.fn());
  PtyClient c(sim.port_path());
  make_terse(c);
  ASSERT_EQ(c.ask("PP2000"), "*");
  clock.advance_s(1.0);  // at 750, 1000 pos/s: a halt stops 250 further on
  ASSERT_EQ(c.ask("H"), "*");
  clock.advance_s(2.0);
  EXPECT_NEAR(sim.angles().pan_pos, 1000, 3);
  ASSERT_EQ(c.ask("PO-100"), "*");
  // 'A' answers only once the motion has finished.
  c.send("A ");
  EXPECT_EQ(c.line(100), std::nullopt);
  clock.advance_s(2.0);
  sim.poke();
  EXPECT_EQ(c.line(), "*");
  EXPECT_NEAR(sim.angles().pan_pos, 900, 3);
}

TEST(PtuSimulator, SlavedModeMovesOnAwait) {
  ManualClock clock;
  PtuSimulator sim({}, clock.fn());
  PtyClient c(sim.port_path());
  make_terse(c);
  ASSERT_EQ(c.ask("S"), "*");
  ASSERT_EQ(c.ask("TP100"), "*");
  clock.advance_s(1.0);
  EXPECT_EQ(sim.angles().tilt_pos, 0);
  c.send("A ");
  // The clock may only move once the unit has taken the 'A' (and started the move).
  ASSERT_TRUE(sim.wait_for_angles([](const SimAngles& a) { return a.moving; }, 1000));
  clock.advance_s(2.0);
  sim.poke();
  EXPECT_EQ(c.line(), "*");
  EXPECT_EQ(sim.angles().tilt_pos, 100);
}

TEST(PtuSimulator, LimitsDisabledRunsIntoTheHardStopAndReportsIt) {
  ManualClock clock;
  PtuSimulator sim({}, clock.fn());
  PtyClient c(sim.port_path());
  make_terse(c);
  EXPECT_EQ(c.ask("L"), "* E");
  ASSERT_EQ(c.ask("LD"), "*");
  EXPECT_EQ(c.ask("L"), "* D");
  ASSERT_EQ(c.ask("PP4000"), "*");
  clock.advance_s(6.0);
  sim.poke();
  EXPECT_EQ(c.drain(), "!P");
  EXPECT_EQ(sim.angles().pan_pos, 3090 + 60);
  EXPECT_EQ(sim.counters().limit_hits, 1u);
  ASSERT_EQ(c.ask("LE"), "*");
  EXPECT_EQ(c.ask("PP4000"), "! Maximum allowable Pan position is 3090");
}

TEST(PtuSimulator, ResetPrintsTheBannerAndHomes) {
  ManualClock clock;
  PtuSimConfig config;
  config.reset_duration_s = 1.0;
  PtuSimulator sim(config, clock.fn());
  PtyClient c(sim.port_path());
  make_terse(c);
  ASSERT_EQ(c.ask("PP300"), "*");
  clock.advance_s(2.0);
  ASSERT_EQ(sim.angles().pan_pos, 300);
  c.send("R ");
  EXPECT_EQ(c.line(), config.banner);
  // Commands sent during the reset wait for it.
  c.send("PP ");
  EXPECT_EQ(c.line(100), std::nullopt);
  clock.advance_s(1.1);
  sim.poke();
  EXPECT_EQ(c.line(), "!T!T!P!P*");
  EXPECT_EQ(c.line(), "* 0");
  EXPECT_EQ(sim.counters().resets, 1u);
}

TEST(PtuSimulator, SaveRestoreAndFactoryDefaults) {
  PtuSimulator sim;
  PtyClient c(sim.port_path());
  make_terse(c);
  ASSERT_EQ(c.ask("PS500"), "*");
  ASSERT_EQ(c.ask("DS"), "*");
  ASSERT_EQ(c.ask("PS800"), "*");
  ASSERT_EQ(c.ask("DR"), "*");
  EXPECT_EQ(c.ask("PS"), "* 500");
  ASSERT_EQ(c.ask("DF"), "*");
  // Factory defaults include echo on and verbose feedback.
  c.send("PS ");
  EXPECT_EQ(c.line(), "PS * Target Pan speed is 1000");
}

TEST(PtuSimulator, PowerCycleRestoresSavedSettingsWithABanner) {
  PtuSimConfig config;
  config.reset_duration_s = 0.0;
  PtuSimulator sim(config);
  PtyClient c(sim.port_path());
  make_terse(c);
  sim.power_cycle();
  EXPECT_EQ(c.line(), config.banner);
  EXPECT_EQ(c.line(), "!T!T!P!P*");
  EXPECT_TRUE(sim.echo_enabled());
  EXPECT_FALSE(sim.terse_feedback());
}

TEST(PtuSimulator, FaultInjection) {
  PtuSimulator sim;
  PtyClient c(sim.port_path());
  make_terse(c);
  sim.drop_output_bytes(2);
  EXPECT_EQ(c.ask("PX"), "3090");  // "* " lost
  EXPECT_EQ(sim.counters().bytes_dropped, 2u);
  sim.inject_output("#$%garbage\r\n");
  EXPECT_EQ(c.line(), "#$%garbage");
  sim.set_silent(true);
  c.send("PP ");
  EXPECT_EQ(c.line(100), std::nullopt);
  sim.set_silent(false);
  EXPECT_EQ(c.ask("PP"), "* 0");
  sim.set_reply_delay_ms(150);
  c.send("PP ");
  EXPECT_EQ(c.line(30), std::nullopt);
  EXPECT_EQ(c.line(1000), "* 0");
}

TEST(PtuSimulator, OutputLargerThanThePtyBufferArrivesWhole) {
  PtuSimulator sim;
  PtyClient c(sim.port_path());
  ASSERT_TRUE(c.ok());
  sim.inject_output(std::string(20000, 'x') + "\r\n");
  const auto line = c.line(5000);
  ASSERT_TRUE(line.has_value());
  EXPECT_EQ(line->size(), 20000u);
  EXPECT_EQ(c.ask("V"), "V * " + PtuSimConfig{}.banner);
}

TEST(PtuSimulator, UnplugRemovesTheLinkAndReplugRestoresIt) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("hmc_ptu_sim_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  PtuSimConfig config;
  config.link_path = (dir / "ttyPTU").string();
  PtuSimulator sim(config);
  ASSERT_TRUE(std::filesystem::is_symlink(config.link_path));
  EXPECT_EQ(std::filesystem::read_symlink(config.link_path).string(), sim.slave_path());
  {
    PtyClient c(config.link_path);
    ASSERT_TRUE(c.ok());
    make_terse(c);
    sim.unplug();
    EXPECT_TRUE(c.hung_up(1000));
    EXPECT_FALSE(std::filesystem::exists(config.link_path));
  }
  sim.replug();
  ASSERT_TRUE(std::filesystem::is_symlink(config.link_path));
  PtyClient c(config.link_path);
  ASSERT_TRUE(c.ok());
  EXPECT_EQ(c.ask("ED"), "*");  // settings survive an unplug (the unit stayed powered)
  EXPECT_EQ(sim.counters().opens, 2u);
  std::filesystem::remove_all(dir);
}

// --link names a path for the simulator's symlink; an existing file there is the user's, not a
// stale link to replace (and delete on exit).
TEST(PtuSimulator, LinkRefusesToReplaceAFileButReplacesAStalePtyLink) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("hmc_ptu_sim_link_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::filesystem::path keep = dir / "keep.txt";
  std::ofstream(keep) << "precious\n";
  PtuSimConfig config;
  config.link_path = keep.string();
  try {
    PtuSimulator sim(config);
    ADD_FAILURE() << "the simulator replaced " << keep;
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(keep.string() + " already exists"), std::string::npos)
        << e.what();
  }
  EXPECT_TRUE(std::filesystem::is_regular_file(std::filesystem::symlink_status(keep)));
  std::ifstream in(keep);
  std::string text;
  std::getline(in, text);
  EXPECT_EQ(text, "precious");

  const std::filesystem::path stale = dir / "ttyPTU";
  std::filesystem::create_symlink("/dev/pts/999", stale);
  config.link_path = stale.string();
  {
    PtuSimulator sim(config);
    EXPECT_EQ(std::filesystem::read_symlink(stale).string(), sim.slave_path());
  }
  std::filesystem::remove_all(dir);
}

TEST(PtuSimulator, ReportsTheLineSettingsTheClientChose) {
  PtuSimulator sim;
  PtyClient c(sim.port_path());
  ASSERT_TRUE(c.ok());
  const SimLineSettings s = sim.line_settings();
  EXPECT_EQ(s.baud, 9600);
  EXPECT_EQ(s.data_bits, 8);
  EXPECT_EQ(s.parity, 'N');
  EXPECT_EQ(s.stop_bits, 1);
  EXPECT_TRUE(s.raw);
}

TEST(SimAxis, TrapezoidReachesTheTargetWithoutOvershoot) {
  SimAxis axis;
  axis.speed = 500;
  axis.acceleration = 1000;
  axis.target = -800;
  double peak_speed = 0.0;
  double prev_v = 0.0;
  double max_dv = 0.0;
  for (int i = 0; i < 5000 && axis.moving(); ++i) {
    EXPECT_FALSE(axis.step(0.001));
    EXPECT_GE(axis.position, -800.0);
    peak_speed = std::max(peak_speed, std::abs(axis.velocity));
    max_dv = std::max(max_dv, std::abs(axis.velocity - prev_v));
    prev_v = axis.velocity;
  }
  EXPECT_FALSE(axis.moving());
  EXPECT_EQ(axis.position, -800.0);
  EXPECT_NEAR(peak_speed, 500.0, 1.0);
  EXPECT_LE(max_dv, 1000.0 * 0.001 * 2.0 + 1e-9);
}

TEST(PtuSimConfig, ValidationNamesTheField) {
  try {
    config::load_string<PtuSimConfig>("speed: 5000\n", "sim.yaml");
    FAIL() << "expected an error";
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("speed"), std::string::npos) << e.what();
  }
  EXPECT_THROW(config::load_string<PtuSimConfig>("sped: 5\n"), config::ConfigError);
}

}  // namespace
}  // namespace hmc::sim
