#!/usr/bin/env bash
# The whole ctest, RUNS times in a row (default 2), each with `stress-ng --cpu CPUS` (default
# 2) running beside it: the tests assert behaviour, not the machine's speed, so a busy machine
# must not fail them. Prints one line per run and a summary; exits 1 if any run failed.
#
#   tools/ci-under-load.sh [--build DIR] [--runs N] [--cpus N] [-- extra ctest arguments]
#
# DIR defaults to build/release (the release preset); it must be built. Each run's ctest
# output goes to DIR/ci-under-load-K.log. Needs stress-ng (tools/install-deps.sh installs it).
set -euo pipefail
cd "$(dirname "$0")/.."

build=build/release
runs=2
cpus=2
ctest_args=()
while [[ $# -gt 0 ]]; do
  case "$1" in
    --build) build=$2; shift 2 ;;
    --runs) runs=$2; shift 2 ;;
    --cpus) cpus=$2; shift 2 ;;
    --) shift; ctest_args=("$@"); break ;;
    -h|--help) sed -n '2,10p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "ci-under-load: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done
if ! command -v stress-ng > /dev/null; then
  echo "ci-under-load: stress-ng is not installed (apt-get install stress-ng)" >&2
  exit 2
fi
if [[ ! -f "$build/CTestTestfile.cmake" ]]; then
  echo "ci-under-load: $build holds no configured build (cmake --preset release first)" >&2
  exit 2
fi

stress_pid=
stop_stress() {
  if [[ -n "$stress_pid" ]]; then
    kill "$stress_pid" 2> /dev/null || true
    wait "$stress_pid" 2> /dev/null || true
    stress_pid=
  fi
}
trap stop_stress EXIT

failed_runs=0
for ((run = 1; run <= runs; run++)); do
  log="$build/ci-under-load-$run.log"
  stress-ng --cpu "$cpus" --quiet &
  stress_pid=$!
  start=$(date +%s)
  status=0
  ctest --test-dir "$build" -j2 --output-on-failure "${ctest_args[@]}" > "$log" 2>&1 || status=$?
  seconds=$(($(date +%s) - start))
  stop_stress
  summary=$(grep -E '^[0-9]+% tests passed' "$log" | tail -1 || true)
  if [[ $status -eq 0 ]]; then
    echo "run $run of $runs: passed in ${seconds} s beside stress-ng --cpu $cpus: ${summary}"
  else
    failed_runs=$((failed_runs + 1))
    echo "run $run of $runs: FAILED in ${seconds} s beside stress-ng --cpu $cpus: ${summary:-ctest exit $status} (see $log)"
    grep -E '^\s+[0-9]+ - .*\((Failed|Timeout|SEGFAULT|Subprocess aborted|Exception)' "$log" | sed 's/^/  /' || true
  fi
done
echo "ci-under-load: $((runs - failed_runs)) of $runs runs passed under stress-ng --cpu $cpus"
[[ $failed_runs -eq 0 ]]
