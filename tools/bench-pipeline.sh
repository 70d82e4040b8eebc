#!/usr/bin/env bash
# Round time of the same CRED session (same seed: identical queries and
# answers) run four ways, for W = 1 and 2 planner workers:
#   local   in one process, planning on W threads of the designer (no plan messages)
#   memq    in one process, W planner-worker services over LCM memq://
#   udpm    one process per service over udpm:// (deploy/launch.sh), inside a
#           private network namespace (needs root)
#   ports   as udpm, with plan traffic on ports of its own (launch.sh --plan-port:
#           each plan datagram wakes only the process it is for)
# For memq and udpm the designer measures, within the run, how long it waited
# for planner workers and splits it with the workers' reports: planning (each
# worker's plans of a batch added up, on average over the workers), queueing (requests waiting at busy workers of an
# unbalanced split) and messages (the rest: messages in flight, dispatch,
# re-sends); "msg share" is the messages' part of a round.
#
#   tools/bench-pipeline.sh [--rounds N] [--seed S] [--modes "local memq udpm ports"]
#                           [-- CRED_RUN_ARGS...]
#
# Environment: CRED_BUILD_DIR (default build/). Prints a table; writes nothing.
set -euo pipefail
repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
bin=${CRED_BUILD_DIR:-$repo/build}
rounds=10
seed=0
modes="local memq udpm ports"
while [ $# -gt 0 ]; do
  case "$1" in
    --rounds) rounds=${2:?}; shift 2 ;;
    --seed) seed=${2:?}; shift 2 ;;
    --modes) modes=${2:?}; shift 2 ;;
    -h|--help) awk 'NR > 1 && !/^#/ { exit } NR > 1 { sub(/^# ?/, ""); print }' "${BASH_SOURCE[0]}"; exit 0 ;;
    --) shift; break ;;
    *) echo "bench-pipeline: unknown option '$1'" >&2; exit 2 ;;
  esac
done
[ -x "$bin/tools/cred" ] || { echo "bench-pipeline: no build in $bin" >&2; exit 2; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# "ms/round planning queueing messages queueing% messages%" from `cred run`'s summary.
figures() { awk -f "$repo/tools/run-summary.awk"; }

run_local() { "$bin/tools/cred" run --quiet --rounds "$rounds" --seed "$seed" --planner local \
                --workers "$1" --db "$tmp/local-$1.db" "${@:2}" | figures; }
run_memq() { "$bin/tools/cred" run --quiet --rounds "$rounds" --seed "$seed" \
               --workers "$1" --db "$tmp/memq-$1.db" "${@:2}" | figures; }
run_udpm() {
  "$repo/tests/netns_run.sh" env CRED_BUILD_DIR="$bin" "$repo/deploy/launch.sh" --workers "$1" \
    --url 'udpm://239.255.76.67:7667?ttl=0' --db "$tmp/udpm-$1.db" --logs "$tmp/logs-$1" \
    ${plan_port:+--plan-port "$plan_port"} \
    -- --quiet --rounds "$rounds" --seed "$seed" "${@:2}" 2>/dev/null | figures
}
run_ports() { plan_port=7700 run_udpm "$@"; }

printf '%-6s %7s %10s %12s %12s %12s %10s\n' mode workers "ms/round" "planning ms" \
  "queueing ms" "messages ms" "msg share"
for w in 1 2; do
  for mode in $modes; do
    case $mode in local|memq|udpm|ports) ;; *) echo "bench-pipeline: unknown mode '$mode'" >&2; exit 2 ;; esac
    if read -r round planning queueing messages _ share < <("run_$mode" "$w" "$@"); then
      [ "$share" = - ] || share=$share%
      printf '%-6s %7d %10s %12s %12s %12s %10s\n' "$mode" "$w" "$round" "$planning" \
        "$queueing" "$messages" "$share"
    else
      printf '%-6s %7d %10s\n' "$mode" "$w" "failed"
    fi
  done
done
