#!/usr/bin/env bash
# How the pipeline scales with planner workers: the same CRED navigation
# session (default map, same seed: identical queries and answers) over udpm,
# one process per service (deploy/launch.sh) inside a private network
# namespace (needs root), with W planner workers whose plans take a fixed wall
# time without using the CPU (cred-planner-worker --sleep-plan-ms X: X ms per
# trajectory). It measures the pipeline, not the domains: rounds per second
# and efficiency = (speed-up over W = 1) / W, for every X and W, from the mean
# of each session's round times in its database. Then the real domains
# (navigation, tabletop, Lunar Lander) at W = 1 and 2 with their own plans.
#
#   tools/bench-scaling.sh [--rounds N] [--seed S] [--workers "1 2 4 8 16 32"]
#                          [--plan-ms "5 20 100"] [--domain-workers "1 2"]
#                          [--bo-batch Q] [--plan-port PORT|none] [--no-domains]
#                          [--domains "navigation tabletop lunar-lander"] [--out PREFIX]
#
# Plan traffic goes on ports of its own from PORT (default 7700; deploy/launch.sh
# --plan-port: each plan datagram wakes only the process it is for);
# --plan-port none keeps it on the session URL with everything else.
#
# --rounds N runs every session for N rounds; without it the sleeping plans'
# sessions run 3, tabletop's and Lunar Lander's 10, and navigation's 100: its
# rounds take about 35 ms, and its messages share of a few per cent settles
# only over many (at W = 2 on one day, docs/scaling.md: 3.0–6.0 % over 3
# rounds, 3.4–5.3 % over 10, 3.7–4.1 % over 100).
# --domains names the real domains measured after the sleeping plans;
# --plan-ms "" measures the real domains alone.
# --bo-batch Q runs every session with BO batches of Q environments; without
# it cred run takes its default for W workers (BoBatchForWorkers, docs/scaling.md).
#
# Writes PREFIX.dat (default docs/scaling.dat; one gnuplot block per X, then
# one per domain) and, when PREFIX.gp exists, draws PREFIX.png and PREFIX.svg
# with it. Environment: CRED_BUILD_DIR (default build/).
set -euo pipefail
repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
bin=${CRED_BUILD_DIR:-$repo/build}
rounds=""
seed=0
workers="1 2 4 8 16 32"
plan_ms="5 20 100"
domain_workers="1 2"
domains=1
domain_list="navigation tabletop lunar-lander"
bo_batch=()
plan_port=(--plan-port 7700)
out=$repo/docs/scaling
die() { echo "bench-scaling: $*" >&2; exit 2; }
while [ $# -gt 0 ]; do
  case "$1" in
    --rounds) rounds=${2:?}; shift 2 ;;
    --seed) seed=${2:?}; shift 2 ;;
    --workers) workers=${2:?}; shift 2 ;;
    --plan-ms) plan_ms=${2?}; shift 2 ;;
    --domain-workers) domain_workers=${2:?}; shift 2 ;;
    --no-domains) domains=0; shift ;;
    --domains) domain_list=${2:?}; shift 2 ;;
    --bo-batch) [[ ${2:-} =~ ^[1-9][0-9]*$ ]] || die "--bo-batch takes a positive integer"
                bo_batch=(--bo-batch "$2"); shift 2 ;;
    --plan-port) case ${2:-} in
                   none) plan_port=() ;;
                   *) [[ ${2:-} =~ ^[1-9][0-9]*$ ]] || die "--plan-port takes a port number or none"
                      plan_port=(--plan-port "$2") ;;
                 esac
                 shift 2 ;;
    --out) out=${2:?}; shift 2 ;;
    -h|--help) awk 'NR > 1 && !/^#/ { exit } NR > 1 { sub(/^# ?/, ""); print }' "${BASH_SOURCE[0]}"; exit 0 ;;
    *) die "unknown option '$1' (see --help)" ;;
  esac
done
[ -z "$rounds" ] || [[ $rounds =~ ^[1-9][0-9]*$ ]] || die "--rounds must be a positive integer, got '$rounds'"
[[ $seed =~ ^[0-9]+$ ]] || die "--seed must be a non-negative integer, got '$seed'"
for w in $workers $domain_workers; do
  [[ $w =~ ^[1-9][0-9]*$ ]] || die "worker counts must be positive integers, got '$w'"
done
for x in $plan_ms; do
  [[ $x =~ ^[0-9]+(\.[0-9]+)?$ ]] || die "--plan-ms takes numbers of milliseconds, got '$x'"
done
[ "${workers%% *}" = 1 ] || die "--workers must start with 1 (the speed-up is over W = 1)"
[ "${domain_workers%% *}" = 1 ] || die "--domain-workers must start with 1"
if [ ! -x "$bin/tools/cred" ] || [ ! -x "$bin/services/cred-planner-worker" ]; then
  die "no build in $bin (set CRED_BUILD_DIR)"
fi
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# session ID W LAUNCH_FILE CRED_RUN_ARGS...: one udpm session of $session_rounds rounds in its own
# network namespace; its summary goes to $tmp/ID.fig as "ms/round planning
# queueing messages queueing% messages%", the mean round time from the
# session's database (cred run prints it to the millisecond, which resolves
# W = 16's efficiency to only about 0.002).
session() {
  local id=$1 w=$2 launch=$3 ms; shift 3
  "$repo/tests/netns_run.sh" env CRED_BUILD_DIR="$bin" "$repo/deploy/launch.sh" \
    --workers "$w" --launch "$launch" --db "$tmp/$id.db" --logs "$tmp/logs-$id" "${plan_port[@]}" \
    -- --quiet --rounds "$session_rounds" --seed "$seed" "${bo_batch[@]}" "$@" >"$tmp/$id.out" 2>&1 &&
    ms=$(sqlite3 "$tmp/$id.db" "select printf('%.2f', avg(wall_ms)) from rounds") &&
    [ -n "$ms" ] &&
    awk -v ms="$ms" -f "$repo/tools/run-summary.awk" "$tmp/$id.out" >"$tmp/$id.fig"
}

# measure LABEL ID LAUNCH_FILE "W..." CRED_RUN_ARGS...: one line per W, and
# the same as a block of the .dat file. A failed session is reported and left
# out; without W = 1 there is nothing to compare with, so the block ends.
measure() {
  local label=$1 id=$2 launch=$3 list=$4; shift 4
  local w base="" ms planning queueing messages _q share
  printf '# %s\n# W  ms/round  rounds/s  speed-up  efficiency  planning_ms  queueing_ms  messages_ms  messages_%%\n' \
    "$label" >>"$dat"
  for w in $list; do
    if ! session "$id-$w" "$w" "$launch" "$@"; then
      echo "bench-scaling: the session '$label' with W = $w failed; its output ends:" >&2
      tail -n 15 "$tmp/$id-$w.out" >&2
      failed=1
      if [ -n "$base" ]; then continue; else break; fi
    fi
    read -r ms planning queueing messages _q share <"$tmp/$id-$w.fig"
    [ -n "$base" ] || base=$ms
    awk -v label="$label" -v w="$w" -v ms="$ms" -v base="$base" -v p="$planning" \
        -v q="$queueing" -v m="$messages" -v s="$share" -v dat="$dat" 'BEGIN {
      speedup = base / ms
      printf "%-24s %3d %9.2f %9.3f %8.2f %10.4f %9s %9s %9s %8s%%\n", label, w, ms,
             1000 / ms, speedup, speedup / w, p, q, m, s
      printf "%d %.2f %.4f %.3f %.4f %s %s %s %s\n", w, ms, 1000 / ms, speedup, speedup / w,
             p, q, m, s >> dat
    }'
  done
  printf '\n\n' >>"$dat"
}

dat=$tmp/scaling.dat
{
  echo "# tools/bench-scaling.sh ${rounds:+--rounds $rounds }--seed $seed ${bo_batch[*]} ${plan_port[*]}: ${rounds:-3 (sleeping plans; navigation 100, the other domains 10)} rounds; udpm, one process per service,"
  echo "# $(nproc) cores, $(date -u +%Y-%m-%dT%H:%MZ). Rounds per second from the mean round"
  echo "# time; efficiency = (speed-up over W = 1) / W; planning, queueing, messages: the"
  echo "# designer's wait for workers per round (cred run's summary)."
} >"$dat"
failed=0
printf '%-24s %3s %9s %9s %8s %10s %9s %9s %9s %9s\n' session W "ms/round" "rounds/s" \
  speed-up efficiency planning queueing messages "msg share"
session_rounds=${rounds:-3}
for x in $plan_ms; do
  launch=$tmp/sleep-$x.launch
  sed "/^worker\*/s/\$/ --sleep-plan-ms $x/" "$repo/deploy/one-host.launch" >"$launch"
  grep -q -- "--sleep-plan-ms $x" "$launch" || die "no worker* line in deploy/one-host.launch"
  measure "navigation, $x ms plans" "sleep-$x" "$launch" "$workers"
done
if [ $domains = 1 ]; then
  for domain in $domain_list; do
    if [ "$domain" = navigation ]; then session_rounds=${rounds:-100}; else session_rounds=${rounds:-10}; fi
    measure "$domain" "$domain" "$repo/deploy/one-host.launch" "$domain_workers" --domain "$domain"
  done
fi
[ $failed = 0 ] || die "some sessions failed; $out.dat is left as it was"
cp "$dat" "$out.dat"
if [ -r "$out.gp" ]; then
  (cd "$(dirname "$out")" && gnuplot "$(basename "$out").gp") && echo "wrote $out.dat, $out.png, $out.svg"
else
  echo "wrote $out.dat"
fi
