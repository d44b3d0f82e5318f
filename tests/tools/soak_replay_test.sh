#!/usr/bin/env bash
# tools/soak-replay.sh end to end on a tiny soak (2000 frames of a 128x96 recording it makes,
# 20 particles: about 10 s on a loaded 2-core machine): its usage errors exit 2, the run exits 0
# with the counters and samples it should have, and its report's verdict and slope follow the
# samples (the same run's samples edited: 1 MiB per 10^5 frames passes, 6 MiB of growth fails).
#   soak_replay_test.sh BUILD_DIR
set -euo pipefail

build=$1
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
soak="$repo/tools/soak-replay.sh"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() {
  echo "FAIL: $*" >&2
  exit 1
}

for bad in "--frames 1000" "--frames x" "--size 128" "--every 0" "--bogus"; do
  set +e
  # shellcheck disable=SC2086
  "$soak" --build "$build" $bad > /dev/null 2>&1
  rc=$?
  set -e
  ((rc == 2)) || fail "soak-replay.sh $bad exited $rc, not 2"
done

out="$tmp/out"
set +e
"$soak" --build "$build" --frames 2000 --every 0.2 --particles 20 --size 128x96 \
  --recording "$tmp/rec" --out "$out" --keep-poses > "$tmp/report.txt" 2>&1
rc=$?
set -e
cat "$tmp/report.txt"
((rc == 0)) || fail "the soak exited $rc"
grep -q '^soak-replay: passed$' "$tmp/report.txt" || fail "no 'passed' verdict"
grep -q 'frames in 2000, processed 2000, dropped 0, failed 0' "$tmp/report.txt" ||
  fail "the counters are not 2000 frames in and processed"
grep -q 'processing 128x96, 20 particles, --max-frames 2000' "$tmp/report.txt" ||
  fail "the report does not state the setup"
[[ $(wc -l < "$tmp/rec/frames.csv") -eq 301 ]] || fail "the recording made has not 300 frames"
grep -q 'width: 128' "$tmp/rec/rig.yaml" || fail "the recording is not 128 px wide"
compgen -G "$tmp/rec/left/*.raw.zst" > /dev/null || fail "the recording's images are not raw.zst"
[[ $(wc -l < "$out/track/poses.jsonl") -eq 2000 ]] || fail "poses.jsonl has not 2000 lines"
[[ $(head -1 "$out/samples.csv") == t_s,frames,rss_kib,hwm_kib,fds,threads ]] ||
  fail "samples.csv's header"
# Frames never go backwards, at least two samples from frame 1000 on, resident memory > 0.
awk -F, 'NR > 1 { if ($2 < last || $3 <= 0) bad = 1; last = $2; if ($2 >= 1000) n++ }
  END { exit (bad || n < 2) }' "$out/samples.csv" || fail "samples.csv's rows"

# The verdict follows the samples: resident memory rising 1024 KiB per 10^5 frames passes and
# reads +1.000 MiB; 6 MiB over the baseline fails.
edited="$tmp/edited"
cp -r "$out" "$edited"
printf 't_s,frames,rss_kib,hwm_kib,fds,threads\n0,10,90000,90000,10,17\n1,1000,100000,100000,10,17\n2,51000,100512,100512,10,17\n3,101000,101024,101024,10,17\n' \
  > "$edited/samples.csv"
/usr/bin/python3 "$repo/tools/soak_report.py" replay "$edited" 1000 2000 0 > "$tmp/edited.txt" ||
  { cat "$tmp/edited.txt"; fail "1 MiB of growth failed the verdict"; }
grep -q 'resident fit: +1.000 MiB per 10^5 frames' "$tmp/edited.txt" || fail "the slope"
grep -q 'growth: +1.00 MiB; max 98.66 MiB at frame 101000' "$tmp/edited.txt" ||
  { cat "$tmp/edited.txt"; fail "the growth and max"; }
sed -i '$ s/101024,101024/106144,106144/' "$edited/samples.csv"
set +e
/usr/bin/python3 "$repo/tools/soak_report.py" replay "$edited" 1000 2000 0 > "$tmp/edited.txt"
rc=$?
set -e
((rc == 1)) || fail "6 MiB of growth exited $rc, not 1"
grep -q 'FAIL final resident within 5 MiB of the baseline' "$tmp/edited.txt" ||
  fail "6 MiB of growth is not named as the failure"
echo "soak_replay_test: ok"
