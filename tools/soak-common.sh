# The shell helpers of the soak scripts (soak-live.sh, soak-replay.sh): sourced, not run.
# Their reports are tools/soak_report.py's.

# shellcheck source=tools/common.sh
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"  # sets repo and the default build

# Prints the header comment of script $1 (from line 2 to the first line that is not a comment)
# as its usage on stderr and exits 2.
soak_usage() {
  awk 'NR > 1 && !/^#/ { exit } NR > 1 { sub(/^# ?/, ""); print }' "$1" >&2
  exit 2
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
