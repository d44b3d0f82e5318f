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
# Prints the first sample after warm-up (the first 10 % of the run, at least one minute) and the
# last, the growth between them, the fit of resident memory against time after warm-up, and the
# counters. Verdict: resident memory grew by at most 5 MB after warm-up, the file descriptors
# and threads are the same at the end as after warm-up, frames_in = processed + dropped + failed,
# the source delivered frames_in, the PTU stayed connected and was steered. Exits 0 when all hold, 1 when one does not,
# 2 for a usage error. Needs root (a network namespace).
set -euo pipefail

repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${HMC_BUILD_DIR:-$repo/build/release}"
minutes=60
every=15
recording=""
out="$repo/out/soak/run"

usage() {
  sed -n '2,23p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//' >&2
  exit 2
}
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
for tool in hmc-track hmc-fake-rig hmc-synth; do
  [[ -x $build/tools/$tool ]] || {
    echo "soak-live: $build/tools/$tool not found (build first, or pass --build DIR)" >&2
    exit 2
  }
done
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
warmup_seconds=$(awk -v s="$run_seconds" 'BEGIN { w = s / 10; if (w < 60) w = 60; printf "%d", w }')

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
sample() {
  local pid=$1 rss hwm threads fds
  rss=$(awk '/^VmRSS:/ { print $2 }' "/proc/$pid/status")
  hwm=$(awk '/^VmHWM:/ { print $2 }' "/proc/$pid/status")
  threads=$(awk '/^Threads:/ { print $2 }' "/proc/$pid/status")
  fds=$(find "/proc/$pid/fd" -mindepth 1 -maxdepth 1 | wc -l)
  echo "$rss,$hwm,$fds,$threads"
}
t0=$(date +%s)
while :; do
  now=$(date +%s)
  elapsed=$((now - t0))
  kill -0 "$track_pid" 2> /dev/null || {
    tail -5 "$out/track.err" >&2
    echo "soak-live: hmc-track stopped after $elapsed s" >&2
    exit 1
  }
  t=$(sample "$track_pid")
  r=$(sample "$rig_pid" | cut -d, -f1,3,4)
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

/usr/bin/python3 - "$out" "$warmup_seconds" "$track_rc" << 'EOF'
import csv, json, sys
out, warmup, rc = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
rows = [{k: float(v) for k, v in r.items()} for r in csv.DictReader(open(f"{out}/samples.csv"))]
after = [r for r in rows if r["t_s"] >= warmup]
if len(after) < 2:
    sys.exit(f"soak-live: too few samples after the {warmup} s warm-up ({len(after)})")
first, last = after[0], after[-1]
n = len(after)
mt = sum(r["t_s"] for r in after) / n
mr = sum(r["track_rss_kib"] for r in after) / n
var = sum((r["t_s"] - mt) ** 2 for r in after)
slope = sum((r["t_s"] - mt) * (r["track_rss_kib"] - mr) for r in after) / var if var else 0.0
s = json.load(open(f"{out}/track/summary.json"))
grow_mb = (last["track_rss_kib"] - first["track_rss_kib"]) / 1024.0
print(f"soak: {last['t_s'] / 60:.1f} min live, {len(rows)} samples; after warm-up "
      f"({first['t_s']:.0f} s) to the end:")
for name, key in (("resident MiB", "track_rss_kib"), ("peak resident MiB", "track_hwm_kib")):
    print(f"  {name}: {first[key] / 1024:.1f} -> {last[key] / 1024:.1f}")
print(f"  resident fit: {slope * 3600 / 1024:+.2f} MiB/h")
print(f"  file descriptors: {first['track_fds']:.0f} -> {last['track_fds']:.0f}; "
      f"threads: {first['track_threads']:.0f} -> {last['track_threads']:.0f}")
print(f"  fake rig resident MiB: {first['rig_rss_kib'] / 1024:.1f} -> {last['rig_rss_kib'] / 1024:.1f}, "
      f"fds {first['rig_fds']:.0f} -> {last['rig_fds']:.0f}, threads {first['rig_threads']:.0f} -> {last['rig_threads']:.0f}")
fin, proc, drop, fail = (s["frames_in"], s["frames_processed"], s["frames_dropped"], s["frames_failed"])
src = s.get("source") or {}
ptu = s.get("ptu") or {}
print(f"  frames in {fin}, processed {proc}, dropped {drop}, failed {fail}, damaged "
      f"{s.get('frames_damaged')}; source out {src.get('frames_out')}, reconnects "
      f"{src.get('reconnects')}; fps {s['fps']:.1f}; latency p99 {s['latency_ms']['p99']:.1f} ms")
print(f"  ptu: {json.dumps(ptu)}")
checks = [
    ("hmc-track exited 0 after SIGTERM", rc == 0),
    ("resident memory grew <= 5 MB after warm-up", grow_mb <= 5.0),
    ("same file descriptors", first["track_fds"] == last["track_fds"]),
    ("same threads", first["track_threads"] == last["track_threads"]),
    ("frames_in = processed + dropped + failed", fin == proc + drop + fail),
    ("the source delivered frames_in", src.get("frames_out") == fin),
    ("frames were processed", proc > 0),
    ("the PTU stayed connected and was steered",
     ptu.get("connected") is True and ptu.get("disconnects") == 0 and ptu.get("gaze_commands", 0) > 0),
]
for name, ok in checks:
    print(f"  {'ok  ' if ok else 'FAIL'} {name}")
bad = [name for name, ok in checks if not ok]
print(f"soak-live: {'passed' if not bad else 'FAILED: ' + '; '.join(bad)}")
sys.exit(1 if bad else 0)
EOF
