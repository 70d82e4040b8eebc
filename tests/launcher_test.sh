#!/usr/bin/env bash
# deploy/launch.sh end to end, inside a private network namespace
# (tests/netns_run.sh makes it):
# 1. a 2-worker multi-process session runs to the end, the recorder writes
#    every round, and no process of it is left behind;
# 2. supervision: the belief sampler, a planner worker and the designer are
#    SIGKILLed mid-session; the launcher restarts them (the designer with
#    --resume) and the session completes with every round once;
# 3. SIGTERM of the launcher (what Ctrl-C does to it in a terminal: a script's
#    background job cannot take SIGINT) marks the session interrupted;
# 4. launch.sh --resume continues it to the end;
# 5. plan traffic on ports of its own (--plan-port): the session of 1 again,
#    with a worker SIGKILLed mid-session and restarted on its port, asks the
#    same queries, and its plan messages never reach the session URL.
set -euo pipefail
repo=$(cd "$(dirname "$0")/.." && pwd)
build=${1:?usage: launcher_test.sh BUILD_DIR}
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
fail() { echo "launcher_test: FAIL: $*" >&2; exit 1; }
sql() { sqlite3 -cmd '.timeout 10000' "$1" "$2" 2>/dev/null || true; }
launch() {  # DB OUT LOGS -- RUN_ARGS...: the launcher itself (exec), so it can be signalled
  local db=$1 out=$2 logs=$3; shift 4
  CRED_BUILD_DIR=$build exec "$repo/deploy/launch.sh" --workers 2 --db "$db" --logs "$logs" \
    -- "$@" >"$out" 2>&1
}
pid_of() { sed -n "s/^launch: started $1 *pid \\([0-9]*\\)$/\\1/p" "$2" | tail -1; }
wait_launch() {  # PID OUT WHAT: waits for a launcher in the background; fails unless it exits 0
  local status
  set +e
  wait "$1"
  status=$?
  set -e
  [ "$status" = 0 ] || { cat "$2" >&2; fail "$3 exited $status"; }
}
wait_rounds() {  # DB SESSION N: until N rounds are stored (30 s at most)
  for _ in $(seq 300); do
    [ "$(sql "$1" "select count(*) from rounds where session_id = '$2'")" -ge "$3" ] 2>/dev/null &&
      return 0
    sleep 0.1
  done
  return 1
}

# 1. A session to the end.
(launch "$dir/one.db" "$dir/one.txt" "$dir/logs1" -- --rounds 3 --seed 4 \
  --session-id launcher-test --quiet) || { cat "$dir/one.txt" "$dir"/logs1/*.log >&2; fail "launch.sh exited non-zero"; }
grep -q '^Done after 3 rounds' "$dir/one.txt" || { cat "$dir/one.txt" >&2; fail "no summary"; }
grep -c 'started worker-' "$dir/one.txt" | grep -qx 2 || fail "expected 2 planner workers"
[ "$(sql "$dir/one.db" "select count(*) from rounds where session_id = 'launcher-test'")" = 3 ] ||
  fail "the database does not hold 3 rounds"
[ "$(sql "$dir/one.db" "select status from sessions where id = 'launcher-test'")" = completed ] ||
  fail "the session is not completed"
for pid in $(sed -n 's/.*pid \([0-9]*\)$/\1/p' "$dir/one.txt"); do
  ! kill -0 "$pid" 2>/dev/null || fail "process $pid is still running"
done
echo "launcher_test: 3 rounds recorded by a 2-worker multi-process session; all processes stopped"

# 2. Supervision: services and the designer die and come back.
launch "$dir/two.db" "$dir/two.txt" "$dir/logs2" -- --rounds 14 --seed 5 \
  --session-id supervised --quiet &
launcher=$!
wait_rounds "$dir/two.db" supervised 2 || fail "the supervised session made no progress"
kill -KILL "$(pid_of belief-sampler "$dir/two.txt")" "$(pid_of worker-1 "$dir/two.txt")"
wait_rounds "$dir/two.db" supervised 7 || fail "no progress after the sampler and a worker died"
kill -KILL "$(pid_of designer "$dir/two.txt")"
wait_launch "$launcher" "$dir/two.txt" "the supervised launch"
grep -q 'launch: belief-sampler exited (status 137); restarting' "$dir/two.txt" ||
  fail "the sampler's restart was not logged"
grep -q 'launch: designer died (status 137); resuming session supervised' "$dir/two.txt" ||
  fail "the designer's resume was not logged"
[ "$(sql "$dir/two.db" "select count(distinct round) || '/' || count(*) from rounds where session_id = 'supervised'")" = 14/14 ] ||
  fail "the database does not hold rounds 1..14 once each"
[ "$(sql "$dir/two.db" "select status from sessions where id = 'supervised'")" = completed ] ||
  fail "the supervised session is not completed"
echo "launcher_test: sampler, worker and designer SIGKILLed and restarted; 14 rounds, completed"

# 3. SIGTERM (Ctrl-C): interrupted, resumable.
launch "$dir/three.db" "$dir/three.txt" "$dir/logs3" -- --rounds 40 --seed 6 \
  --session-id ctrl-c --quiet &
launcher=$!
wait_rounds "$dir/three.db" ctrl-c 2 || fail "the third session made no progress"
kill -TERM "$launcher"
set +e
wait "$launcher"
status=$?
set -e
[ "$status" = 130 ] || { cat "$dir/three.txt" >&2; fail "after SIGTERM the launcher exited $status, expected 130"; }
[ "$(sql "$dir/three.db" "select status from sessions where id = 'ctrl-c'")" = interrupted ] ||
  fail "after SIGTERM the session is not interrupted"
echo "launcher_test: SIGTERM marked the session interrupted (exit 130)"

# 4. After everything died: --resume continues the interrupted session to the end.
(CRED_BUILD_DIR=$build exec "$repo/deploy/launch.sh" --workers 2 --db "$dir/three.db" \
  --logs "$dir/logs4" --resume -- --quiet >"$dir/four.txt" 2>&1) ||
  { cat "$dir/four.txt" >&2; fail "launch.sh --resume exited non-zero"; }
grep -q 'Resuming session ctrl-c after round' "$dir/four.txt" || fail "the designer did not resume"
[ "$(sql "$dir/three.db" "select count(distinct round) || '/' || count(*) from rounds where session_id = 'ctrl-c'")" = 40/40 ] ||
  fail "the resumed session does not hold rounds 1..40 once each"
[ "$(sql "$dir/three.db" "select status from sessions where id = 'ctrl-c'")" = completed ] ||
  fail "the resumed session is not completed"
echo "launcher_test: launch.sh --resume completed the interrupted session (40 rounds)"

# 5. --plan-port: the same session as 1 (same seed), plan traffic on ports of its own.
(CRED_BUILD_DIR=$build exec "$repo/deploy/launch.sh" --workers 2 --db "$dir/five.db" \
  --logs "$dir/logs5" --plan-port 7700 -- --rounds 3 --seed 4 --session-id launcher-test \
  --quiet >"$dir/five.txt" 2>&1) || { cat "$dir/five.txt" "$dir"/logs5/*.log >&2; fail "launch.sh --plan-port exited non-zero"; }
grep -q -- '--plan-url udpm://239.255.76.67:7700?ttl=0' "$dir/five.txt" ||
  fail "the designer was not given --plan-url on port 7700"
queries="select round, theta, features_a, features_b, answer from rounds
  where session_id = 'launcher-test' order by round"
[ "$(sql "$dir/five.db" "$queries")" = "$(sql "$dir/one.db" "$queries")" ] ||
  fail "with --plan-port the session asked other queries than without"
[ "$(sql "$dir/one.db" "select count(*) from messages where channel like 'CRED_PLAN_%'")" -gt 0 ] ||
  fail "without --plan-port the recorder heard no plan traffic"
[ "$(sql "$dir/five.db" "select count(*) from messages where channel like 'CRED_PLAN_%'")" = 0 ] ||
  fail "with --plan-port plan traffic reached the session URL"
# A worker SIGKILLed mid-session comes back on its own port and the session ends.
launch_ports() {
  CRED_BUILD_DIR=$build exec "$repo/deploy/launch.sh" --workers 2 --db "$dir/six.db" \
    --logs "$dir/logs6" --plan-port 7700 -- --rounds 12 --seed 7 --session-id ports --quiet \
    >"$dir/six.txt" 2>&1
}
launch_ports &
launcher=$!
wait_rounds "$dir/six.db" ports 3 || fail "the --plan-port session made no progress"
kill -KILL "$(pid_of worker-0 "$dir/six.txt")" "$(pid_of worker-1 "$dir/six.txt")"
wait_launch "$launcher" "$dir/six.txt" "the --plan-port session"
grep -q 'launch: worker-0 exited (status 137); restarting' "$dir/six.txt" ||
  fail "worker-0's restart was not logged"
[ "$(sql "$dir/six.db" "select count(distinct round) || '/' || count(*) from rounds where session_id = 'ports'")" = 12/12 ] ||
  fail "the --plan-port session does not hold rounds 1..12 once each"
echo "launcher_test: --plan-port asks the same queries, keeps plan traffic off the session URL, and survives both workers SIGKILLed"
