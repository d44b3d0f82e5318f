#!/usr/bin/env bash
# hmc's SIR filter step against Orocos BFL's bootstrap filter set up the same way (diagonal
# random walk, same likelihood, multinomial resampling; bench/pf_bfl_bench.cc), per N.
#   tools/bench-bfl.sh [REPETITIONS]   (default 5)
# Every row is repeated in random order (so a load change on a shared machine hits both
# filters alike) and the table gives the median CPU time per step on one thread and BFL's
# time over hmc's. The correctness side is tests/pf/bfl_kalman_test.cc (pf_bfl_test).
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${HMC_BUILD_DIR:-$root/build/release}"
reps="${1:-5}"
bench="$build/bench/pf_bfl_bench"
if [[ ! -x "$bench" ]]; then
  echo "bench-bfl: $bench is missing; build it (needs liborocos-bfl-dev):" \
    "cmake --build $build --target pf_bfl_bench" >&2
  exit 1
fi
echo "load average before: $(cut -d' ' -f1-3 /proc/loadavg), $(nproc) cores"
# The library's preamble goes to a log, shown if the bench fails; the per-row lines are cut.
log="$(mktemp)"
trap 'rm -f "$log"' EXIT
if ! "$bench" --benchmark_repetitions="$reps" --benchmark_enable_random_interleaving=true \
  --benchmark_report_aggregates_only=true --benchmark_min_time=0.2 2>"$log" |
  sed -n '/^CPU time per filter step/,$p'; then
  cat "$log" >&2
  exit 1
fi
echo "load average after: $(cut -d' ' -f1-3 /proc/loadavg)"
