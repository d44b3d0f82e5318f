# The shell helpers of the soak scripts (soak-live.sh, soak-replay.sh): sourced, not run.
# Their reports are tools/soak_report.py's.

# The repository and the default build tree (HMC_BUILD_DIR, else build/release).
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${HMC_BUILD_DIR:-$repo/build/release}"

# Prints the header comment of script $1 (from line 2 to the first line that is not a comment)
# as its usage on stderr and exits 2.
soak_usage() {
  awk 'NR > 1 && !/^#/ { exit } NR > 1 { sub(/^# ?/, ""); print }' "$1" >&2
  exit 2
}

# soak_need_tools NAME BUILD TOOL...: exits 2 naming the first of BUILD/tools/TOOL not built.
soak_need_tools() {
  local name=$1 build=$2 tool
  shift 2
  for tool in "$@"; do
    [[ -x $build/tools/$tool ]] || {
      echo "$name: $build/tools/$tool not found (build first, or pass --build DIR)" >&2
      exit 2
    }
  done
}

# soak_sample PID: "resident KiB,peak resident KiB,open fds,threads" of a running process, from
# /proc; fails when the process has gone.
soak_sample() {
  local pid=$1 status fds
  status=$(cat "/proc/$pid/status" 2> /dev/null) || return 1
  fds=$(find "/proc/$pid/fd" -mindepth 1 -maxdepth 1 2> /dev/null | wc -l)
  awk -v fds="$fds" '/^VmRSS:/ { r = $2 } /^VmHWM:/ { h = $2 } /^Threads:/ { t = $2 }
    END { if (r == "") exit 1; print r "," h "," fds "," t }' <<< "$status"
}
