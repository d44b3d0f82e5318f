#!/usr/bin/env bash
# A replay soak (issue 28, flat memory): `hmc-track --replay REC --every-frame` with
# replay.loop=true plays a short recording over and over until --max-frames ends the run after
# --frames frames. Every --every seconds the tracker's resident memory (VmRSS), peak (VmHWM),
# open file descriptors and threads are read from /proc, with the frames processed so far from
# its live view (--http on a free loopback port, /status.json), into OUT/samples.csv.
#
#   tools/soak-replay.sh [--frames N] [--particles P] [--size WxH] [--every S] [--recording REC]
#                        [--out DIR] [--build DIR] [--keep-poses]
#
# --frames N      frames to process (default 1000000)
# --particles P   particles per layer (default 100)
# --size WxH      the recording's and the processing image size (default 160x120)
# --every S       sampling interval, s (default 5; at most 1 until the baseline)
# --recording REC what is replayed (default out/soak/wave-WxH-zst); made with hmc-synth when REC
#                 does not exist: the procedural wave, 300 frames at 30 fps, plain room, raw.zst
#                 images, through config/rigs/bumblebee-like.yaml scaled to WxH
# --out DIR       samples, the tracker's output and logs (default out/soak/replay)
# --build DIR     build tree with the tools (default build/release; or HMC_BUILD_DIR)
# --keep-poses    keep OUT/track/poses.jsonl (about 0.8 KB a frame); by default it is deleted
#                 once its lines have been counted
#
# The tracker runs config/default.yaml with only the sizes and the particles changed (the same
# stages, cues and filter as the default; a small image and few particles make 10^6 frames
# reachable in about an hour on two idle cores). The baseline is the first sample at or after
# frame 1000. Prints the frames, the baseline, final and largest resident memory, the growth, the
# least-squares slope of resident memory per 10^5 frames, and the checks. Verdict: the final
# resident memory is within 5 MiB of the baseline, the fds and threads are the same, hmc-track
# exited 0 with frames_in = frames_processed = N and one pose a frame. Exits 0 when all hold, 1
# when one does not, 2 for a usage error.
set -euo pipefail

# shellcheck source=tools/soak-common.sh
source "$(dirname "${BASH_SOURCE[0]}")/soak-common.sh"  # sets repo and the default build
frames=1000000
particles=100
size=160x120
every=5
recording=""
out="$repo/out/soak/replay"
keep_poses=0
baseline_frames=1000

usage() { soak_usage "${BASH_SOURCE[0]}"; }
while (($#)); do
  case "$1" in
    --frames) [[ $# -ge 2 && $2 =~ ^[1-9][0-9]*$ ]] || usage; frames=$2; shift 2 ;;
    --particles) [[ $# -ge 2 && $2 =~ ^[1-9][0-9]*$ ]] || usage; particles=$2; shift 2 ;;
    --size) [[ $# -ge 2 && $2 =~ ^[1-9][0-9]*x[1-9][0-9]*$ ]] || usage; size=$2; shift 2 ;;
    --every) [[ $# -ge 2 && $2 =~ ^[0-9]+([.][0-9]+)?$ && ! $2 =~ ^0+([.]0+)?$ ]] || usage
      every=$2; shift 2 ;;
    --recording) [[ $# -ge 2 ]] || usage; recording=$2; shift 2 ;;
    --out) [[ $# -ge 2 ]] || usage; out=$2; shift 2 ;;
    --build) [[ $# -ge 2 ]] || usage; build=$2; shift 2 ;;
    --keep-poses) keep_poses=1; shift ;;
    -h | --help) usage ;;
    *) echo "soak-replay: unknown argument '$1'" >&2; usage ;;
  esac
done
((frames > baseline_frames)) || {
  echo "soak-replay: --frames must be more than the $baseline_frames frames before the baseline" >&2
  exit 2
}
need_built soak-replay "$build" tools/hmc-track tools/hmc-synth
command -v curl > /dev/null || { echo "soak-replay: needs curl" >&2; exit 2; }
early=$(awk -v s="$every" 'BEGIN { print (s < 1 ? s : 1) }')  # sampling before the baseline, s
width=${size%x*}
height=${size#*x}

[[ -n $recording ]] || recording="$repo/out/soak/wave-$size-zst"
if [[ ! -e $recording ]]; then
  echo "soak-replay: making $recording with hmc-synth"
  rm -rf "$recording.tmp"
  mkdir -p "$recording.tmp"
  # The default head binned to WxH: the whole person in view at the smaller size.
  /usr/bin/python3 - "$repo/config/rigs/bumblebee-like.yaml" "$width" "$height" \
    > "$recording.tmp/rig.yaml" << 'EOF'
import sys, yaml
rig = yaml.safe_load(open(sys.argv[1]))
w, h = int(sys.argv[2]), int(sys.argv[3])
for cam in (rig["left"], rig["right"]):
    sx, sy = w / cam["width"], h / cam["height"]
    k = cam["K"]
    cam["K"] = [k[0] * sx, 0, (k[2] + 0.5) * sx - 0.5, 0, k[4] * sy, (k[5] + 0.5) * sy - 0.5, 0, 0, 1]
    cam["width"], cam["height"] = w, h
print(yaml.safe_dump(rig, default_flow_style=None, sort_keys=False), end="")
EOF
  "$build/tools/hmc-synth" --procedural wave --frames 300 --scene plain \
    --rig "$recording.tmp/rig.yaml" --set recorder.image_format=raw.zst \
    --out "$recording.tmp/rec" > /dev/null
  mv "$recording.tmp/rec" "$recording"
  rm -rf "$recording.tmp"
fi
[[ -f $recording/frames.csv ]] || { echo "soak-replay: $recording has no frames.csv" >&2; exit 2; }

rm -rf "$out"
mkdir -p "$out"
setup="config/default.yaml, --every-frame, replay.loop=true, processing ${width}x$height,"
setup+=" $particles particles, --max-frames $frames, on $recording"
echo "soak-replay: $setup" | tee "$out/setup.txt"

track_pid=""
cleanup() {
  [[ -n $track_pid ]] && kill "$track_pid" 2> /dev/null || true
  wait 2> /dev/null || true
}
trap cleanup EXIT

"$build/tools/hmc-track" --config "$repo/config/default.yaml" --replay "$recording" \
  --every-frame --set replay.loop=true --set "run.processing_width=$width" \
  --set "run.processing_height=$height" --particles "$particles" --max-frames "$frames" \
  --http 127.0.0.1:0 --out "$out/track" > "$out/track.out" 2> "$out/track.err" &
track_pid=$!
url=""
for _ in $(seq 1 600); do
  url=$(sed -n 's|.*live view on \(http://[^ ]*\)|\1|p' "$out/track.err" | head -1)
  [[ -n $url ]] && break
  kill -0 "$track_pid" 2> /dev/null || break
  sleep 0.1
done
[[ -n $url ]] || {
  tail -5 "$out/track.err" >&2
  echo "soak-replay: hmc-track's live view did not start" >&2
  exit 1
}

# One line per sample: seconds since start, frames processed, resident KiB, peak resident KiB,
# fds, threads. /proc is read before the status request, so curl's connection is not counted.
echo "t_s,frames,rss_kib,hwm_kib,fds,threads" > "$out/samples.csv"
t0=$(date +%s.%N)
processed=0
while :; do
  proc=$(soak_sample "$track_pid") || break
  status=$(curl -sf --max-time 10 "${url}status.json") || break
  processed=$(sed -n 's/.*"frames_processed":\([0-9]*\).*/\1/p' <<< "$status")
  [[ -n $processed ]] || { echo "soak-replay: no frames_processed in $status" >&2; exit 1; }
  elapsed=$(awk -v t0="$t0" -v t1="$(date +%s.%N)" 'BEGIN { printf "%.1f", t1 - t0 }')
  echo "$elapsed,$processed,$proc" >> "$out/samples.csv"
  if ((processed < baseline_frames)); then sleep "$early"; else sleep "$every"; fi
done
set +e
wait "$track_pid"
track_rc=$?
set -e
track_pid=""

set +e
/usr/bin/python3 "$repo/tools/soak_report.py" replay "$out" "$baseline_frames" "$frames" \
  "$track_rc"
verdict=$?
set -e
((keep_poses)) || rm -f "$out/track/poses.jsonl"
echo "soak-replay: $setup"
exit "$verdict"
