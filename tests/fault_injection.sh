#!/usr/bin/env bash
# Fault injection for the round protocol (docs/protocol.md): multi-process
# navigation sessions over udpm inside a private network namespace (run it
# through tests/netns_run.sh), with datagrams dropped by iptables' statistic
# match, services SIGKILLed at random moments (restarted with the same flags,
# or not), and the mistakes a new lab user makes. Every trial then reads the
# session database: a session that should complete holds exactly the rounds
# of an uninterrupted run of the same seed, each once, and is `completed`; one
# that cannot is `aborted` (or refused) with the reason, within the deadline.
#
#   tests/netns_run.sh tests/fault_injection.sh BUILD_DIR [options]
#
#   --trials N       trials of each loss, kill and abort fault (default 1: the CI
#                    size); the mistakes and forged trials run once
#   --rounds R       rounds per session (default 8)
#   --loss LIST      loss probabilities to try (default 0.01,0.05,0.20)
#   --only LIST      fault kinds to run: loss,kill,abort,mistakes,forged (default all)
#   --keep DIR       keep every trial's database and logs in DIR
#
# Prints one line per trial and a summary "N passed, M failed"; exits 1 when a
# trial failed. QUIET= (empty) in the environment shows the designer's info log. The figures of the closing notes come from --trials 20 / 50.
set -uo pipefail

case ${1:-} in
  -h|--help) awk 'NR > 1 && !/^#/ { exit } NR > 1 { sub(/^# ?/, ""); print }' "${BASH_SOURCE[0]}"; exit 0 ;;
  ""|-*) echo "usage: fault_injection.sh BUILD_DIR [options] (got '${1:-}'; see --help)" >&2; exit 2 ;;
esac
build=$1
shift
trials=1
rounds=8
losses=0.01,0.05,0.20
only=loss,kill,abort,mistakes,forged
keep=""
while [ $# -gt 0 ]; do
  case "$1" in
    --trials) trials=${2:?}; shift 2 ;;
    --rounds) rounds=${2:?}; shift 2 ;;
    --loss) losses=${2:?}; shift 2 ;;
    --only) only=${2:?}; shift 2 ;;
    --keep) keep=${2:?}; shift 2 ;;
    -h|--help) awk 'NR > 1 && !/^#/ { exit } NR > 1 { sub(/^# ?/, ""); print }' "${BASH_SOURCE[0]}"; exit 0 ;;
    *) echo "fault_injection: unknown option '$1'" >&2; exit 2 ;;
  esac
done
command -v sqlite3 >/dev/null || { echo "fault_injection: needs sqlite3" >&2; exit 2; }
command -v iptables >/dev/null || { echo "fault_injection: needs iptables" >&2; exit 2; }

URL='udpm://239.255.76.67:7667?ttl=0'
SEED=7
DEADLINE=5        # seconds: the abort and mistake trials wait for it
LOSS_DEADLINE=60  # the default: under loss only a dead service should end a session
work=$(mktemp -d)
trap 'stop_all; rm -rf "$work"' EXIT
passed=0
failed=0
declare -A pid cmd

log() { printf 'fault_injection: %s\n' "$*"; }

start() {  # NAME ARGV...: starts (or restarts) a service, remembering its command
  local name=$1; shift
  cmd[$name]="$*"
  "$@" >>"$trial_dir/$name.log" 2>&1 &
  pid[$name]=$!
}

restart() { start "$1" ${cmd[$1]}; }

stop_all() { stop_all_quietly 2>/dev/null; }
stop_all_quietly() {
  local p
  for p in "${pid[@]}"; do kill -TERM "$p" 2>/dev/null; done
  for _ in $(seq 30); do
    local alive=0
    for p in "${pid[@]}"; do kill -0 "$p" 2>/dev/null && alive=1; done
    [ $alive = 0 ] && break
    sleep 0.1
  done
  for p in "${pid[@]}"; do kill -KILL "$p" 2>/dev/null; done
  wait 2>/dev/null
  pid=()
  cmd=()
  iptables -F INPUT 2>/dev/null
}

new_trial() {  # NAME
  trial=$1
  trial_dir=$work/$trial
  mkdir -p "$trial_dir"
  db=$trial_dir/session.db
  session=$trial
  d_workers=2
  d_rounds=$rounds
  d_deadline=$DEADLINE
  key_args=()
}

# The services of a session (not the designer), as deploy/one-host.launch has them.
start_services() {  # [EXTRA WORKER ARGS...]
  start recorder "$build/services/cred-recorder" --lcm-url "$URL" "${key_args[@]}" --db "$db"
  start sampler "$build/services/cred-belief-sampler" --lcm-url "$URL" "${key_args[@]}"
  start collector "$build/services/cred-preference-collector" --lcm-url "$URL" "${key_args[@]}"
  start worker-0 "$build/services/cred-planner-worker" --lcm-url "$URL" "${key_args[@]}" \
    --worker-id worker-0 "$@"
  start worker-1 "$build/services/cred-planner-worker" --lcm-url "$URL" "${key_args[@]}" \
    --worker-id worker-1 "$@"
}

designer_args() {
  echo --transport udpm --lcm-url "$URL" "${key_args[@]}" --workers "$d_workers" \
    --rounds "$d_rounds" --seed "$SEED" \
    --session-id "$session" --deadline-s "$d_deadline" ${QUIET---quiet}
}

start_designer() {  # [EXTRA ARGS...]
  start designer "$build/tools/cred" run $(designer_args) "$@"
}

wait_designer() {  # TIMEOUT_S: sets designer_status (-1 on timeout)
  local waited=0
  designer_status=-1
  while [ "$waited" -lt $(($1 * 10)) ]; do
    if ! kill -0 "${pid[designer]}" 2>/dev/null; then
      wait "${pid[designer]}"
      designer_status=$?
      return
    fi
    sleep 0.1
    waited=$((waited + 1))
  done
}

# Reads wait for the recorder's own transactions (a restarted recorder
# recovers the WAL under an exclusive lock).
sqlite3() { command sqlite3 -cmd '.timeout 10000' "$@"; }

rounds_of() {  # DB SESSION: the rounds as they must match, one per line
  sqlite3 -separator '|' "$1" "select round, answer, features_a, features_b, theta, belief_mean,
    info_gain from rounds where session_id = '$2' order by round" 2>/dev/null
}
status_of() { sqlite3 "$1" "select status from sessions where id = '$2'" 2>/dev/null; }
detail_of() { sqlite3 "$1" "select end_detail from sessions where id = '$2'" 2>/dev/null; }

pass() { passed=$((passed + 1)); printf 'PASS %-28s %s\n' "$trial" "$*"; finish_trial; }
fail() {
  failed=$((failed + 1))
  printf 'FAIL %-28s %s\n' "$trial" "$*"
  tail -n 5 "$trial_dir"/*.log 2>/dev/null | sed 's/^/    /'
  finish_trial
}
finish_trial() {
  stop_all
  [ -n "$keep" ] && mkdir -p "$keep" && cp -r "$trial_dir" "$keep/"
  rm -rf "$trial_dir"
}

# A session that must end completed with exactly the reference rounds.
check_complete() {  # EXTRA_DESCRIPTION
  local got status
  got=$(rounds_of "$db" "$session")
  status=$(status_of "$db" "$session")
  if [ "$designer_status" != 0 ]; then
    fail "designer exited $designer_status, expected 0 $1"
  elif [ "$status" != completed ]; then
    fail "status '$status', expected completed $1"
  elif [ "$got" != "$reference" ]; then
    fail "rounds differ from the uninterrupted run ($(printf '%s\n' "$got" | grep -c .) of $rounds rows) $1"
  else
    pass "$rounds rounds = reference, completed $1"
  fi
}

# SIGKILLs KIND at a random moment within the fault-free session's length;
# sets delay_ms, and killed=0 (with designer_status) when the designer had
# already finished, so there was nothing left to disturb.
kill_at_random_moment() {  # KIND
  delay_ms=$(( 100 + RANDOM % (ref_ms > 200 ? ref_ms - 100 : 100) ))
  sleep "$(awk "BEGIN {print $delay_ms / 1000}")"
  if ! kill -0 "${pid[designer]}" 2>/dev/null; then
    killed=0
    wait "${pid[designer]}"
    designer_status=$?
    return
  fi
  killed=1
  { kill -KILL "${pid[$1]}"; wait "${pid[$1]}"; } 2>/dev/null
}

# ---------------------------------------------------------------- reference
new_trial reference
start_services
t0=$(date +%s%N)
start_designer
wait_designer 120
ref_ms=$(( ($(date +%s%N) - t0) / 1000000 ))
reference=$(rounds_of "$db" "$session")
if [ "$designer_status" != 0 ] || [ "$(printf '%s\n' "$reference" | grep -c .)" != "$rounds" ]; then
  fail "the fault-free session did not complete (exit $designer_status)"
  echo "$passed passed, $failed failed"
  exit 1
fi
pass "fault-free session: $rounds rounds in $ref_ms ms"
# Each trial uses its own session id; the reference rows do not contain it.

want() { [[ ",$only," == *",$1,"* ]]; }

# ------------------------------------------------------------ datagram loss
if want loss; then
  IFS=, read -r -a loss_list <<<"$losses"
  for p in "${loss_list[@]}"; do
    for ((t = 1; t <= trials; t++)); do
      new_trial "loss-$p-$t"
      iptables -A INPUT -i lo -d 224.0.0.0/4 -p udp -m statistic --mode random \
        --probability "$p" -j DROP || { fail "iptables failed"; continue; }
      start_services
      t0=$(date +%s%N)
      d_deadline=$LOSS_DEADLINE
      start_designer
      wait_designer 300
      ms=$(( ($(date +%s%N) - t0) / 1000000 ))
      iptables -F INPUT
      check_complete "in $ms ms (fault-free $ref_ms ms, x$(awk "BEGIN {printf \"%.2f\", $ms / $ref_ms}"))"
    done
  done
fi

# ------------------------------------------------ SIGKILL and restart
if want kill; then
  for kind in designer sampler collector recorder worker-1; do
    for ((t = 1; t <= trials; t++)); do
      new_trial "kill-$kind-$t"
      start_services
      start_designer
      kill_at_random_moment "$kind"
      if [ $killed = 0 ]; then
        check_complete "(the session had ended before the SIGKILL at $delay_ms ms)"
        continue
      fi
      sleep 0.5
      if [ "$kind" != designer ]; then
        restart "$kind"
      elif [ "$(sqlite3 "$db" "select count(*) from sessions where id = '$session'")" = 1 ]; then
        # A designer comes back by resuming from the recorder's database, as
        # deploy/launch.sh restarts it.
        start designer "$build/tools/cred" run $(designer_args) --resume "$db" --session "$session"
      else
        start_designer  # killed before the session was stored: it starts again
      fi
      wait_designer 120
      check_complete "(SIGKILL at $delay_ms ms, restarted)"
    done
  done
fi

# ---------------------------------------- SIGKILL without restart: aborted
if want abort; then
  for kind in sampler collector recorder; do
    for ((t = 1; t <= trials; t++)); do
      new_trial "abort-$kind-$t"
      start_services
      start_designer
      kill_at_random_moment "$kind"
      t0=$(date +%s%N)
      [ $killed = 1 ] && wait_designer $((DEADLINE * 4))
      ms=$(( ($(date +%s%N) - t0) / 1000000 ))
      status=$(status_of "$db" "$session")
      case $kind in
        sampler) expect_status=aborted; expect_reason='belief sampler' ;;
        collector) expect_status=aborted; expect_reason='preference collector' ;;
        # No one is left to write: the session stays running, or has no row
        # when the recorder died before it acknowledged the session.
        recorder) expect_status=running; expect_reason='recorder' ;;
      esac
      reason=$(detail_of "$db" "$session")
      [ "$kind" = recorder ] && reason=$(grep -o 'no progress.*' "$trial_dir/designer.log" | tail -1)
      if [ "$designer_status" = 0 ] && [ "$(rounds_of "$db" "$session" | grep -c .)" = "$rounds" ]; then
        pass "the session had finished before the SIGKILL at $delay_ms ms"
      elif [ "$designer_status" = -1 ] || [ "$designer_status" = 0 ]; then
        fail "designer exit $designer_status, expected a non-zero exit within the deadline"
      elif [ "$status" != "$expect_status" ] && ! { [ "$kind" = recorder ] && [ -z "$status" ]; }; then
        fail "status '$status', expected $expect_status"
      elif [[ "$reason" != *"$expect_reason"* ]]; then
        fail "the reason does not name the $expect_reason: $reason"
      else
        pass "exit $designer_status ${ms} ms after the SIGKILL, $status: ${reason:0:90}"
      fi
    done
  done
fi

# ----------------------------------------------------------------- mistakes
if want mistakes; then
  # No recorder over udpm: the session does not start, and says why.
  new_trial no-recorder
  start sampler "$build/services/cred-belief-sampler" --lcm-url "$URL"
  start collector "$build/services/cred-preference-collector" --lcm-url "$URL"
  start worker-0 "$build/services/cred-planner-worker" --lcm-url "$URL" --worker-id worker-0
  d_workers=1
  start_designer
  wait_designer $((DEADLINE * 4))
  if [ "$designer_status" != 0 ] && [ "$designer_status" != -1 ] &&
     grep -q 'recorder' "$trial_dir/designer.log"; then
    pass "refused with exit $designer_status: $(grep -o 'no progress.*' "$trial_dir/designer.log" | tail -1 | cut -c1-80)"
  else
    fail "exit $designer_status without naming the recorder"
  fi

  # No belief sampler: aborted with the reason in the database.
  new_trial no-sampler
  start recorder "$build/services/cred-recorder" --lcm-url "$URL" --db "$db"
  start collector "$build/services/cred-preference-collector" --lcm-url "$URL"
  start worker-0 "$build/services/cred-planner-worker" --lcm-url "$URL" --worker-id worker-0
  d_workers=1
  start_designer
  wait_designer $((DEADLINE * 4))
  if [ "$designer_status" = 1 ] && [ "$(status_of "$db" "$session")" = aborted ] &&
     [[ "$(detail_of "$db" "$session")" == *"belief sampler"* ]]; then
    pass "aborted: $(detail_of "$db" "$session" | cut -c1-90)"
  else
    fail "exit $designer_status, status '$(status_of "$db" "$session")': $(detail_of "$db" "$session")"
  fi

  # A planner worker loaded with another configuration of the map is named and gets no work.
  new_trial other-map-worker
  start recorder "$build/services/cred-recorder" --lcm-url "$URL" --db "$db"
  start sampler "$build/services/cred-belief-sampler" --lcm-url "$URL"
  start collector "$build/services/cred-preference-collector" --lcm-url "$URL"
  start worker-0 "$build/services/cred-planner-worker" --lcm-url "$URL" --worker-id worker-0 \
    --segments 4
  d_workers=1
  start_designer
  wait_designer $((DEADLINE * 4))
  if [ "$designer_status" != 0 ] && [ "$designer_status" != -1 ] &&
     grep -q 'worker-0 plans .navigation. with domain fingerprint' "$trial_dir/designer.log" &&
     [ "$(rounds_of "$db" "$session" | grep -c .)" = 0 ]; then
    pass "refused, naming the worker's fingerprint; no round stored"
  else
    fail "exit $designer_status; the mismatched worker was not named or rounds were stored"
  fi

  # A rerun of a stored session id with other settings fails and changes nothing.
  new_trial conflicting-rerun
  start_services
  start_designer
  wait_designer 120
  before=$(rounds_of "$db" "$session"; status_of "$db" "$session")
  d_rounds=$((rounds + 2))
  start designer "$build/tools/cred" run $(designer_args)
  wait_designer $((DEADLINE * 4))
  after=$(rounds_of "$db" "$session"; status_of "$db" "$session")
  if [ "$designer_status" != 0 ] && [ "$designer_status" != -1 ] && [ "$before" = "$after" ] &&
     grep -q 'refused session' "$trial_dir/designer.log"; then
    pass "refused with exit $designer_status; the stored session is unchanged"
  else
    fail "exit $designer_status; database changed: $([ "$before" = "$after" ] && echo no || echo yes)"
  fi

  # SIGINT marks the session interrupted; --resume finishes it with the reference rounds.
  new_trial interrupted
  start_services
  start_designer
  # Mid-session, whatever the machine's speed: once two rounds are stored.
  for _ in $(seq 600); do
    [ "$(sqlite3 "$db" "select count(*) from rounds where session_id = '$session'" 2>/dev/null)" \
      -ge 2 ] 2>/dev/null && break
    kill -0 "${pid[designer]}" 2>/dev/null || break
    sleep 0.05
  done
  kill -INT "${pid[designer]}"
  wait_designer 30
  status=$(status_of "$db" "$session")
  if [ "$designer_status" != 130 ] || [ "$status" != interrupted ]; then
    fail "after SIGINT: exit $designer_status, status '$status' (expected 130, interrupted)"
  else
    start designer "$build/tools/cred" run $(designer_args) --resume "$db" --session "$session"
    wait_designer 120
    check_complete "(SIGINT, then --resume)"
  fi
fi

# ----------------------------------------------- strangers on the network
if want forged; then
  # With a session key, forged and replayed messages from a process without
  # it (tests/forger.cc: answers, rounds, queries, starts, ends, plan results,
  # ghost heartbeats) change nothing.
  new_trial forged
  (umask 077 && head -c 32 /dev/urandom >"$trial_dir/session.key")
  key_args=(--key-file "$trial_dir/session.key")
  start_services
  start forger "$build/tests/cred-forger" --lcm-url "$URL"
  start_designer
  wait_designer 120
  { kill -TERM "${pid[forger]}"; wait "${pid[forger]}"; } 2>/dev/null
  forged=$(grep -o 'published [0-9]*' "$trial_dir/forger.log" | grep -o '[0-9]*')
  sessions=$(sqlite3 "$db" "select count(*) from sessions")
  if [ "${forged:-0}" -lt 100 ]; then
    fail "the forger published only ${forged:-0} messages"
  elif [ "$sessions" != 1 ]; then
    fail "the database holds $sessions sessions; the forged SESSION_START made one"
  else
    check_complete "under $forged forged and replayed messages"
  fi
fi

echo "$passed passed, $failed failed"
[ "$failed" = 0 ]
