#!/usr/bin/env bash
# What --http costs the tracker: fps of `hmc-track --replay REC --every-frame` without the live
# view, and with it and a client reading the MJPEG stream (curl in the background).
#   tools/bench-live-view.sh [RECORDING] [--runs N]
# RECORDING defaults to out/bench/wave-plain-300 (made with hmc-synth if missing). Runs
# alternate between the two settings (N each, default 3) so that a change in the machine's
# load hits both; prints each run's fps and the medians. The client connects once the server
# answers, so the first few frames of an --http run may be processed with nobody watching.
# Set HMC_BUILD_DIR for another build (default build/release).
set -euo pipefail

# shellcheck source=tools/common.sh
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"  # sets repo and the default build
root="$repo"
recording=""
runs=3
while (($#)); do
  case "$1" in
    --runs) runs="$2"; shift ;;
    *) recording="$1" ;;
  esac
  shift
done
need_built bench-live-view "$build" tools/hmc-track tools/hmc-synth
if [[ -z "$recording" ]]; then
  recording="$root/out/bench/wave-plain-300"
  if [[ ! -f "$recording/frames.csv" ]]; then
    mkdir -p "$root/out/bench"
    "$build/tools/hmc-synth" --procedural wave --frames 300 --scene plain --out "$recording"
  fi
fi
command -v curl > /dev/null || { echo "bench-live-view: needs curl" >&2; exit 1; }

out="$(mktemp -d)"
curl_pid=""
trap '[[ -n "$curl_pid" ]] && kill "$curl_pid" 2> /dev/null; rm -rf "$out"' EXIT
fps_of() { python3 -c 'import json,sys; print("%.2f" % json.load(open(sys.argv[1]))["fps"])' "$1"; }

# A free loopback port for the --http runs.
port="$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])')"
plain=()
http=()
for ((i = 1; i <= runs; i++)); do
  "$build/tools/hmc-track" --config "$root/config/default.yaml" --replay "$recording" \
    --every-frame --out "$out/plain$i" > /dev/null 2>&1
  plain+=("$(fps_of "$out/plain$i/summary.json")")

  "$build/tools/hmc-track" --config "$root/config/default.yaml" --replay "$recording" \
    --every-frame --out "$out/http$i" --http "127.0.0.1:$port" > /dev/null 2>&1 &
  track_pid=$!
  # The stream request is retried until the server is up; then curl reads it to the end.
  curl -s --retry 50 --retry-delay 0 --retry-connrefused --retry-max-time 20 \
    -o "$out/stream$i.mjpg" "http://127.0.0.1:$port/stream.mjpg" &
  curl_pid=$!
  wait "$track_pid"
  kill "$curl_pid" 2> /dev/null || true
  wait "$curl_pid" 2> /dev/null || true
  curl_pid=""
  http+=("$(fps_of "$out/http$i/summary.json")")
  parts="$(grep -c -a -- '--hmcframe' "$out/stream$i.mjpg" || true)"
  printf 'run %d: fps without --http %s, with --http and a client %s (%s frames streamed)\n' \
    "$i" "${plain[-1]}" "${http[-1]}" "$parts"
done
median() { printf '%s\n' "$@" | sort -g | awk '{a[NR]=$1} END {print (NR%2) ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2}'; }
m_plain="$(median "${plain[@]}")"
m_http="$(median "${http[@]}")"
python3 -c 'import sys; p,h=map(float,sys.argv[1:]); print("median fps: without --http %.2f, with --http and a client %.2f (%+.1f %%)" % (p,h,100*(h-p)/p))' \
  "$m_plain" "$m_http"
