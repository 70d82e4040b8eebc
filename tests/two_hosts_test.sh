#!/usr/bin/env bash
# The multi-host recipe of docs/deploy.md on two "hosts": two network
# namespaces joined by a veth pair (addresses of the TEST-NET-1 documentation
# range, which exist only inside them), multicast routed over the veth. Host A
# runs the recorder, belief sampler, collector and designer; host B runs the
# two planner workers. Over udpm with ttl=1, signed with a session key, the
# session completes, every
# round is stored, and the plans came from host B's workers.
# Exits 77 (CTest: skipped) when namespaces cannot be made here (not root).
set -euo pipefail
repo=$(cd "$(dirname "$0")/.." && pwd)
build=${1:?usage: two_hosts_test.sh BUILD_DIR}
a=cred-host-a-$$
b=cred-host-b-$$
if ! ip netns add "$a" 2>/dev/null; then
  echo "two_hosts_test: cannot create network namespaces (needs root): skipping" >&2
  exit 77
fi
dir=$(mktemp -d)
cleanup() {
  local pids
  pids=$(ip netns pids "$a" 2>/dev/null; ip netns pids "$b" 2>/dev/null)
  { [ -n "$pids" ] && kill -TERM $pids; sleep 0.5; [ -n "$pids" ] && kill -KILL $pids; wait; } \
    2>/dev/null || true
  ip netns del "$a" 2>/dev/null || true
  ip netns del "$b" 2>/dev/null || true
  rm -rf "$dir"
}
trap cleanup EXIT
fail() { echo "two_hosts_test: FAIL: $*" >&2; tail -n 20 "$dir"/*.log >&2 || true; exit 1; }

ip netns add "$b"
ip link add veth-a netns "$a" type veth peer name veth-b netns "$b"
ip -n "$a" addr add 192.0.2.1/24 dev veth-a
ip -n "$b" addr add 192.0.2.2/24 dev veth-b
for ns in "$a" "$b"; do
  ip -n "$ns" link set lo up
done
ip -n "$a" link set veth-a up
ip -n "$b" link set veth-b up
ip -n "$a" route add 224.0.0.0/4 dev veth-a
ip -n "$b" route add 224.0.0.0/4 dev veth-b

url='udpm://239.255.76.67:7667?ttl=1'
# ttl=1 reaches other hosts: the session is signed with a key both hosts hold.
(umask 077; head -c 32 /dev/urandom >"$dir/session.key")
key=(--key-file "$dir/session.key")
on() { local ns=$1 name=$2; shift 2; ip netns exec "$ns" "$@" >"$dir/$name.log" 2>&1 & }
on "$b" worker-b0 "$build/services/cred-planner-worker" --lcm-url "$url" "${key[@]}" --worker-id host-b-0
on "$b" worker-b1 "$build/services/cred-planner-worker" --lcm-url "$url" "${key[@]}" --worker-id host-b-1
on "$a" recorder "$build/services/cred-recorder" --lcm-url "$url" "${key[@]}" --db "$dir/session.db"
on "$a" sampler "$build/services/cred-belief-sampler" --lcm-url "$url" "${key[@]}"
on "$a" collector "$build/services/cred-preference-collector" --lcm-url "$url" "${key[@]}"
ip netns exec "$a" "$build/tools/cred" run --transport udpm --lcm-url "$url" "${key[@]}" --workers 2 \
  --rounds 5 --seed 3 --session-id two-hosts --deadline-s 20 --quiet >"$dir/designer.log" 2>&1 \
  || fail "the designer on host A exited non-zero"

grep -q '^Done after 5 rounds' "$dir/designer.log" || fail "no summary"
rounds=$(sqlite3 "$dir/session.db" "select count(*) from rounds where session_id = 'two-hosts'")
status=$(sqlite3 "$dir/session.db" "select status from sessions where id = 'two-hosts'")
[ "$rounds" = 5 ] || fail "the database holds $rounds rounds, expected 5"
[ "$status" = completed ] || fail "status '$status', expected completed"
# Host B's workers planned: their results were recorded on host A.
results=$(sqlite3 "$dir/session.db" "select count(*) from messages where session_id = 'two-hosts'
  and channel = 'CRED_PLAN_RESULT'")
[ "$results" -gt 0 ] || fail "no plan result from host B was recorded"
echo "two_hosts_test: 5 rounds over a veth pair, $results plan results from host B's workers"
