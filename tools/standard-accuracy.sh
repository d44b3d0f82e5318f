#!/usr/bin/env bash
# The standard-set accuracy figure of issue 6: mean RMS per joint of hmc-track with the default
# config on the four standard sequences, over tracker seeds.
#   tools/standard-accuracy.sh [--seeds FIRST-LAST] [--frames N] [--jobs J] [--out DIR] [--set k=v ...]
# --seeds   tracker seeds (default 1-8)
# --frames  frames per sequence (default 0: the whole clips `hmc-synth --standard` writes; the
#           README's 90-frame figures use --frames 90)
# --jobs    runs in parallel, each with --threads 1, which gives the same poses as any count
#           (default: cores)
# --out     where the recordings and runs go (default out/standard-accuracy); recordings are
#           generated once with hmc-synth and reused
# --set     passed on to hmc-track (repeatable)
# Prints each run, then per sequence and overall: mean, median, min and max of the runs' mean
# RMS per joint (summary.json rms.mean_m), cm. Runs are --every-frame, so figures reproduce.
set -euo pipefail

# shellcheck source=tools/common.sh
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"  # sets repo and the default build
root="$repo"
seeds="1-8"
frames=0
parallel="$(nproc)"
out="$root/out/standard-accuracy"
sets=()
while [[ $# -gt 0 ]]; do
  case "$1" in
    --seeds) seeds="$2"; shift 2 ;;
    --frames) frames="$2"; shift 2 ;;
    --jobs) parallel="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    --set) sets+=(--set "$2"); shift 2 ;;
    *) echo "standard-accuracy.sh: unknown argument '$1' (see the usage at the top of $0)" >&2
       exit 2 ;;
  esac
done
if [[ ! "$seeds" =~ ^([0-9]+)-([0-9]+)$ ]]; then
  echo "standard-accuracy.sh: --seeds takes FIRST-LAST, e.g. 1-8 (got '$seeds')" >&2
  exit 2
fi
first="${BASH_REMATCH[1]}"
last="${BASH_REMATCH[2]}"
need_built standard-accuracy.sh "$build" tools/hmc-synth tools/hmc-track

recordings="$out/recordings-$frames"
if [[ ! -f "$recordings/.complete" ]]; then
  mkdir -p "$recordings"
  # 0 leaves hmc-synth's own length: the whole clips (300, 559, 300 and 300 frames).
  limit=()
  if [[ "$frames" != 0 ]]; then limit=(--standard-frames "$frames"); fi
  "$build/tools/hmc-synth" --standard "${limit[@]}" --out "$recordings" >&2
  touch "$recordings/.complete"
fi
sequences=()
for d in "$recordings"/*/; do sequences+=("$(basename "$d")"); done

runs="$out/runs-$frames"
rm -rf "$runs"
mkdir -p "$runs"
failed=0
run_one() {
  local sequence="$1" seed="$2"
  if ! "$build/tools/hmc-track" --config "$root/config/default.yaml" \
      --replay "$recordings/$sequence" --out "$runs/$sequence.$seed" --every-frame \
      --threads 1 --seed "$seed" --set log.console=false "${sets[@]}" \
      > "$runs/$sequence.$seed.log" 2>&1; then
    echo "standard-accuracy.sh: hmc-track failed on $sequence, seed $seed; see" \
         "$runs/$sequence.$seed.log" >&2
    return 1
  fi
}
for sequence in "${sequences[@]}"; do
  for seed in $(seq "$first" "$last"); do
    run_one "$sequence" "$seed" &
    if (( $(jobs -rp | wc -l) >= parallel )); then wait -n || failed=1; fi
  done
done
while (( $(jobs -rp | wc -l) > 0 )); do wait -n || failed=1; done
wait || failed=1
if [[ $failed == 1 ]]; then
  echo "standard-accuracy.sh: some runs failed (above); no figure printed" >&2
  exit 1
fi

python3 - "$runs" "$frames" <<'PY'
import glob, json, os, statistics, sys
runs, frames = sys.argv[1], int(sys.argv[2])
per = {}
def run_key(path):
    sequence, seed = os.path.basename(os.path.dirname(path)).rsplit(".", 1)
    return sequence, int(seed)
for path in sorted(glob.glob(os.path.join(runs, "*", "summary.json")), key=run_key):
    sequence, seed = run_key(path)
    s = json.load(open(path))
    rms = s["rms"]["mean_m"] * 100
    per.setdefault(sequence, []).append(rms)
    print(f"{sequence:<22} seed {seed:>3}  frames {s['frames_processed']:>4}  {rms:6.2f} cm")
def line(name, values):
    print(f"{name:<22} runs {len(values):>3}  mean {statistics.mean(values):6.2f}  "
          f"median {statistics.median(values):6.2f}  min {min(values):6.2f}  "
          f"max {max(values):6.2f} cm")
print(f"\nmean RMS per joint, default config, {'whole clips' if frames == 0 else f'first {frames} frames'}")
for sequence, values in sorted(per.items()):
    line(sequence, values)
line("standard set", [v for values in per.values() for v in values])
PY
