#!/usr/bin/env bash
# Tracker speed over particle counts, threads and processing sizes, and what a particle costs.
#   tools/bench-track.sh [RECORDING] [--quick] [--build DIR]
# RECORDING defaults to out/bench/wave-plain-300-zst: 300 frames of a waving person at 640x480
# in raw.zst (made with hmc-synth if missing; raw.zst so that decoding does not set the pace).
# Every run is --every-frame with the default config, so the RMS figures are reproducible; the
# speed depends on the machine and its load (run it on an otherwise idle machine).
#
# Prints:
#  1. fps against particles (100..4000, per layer of the default two-layer filter) and threads
#     (1, 2), with the latency p50/p99 and the RMS;
#  2. the cost per particle: a least-squares line through the mean frame time (1/fps) against
#     the particle count, per thread count: its slope is the time one particle (both layers:
#     proposal, forward kinematics, projection, every cue's score, resampling) adds to a frame,
#     its intercept what a frame costs without particles (decoding, cue images, proposals);
#  3. fps and RMS at 1000 particles for processing sizes 320x240, 480x360 and 640x480.
# --quick runs 100, 400, 1000 particles and the default size only.
set -euo pipefail

# shellcheck source=tools/common.sh
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"  # sets repo and the default build
root="$repo"
recording=""
quick=0
while (($#)); do
  case "$1" in
    --quick) quick=1; shift ;;
    --build) [[ $# -ge 2 ]] || { echo "bench-track: --build needs a directory" >&2; exit 2; }
      build="$2"; shift 2 ;;
    -h|--help) sed -n '2,17p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
    -*) echo "bench-track: unknown option $1 (see --help)" >&2; exit 2 ;;
    *) recording="$1"; shift ;;
  esac
done
need_built bench-track "$build" tools/hmc-track tools/hmc-synth
if [[ -z "$recording" ]]; then
  recording="$root/out/bench/wave-plain-300-zst"
  if [[ ! -f "$recording/frames.csv" ]]; then
    mkdir -p "$root/out/bench"
    "$build/tools/hmc-synth" --procedural wave --frames 300 --scene plain \
      --set recorder.image_format=raw.zst --out "$recording" > /dev/null
  fi
fi
if [[ ! -f "$recording/frames.csv" ]]; then
  echo "bench-track: $recording is not a recording (no frames.csv)" >&2
  exit 2
fi

particles=(100 200 400 1000 2000 4000)
threads=(1 2)
sizes=(320x240 480x360 640x480)
if [[ $quick == 1 ]]; then
  particles=(100 400 1000)
  sizes=(320x240)
fi

out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
results="$out/results.tsv"
: > "$results"
run() {
  local n="$1" size="$2" t="$3"
  local w="${size%x*}" h="${size#*x}"
  "$build/tools/hmc-track" --config "$root/config/default.yaml" --replay "$recording" \
    --out "$out/run" --every-frame --particles "$n" --threads "$t" \
    --set "run.processing_width=$w" --set "run.processing_height=$h" \
    --set log.console=false > /dev/null
  /usr/bin/python3 - "$out/run/summary.json" "$n" "$size" "$t" "$results" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
rms = s["rms"]["mean_m"] * 100 if s["rms"] else float("nan")
n, size, t = sys.argv[2:5]
print(f'{n:<10} {size:<9} {t:<8} {s["fps"]:8.1f} '
      f'{s["latency_ms"]["p50"]:9.1f} {s["latency_ms"]["p99"]:9.1f} {rms:9.1f}')
with open(sys.argv[5], "a") as f:
    f.write(f'{n}\t{size}\t{t}\t{s["fps"]}\n')
PY
}
header() { printf '%-10s %-9s %-8s %8s %9s %9s %9s\n' particles size threads fps p50_ms p99_ms rms_cm; }

echo "== fps against particles and threads ($(basename "$recording"), processing 320x240)"
header
for t in "${threads[@]}"; do
  for n in "${particles[@]}"; do run "$n" 320x240 "$t"; done
done

echo "== cost per particle (least squares of the frame time 1/fps against particles)"
/usr/bin/python3 - "$results" <<'PY'
import sys
rows = [l.split("\t") for l in open(sys.argv[1]) if l.strip()]
for t in sorted({r[2] for r in rows}):
    pts = [(int(r[0]), 1000.0 / float(r[3])) for r in rows if r[2] == t and r[1] == "320x240"]
    n = len(pts)
    mx = sum(p[0] for p in pts) / n
    my = sum(p[1] for p in pts) / n
    sxx = sum((p[0] - mx) ** 2 for p in pts)
    slope = sum((p[0] - mx) * (p[1] - my) for p in pts) / sxx
    intercept = my - slope * mx
    worst = max(abs(p[1] - (intercept + slope * p[0])) for p in pts)
    print(f"threads {t}: {slope * 1000:.2f} us per particle per frame, "
          f"{intercept:.2f} ms per frame without particles (worst residual {worst:.2f} ms)")
PY

echo "== processing sizes at 1000 particles, 2 threads"
header
for size in "${sizes[@]}"; do run 1000 "$size" 2; done
