#!/usr/bin/env bash
# A long live run on the fake rig (issue 29): hmc-fake-rig serves a recording as two GigE Vision
# cameras and a simulated PTU-D46 in a private network namespace, and `hmc-track --live` tracks
# it with the gaze loop on, for --minutes. Every --every seconds the tracker's resident memory,
# open file descriptors and threads are read from /proc and written to OUT/samples.csv. At the
# end the tracker is stopped with SIGTERM and its summary.json is checked.
#
#   tools/soak-live.sh [--minutes M] [--every S] [--recording REC] [--out DIR] [--build DIR]
#
# --minutes M     length of the live run (default 60)
# --every S       sampling interval, s (default 15)
# --recording REC what the fake rig serves, in a loop (default: out/soak/crossing-300, made with
#                 hmc-synth --procedural crossing: the person walks across, so the head turns)
# --out DIR       where the samples, the tracker's output and the logs go (default out/soak/run)
# --build DIR     build tree with the tools (default build/release; or HMC_BUILD_DIR)
#
# Prints the first sample after warm-up (the first 10 % of the run, at least one minute, or half
# of a run shorter than two minutes) and the last, the growth between them, the fit of resident
# memory against time after warm-up, the counters, the capture-to-estimate latency (p50, p95,
# p99 and max over the whole run, with the frames the real-time gate dropped) and each stage's
# p50/p95/p99 from summary.json's stages_ms, and whether issue 28's live target holds (p99
# <= 20 ms, no drops; printed, not part of the verdict). Verdict: resident memory grew by at most
# 5 MiB after warm-up, the file descriptors and threads are the same at the end as after warm-up,
# frames_in = processed + dropped + failed, the source delivered frames_in, the PTU stayed
# connected and was steered. Exits 0 when all hold, 1 when one does not, 2 for a usage error.
# Needs root (a network namespace). The report is tools/soak_report.py's.
set -euo pipefail

# shellcheck source=tools/soak-common.sh
source "$(dirname "${BASH_SOURCE[0]}")/soak-common.sh"  # sets repo and the default build
minutes=60
every=15
recording=""
out="$repo/out/soak/run"

usage() { soak_usage "${BASH_SOURCE[0]}"; }
while (($#)); do
  case "$1" in
    --minutes) [[ $# -ge 2 && $2 =~ ^[0-9]+([.][0-9]+)?$ ]] || usage; minutes=$2; shift 2 ;;
    --every) [[ $# -ge 2 && $2 =~ ^[1-9][0-9]*$ ]] || usage; every=$2; shift 2 ;;
    --recording) [[ $# -ge 2 ]] || usage; recording=$2; shift 2 ;;
    --out) [[ $# -ge 2 ]] || usage; out=$2; shift 2 ;;
    --build) [[ $# -ge 2 ]] || usage; build=$2; shift 2 ;;
    -h | --help) usage ;;
    *) echo "soak-live: unknown argument '$1'" >&2; usage ;;
  esac
done
need_built soak-live "$build" tools/hmc-track tools/hmc-fake-rig tools/hmc-synth
if [[ ${HMC_IN_NETNS:-} != 1 ]]; then
  exec "$repo/tools/run-in-netns.sh" "${BASH_SOURCE[0]}" --minutes "$minutes" --every "$every" \
    ${recording:+--recording "$recording"} --out "$out" --build "$build"
fi

if [[ -z $recording ]]; then
  recording="$repo/out/soak/crossing-300"
  if [[ ! -f $recording/frames.csv ]]; then
    mkdir -p "$(dirname "$recording")"
    "$build/tools/hmc-synth" --procedural crossing --frames 300 --out "$recording" > /dev/null
  fi
fi
[[ -f $recording/frames.csv ]] || { echo "soak-live: $recording has no frames.csv" >&2; exit 2; }

rm -rf "$out"
mkdir -p "$out"
run_seconds=$(awk -v m="$minutes" 'BEGIN { printf "%d", m * 60 }')
warmup_seconds=$(awk -v s="$run_seconds" \
  'BEGIN { w = s / 10; m = s / 2 < 60 ? s / 2 : 60; if (w < m) w = m; printf "%d", w }')

rig_pid=""
track_pid=""
cleanup() {
  [[ -n $track_pid ]] && kill "$track_pid" 2> /dev/null || true
  [[ -n $rig_pid ]] && kill "$rig_pid" 2> /dev/null || true
  wait 2> /dev/null || true
}
trap cleanup EXIT

"$build/tools/hmc-fake-rig" --recording "$recording" --ptu --crop 320x240 \
  --write-rig "$out/rig.yaml" --duration $((run_seconds + 120)) > "$out/fake-rig.out" \
  2> "$out/fake-rig.err" &
rig_pid=$!
for _ in $(seq 1 600); do
  grep -q '^rig:' "$out/fake-rig.out" 2> /dev/null && break
  kill -0 "$rig_pid" 2> /dev/null || { cat "$out/fake-rig.err" >&2; echo "soak-live: the fake rig stopped" >&2; exit 1; }
  sleep 0.1
done
grep -q '^rig:' "$out/fake-rig.out" || { echo "soak-live: the fake rig wrote no rig in 60 s" >&2; exit 1; }

"$build/tools/hmc-track" --config "$repo/config/default.yaml" --live --rig "$out/rig.yaml" \
  --out "$out/track" > "$out/track.out" 2> "$out/track.err" &
track_pid=$!

# One line per sample: seconds since start, resident KiB, peak resident KiB, fds, threads,
# and the same three for the fake rig.
echo "t_s,track_rss_kib,track_hwm_kib,track_fds,track_threads,rig_rss_kib,rig_fds,rig_threads" \
  > "$out/samples.csv"
t0=$(date +%s)
while :; do
  now=$(date +%s)
  elapsed=$((now - t0))
  kill -0 "$track_pid" 2> /dev/null || {
    tail -5 "$out/track.err" >&2
    echo "soak-live: hmc-track stopped after $elapsed s" >&2
    exit 1
  }
  t=$(soak_sample "$track_pid")
  r=$(soak_sample "$rig_pid" | cut -d, -f1,3,4)
  echo "$elapsed,$t,$r" >> "$out/samples.csv"
  ((elapsed >= run_seconds)) && break
  sleep "$every"
done
kill -TERM "$track_pid"
set +e
wait "$track_pid"
track_rc=$?
set -e
track_pid=""

/usr/bin/python3 "$repo/tools/soak_report.py" live "$out" "$warmup_seconds" "$track_rc"
