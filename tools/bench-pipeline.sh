#!/usr/bin/env bash
# Round time of the same CRED session (same seed: identical queries and
# answers) run four ways, side by side, with the messaging overhead against the
# baseline that plans on local threads without any plan messages:
#   local   in one process, planning on W threads of the designer
#   memq    in one process, W planner-worker services over LCM memq://
#   udpm    one process per service over udpm:// (deploy/launch.sh), inside a
#           private network namespace (needs root)
# for W = 1 and 2 planner workers.
#
#   tools/bench-pipeline.sh [--rounds N] [--seed S] [-- CRED_RUN_ARGS...]
#
# Environment: CRED_BUILD_DIR (default build/). Prints a table; writes nothing.
set -euo pipefail
repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
bin=${CRED_BUILD_DIR:-$repo/build}
rounds=10
seed=0
while [ $# -gt 0 ]; do
  case "$1" in
    --rounds) rounds=${2:?}; shift 2 ;;
    --seed) seed=${2:?}; shift 2 ;;
    -h|--help) sed -n '2,14p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
    --) shift; break ;;
    *) echo "bench-pipeline: unknown option '$1'" >&2; exit 2 ;;
  esac
done
[ -x "$bin/tools/cred" ] || { echo "bench-pipeline: no build in $bin" >&2; exit 2; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# Mean wall time per round from the summary line of `cred run`.
per_round() { sed -n 's/.*(\([0-9.]*\) ms per round).*/\1/p' | tail -n 1; }

run_local() { "$bin/tools/cred" run --quiet --rounds "$rounds" --seed "$seed" --planner local \
                --workers "$1" --db "$tmp/local-$1.db" "${@:2}" | per_round; }
run_memq() { "$bin/tools/cred" run --quiet --rounds "$rounds" --seed "$seed" \
               --workers "$1" --db "$tmp/memq-$1.db" "${@:2}" | per_round; }
run_udpm() {
  "$repo/tests/netns_run.sh" env CRED_BUILD_DIR="$bin" "$repo/deploy/launch.sh" --workers "$1" \
    --url 'udpm://239.255.76.67:7667?ttl=0' --db "$tmp/udpm-$1.db" --logs "$tmp/logs-$1" \
    -- --quiet --rounds "$rounds" --seed "$seed" "${@:2}" 2>/dev/null | per_round
}

printf '%-8s %8s %14s %14s %10s\n' mode workers "ms/round" "overhead ms" "overhead"
for w in 1 2; do
  base=$(run_local "$w" "$@")
  printf '%-8s %8d %14.1f %14s %10s\n' local "$w" "$base" "-" "-"
  for mode in memq udpm; do
    t=$("run_$mode" "$w" "$@" || true)
    if [ -z "$t" ]; then printf '%-8s %8d %14s\n' "$mode" "$w" "failed"; continue; fi
    awk -v m="$mode" -v w="$w" -v t="$t" -v b="$base" \
      'BEGIN { printf "%-8s %8d %14.1f %14.1f %9.1f%%\n", m, w, t, t - b, 100 * (t - b) / t }'
  done
done
