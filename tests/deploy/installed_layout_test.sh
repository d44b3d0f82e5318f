#!/usr/bin/env bash
# An installed hmc works from its own files (issue 30): `cmake --install` into a temporary
# DESTDIR with prefix /usr, as the package lays it out, then the installed hmc-synth renders a
# tiny recording and the installed hmc-track tracks it with the installed /etc/hmc/tracker.yaml.
# Run as root, both run with the whole source tree (and so the build tree in it) hidden under an
# empty tmpfs in a private mount namespace: whatever they read is the installed data. Without
# the installed data, a tool names both places it looked.
#   installed_layout_test.sh BUILD_DIR SOURCE_DIR
set -euo pipefail

build="$(cd "$1" && pwd)"
source_dir="$(cd "$2" && pwd)"
tmp="$(mktemp -d "${TMPDIR:-/tmp}/hmc_installed_layout.XXXXXX")"
trap 'rm -rf "$tmp"' EXIT
root="$tmp/root"
fail() {
  echo "FAIL: $*" >&2
  exit 1
}

DESTDIR="$root" cmake --install "$build" --prefix /usr > "$tmp/install.log" 2>&1 ||
  { cat "$tmp/install.log" >&2; fail "cmake --install into DESTDIR $root failed"; }
for f in usr/bin/hmc-track usr/bin/hmc-synth; do
  [[ -x "$root/$f" ]] || fail "cmake --install did not install /$f"
done
for f in etc/hmc/tracker.yaml usr/share/hmc/config/skin/default.yaml \
  usr/share/hmc/config/skeletons/procedural.yaml usr/share/hmc/config/subjects/subject1.yaml \
  lib/systemd/system/hmc-track.service lib/udev/rules.d/60-hmc.rules; do
  [[ -f "$root/$f" ]] || fail "cmake --install did not install /$f"
done
[[ ! -e "$root/usr/bin/pipeline_tracker_test" ]] || fail "a test binary was installed"

# Runs a command with the source tree hidden (root: a private mount namespace), else as it is.
hidden=no
if [[ $(id -u) -eq 0 && "$tmp" != "$source_dir"/* ]] &&
  unshare --mount --propagation private true 2> /dev/null; then
  hidden=yes
fi
run() {
  if [[ $hidden == yes ]]; then
    # shellcheck disable=SC2016  # $0 and $@ are the inner shell's
    unshare --mount --propagation private sh -c \
      'mount -t tmpfs -o size=1m hmc-hidden "$0" && exec "$@"' "$source_dir" "$@"
  else
    "$@"
  fi
}
if [[ $hidden == yes ]]; then
  [[ -z "$(run ls -A "$source_dir")" ]] || fail "the source tree is not hidden"
else
  echo "note: not root, the source tree stays visible; checking the paths the tools report"
fi

run "$root/usr/bin/hmc-synth" --procedural wave --frames 6 --out "$tmp/rec" > "$tmp/synth.log" 2>&1 ||
  { cat "$tmp/synth.log" >&2; fail "the installed hmc-synth failed"; }
[[ -f "$tmp/rec/frames.csv" ]] || fail "the installed hmc-synth wrote no frames.csv"

run "$root/usr/bin/hmc-track" --config "$root/etc/hmc/tracker.yaml" --replay "$tmp/rec" \
  --out "$tmp/track" --set log.console=false > "$tmp/track.out" 2>&1 ||
  { cat "$tmp/track.out" >&2; fail "the installed hmc-track failed on the installed config"; }
summary="$tmp/track/summary.json"
[[ -f "$summary" ]] || fail "hmc-track wrote no summary.json"
processed="$(python3 -c 'import json, sys; print(json.load(open(sys.argv[1]))["frames_processed"])' "$summary")"
[[ "$processed" == 6 ]] || fail "summary.json reports $processed frames processed, not 6"
log="$tmp/track/hmc-track.log"
grep -q "shared data $root/usr/share/hmc/config\$" "$log" ||
  fail "hmc-track did not take the shared data from $root/usr/share/hmc/config: $(grep 'shared data' "$log" || true)"
grep -q "skin_model: $root/usr/share/hmc/config/skin/default.yaml" "$log" ||
  fail "hmc-track did not load the installed skin model: $(grep 'skin_model' "$log" || true)"

# Without the installed data (and the source tree gone), the error names both places.
rm -rf "$root/usr/share/hmc/config"
if [[ $hidden == yes ]]; then
  if run "$root/usr/bin/hmc-synth" --procedural wave --frames 2 --out "$tmp/rec2" > "$tmp/err.log" 2>&1; then
    fail "hmc-synth ran without any shared data"
  fi
  if ! grep -q "$root/usr/share/hmc/config" "$tmp/err.log" ||
    ! grep -q "$source_dir/config" "$tmp/err.log"; then
    fail "the error does not name both places: $(cat "$tmp/err.log")"
  fi
  echo "without the shared data: $(cat "$tmp/err.log")"
fi
echo "installed layout: hmc-synth and hmc-track ran from $root/usr/bin on the installed data" \
  "(source tree hidden: $hidden), $processed frames tracked"
