#!/usr/bin/env bash
# deploy/launch.sh runs a multi-process session with 2 planner workers to the
# end, the recorder writes every round, and no process of it is left behind.
# Runs inside a private network namespace (tests/netns_run.sh makes it).
set -euo pipefail
repo=$(cd "$(dirname "$0")/.." && pwd)
build=${1:?usage: launcher_test.sh BUILD_DIR}
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
fail() { echo "launcher_test: FAIL: $*" >&2; exit 1; }

CRED_BUILD_DIR=$build "$repo/deploy/launch.sh" --workers 2 --db "$dir/session.db" \
  --url 'udpm://239.255.76.67:7667?ttl=0' --logs "$dir/logs" \
  -- --rounds 3 --seed 4 --session-id launcher-test --quiet >"$dir/out.txt" 2>&1 \
  || { cat "$dir/out.txt" "$dir"/logs/*.log >&2; fail "launch.sh exited non-zero"; }

grep -q '^Done after 3 rounds' "$dir/out.txt" || { cat "$dir/out.txt" >&2; fail "no summary"; }
grep -c 'started worker-' "$dir/out.txt" | grep -qx 2 || fail "expected 2 planner workers"
rounds=$(sqlite3 "$dir/session.db" "select count(*) from rounds where session_id = 'launcher-test'")
[ "$rounds" = 3 ] || fail "the database holds $rounds rounds, expected 3"
status=$(sqlite3 "$dir/session.db" "select status from sessions where id = 'launcher-test'")
[ "$status" = completed ] || fail "session status '$status', expected completed"
# Every process the launcher started has stopped.
for pid in $(sed -n 's/.*pid \([0-9]*\)$/\1/p' "$dir/out.txt"); do
  ! kill -0 "$pid" 2>/dev/null || fail "process $pid is still running"
done
echo "launcher_test: 3 rounds recorded by a 2-worker multi-process session; all processes stopped"
