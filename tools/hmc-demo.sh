#!/usr/bin/env bash
# The README's demo: track a built-in procedural sequence and print the final table.
# Installs nothing; expects a built tree (default build/release, or $HMC_BUILD_DIR).
#   tools/hmc-demo.sh [--frames N] [--motion wave|reach|...] [--scene plain|cluttered|table] [extra hmc-track options...]
# Generates out/demo/<motion>-<scene>-<frames>/ with hmc-synth if it is not there yet, runs hmc-track
# on it with config/default.yaml, and writes out/demo/track/ (poses.jsonl, summary.json,
# overlay.avi, trace.json, hmc-track.log).
set -euo pipefail

# shellcheck source=tools/common.sh
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"  # sets repo and the default build
root="$repo"
frames=150
motion=wave
scene=plain
extra=()
while [[ $# -gt 0 ]]; do
  case "$1" in
    --frames) frames="$2"; shift 2 ;;
    --motion) motion="$2"; shift 2 ;;
    --scene) scene="$2"; shift 2 ;;
    *) extra+=("$1"); shift ;;
  esac
done

synth="$build/tools/hmc-synth"
track="$build/tools/hmc-track"
need_built hmc-demo "$build" tools/hmc-synth tools/hmc-track

out="$root/out/demo"
recording="$out/$motion-$scene-$frames"
if [[ ! -f "$recording/frames.csv" ]]; then
  echo "hmc-demo: generating $recording ($frames frames of procedural '$motion')"
  rm -rf "$recording"
  mkdir -p "$out"
  "$synth" --procedural "$motion" --frames "$frames" --scene "$scene" --out "$recording"
fi

result="$out/track"
rm -rf "$result"
"$track" --config "$root/config/default.yaml" --replay "$recording" --out "$result" \
  --overlay "$result/overlay.avi" --trace "$result/trace.json" \
  --set log.console=false "${extra[@]}"
echo
echo "  recording: $recording"
echo "  overlay video: $result/overlay.avi   trace (chrome://tracing, ui.perfetto.dev): $result/trace.json"
echo "  log: $result/hmc-track.log"
