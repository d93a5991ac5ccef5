#!/usr/bin/env bash
# Runs the given command inside a new network namespace whose only interface is its own
# loopback, with multicast routed on it: DDS discovery and data never leave it (issue 20's
# network rule). Every DDS test and experiment goes through this script.
#   tests/ros2/netns.sh CMD ARGS...
set -euo pipefail
if [ "${BLENDCHAIR_IN_NETNS:-}" != "1" ]; then
  exec unshare -n env BLENDCHAIR_IN_NETNS=1 "$0" "$@"
fi
ip link set lo up
ip link set lo multicast on
ip route add 224.0.0.0/4 dev lo
# Nothing but loopback may exist here.
if ip -o link show | grep -v ': lo:' | grep -q .; then
  echo "netns.sh: an interface other than lo is present" >&2
  exit 3
fi
exec "$@"
