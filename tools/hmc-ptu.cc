// hmc-ptu: bench tool for a FLIR / Directed Perception PTU-D46/E46 (or hmc-ptu-sim).
//
//   hmc-ptu --port DEV [--baud B] status
//   hmc-ptu --port DEV goto PAN TILT        (radians; waits until there)
//   hmc-ptu --port DEV speed PAN TILT       (rad/s)
//   hmc-ptu --port DEV halt | reset
//
// Positive pan turns right, positive tilt up. Exit status 0 on success, 1 on failure, 2 for a
// bad command line or --baud.
#include <fmt/core.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <string>

#include "cli.h"
#include "drivers/ptu/flir_ptu.h"

namespace {

using hmc::drivers::CommandResult;
using hmc::drivers::FlirPtu;
using hmc::drivers::PanTiltCommand;
using hmc::drivers::PanTiltState;
using hmc::drivers::PanTiltStats;

void print_status(const FlirPtu& ptu) {
  const auto s = ptu.state();
  const auto l = ptu.limits();
  const auto st = ptu.stats();
  fmt::print("port:       {}\n", ptu.config().port);
  fmt::print("connected:  {}\n", s.connected ? "yes" : "no");
  if (s.valid) {
    fmt::print("position:   pan {:+.4f} rad  tilt {:+.4f} rad\n", s.pan_rad, s.tilt_rad);
  } else {
    fmt::print("position:   unknown (no measurement from the unit yet)\n");
  }
  fmt::print("target:     pan {:+.4f} rad  tilt {:+.4f} rad\n", s.pan_target_rad,
             s.tilt_target_rad);
  fmt::print("speed:      pan {:.4f} rad/s  tilt {:.4f} rad/s\n", s.pan_speed_rad_s,
             s.tilt_speed_rad_s);
  fmt::print("limits:     pan [{:+.4f}, {:+.4f}] rad  tilt [{:+.4f}, {:+.4f}] rad\n", l.pan_min_rad,
             l.pan_max_rad, l.tilt_min_rad, l.tilt_max_rad);
  fmt::print("max speed:  pan {:.4f} rad/s  tilt {:.4f} rad/s\n", l.pan_speed_max_rad_s,
             l.tilt_speed_max_rad_s);
  fmt::print("resolution: pan {:.3e} rad  tilt {:.3e} rad\n", l.pan_resolution_rad,
             l.tilt_resolution_rad);
  fmt::print("counters:   sent {} timeouts {} retries {} errors {} garbage {} B reopens {}\n",
             st.commands_sent, st.timeouts, st.retries, st.error_replies, st.garbage_bytes,
             st.reopens);
}

bool queued(CommandResult r, const std::string& what) {
  if (r == CommandResult::kQueued) return true;
  fmt::print(stderr, "hmc-ptu: {} refused: {}\n", what,
             r == CommandResult::kRefused ? "beyond the unit's limits (see 'status')"
                                          : "the unit is not ready");
  return false;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Query and move a FLIR PTU-D46/E46 pan-tilt unit (radians)"};
  // At most one, checked below: with require_subcommand(1) CLI11 answered a misspelt one
  // ("dance") with "A subcommand is required", naming neither it nor the known ones.
  app.require_subcommand(0, 1);
  hmc::drivers::PtuConfig config;
  double timeout_s = 30.0;
  app.add_option("--port", config.port, "serial device, e.g. /dev/ttyUSB0")->required();
  app.add_option("--baud", config.baud, "line speed, bit/s (the unit ships at 9600)");
  app.add_option("--timeout", timeout_s, "longest wait for a move or reset, s")
      ->check(hmc::cli::number(0.1, 3600.0));
  auto* status = app.add_subcommand("status", "print position, limits and counters");
  double pan = 0.0, tilt = 0.0;
  auto* go = app.add_subcommand("goto", "move to PAN TILT (rad) and wait until there");
  go->add_option("pan", pan, "rad")->required()->check(hmc::cli::number());
  go->add_option("tilt", tilt, "rad")->required()->check(hmc::cli::number());
  double pan_speed = 0.0, tilt_speed = 0.0;
  auto* speed = app.add_subcommand("speed", "set the speeds PAN TILT (rad/s)");
  speed->add_option("pan", pan_speed, "rad/s")->required()->check(hmc::cli::number());
  speed->add_option("tilt", tilt_speed, "rad/s")->required()->check(hmc::cli::number());
  auto* halt = app.add_subcommand("halt", "stop both axes");
  auto* reset = app.add_subcommand("reset", "reset (recalibrate) the unit");
  hmc::cli::exit_codes(app, {{0, "done"},
                             {1, "failure (no unit on the port, a refused or unfinished move)"},
                             {2, "bad command line (or --baud)"}});
  if (const auto rc = hmc::cli::parse(app, argc, argv)) return *rc;
  if (app.get_subcommands().empty()) {
    std::fprintf(stderr,
                 "hmc-ptu: a subcommand is required: status, goto, speed, halt or reset\n"
                 "Run with --help for more information.\n");
    return hmc::cli::kExitUsage;
  }

  try {
    config.reset_timeout_ms = static_cast<int>(timeout_s * 1000);
    FlirPtu ptu(config);
    const auto timeout = std::chrono::milliseconds(static_cast<int64_t>(timeout_s * 1000));
    if (*go) {
      if (!queued(ptu.move_to(pan, tilt), "goto")) return 1;
      const auto l = ptu.limits();
      const bool there = ptu.wait_for(
          [&](const PanTiltState& s, const PanTiltStats&) {
            return s.valid &&
                   std::abs(s.pan_rad - s.pan_target_rad) <= 1.5 * l.pan_resolution_rad &&
                   std::abs(s.tilt_rad - s.tilt_target_rad) <= 1.5 * l.tilt_resolution_rad &&
                   std::abs(s.pan_target_rad - pan) <= l.pan_resolution_rad &&
                   std::abs(s.tilt_target_rad - tilt) <= l.tilt_resolution_rad;
          },
          timeout);
      if (!there) {
        fmt::print(stderr, "hmc-ptu: not at the target after {} s\n", timeout_s);
        print_status(ptu);
        return 1;
      }
    } else if (*speed) {
      if (!queued(ptu.set_speed(pan_speed, tilt_speed), "speed")) return 1;
    } else if (*halt) {
      if (!queued(ptu.command(PanTiltCommand::halt()), "halt")) return 1;
    } else if (*reset) {
      if (!queued(ptu.command(PanTiltCommand::reset()), "reset")) return 1;
      if (!ptu.wait_for(
              [](const PanTiltState&, const PanTiltStats& st) { return st.resets_seen > 0; },
              timeout)) {
        fmt::print(stderr, "hmc-ptu: the reset did not finish within {} s\n", timeout_s);
        return 1;
      }
    }
    if (!ptu.wait_idle(timeout)) {
      fmt::print(stderr, "hmc-ptu: the unit is still busy after {} s\n", timeout_s);
      return 1;
    }
    // Right after start-up the worker has not polled yet: the position would print as 0.
    if (!ptu.wait_for([](const PanTiltState& s, const PanTiltStats&) { return s.valid; },
                      timeout)) {
      fmt::print(stderr, "hmc-ptu: no position from the unit within {} s\n", timeout_s);
      print_status(ptu);
      return 1;
    }
    if (*status || *go || *halt || *reset) print_status(ptu);
  } catch (const hmc::config::ConfigError& e) {
    fmt::print(stderr, "hmc-ptu: {}\n", e.what());
    return hmc::cli::kExitUsage;
  } catch (const std::exception& e) {
    fmt::print(stderr, "hmc-ptu: {}\n", e.what());
    return 1;
  }
  return 0;
}
