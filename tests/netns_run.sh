#!/bin/sh
# Runs a command inside a private network namespace whose loopback carries
# multicast, so udpm:// tests never join a group on the machine's network.
# Exits 77 (CTest: skipped) when namespaces cannot be made here (not root).
if ! unshare -n true 2>/dev/null; then
  echo "netns_run: cannot create a network namespace (needs root): skipping" >&2
  exit 77
fi
exec unshare -n sh -c 'ip link set lo up && ip route add 224.0.0.0/4 dev lo && exec "$@"' sh "$@"
