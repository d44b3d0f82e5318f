// hmc-ptu-sim: a PTU-D46 simulator on a pseudo-terminal, for bench work without hardware.
//
//   hmc-ptu-sim [--link /tmp/ttyPTU] [--config sim.yaml] [--set key=value]...
//               [--time-scale F] [--reset-on-start]
//
// Prints the pty path (and the link) on stdout, then serves until SIGINT or SIGTERM, and
// prints the unit's counters on the way out. Point a driver at the printed path, e.g.
//   hmc-ptu --port /tmp/ttyPTU status
#include <fmt/core.h>

#include <CLI/CLI.hpp>
#include <csignal>
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include "cli.h"
#include "core/config.h"
#include "sim/ptu/ptu_simulator.h"

int main(int argc, char** argv) {
  CLI::App app{"PTU-D46 pan-tilt unit simulator on a pseudo-terminal"};
  std::string config_file;
  std::vector<std::string> sets;
  std::string link;
  double time_scale = 0.0;
  bool reset_on_start = false;
  app.add_option("--config", config_file, "YAML file with simulator settings (PtuSimConfig)");
  app.add_option("--set", sets, "override a setting, e.g. --set pan_max=2000");
  app.add_option("--link", link, "symlink to create to the pty (survives unplug/replug)");
  app.add_option("--time-scale", time_scale, "unit seconds per host second (faster motion)")
      ->check(hmc::cli::number(0.01, 1000.0));
  app.add_flag("--reset-on-start", reset_on_start, "print the banner and reset as at power-up");
  hmc::cli::exit_codes(app, {{0, "stopped by SIGINT or SIGTERM"},
                             {1, "the pty or the link cannot be made"},
                             {2, "bad command line or config"}});
  if (const auto rc = hmc::cli::parse(app, argc, argv)) return *rc;

  // Block the stop signals before any thread starts, so only sigwait() below sees them.
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGINT);
  sigaddset(&stop_signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);

  try {
    auto config = hmc::config::load<hmc::sim::PtuSimConfig>(config_file, sets);
    if (!link.empty()) config.link_path = link;
    if (time_scale > 0.0) config.time_scale = time_scale;
    if (reset_on_start) config.reset_on_start = true;
    hmc::sim::PtuSimulator sim(config);
    fmt::print("pty: {}\n", sim.slave_path());
    if (!config.link_path.empty()) fmt::print("link: {}\n", config.link_path);
    fmt::print("resolution: {} arc-sec/position, pan [{}, {}], tilt [{}, {}] positions\n",
               config.resolution_arcsec, config.pan_min, config.pan_max, config.tilt_min,
               config.tilt_max);
    std::fflush(stdout);
    int signal = 0;
    sigwait(&stop_signals, &signal);
    const hmc::sim::SimCounters c = sim.counters();
    const hmc::sim::SimAngles a = sim.angles();
    fmt::print(
        "stopped by signal {}: {} commands, {} error replies, {} resets, {} bytes in, {} out; "
        "pan {} tilt {} positions\n",
        signal, c.commands, c.error_replies, c.resets, c.bytes_in, c.bytes_out, a.pan_pos,
        a.tilt_pos);
  } catch (const hmc::config::ConfigError& e) {
    fmt::print(stderr, "hmc-ptu-sim: bad config: {}\n", e.what());
    return hmc::cli::kExitUsage;
  } catch (const std::exception& e) {
    fmt::print(stderr, "hmc-ptu-sim: {}\n", e.what());
    return hmc::cli::kExitRuntime;
  }
  return 0;
}
