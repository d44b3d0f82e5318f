#!/usr/bin/env bash
# Tracker speed and accuracy over particle counts, processing sizes and thread counts.
#   tools/bench-track.sh [RECORDING] [--quick]
# RECORDING defaults to out/bench/wave-plain-300 (generated with hmc-synth at 640x480 if missing).
# Prints one line per run: particles, processing size, threads, fps, latency p50/p99 (ms),
# mean RMS (cm). Every run is --every-frame, so RMS figures are reproducible; fps depends on the
# machine and its load (run it on an otherwise idle machine).
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${HMC_BUILD_DIR:-$root/build/release}"
recording=""
quick=0
for arg in "$@"; do
  case "$arg" in
    --quick) quick=1 ;;
    *) recording="$arg" ;;
  esac
done
if [[ -z "$recording" ]]; then
  recording="$root/out/bench/wave-plain-300"
  if [[ ! -f "$recording/frames.csv" ]]; then
    mkdir -p "$root/out/bench"
    "$build/tools/hmc-synth" --procedural wave --frames 300 --scene plain --out "$recording"
  fi
fi

particles=(100 200 400 1000 2000 4000)
sizes=(320x240 640x480 160x120)
threads=(1 2)
if [[ $quick == 1 ]]; then
  particles=(100 400 1000)
  sizes=(320x240)
fi

out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
printf '%-10s %-9s %-8s %8s %9s %9s %9s\n' particles size threads fps p50_ms p99_ms rms_cm
run() {
  local n="$1" size="$2" t="$3"
  local w="${size%x*}" h="${size#*x}"
  "$build/tools/hmc-track" --config "$root/config/default.yaml" --replay "$recording" \
    --out "$out/run" --every-frame --particles "$n" --threads "$t" \
    --set "run.processing_width=$w" --set "run.processing_height=$h" \
    --set log.console=false > /dev/null
  python3 - "$out/run/summary.json" "$n" "$size" "$t" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
rms = s["rms"]["mean_m"] * 100 if s["rms"] else float("nan")
print(f'{sys.argv[2]:<10} {sys.argv[3]:<9} {sys.argv[4]:<8} {s["fps"]:8.1f} '
      f'{s["latency_ms"]["p50"]:9.1f} {s["latency_ms"]["p99"]:9.1f} {rms:9.1f}')
PY
}
for n in "${particles[@]}"; do run "$n" 320x240 2; done
for size in "${sizes[@]:1}"; do run 400 "$size" 2; done
for t in "${threads[@]}"; do run 400 320x240 "$t"; done
