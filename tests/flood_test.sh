#!/usr/bin/env bash
# A hostile flood (docs/security.md): the services of a signed session keep
# serving while a process without the key (tests/forger.cc --rate) publishes
# R messages per second on every CRED channel: unsigned and wrongly signed
# copies of the session's messages, forged answers, rounds, queries, starts,
# ends, plan results and heartbeats, messages of made-up sessions, replays,
# random bytes and oversized messages. Sessions run back to back for the
# whole flood, each must complete with the rounds of a flood-free run of the
# same seed, and afterwards the database holds only those sessions. Prints
# each service's memory (VmRSS before, at its peak during, and after the
# flood), the database size and the forger's achieved rate.
#
#   tests/netns_run.sh tests/flood_test.sh BUILD_DIR [options]
#
#   --rate R        hostile messages per second on each channel (default 1000)
#   --seconds S     length of the flood (default 10)
#   --rounds N      rounds per session (default 6)
#   --max-growth M  fail when a service's RSS grows by more than M MiB (default 64)
#   --keep DIR      keep the database and logs in DIR
#
# Exits 1 when a session failed, the database holds anything else, or memory
# grew past the bound. The closing note's figures: --rate 10000 --seconds 60.
set -uo pipefail

case ${1:-} in
  -h|--help) awk 'NR > 1 && !/^#/ { exit } NR > 1 { sub(/^# ?/, ""); print }' "${BASH_SOURCE[0]}"; exit 0 ;;
  ""|-*) echo "usage: flood_test.sh BUILD_DIR [options] (got '${1:-}'; see --help)" >&2; exit 2 ;;
esac
build=$1
shift
rate=1000
seconds=10
rounds=6
max_growth_mib=64
keep=""
while [ $# -gt 0 ]; do
  case "$1" in
    --rate) rate=${2:?}; shift 2 ;;
    --seconds) seconds=${2:?}; shift 2 ;;
    --rounds) rounds=${2:?}; shift 2 ;;
    --max-growth) max_growth_mib=${2:?}; shift 2 ;;
    --keep) keep=${2:?}; shift 2 ;;
    -h|--help) awk 'NR > 1 && !/^#/ { exit } NR > 1 { sub(/^# ?/, ""); print }' "${BASH_SOURCE[0]}"; exit 0 ;;
    *) echo "flood_test: unknown option '$1'" >&2; exit 2 ;;
  esac
done
command -v sqlite3 >/dev/null || { echo "flood_test: needs sqlite3" >&2; exit 2; }

URL='udpm://239.255.76.67:7667?ttl=0'
SEED=7
work=$(mktemp -d)
db=$work/session.db
key=$work/session.key
(umask 077 && head -c 32 /dev/urandom >"$key")
declare -A pid
services=(recorder sampler collector worker-0 worker-1)
failures=0

cleanup() {
  for p in "${pid[@]}"; do kill -TERM "$p" 2>/dev/null; done
  sleep 0.5
  for p in "${pid[@]}"; do kill -KILL "$p" 2>/dev/null; done
  wait 2>/dev/null
  [ -n "$keep" ] && mkdir -p "$keep" && cp -r "$work"/. "$keep/"
  rm -rf "$work"
}
trap cleanup EXIT

fail() { failures=$((failures + 1)); echo "FAIL: $*"; }
sqlite3() { command sqlite3 -cmd '.timeout 10000' "$@"; }
rss_kib() { awk '/^VmRSS/ {print $2}' "/proc/$1/status" 2>/dev/null || echo 0; }

start() {  # NAME ARGV...
  local name=$1; shift
  "$@" >>"$work/$name.log" 2>&1 &
  pid[$name]=$!
}

start recorder "$build/services/cred-recorder" --lcm-url "$URL" --key-file "$key" --db "$db"
start sampler "$build/services/cred-belief-sampler" --lcm-url "$URL" --key-file "$key"
start collector "$build/services/cred-preference-collector" --lcm-url "$URL" --key-file "$key"
for w in worker-0 worker-1; do
  start "$w" "$build/services/cred-planner-worker" --lcm-url "$URL" --key-file "$key" \
    --worker-id "$w"
done

rounds_of() {  # SESSION
  sqlite3 -separator '|' "$db" "select round, answer, features_a, features_b, theta,
    belief_mean, info_gain from rounds where session_id = '$1' order by round"
}

session_count=0
run_session() {  # ID: runs one session to its end; returns the designer's status
  session_count=$((session_count + 1))
  "$build/tools/cred" run --transport udpm --lcm-url "$URL" --key-file "$key" --workers 2 \
    --rounds "$rounds" --seed "$SEED" --session-id "$1" --quiet >>"$work/designer.log" 2>&1
}

# ------------------------------------------------------------- reference
if ! run_session reference; then
  fail "the flood-free session did not complete"
  tail -n 20 "$work"/*.log
  exit 1
fi
reference=$(rounds_of reference)
db_bytes() { echo $(( $(stat -c %s "$db") + $(stat -c %s "$db-wal" 2>/dev/null || echo 0) )); }
db_before=$(db_bytes)
declare -A rss_before rss_peak
for s in "${services[@]}"; do
  rss_before[$s]=$(rss_kib "${pid[$s]}")
  rss_peak[$s]=${rss_before[$s]}
done

# ------------------------------------------------------------- the flood
start forger "$build/tests/cred-forger" --lcm-url "$URL" --rate "$rate" --duration-s "$seconds"
sampler_loop() {
  while kill -0 "${pid[forger]}" 2>/dev/null; do
    for s in "${services[@]}"; do echo "$s $(rss_kib "${pid[$s]}")"; done
    sleep 0.5
  done >"$work/rss.txt"
}
sampler_loop &
rss_sampler=$!
sleep 1  # the forger has learned nothing yet; it floods from the first session it hears

k=0
completed=0
while kill -0 "${pid[forger]}" 2>/dev/null; do
  k=$((k + 1))
  t0=$(date +%s%N)
  if run_session "flood-$k"; then
    got=$(rounds_of "flood-$k")
    ms=$(( ($(date +%s%N) - t0) / 1000000 ))
    if [ "$got" = "$reference" ]; then
      completed=$((completed + 1))
      echo "session flood-$k: $rounds rounds = reference, completed in $ms ms under the flood"
    else
      fail "session flood-$k completed but its rounds differ from the reference"
    fi
  else
    fail "session flood-$k did not complete under the flood (see designer.log)"
  fi
done
wait "${pid[forger]}"
unset 'pid[forger]'
wait "$rss_sampler"
if ! run_session after; then
  fail "the session after the flood did not complete"
elif [ "$(rounds_of after)" != "$reference" ]; then
  fail "the session after the flood differs from the reference"
fi

while read -r s kib; do
  [ "${kib:-0}" -gt "${rss_peak[$s]}" ] && rss_peak[$s]=$kib
done <"$work/rss.txt"
declare -A rss_after
for s in "${services[@]}"; do rss_after[$s]=$(rss_kib "${pid[$s]}"); done

# ------------------------------------------------------------- what is left
for p in "${pid[@]}"; do kill -TERM "$p" 2>/dev/null; done
wait 2>/dev/null
expected=$((session_count))
sessions=$(sqlite3 "$db" "select count(*) from sessions")
foreign=$(sqlite3 "$db" "select count(*) from sessions where id not in ('reference', 'after')
  and id not like 'flood-%'")
stray_rounds=$(sqlite3 "$db" "select count(*) from rounds where session_id not in
  (select id from sessions)")
bad_status=$(sqlite3 "$db" "select count(*) from sessions where status != 'completed'")
rows=$(sqlite3 "$db" "select count(*) from rounds")
db_after=$(db_bytes)
# What the recorder archived per session: a flooded session may hold a few
# more re-sent messages than the reference, never the flood's.
archived() { sqlite3 "$db" "select coalesce(sum(length(bytes)), 0) from messages where session_id = '$1'"; }
ref_archived=$(archived reference)
max_archived=$(sqlite3 "$db" "select coalesce(max(b), 0) from (select sum(length(bytes)) as b
  from messages where session_id like 'flood-%' group by session_id)")
unbound=$(sqlite3 "$db" "select count(*) from messages where session_id is not null and
  session_id != '' and session_id not in (select id from sessions)")

grep -h 'flood published' "$work/forger.log"
echo "sessions under the flood: $completed of $k completed with the reference rounds"
printf '%-10s %12s %12s %12s %12s\n' service 'RSS before' 'peak during' 'after' growth
for s in "${services[@]}"; do
  growth=$(( (rss_peak[$s] - rss_before[$s]) / 1024 ))
  printf '%-10s %9d KiB %9d KiB %9d KiB %8d MiB\n' "$s" "${rss_before[$s]}" "${rss_peak[$s]}" \
    "${rss_after[$s]}" "$growth"
  [ "$growth" -gt "$max_growth_mib" ] && fail "$s grew by $growth MiB (bound $max_growth_mib)"
done
grep -h 'dropped .* unsigned' "$work"/recorder.log | tail -n 1 | sed 's/^.*recorder:/recorder:/'
echo "database: $db_before bytes after the reference session, $db_after after $expected" \
  "sessions ($rows rounds); messages archived: $ref_archived bytes for the reference session," \
  "at most $max_archived for a flooded one"
[ "$unbound" = 0 ] || fail "$unbound archived messages belong to no session"
[ "$max_archived" -le $((ref_archived * 3 / 2)) ] \
  || fail "a flooded session archived $max_archived bytes, the reference $ref_archived"
[ "$sessions" = "$expected" ] || fail "the database holds $sessions sessions, expected $expected"
[ "$foreign" = 0 ] || fail "the database holds $foreign sessions nobody ran"
[ "$stray_rounds" = 0 ] || fail "$stray_rounds rounds belong to no session"
[ "$bad_status" = 0 ] || fail "$bad_status sessions are not completed"
[ "$rows" = $((expected * rounds)) ] || fail "$rows rounds stored, expected $((expected * rounds))"
[ "$completed" -ge 1 ] || fail "no session ran under the flood"
if [ "$failures" = 0 ]; then
  echo "PASS: $completed sessions under the flood and one after it completed; the database holds only them"
else
  tail -n 5 "$work"/*.log
fi
[ "$failures" = 0 ]
