// Every hmc tool as a program: what tools/cli.h promises (README: a bad command line exits 2,
// --help lists the exit codes, a number option takes only a finite number in its range), and
// the user-named files each tool reads, named when they cannot be.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <thread>
#include <vector>

#include "../common/run_tool.h"
#include "../common/temp_dir.h"
#include "sim/ptu/ptu_simulator.h"

namespace {

namespace fs = std::filesystem;

const char* const kTools[] = {"hmc-calib",      "hmc-devices", "hmc-eval", "hmc-fake-rig",
                              "hmc-learn-skin", "hmc-oracle",  "hmc-ptu",  "hmc-ptu-sim",
                              "hmc-score-live", "hmc-synth",   "hmc-track"};

using Output = hmc::test_support::ToolOutput;
using hmc::test_support::slurp;

class ToolsCli : public ::testing::Test {
 protected:
  hmc::test_support::TempDir tmp_{"hmc_tools_cli_"};
  Output run(const std::string& tool, const std::vector<std::string>& args) {
    return hmc::test_support::run_tool(std::string(HMC_BINARY_DIR) + "/tools/" + tool, args,
                                       tmp_.path());
  }
};

// CLI11's own exit codes (105 for a bad value, 106 for a missing option, 109 for an unknown
// one) are not the 2 the README promises.
TEST_F(ToolsCli, EveryToolExits2ForAnUnknownOption) {
  for (const char* tool : kTools) {
    const Output r = run(tool, {"--no-such-option"});
    EXPECT_EQ(r.exit_code, 2) << tool << ": " << r.err;
    // CLI11 names a missing required option first, where a tool has one.
    EXPECT_NE(r.err.find("Run with --help for more information."), std::string::npos)
        << tool << ": " << r.err;
  }
}

TEST_F(ToolsCli, EveryToolsHelpListsItsExitCodes) {
  for (const char* tool : kTools) {
    const Output r = run(tool, {"--help"});
    EXPECT_EQ(r.exit_code, 0) << tool;
    EXPECT_NE(r.out.find("Exit codes:\n  0  "), std::string::npos) << tool << ": " << r.out;
    EXPECT_NE(r.out.find("\n  2  bad command line"), std::string::npos) << tool << ": " << r.out;
  }
}

// Every option says what it is: four of hmc-fake-rig's had an empty description.
TEST_F(ToolsCli, EveryOptionOfTheFakeRigHasADescription) {
  const Output r = run("hmc-fake-rig", {"--help"});
  ASSERT_EQ(r.exit_code, 0);
  for (const char* flag :
       {"--left-address", "--right-address", "--left-serial", "--right-serial"}) {
    const std::size_t at = r.out.find(std::string("  ") + flag + " TEXT");
    ASSERT_NE(at, std::string::npos) << flag << "\n" << r.out;
    const std::string line = r.out.substr(at, r.out.find('\n', at) - at);
    EXPECT_GT(line.find_first_not_of(' ', line.find("TEXT") + 4), line.find("TEXT") + 4) << line;
    EXPECT_NE(line.find("default"), std::string::npos) << line;
  }
}

// CLI11's Range lets NaN through (every comparison with NaN is false): --fps nan gave every
// timestamp INT64_MIN, --distance nan rendered at 2.5 m.
TEST_F(ToolsCli, NumberOptionsRejectNanNamingTheOption) {
  const std::string out = (tmp_.path() / "rec").string();
  for (const auto& [flag, value] : {std::pair{"--fps", "nan"}, std::pair{"--distance", "nan"},
                                    std::pair{"--duration", "inf"}, std::pair{"--fps", "30x"}}) {
    const Output r =
        run("hmc-synth", {"--procedural", "wave", "--frames", "2", flag, value, "--out", out});
    EXPECT_EQ(r.exit_code, 2) << flag << " " << value << ": " << r.err;
    EXPECT_NE(r.err.find(flag), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("is not a finite number"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(out)) << flag;
  }
  const Output ptu = run("hmc-ptu", {"--port", "/dev/null", "goto", "nan", "0"});
  EXPECT_EQ(ptu.exit_code, 2) << ptu.err;
  EXPECT_NE(ptu.err.find("'nan' is not a finite number"), std::string::npos) << ptu.err;
  EXPECT_EQ(ptu.err.find("limits"), std::string::npos) << ptu.err;
}

// CLI11 2.1 clamps an integer beyond int64 to INT64_MAX without a word.
TEST_F(ToolsCli, IntegerOptionsRejectOverflowAndFractions) {
  for (const char* seed : {"99999999999999999999", "-1", "1.5", "0x10"}) {
    const Output r =
        run("hmc-track", {"--config", "x.yaml", "--replay", "r", "--out", "o", "--seed", seed});
    EXPECT_EQ(r.exit_code, 2) << seed << ": " << r.err;
    EXPECT_NE(r.err.find("--seed"), std::string::npos) << r.err;
  }
  const Output big = run("hmc-track", {"--print-config", "--seed", "99999999999999999999"});
  EXPECT_NE(big.err.find("too large"), std::string::npos) << big.err;
}

// --square 0 meant "not given" and calibrated with the config's 0.025 m.
TEST_F(ToolsCli, CalibSquareOfZeroIsRefused) {
  const Output r = run("hmc-calib", {"--dir", tmp_.path().string(), "--board", "9x6", "--square",
                                     "0", "--out", (tmp_.path() / "rig.yaml").string()});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("--square"), std::string::npos) << r.err;
}

// A directory named as the config: "basic_filebuf::underflow error" naming no file, or an
// abort (hmc-track, hmc-eval: exit 134).
TEST_F(ToolsCli, ConfigThatIsADirectoryIsNamed) {
  const std::string dir = tmp_.path().string();
  const std::string rec = (tmp_.path() / "rec").string();
  const std::string out = (tmp_.path() / "out").string();
  const std::vector<std::pair<std::string, std::vector<std::string>>> runs = {
      {"hmc-track", {"--config", dir, "--replay", rec, "--out", out}},
      {"hmc-eval", {"--config", dir, rec, "--out", out}},
      {"hmc-oracle", {"--config", dir, "--replay", rec}},
      {"hmc-synth", {"--config", dir, "--procedural", "wave", "--frames", "2", "--out", rec}},
      {"hmc-calib", {"--config", dir, "--dir", dir, "--out", (tmp_.path() / "rig.yaml").string()}},
      {"hmc-ptu-sim", {"--config", dir}},
  };
  for (const auto& [tool, args] : runs) {
    const Output r = run(tool, args);
    EXPECT_EQ(r.exit_code, 2) << tool << ": " << r.err;
    EXPECT_NE(r.err.find(dir + ": YAML file is a directory"), std::string::npos)
        << tool << ": " << r.err;
    EXPECT_EQ(r.err.find("basic_filebuf"), std::string::npos) << tool << ": " << r.err;
  }
}

// --link on the user's file replaced it with a symlink and deleted it on exit.
TEST_F(ToolsCli, PtuSimLinkDoesNotReplaceAFile) {
  const fs::path keep = tmp_.path() / "keep.txt";
  std::ofstream(keep) << "precious\n";
  const Output r = run("hmc-ptu-sim", {"--link", keep.string()});
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find(keep.string() + " already exists"), std::string::npos) << r.err;
  EXPECT_EQ(slurp(keep), "precious\n");
}

// `status` right after start-up printed pan +0.0000 (the worker had not polled yet) while the
// unit was where an earlier `goto` left it.
TEST_F(ToolsCli, PtuStatusAfterGotoPrintsWhereTheUnitIs) {
  hmc::sim::PtuSimConfig config;
  config.link_path = (tmp_.path() / "ttyPTU").string();
  config.time_scale = 20.0;
  hmc::sim::PtuSimulator sim(config);
  const Output go = run("hmc-ptu", {"--port", config.link_path, "goto", "0.3", "0"});
  ASSERT_EQ(go.exit_code, 0) << go.err << go.out;
  const Output status = run("hmc-ptu", {"--port", config.link_path, "status"});
  ASSERT_EQ(status.exit_code, 0) << status.err;
  const std::string key = "position:   pan ";
  const std::size_t at = status.out.find(key);
  ASSERT_NE(at, std::string::npos) << status.out;
  EXPECT_NEAR(std::stod(status.out.substr(at + key.size())), 0.3, 0.002) << status.out;
}

// Found by tools/bad-inputs.py: each message named neither the input nor the option.
TEST_F(ToolsCli, BadInputsTheTableFoundAreNamed) {
  // "A subcommand is required" for a misspelt one.
  const Output ptu = run("hmc-ptu", {"--port", "/dev/null", "dance"});
  EXPECT_EQ(ptu.exit_code, 2) << ptu.err;
  EXPECT_NE(ptu.err.find("dance"), std::string::npos) << ptu.err;
  const Output none = run("hmc-ptu", {"--port", "/dev/null"});
  EXPECT_EQ(none.exit_code, 2) << none.err;
  EXPECT_NE(none.err.find("status, goto"), std::string::npos) << none.err;
  // "hmc-eval: stoi".
  const Output eval = run(
      "hmc-eval", {"--standard", "--out", (tmp_.path() / "e").string(), "--budgets", "100,abc"});
  EXPECT_EQ(eval.exit_code, 2) << eval.err;
  EXPECT_NE(eval.err.find("--budgets: bad count 'abc'"), std::string::npos) << eval.err;
  // "test pattern needs a positive size and frame count".
  const Output rig = run("hmc-fake-rig", {"--pattern", "0x0", "--duration", "1"});
  EXPECT_EQ(rig.exit_code, 1) << rig.err;
  EXPECT_NE(rig.err.find("--pattern wants a positive WxH"), std::string::npos) << rig.err;
  // An OpenCV assertion (adaptiveThreshold's blockSize) for a 10x10 picture.
  const fs::path tiny = tmp_.path() / "tiny.pgm";
  {
    std::ofstream pgm(tiny);
    pgm << "P2\n10 10\n255\n";
    for (int i = 0; i < 100; ++i) pgm << (i % 2 ? "255 " : "0 ");
  }
  const Output calib =
      run("hmc-calib", {"--left", tiny.string(), "--right", tiny.string(), "--board", "9x6",
                        "--out", (tmp_.path() / "rig.yaml").string()});
  EXPECT_EQ(calib.exit_code, 1) << calib.err;
  EXPECT_NE(calib.err.find("no board in tiny.pgm (10x10"), std::string::npos) << calib.err;
}

// hmc-ptu-sim as a program: it serves a PTU-D46 on a pty behind --link, hmc-ptu drives it there,
// and SIGTERM ends it with exit 0 and the link removed.
TEST_F(ToolsCli, PtuSimServesHmcPtuAndEndsCleanlyOnSigterm) {
  const fs::path link = tmp_.path() / "ttyPTU";
  const std::string sim = std::string(HMC_BINARY_DIR) + "/tools/hmc-ptu-sim";
  const fs::path log = tmp_.path() / "ptu-sim.log";
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    const std::string out = log.string();
    std::freopen(out.c_str(), "w", stdout);
    std::freopen(out.c_str(), "a", stderr);
    ::execl(sim.c_str(), sim.c_str(), "--link", link.c_str(), "--time-scale", "20",
            static_cast<char*>(nullptr));
    std::_Exit(127);
  }
  // The link appears once the pty is ready (the simulator's start-up, bounded here by 30 s).
  for (int i = 0; i < 3000 && !fs::is_symlink(link); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_TRUE(fs::is_symlink(link)) << slurp(log);
  const Output go = run("hmc-ptu", {"--port", link.string(), "goto", "0.3", "-0.1"});
  EXPECT_EQ(go.exit_code, 0) << go.err << go.out;
  const Output status = run("hmc-ptu", {"--port", link.string(), "status"});
  EXPECT_EQ(status.exit_code, 0) << status.err;
  const std::string key = "position:   pan ";
  const std::size_t at = status.out.find(key);
  EXPECT_NE(at, std::string::npos) << status.out;
  if (at != std::string::npos) {
    EXPECT_NEAR(std::stod(status.out.substr(at + key.size())), 0.3, 0.002) << status.out;
    const std::size_t tilt = status.out.find("tilt ", at);
    ASSERT_NE(tilt, std::string::npos) << status.out;
    EXPECT_NEAR(std::stod(status.out.substr(tilt + 5)), -0.1, 0.002) << status.out;
  }
  ASSERT_EQ(::kill(pid, SIGTERM), 0);
  int wstatus = 0;
  ASSERT_EQ(::waitpid(pid, &wstatus, 0), pid);
  EXPECT_TRUE(WIFEXITED(wstatus)) << slurp(log);
  EXPECT_EQ(WEXITSTATUS(wstatus), 0) << slurp(log);
  EXPECT_FALSE(fs::exists(fs::symlink_status(link))) << "the link outlived the simulator";
}

}  // namespace
