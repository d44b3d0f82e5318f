#!/usr/bin/env bash
# The Debian package (issue 30), built by CPack into a temporary directory and inspected with
# dpkg-deb: no network, no chroot (tools/check-deb.sh installs it in one).
#   deb_package_test.sh BUILD_DIR SOURCE_DIR VERSION
set -euo pipefail

build="$(cd "$1" && pwd)"
source_dir="$(cd "$2" && pwd)"
version="$3"
tmp="$(mktemp -d "${TMPDIR:-/tmp}/hmc_deb_package.XXXXXX")"
trap 'rm -rf "$tmp"' EXIT
fail() {
  echo "FAIL: $*" >&2
  exit 1
}

cpack --config "$build/CPackConfig.cmake" -B "$tmp/out" > "$tmp/cpack.log" 2>&1 ||
  { cat "$tmp/cpack.log" >&2; fail "cpack failed (log above)"; }
deb="$tmp/out/hmc_${version}_amd64.deb"
[[ -f "$deb" ]] || fail "cpack made no $(basename "$deb"): $(ls "$tmp/out")"

field() { dpkg-deb --field "$deb" "$1"; }
[[ "$(field Package)" == hmc ]] || fail "Package is '$(field Package)', not hmc"
[[ "$(field Version)" == "$version" ]] || fail "Version is '$(field Version)', not $version"
[[ "$(field Architecture)" == amd64 ]] || fail "Architecture is '$(field Architecture)'"
depends="$(field Depends)"
for dep in adduser libaravis-0.8-0 libopencv-core406 libtbb12 libyaml-cpp0.7 libusb-1.0-0; do
  [[ ", $depends," == *", $dep"[\ ,]* ]] || fail "Depends does not name $dep: $depends"
done

dpkg-deb --extract "$deb" "$tmp/root"
dpkg-deb --control "$deb" "$tmp/control"

# The user-facing tools, and nothing else, in /usr/bin.
expected="hmc-calib hmc-devices hmc-eval hmc-fake-rig hmc-learn-skin hmc-oracle hmc-ptu hmc-ptu-sim hmc-score-live hmc-synth hmc-track"
actual="$(find "$tmp/root/usr/bin" -mindepth 1 -printf '%f\n' | sort | tr '\n' ' ' | sed 's/ $//')"
[[ "$actual" == "$expected" ]] || fail "/usr/bin holds '$actual', expected '$expected'"
for tool in $expected; do
  [[ -x "$tmp/root/usr/bin/$tool" ]] || fail "/usr/bin/$tool is not executable"
done
if find "$tmp/root" -name '*_test' -o -name '*_bench' | grep -q .; then
  fail "tests or benchmarks are packaged: $(find "$tmp/root" -name '*_test' -o -name '*_bench')"
fi

# The shared data, the default config (a conffile, the repository's default.yaml), unit, udev.
for f in usr/share/hmc/config/default.yaml usr/share/hmc/config/skin/default.yaml \
  usr/share/hmc/config/skeletons/procedural.yaml usr/share/hmc/config/body/average.yaml \
  usr/share/hmc/config/scenes/plain.yaml usr/share/hmc/config/subjects/subject1.yaml \
  usr/share/hmc/config/rigs/bumblebee-like.yaml usr/share/hmc/config/benchmark/test.yaml \
  usr/share/hmc/tools/plot-benchmark.py usr/share/hmc/tools/plot-study.py \
  usr/share/doc/hmc/robot-setup.md \
  etc/hmc/tracker.yaml lib/systemd/system/hmc-track.service lib/udev/rules.d/60-hmc.rules; do
  [[ -f "$tmp/root/$f" ]] || fail "the package has no /$f"
done
cmp -s "$tmp/root/etc/hmc/tracker.yaml" "$source_dir/config/default.yaml" ||
  fail "/etc/hmc/tracker.yaml is not config/default.yaml"
[[ -f "$tmp/control/conffiles" ]] || fail "the package has no conffiles"
grep -qx /etc/hmc/tracker.yaml "$tmp/control/conffiles" ||
  fail "conffiles does not list /etc/hmc/tracker.yaml: $(cat "$tmp/control/conffiles")"
while read -r conffile; do
  [[ -f "$tmp/root$conffile" ]] || fail "conffile $conffile is not in the package"
done < "$tmp/control/conffiles"
unit="$tmp/root/lib/systemd/system/hmc-track.service"
grep -q '^ExecStart=/usr/bin/hmc-track --config /etc/hmc/tracker.yaml ' "$unit" ||
  fail "the unit does not run /usr/bin/hmc-track with /etc/hmc/tracker.yaml"
grep -q '^User=hmc$' "$unit" || fail "the unit does not run as user hmc"
grep -q '^LogsDirectory=hmc$' "$unit" || fail "the unit has no LogsDirectory=hmc (/var/log/hmc)"
if find "$tmp/root/etc" -path '*systemd*' | grep -q .; then
  fail "the package enables the unit: $(find "$tmp/root/etc" -path '*systemd*')"
fi
# The rules with their continued lines joined.
rules="$tmp/60-hmc.rules"
sed -e ':a' -e '/\\$/N; s/\\\n//; ta' "$tmp/root/lib/udev/rules.d/60-hmc.rules" > "$rules"
grep -q 'ENV{ID_USB_INTERFACES}=="\*:ef05??:\*".*GROUP="video"' "$rules" ||
  fail "60-hmc.rules does not give USB3 Vision (class ef, subclass 05) devices to group video"
grep -q 'KERNEL=="ttyUSB\[0-9\]\*.*GROUP="dialout"' "$rules" ||
  fail "60-hmc.rules does not give ttyUSB to group dialout"

# Maintainer scripts: present, executable, valid sh; postinst makes the user, postrm purges.
for script in postinst prerm postrm; do
  [[ -x "$tmp/control/$script" ]] || fail "the package has no executable $script"
  sh -n "$tmp/control/$script" || fail "$script is not valid sh"
done
grep -q 'adduser .*--system.* hmc' "$tmp/control/postinst" || fail "postinst does not add user hmc"
for group in video dialout plugdev; do
  grep -q "$group" "$tmp/control/postinst" || fail "postinst does not put hmc in $group"
done
if grep -Eq '^[[:space:]]*(systemctl|deb-systemd-helper)[[:space:]]+enable' "$tmp/control/postinst"; then
  fail "postinst enables the unit"
fi
grep -q 'rm -rf /etc/hmc /var/log/hmc /var/lib/hmc' "$tmp/control/postrm" ||
  fail "postrm purge does not remove /etc/hmc, /var/log/hmc and /var/lib/hmc"

echo "$(basename "$deb"): $(stat -c %s "$deb") bytes, Installed-Size $(field Installed-Size) KiB;" \
  "Depends: $depends"
