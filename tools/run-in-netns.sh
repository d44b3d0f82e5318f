#!/bin/sh
# Runs a command in a private network namespace whose loopback is up and also answers on
# 127.0.0.2, so two fake GigE Vision cameras (127.0.0.1 and 127.0.0.2) and the driver talk
# to each other without touching the host's network. Needs root (or CAP_SYS_ADMIN).
#
#   tools/run-in-netns.sh COMMAND [ARG...]
#
# Already inside such a namespace (HMC_IN_NETNS=1) it just runs the command.
set -eu

if [ "$#" -eq 0 ]; then
  echo "usage: $0 COMMAND [ARG...]" >&2
  exit 2
fi

if [ "${HMC_IN_NETNS:-}" = "1" ]; then
  exec "$@"
fi

if ! command -v unshare >/dev/null 2>&1 || ! command -v ip >/dev/null 2>&1; then
  echo "$0: needs unshare (util-linux) and ip (iproute2)" >&2
  exit 2
fi

HMC_IN_NETNS=1 exec unshare -n sh -c '
  set -e
  ip link set lo up
  ip addr add 127.0.0.2/32 dev lo
  exec "$@"
' run-in-netns "$@"
