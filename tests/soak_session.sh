#!/usr/bin/env bash
# A long multi-process session over udpm (run it inside a private network
# namespace: tests/netns_run.sh tests/soak_session.sh BUILD_DIR ...): samples
# every process's resident memory as the rounds go by, then prints, per
# process, its RSS after the warm-up and at the end and the spread between,
# and the round time (wall, of it query generation) of the first and the last
# hundred rounds. A tool for the closing notes, not a CI test: it takes minutes.
#
#   --rounds N        session length (default 1000)
#   --warmup K        rounds before the memory baseline (default 100)
#   --evaluations E   environments per round (default 30, the session default)
#   --out FILE        the samples as CSV (round, process, rss_kb)
set -euo pipefail
case ${1:-} in
  -h|--help) awk 'NR > 1 && !/^#/ { exit } NR > 1 { sub(/^# ?/, ""); print }' "${BASH_SOURCE[0]}"; exit 0 ;;
  ""|-*) echo "usage: soak_session.sh BUILD_DIR [options] (got '${1:-}'; see --help)" >&2; exit 2 ;;
esac
build=$1
shift
rounds=1000
warmup=100
evaluations=30
out=""
while [ $# -gt 0 ]; do
  case "$1" in
    --rounds) rounds=${2:?}; shift 2 ;;
    --warmup) warmup=${2:?}; shift 2 ;;
    --evaluations) evaluations=${2:?}; shift 2 ;;
    --out) out=${2:?}; shift 2 ;;
    -h|--help) awk 'NR > 1 && !/^#/ { exit } NR > 1 { sub(/^# ?/, ""); print }' "${BASH_SOURCE[0]}"; exit 0 ;;
    *) echo "soak_session: unknown option '$1'" >&2; exit 2 ;;
  esac
done
url='udpm://239.255.76.67:7667?ttl=0'
dir=$(mktemp -d)
declare -A pid
cleanup() {
  { kill -TERM "${pid[@]}"; sleep 1; kill -KILL "${pid[@]}"; wait; } 2>/dev/null || true
  rm -rf "$dir"
}
trap cleanup EXIT
start() { local name=$1; shift; "$@" >"$dir/$name.log" 2>&1 & pid[$name]=$!; }
start recorder "$build/services/cred-recorder" --lcm-url "$url" --db "$dir/soak.db"
start sampler "$build/services/cred-belief-sampler" --lcm-url "$url"
start collector "$build/services/cred-preference-collector" --lcm-url "$url"
start worker-0 "$build/services/cred-planner-worker" --lcm-url "$url" --worker-id worker-0
start worker-1 "$build/services/cred-planner-worker" --lcm-url "$url" --worker-id worker-1
start designer "$build/tools/cred" run --transport udpm --lcm-url "$url" --workers 2 \
  --rounds "$rounds" --evaluations "$evaluations" --seed 11 --session-id soak --quiet

samples=$dir/samples.csv
echo "round,process,rss_kb" >"$samples"
stored=0
while kill -0 "${pid[designer]}" 2>/dev/null; do
  sleep 2
  stored=$(sqlite3 "$dir/soak.db" "select count(*) from rounds where session_id = 'soak'" 2>/dev/null || echo "$stored")
  for name in "${!pid[@]}"; do
    rss=$(awk '/^VmRSS/ {print $2}' "/proc/${pid[$name]}/status" 2>/dev/null || true)
    [ -n "$rss" ] && echo "$stored,$name,$rss" >>"$samples"
  done
  printf '\rsoak_session: %d of %d rounds' "$stored" "$rounds" >&2
done
echo >&2
wait "${pid[designer]}" || { tail -5 "$dir/designer.log" >&2; echo "soak_session: the designer failed" >&2; exit 1; }
[ -n "$out" ] && cp "$samples" "$out"
status=$(sqlite3 "$dir/soak.db" "select status || ', ' || rounds_completed || ' rounds' from sessions where id = 'soak'")
echo "session: $status"
echo "resident memory (kB): after round $warmup -> at the end (min..max after the warm-up, spread)"
for name in designer recorder sampler collector worker-0 worker-1; do
  awk -F, -v p="$name" -v w="$warmup" '$2 == p && $1 >= w {
      if (!n++) { first = $3; lo = $3; hi = $3 }
      last = $3; if ($3 < lo) lo = $3; if ($3 > hi) hi = $3 }
    END { if (n) printf "  %-10s %7d -> %7d   (%d..%d, %+.1f %%)\n", p, first, last, lo, hi,
                        100 * (hi - lo) / first }' "$samples"
done
sqlite3 -separator ' ' "$dir/soak.db" "
  select 'round time (ms): rounds 1-100:', round(avg(wall_ms), 1), 'wall,', round(avg(generation_ms), 1), 'generation'
    from rounds where session_id = 'soak' and round <= 100;
  select 'round time (ms): the last 100:', round(avg(wall_ms), 1), 'wall,', round(avg(generation_ms), 1), 'generation'
    from rounds where session_id = 'soak' and round > $rounds - 100;"
