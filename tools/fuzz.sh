#!/usr/bin/env bash
# Builds the libFuzzer targets of fuzz/ with clang (ASan + UBSan, HMC_FUZZ=ON) in its own build
# folder and runs each for N seconds on a copy of its seed corpus (fuzz/corpus/<target>/).
# Crash, leak, timeout and out-of-memory inputs are saved under <build>/crashes/<target>/ and
# listed (libFuzzer stops a target at its first finding, so C counts at most one per target;
# replay one with `<build>/fuzz/fuzz_<target> FILE`). Ends with the line
# `fuzz: T targets, S s, C crashes` (S: the fuzzing time, build excluded); exits 1 when C > 0,
# 2 for a usage or build error.
#
#   tools/fuzz.sh [--seconds N] [--build DIR] [--only NAME[,NAME...]]
#
# --seconds N   fuzzing time per target (default 10)
# --build DIR   build folder (default build/fuzz of the source tree)
# --only NAMES  run only these targets (config, rig, frames_csv, truth_csv, bvh, poses_jsonl,
#               ptu_reply, pixel_convert)
# Needs clang and libFuzzer (Debian: clang, libclang-rt-14-dev; tools/install-deps.sh).
set -euo pipefail

src="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
seconds=10
build="$src/build/fuzz"
only=""
all_targets=(config rig frames_csv truth_csv bvh poses_jsonl ptu_reply pixel_convert)

usage() {
  sed -n '2,16p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//' >&2
  exit 2
}
while (($#)); do
  case "$1" in
    --seconds) [[ $# -ge 2 && $2 =~ ^[1-9][0-9]*$ ]] || usage; seconds=$2; shift 2 ;;
    --build) [[ $# -ge 2 ]] || usage; build=$2; shift 2 ;;
    --only) [[ $# -ge 2 ]] || usage; only=$2; shift 2 ;;
    -h | --help) usage ;;
    *) echo "fuzz.sh: unknown argument '$1'" >&2; usage ;;
  esac
done

targets=()
if [[ -n $only ]]; then
  IFS=, read -ra wanted <<<"$only"
  for w in "${wanted[@]}"; do
    found=0
    for t in "${all_targets[@]}"; do [[ $t == "$w" ]] && found=1; done
    ((found)) || { echo "fuzz.sh: no target '$w' (${all_targets[*]})" >&2; exit 2; }
    targets+=("$w")
  done
else
  targets=("${all_targets[@]}")
fi

cxx=$(command -v clang++ || command -v clang++-14 || true)
if [[ -z $cxx ]]; then
  echo "fuzz.sh: clang++ not found (tools/install-deps.sh installs clang and libclang-rt-14-dev)" >&2
  exit 2
fi
launcher=()
if command -v ccache >/dev/null; then
  launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
  export CCACHE_BASEDIR="${CCACHE_BASEDIR:-$(dirname "$src")}"
fi
generator=()
command -v ninja >/dev/null && generator=(-G Ninja)
jobs=$(nproc)

t0=$(date +%s)
mkdir -p "$(dirname "$build")"  # a fresh clone has no build/ for the configure log
if [[ ! -f $build/CMakeCache.txt ]]; then
  cmake -S "$src" -B "$build" "${generator[@]}" -DCMAKE_CXX_COMPILER="$cxx" "${launcher[@]}" \
    -DCMAKE_BUILD_TYPE=RelWithDebInfo -DHMC_FUZZ=ON -DHMC_BUILD_TESTS=OFF \
    -DHMC_BUILD_BENCH=OFF >"$build.configure.log" 2>&1 ||
    { cat "$build.configure.log" >&2; echo "fuzz.sh: configure failed" >&2; exit 2; }
fi
build_targets=()
for t in "${targets[@]}"; do build_targets+=("fuzz_$t"); done
if ! cmake --build "$build" -j"$jobs" --target "${build_targets[@]}" >"$build/fuzz-build.log" 2>&1; then
  tail -40 "$build/fuzz-build.log" >&2
  echo "fuzz.sh: build failed (log: $build/fuzz-build.log)" >&2
  exit 2
fi
t1=$(date +%s)
echo "fuzz.sh: built ${#targets[@]} targets in $((t1 - t0)) s"

export ASAN_OPTIONS="${ASAN_OPTIONS:-verify_asan_link_order=0}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
crashes=0
fuzz_seconds=0
for t in "${targets[@]}"; do
  corpus="$build/runs/$t/corpus"
  artifacts="$build/crashes/$t"
  rm -rf "$corpus"
  mkdir -p "$corpus" "$artifacts"
  cp "$src/fuzz/corpus/$t/"* "$corpus/"
  log="$build/runs/$t/fuzz.log"
  s0=$(date +%s)
  set +e
  "$build/fuzz/fuzz_$t" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
    -max_len=65536 -print_final_stats=1 -artifact_prefix="$artifacts/" "$corpus" >"$log" 2>&1 &
  pid=$!
  wait "$pid"
  rc=$?
  set -e
  rm -f /tmp/hmc-fuzz-"$pid"-*
  s1=$(date +%s)
  fuzz_seconds=$((fuzz_seconds + s1 - s0))
  runs=$(grep -o '^stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo '?')
  found=$(find "$artifacts" -newer "$corpus" -type f \( -name 'crash-*' -o -name 'leak-*' \
    -o -name 'timeout-*' -o -name 'oom-*' -o -name 'slow-unit-*' \) | sort)
  n=0
  [[ -n $found ]] && n=$(wc -l <<<"$found")
  if ((rc != 0 && n == 0)); then n=1; found="(no input saved; exit $rc)"; fi
  if ((n > 0)); then
    crashes=$((crashes + n))
    echo "fuzz.sh: $t: $n crash(es) in $((s1 - s0)) s ($runs runs); log $log"
    while read -r f; do echo "fuzz.sh:   $f"; done <<<"$found"
    grep -m1 -E '^(==[0-9]+==ERROR|SUMMARY|.*runtime error|terminate called|.*uncaught)' "$log" |
      sed 's/^/fuzz.sh:   /' || true
  else
    echo "fuzz.sh: $t: ok in $((s1 - s0)) s ($runs runs)"
  fi
done

echo "fuzz: ${#targets[@]} targets, $fuzz_seconds s, $crashes crashes"
((crashes == 0))
