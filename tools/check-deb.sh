#!/usr/bin/env bash
# The .deb on a fresh Debian bookworm (issue 30): builds the package (or takes --deb FILE),
# installs it with `apt install ./hmc_*.deb` in a minimal debootstrap chroot, runs every tool's
# --help, the installed hmc-synth, and the demo recording through the installed
# /usr/bin/hmc-track with /etc/hmc/tracker.yaml as user hmc, upgrades it over an edited
# /etc/hmc/tracker.yaml (the edit must stay), then `apt remove` and `apt purge` and checks that
# nothing of it is left: no file, user, group, /etc/hmc, /var/log/hmc or /var/lib/hmc.
#
#   tools/check-deb.sh [--deb FILE] [--build DIR] [--keep]
#
# Run as root (debootstrap, chroot, mount). Needs the network once (deb.debian.org): the base
# chroot is cached as out/check-deb/bookworm-minbase.tar.gz and the packages apt fetched in
# out/check-deb/archives/, so a second run is fast. The recording comes from the build tree's
# hmc-synth, as tools/hmc-demo.sh makes it (out/demo/wave-plain-150). --keep leaves the chroot
# in out/check-deb/root. Exits non-zero with a message naming the failed step.
# shellcheck disable=SC2016  # the ${Field} in dpkg-query's formats is dpkg's, not the shell's
set -euo pipefail

repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${HMC_BUILD_DIR:-$repo/build/release}"
deb=""
keep=no
while [[ $# -gt 0 ]]; do
  case "$1" in
    --deb) deb="$2"; shift 2 ;;
    --build) build="$2"; shift 2 ;;
    --keep) keep=yes; shift ;;
    -h | --help) sed -n '2,16p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "check-deb: unknown option $1 (see --help)" >&2; exit 2 ;;
  esac
done

mirror=http://deb.debian.org/debian
work="$repo/out/check-deb"
base_tar="$work/bookworm-minbase.tar.gz"
archives="$work/archives"
root="$work/root"
t_start=$(date +%s.%N)

die() {
  echo "check-deb: FAILED: $*" >&2
  exit 1
}
step() { echo "check-deb: $*"; }
seconds_since() { awk -v a="$1" -v b="$(date +%s.%N)" 'BEGIN { printf "%.1f", b - a }'; }
in_root() { chroot "$root" /usr/bin/env -i PATH=/usr/sbin:/usr/bin:/sbin:/bin LANG=C.UTF-8 \
  DEBIAN_FRONTEND=noninteractive "$@"; }

[[ $(id -u) -eq 0 ]] || die "run as root (debootstrap, chroot and mount need it)"
for tool in debootstrap dpkg-deb chroot mount umount mountpoint tar python3; do
  command -v "$tool" > /dev/null || die "$tool is missing: run bash tools/install-deps.sh"
done

# Mounts under the chroot, unmounted in reverse order whatever happens; the chroot is removed
# only once nothing is mounted in it.
mounted=()
mounts_under() { awk -v r="$1/" 'index($2 "/", r) == 1 { print $2 }' /proc/self/mounts; }
cleanup() {
  local rc=$?
  local i
  for ((i = ${#mounted[@]} - 1; i >= 0; i--)); do
    if mountpoint -q "${mounted[i]}"; then
      umount "${mounted[i]}" 2> /dev/null || umount -l "${mounted[i]}" || true
    fi
  done
  if [[ -d "$root" && $keep == no ]]; then
    if [[ -z "$(mounts_under "$root")" ]]; then
      rm -rf "$root"
    else
      echo "check-deb: still mounted under $root, not removing it: $(mounts_under "$root")" >&2
    fi
  fi
  [[ $rc -eq 0 ]] || echo "check-deb: exit $rc" >&2
}
trap cleanup EXIT
trap 'die "line $LINENO: $BASH_COMMAND"' ERR
mount_in_root() {  # TYPE SOURCE DIR [OPTIONS]
  mkdir -p "$root/$3"
  mount -t "$1" ${4:+-o "$4"} "$2" "$root/$3"
  mounted+=("$root/$3")
}

# 1. The package.
mkdir -p "$work" "$archives"
if [[ -z "$deb" ]]; then
  [[ -f "$build/CMakeCache.txt" ]] ||
    die "no build in $build: cmake --preset release && cmake --build --preset release -j2"
  version="$(sed -n 's/^CMAKE_PROJECT_VERSION:STATIC=//p' "$build/CMakeCache.txt")"
  step "building the package in $build (cmake --build $build --target package)"
  cmake --build "$build" --target package > "$work/package.log" 2>&1 ||
    { tail -20 "$work/package.log" >&2; die "cmake --build $build --target package failed"; }
  deb="$build/hmc_${version}_amd64.deb"
fi
[[ -f "$deb" ]] || die "no package $deb"
deb="$(cd "$(dirname "$deb")" && pwd)/$(basename "$deb")"
version="$(dpkg-deb --field "$deb" Version)"
deb_bytes=$(stat -c %s "$deb")
step "package $deb ($deb_bytes bytes, version $version)"

# 2. The base chroot: debootstrap once, then from the tarball.
base_from="the cached $base_tar"
if [[ ! -f "$base_tar" ]]; then
  step "debootstrap --variant=minbase bookworm from $mirror (once; cached in $base_tar)"
  t=$(date +%s.%N)
  rm -rf "$work/base.tmp"
  debootstrap --variant=minbase bookworm "$work/base.tmp" "$mirror" > "$work/debootstrap.log" 2>&1 ||
    { tail -20 "$work/debootstrap.log" >&2; die "debootstrap failed (log: $work/debootstrap.log)"; }
  [[ -z "$(mounts_under "$work/base.tmp")" ]] || die "debootstrap left mounts in $work/base.tmp"
  chroot "$work/base.tmp" apt-get clean  # debootstrap's own .debs
  tar -C "$work/base.tmp" --numeric-owner -czf "$base_tar.tmp" .
  mv "$base_tar.tmp" "$base_tar"
  rm -rf "$work/base.tmp"
  base_from="debootstrap in $(seconds_since "$t") s"
  step "base chroot made by $base_from"
fi
[[ -z "$(mounts_under "$root")" ]] || die "something is mounted under $root: $(mounts_under "$root")"
rm -rf "$root"
mkdir -p "$root"
tar -C "$root" --numeric-owner -xzf "$base_tar"
cp /etc/resolv.conf "$root/etc/resolv.conf"
in_root apt-get clean  # a tarball made before this line was here holds debootstrap's .debs
# No daemon a dependency brings may start in the chroot.
printf '#!/bin/sh\nexit 101\n' > "$root/usr/sbin/policy-rc.d"
chmod 755 "$root/usr/sbin/policy-rc.d"
mount_in_root proc proc /proc
mount_in_root devpts devpts /dev/pts newinstance,ptmxmode=0666
mount_in_root tmpfs tmpfs /dev/shm size=64m
[[ -c "$root/dev/null" ]] || die "the chroot has no /dev/null (debootstrap could not make devices)"
for g in video dialout plugdev; do
  in_root getent group "$g" > /dev/null || die "the fresh chroot has no group $g"
done

# 3. apt install ./hmc_*.deb, with what earlier runs fetched.
step "apt-get update in the chroot"
in_root apt-get update -qq > "$work/apt-update.log" 2>&1 ||
  { cat "$work/apt-update.log" >&2; die "apt-get update in the chroot failed (is $mirror reachable?)"; }
kib_before=$(du -sxk "$root" | cut -f1)  # with apt's lists, without any downloaded .deb
cached=$(find "$archives" -name '*.deb' | wc -l)
if ((cached > 0)); then cp "$archives"/*.deb "$root/var/cache/apt/archives/"; fi
cp "$deb" "$root/tmp/"
# What the Depends alone pull in; apt install also takes the dependencies' Recommends.
strict=$(in_root sh -c "cd /tmp && apt-get install -s --no-install-recommends ./$(basename "$deb")" |
  grep -c '^Inst ')
step "apt install ./$(basename "$deb") ($cached packages cached from earlier runs)"
t=$(date +%s.%N)
# apt (unlike apt-get) deletes what it downloaded; keep it for the cache.
in_root sh -c "cd /tmp && apt install -y -o APT::Keep-Downloaded-Packages=true \
  ./$(basename "$deb")" > "$work/apt-install.log" 2>&1 ||
  { tail -30 "$work/apt-install.log" >&2; die "apt install ./$(basename "$deb") failed in the chroot"; }
install_s=$(seconds_since "$t")
newly=$(sed -n 's/^\([0-9]*\) upgraded, \([0-9]*\) newly installed.*/\2/p' "$work/apt-install.log")
cp -n "$root"/var/cache/apt/archives/*.deb "$archives/" 2> /dev/null || true
kib_archives=$(du -sxk "$root/var/cache/apt/archives" | cut -f1)
kib_used=$(($(du -sxk "$root" | cut -f1) - kib_archives - kib_before))
installed_kib=$(in_root dpkg-query -W -f='${Installed-Size}' hmc)
step "installed: hmc and $((newly - 1)) dependencies in $install_s s ($((strict - 1)) without Recommends)"
grep -A3 '^hmc: hmc-track.service is installed but not enabled' "$work/apt-install.log" ||
  die "postinst did not say how to enable the unit"

# 4. What the install left.
[[ "$(in_root dpkg-query -W -f='${Status}' hmc)" == "install ok installed" ]] ||
  die "dpkg does not list hmc as installed"
in_root dpkg-query -L hmc | sort > "$work/hmc-files.txt"
for tool in hmc-track hmc-synth hmc-eval hmc-calib hmc-oracle hmc-devices hmc-ptu hmc-ptu-sim \
  hmc-fake-rig hmc-learn-skin hmc-score-live; do
  [[ -x "$root/usr/bin/$tool" ]] || die "/usr/bin/$tool is not installed"
  in_root "/usr/bin/$tool" --help > "$work/help.txt" 2>&1 ||
    { cat "$work/help.txt" >&2; die "/usr/bin/$tool --help failed in the chroot (a missing library?)"; }
done
in_root /usr/bin/hmc-track --help | head -3
[[ -f "$root/etc/hmc/tracker.yaml" ]] || die "no /etc/hmc/tracker.yaml"
in_root dpkg-query -W -f='${Conffiles}\n' hmc | grep -q '^ /etc/hmc/tracker.yaml ' ||
  die "/etc/hmc/tracker.yaml is not a conffile"
[[ -f "$root/lib/systemd/system/hmc-track.service" ]] || die "no /lib/systemd/system/hmc-track.service"
[[ -f "$root/lib/udev/rules.d/60-hmc.rules" ]] || die "no /lib/udev/rules.d/60-hmc.rules"
[[ ! -e "$root/etc/systemd/system/multi-user.target.wants/hmc-track.service" ]] ||
  die "the unit was enabled on install"
groups="$(in_root id -nG hmc)" || die "no user hmc"
for g in hmc video dialout plugdev; do
  [[ " $groups " == *" $g "* ]] || die "user hmc is not in group $g (groups: $groups)"
done
[[ "$(in_root getent passwd hmc | cut -d: -f7)" == /usr/sbin/nologin ]] || die "user hmc can log in"
for d in /var/lib/hmc /var/log/hmc; do
  owner="$(in_root stat -c %U:%G "$d")"
  [[ "$owner" == hmc:hmc ]] || die "$d is owned by $owner, not hmc:hmc"
done
hmc_uid=$(in_root id -u hmc)
hmc_gid=$(in_root id -g hmc)
as_hmc() { chroot --userspec="$hmc_uid:$hmc_gid" "$root" /usr/bin/env -i PATH=/usr/bin:/bin \
  HOME=/var/lib/hmc LANG=C.UTF-8 "$@"; }

# 5. The installed tools on their own data, as user hmc.
as_hmc /usr/bin/hmc-synth --procedural reach --frames 3 --out /var/lib/hmc/synth > "$work/synth.log" 2>&1 ||
  { cat "$work/synth.log" >&2; die "the installed hmc-synth failed in the chroot"; }
recording="$repo/out/demo/wave-plain-150"
if [[ ! -f "$recording/frames.csv" ]]; then
  [[ -x "$build/tools/hmc-synth" ]] || die "no $build/tools/hmc-synth to render the demo recording"
  step "rendering the demo recording $recording (as tools/hmc-demo.sh does)"
  rm -rf "$recording"
  mkdir -p "$(dirname "$recording")"
  "$build/tools/hmc-synth" --procedural wave --frames 150 --scene plain --out "$recording" \
    > "$work/demo-synth.log" 2>&1 ||
    { cat "$work/demo-synth.log" >&2; die "hmc-synth could not render the demo recording"; }
fi
rm -rf "$root/tmp/demo"
cp -r "$recording" "$root/tmp/demo"
chmod -R a+rX "$root/tmp/demo"
step "the demo through the installed /usr/bin/hmc-track, as user hmc"
as_hmc /usr/bin/hmc-track --config /etc/hmc/tracker.yaml --replay /tmp/demo \
  --out /var/lib/hmc/demo --overlay /var/lib/hmc/demo/overlay.avi \
  --set log.console=false --set log.file=/var/log/hmc/demo.log > "$work/demo.txt" 2>&1 ||
  { cat "$work/demo.txt" >&2; die "the installed hmc-track failed on the demo recording"; }
sed -n '1,4p' "$work/demo.txt"
summary="$root/var/lib/hmc/demo/summary.json"
[[ -f "$summary" ]] || die "the installed hmc-track wrote no summary.json"
read -r frames_in frames_processed fps < <(python3 -c '
import json, sys
s = json.load(open(sys.argv[1]))
print(s["frames_in"], s["frames_processed"], round(s["fps"], 1))' "$summary")
frames_expected=$(($(wc -l < "$recording/frames.csv") - 1))
((frames_processed > 0 && frames_processed == frames_expected)) ||
  die "summary.json reports $frames_processed frames processed of $frames_expected"
[[ -s "$root/var/lib/hmc/demo/overlay.avi" ]] || die "no overlay video (OpenCV's videoio)"
grep -q "shared data /usr/share/hmc/config" "$root/var/log/hmc/demo.log" ||
  die "hmc-track did not find /usr/share/hmc/config"
grep -q "skin_model: /usr/share/hmc/config/skin/default.yaml" "$root/var/log/hmc/demo.log" ||
  die "hmc-track did not take the skin model from /usr/share/hmc/config"

# 6. An upgrade keeps an edited /etc/hmc/tracker.yaml: the same files as version <v>+check.1.
echo "# edited by check-deb" >> "$root/etc/hmc/tracker.yaml"
rm -rf "$work/repack"
dpkg-deb -R "$deb" "$work/repack"
sed -i "s/^Version: .*/Version: ${version}+check.1/" "$work/repack/DEBIAN/control"
dpkg-deb -b --root-owner-group "$work/repack" "$root/tmp/hmc_${version}+check.1_amd64.deb" > /dev/null
rm -rf "$work/repack"
in_root sh -c "cd /tmp && apt install -y ./hmc_${version}+check.1_amd64.deb" > "$work/apt-upgrade.log" 2>&1 ||
  { tail -20 "$work/apt-upgrade.log" >&2; die "the upgrade to ${version}+check.1 failed"; }
[[ "$(in_root dpkg-query -W -f='${Version}' hmc)" == "${version}+check.1" ]] || die "no upgrade"
grep -q '^# edited by check-deb$' "$root/etc/hmc/tracker.yaml" ||
  die "the upgrade lost the edit to /etc/hmc/tracker.yaml"
in_root id hmc > /dev/null || die "the upgrade lost user hmc"
step "upgrade to ${version}+check.1 kept the edited /etc/hmc/tracker.yaml"

# 7. apt remove: the files go, the conffile and the user stay.
in_root apt remove -y hmc > "$work/apt-remove.log" 2>&1 ||
  { tail -20 "$work/apt-remove.log" >&2; die "apt remove hmc failed"; }
[[ ! -e "$root/usr/bin/hmc-track" ]] || die "apt remove left /usr/bin/hmc-track"
[[ "$(in_root dpkg-query -W -f='${Status}' hmc)" == "deinstall ok config-files" ]] ||
  die "after apt remove, hmc is not in state config-files"
[[ -f "$root/etc/hmc/tracker.yaml" ]] || die "apt remove took the conffile (only purge may)"

# 8. apt purge: nothing is left.
in_root apt purge -y hmc > "$work/apt-purge.log" 2>&1 ||
  { tail -20 "$work/apt-purge.log" >&2; die "apt purge hmc failed"; }
status="$(in_root dpkg-query -W -f='${Status}' hmc 2> /dev/null || true)"
[[ -z "$status" || "$status" == *" not-installed" ]] || die "after apt purge hmc is '$status'"
left=()
while read -r path; do
  case "$path" in
    /. | /etc | /lib | /lib/systemd | /lib/systemd/system | /lib/udev | /lib/udev/rules.d | /usr | \
      /usr/bin | /usr/share | /usr/share/doc) continue ;;
  esac
  if [[ -e "$root$path" || -L "$root$path" ]]; then left+=("$path"); fi
done < "$work/hmc-files.txt"
((${#left[@]} == 0)) || die "apt purge left package files: ${left[*]}"
for d in /etc/hmc /var/log/hmc /var/lib/hmc /usr/share/hmc; do
  [[ ! -e "$root$d" ]] || die "apt purge left $d"
done
if in_root getent passwd hmc > /dev/null; then die "apt purge left user hmc"; fi
if in_root getent group hmc > /dev/null; then die "apt purge left group hmc"; fi
for g in video dialout plugdev; do
  members="$(in_root getent group "$g" | cut -d: -f4)"
  [[ ",$members," != *",hmc,"* ]] || die "apt purge left hmc in group $g"
done
step "apt remove and apt purge left nothing ($(wc -l < "$work/hmc-files.txt") package paths checked)"

total_s=$(seconds_since "$t_start")
cat << EOF

check-deb: PASSED on a debootstrap --variant=minbase bookworm chroot ($base_from)
  package        $(basename "$deb"): $(awk -v b="$deb_bytes" 'BEGIN { printf "%.1f MB", b / 1e6 }') ($deb_bytes bytes)
  installed      hmc itself $(awk -v k="$installed_kib" 'BEGIN { printf "%.1f MB", k / 1024 }') (Installed-Size $installed_kib KiB); with its $((newly - 1)) dependencies ($((strict - 1)) without their Recommends) $(awk -v k="$kib_used" 'BEGIN { printf "%.0f MB", k / 1024 }') on disk (+ $(awk -v k="$kib_archives" 'BEGIN { printf "%.0f MB", k / 1024 }') of .debs in apt's cache)
  install time   $install_s s (apt install, $cached of the packages cached from an earlier run)
  demo           $frames_processed of $frames_in frames through /usr/bin/hmc-track as user hmc, $fps fps
  total          $total_s s
EOF
