#!/usr/bin/env bash
# Every executable and script a user runs answers --help with exit 0 and its
# usage on stdout, and a bad flag with exit 2 and a message on stderr that
# names the flag (docs/pipeline.md: "2 for bad flags"), before doing any work.
#
#   tests/cli_exit_test.sh BUILD_DIR
set -uo pipefail
case ${1:-} in
  -h|--help) awk 'NR > 1 && !/^#/ { exit } NR > 1 { sub(/^# ?/, ""); print }' "${BASH_SOURCE[0]}"; exit 0 ;;
  ""|-*) echo "usage: cli_exit_test.sh BUILD_DIR (got '${1:-}'; see --help)" >&2; exit 2 ;;
esac
build=$1
repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
failed=0
out=$(mktemp) err=$(mktemp)
trap 'rm -f "$out" "$err"' EXIT

# help NAME COMMAND...: --help exits 0 with the usage on stdout.
help() {
  local name=$1 status; shift
  "$@" --help >"$out" 2>"$err"; status=$?
  if [ $status != 0 ] || [ ! -s "$out" ]; then
    echo "FAIL $name --help: exit $status, $(wc -c <"$out") bytes on stdout"; failed=1
  fi
}
# check NAME COMMAND...: --help, then an unknown flag: exit 2 and a message
# naming it, also where a required argument is missing too.
check() {
  local name=$1 status; shift
  help "$name" "$@"
  "$@" --no-such-flag >"$out" 2>"$err"; status=$?
  if [ $status != 2 ] || ! grep -q -- "--no-such-flag" "$err"; then
    echo "FAIL $name --no-such-flag: exit $status (expected 2), stderr: $(head -c 200 "$err")"; failed=1
  fi
}
# bad NAME EXPECTED_TEXT COMMAND...: a bad value, exit 2, stderr names it.
bad() {
  local name=$1 text=$2 status; shift 2
  "$@" >"$out" 2>"$err"; status=$?
  if [ $status != 2 ] || ! grep -q -- "$text" "$err"; then
    echo "FAIL $name: exit $status (expected 2), stderr: $(head -c 200 "$err")"; failed=1
  fi
}

for exe in tools/cred-draw tools/cred-draw-tabletop tools/cred-experiment tools/cred-log \
           tools/cred-replay tools/cred-report tools/cred-train-vae services/cred-belief-sampler \
           services/cred-planner-worker services/cred-preference-collector services/cred-recorder; do
  [ -x "$build/$exe" ] || { echo "FAIL $exe is not built"; failed=1; continue; }
  check "$exe" "$build/$exe"
done
for sub in run rerun study; do check "cred $sub" "$build/tools/cred" "$sub"; done
for sub in export import; do check "cred-log $sub" "$build/tools/cred-log" "$sub"; done
bad "cred run --rounds 0" "--rounds" "$build/tools/cred" run --rounds 0
bad "cred run --method NOPE" "--method: unknown method 'NOPE'" "$build/tools/cred" run --method NOPE
bad "cred-experiment --methods" "--methods: unknown method 'XX'" "$build/tools/cred-experiment" --methods CRED,XX
bad "cred-experiment --users 11" "--users" "$build/tools/cred-experiment" --users 11
bad "cred-planner-worker --lcm-url" "--lcm-url" "$build/services/cred-planner-worker" --lcm-url
bad "cred-replay without --db" "--db is required" "$build/tools/cred-replay"
bad "cred-recorder --nice 20" "--nice" "$build/services/cred-recorder" --nice 20
# The recorder lowers its own CPU priority by --nice levels (default 10), off
# a round's critical path; 0 keeps the one it was started with.
for n in 0 5 10 19; do
  db=$(mktemp -u --suffix=.db)
  if [ $n = 10 ]; then nice_flag=(); else nice_flag=(--nice "$n"); fi
  "$build/services/cred-recorder" --lcm-url memq:// --db "$db" "${nice_flag[@]}" >"$out" 2>"$err" &
  pid=$!
  got="" want=$(( $(nice) + n > 19 ? 19 : $(nice) + n ))
  for _ in $(seq 50); do  # it lowers its priority once it has parsed its flags
    sleep 0.1
    got=$(ps -o ni= -p $pid 2>/dev/null | tr -d ' ')
    [ "$got" = "$want" ] && break
  done
  [ "$got" = "$want" ] || { echo "FAIL cred-recorder ${nice_flag[*]:-(default)}: nice $got, expected $want"; failed=1; }
  kill -TERM $pid 2>/dev/null; wait $pid 2>/dev/null
  rm -f "$db" "$db"-wal "$db"-shm
done
for script in deploy/launch.sh tools/bench-pipeline.sh tools/bench-scaling.sh \
              tests/fault_injection.sh tests/flood_test.sh tests/soak_session.sh; do
  check "$script" "$repo/$script"
done
help tools/cred-spy "$repo/tools/cred-spy"  # other flags are lcm-spy's
bad "deploy/setup.sh nonsense" "nonsense" "$repo/deploy/setup.sh" nonsense

[ $failed = 0 ] && echo "every --help exits 0 and every bad flag exits 2"
exit $failed
