#!/usr/bin/env bash
# Starts a CRED session as separate processes on this host, as a launch file
# lists them (default deploy/one-host.launch), waits for the designer (the
# last line) to finish, then stops every other process cleanly (SIGTERM, and
# SIGKILL after a grace period). Ctrl-C stops them all.
#
#   deploy/launch.sh [--workers W] [--db FILE] [--url URL] [--launch FILE]
#                    [--logs DIR] [-- CRED_RUN_ARGS...]
#
# CRED_RUN_ARGS go to `cred run` (e.g. --rounds 10 --method CRED --seed 3);
# the domain flags among them (--domain, --map, --start, --goal,
# --terrain-set, --segments, --domain-config) go to the planner workers too.
# Environment: CRED_BUILD_DIR (default build/). udpm needs a multicast route;
# see docs/pipeline.md ("Multi-process sessions").
set -euo pipefail

repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BIN=${CRED_BUILD_DIR:-$repo/build}
WORKERS=2
DB=cred-session.db
URL='udpm://239.255.76.67:7667?ttl=1'
launch_file=$repo/deploy/one-host.launch
logs=""
die() { printf 'launch: error: %s\n' "$*" >&2; exit 2; }

while [ $# -gt 0 ]; do
  case "$1" in
    --workers) WORKERS=${2:?}; shift 2 ;;
    --db) DB=${2:?}; shift 2 ;;
    --url) URL=${2:?}; shift 2 ;;
    --launch) launch_file=${2:?}; shift 2 ;;
    --logs) logs=${2:?}; shift 2 ;;
    -h|--help) sed -n '2,14p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
    --) shift; break ;;
    *) die "unknown option '$1' (see --help)" ;;
  esac
done
[[ $WORKERS =~ ^[1-9][0-9]*$ ]] || die "--workers must be a positive integer, got '$WORKERS'"
[ -r "$launch_file" ] || die "cannot read launch file $launch_file"
[ -x "$BIN/tools/cred" ] || die "no build in $BIN (run deploy/setup.sh, or set CRED_BUILD_DIR)"
RUN_ARGS=("$@")
DOMAIN_ARGS=()
for ((k = 0; k < ${#RUN_ARGS[@]}; k++)); do
  case "${RUN_ARGS[k]}" in
    --domain|--map|--start|--goal|--terrain-set|--segments|--domain-config)
      DOMAIN_ARGS+=("${RUN_ARGS[k]}" "${RUN_ARGS[k + 1]:-}"); k=$((k + 1)) ;;
  esac
done
[ -n "$logs" ] && mkdir -p "$logs"

pids=()
names=()
cleanup() {
  local pid
  for pid in "${pids[@]}"; do kill -TERM "$pid" 2>/dev/null || true; done
  for _ in $(seq 50); do
    local alive=0
    for pid in "${pids[@]}"; do kill -0 "$pid" 2>/dev/null && alive=1; done
    [ $alive = 0 ] && break
    sleep 0.1
  done
  for pid in "${pids[@]}"; do kill -KILL "$pid" 2>/dev/null || true; done
  wait 2>/dev/null || true
}
trap cleanup EXIT
trap 'exit 130' INT TERM

# Expands one launch-file line into words, with the variables above.
expand() {
  local word out=()
  for word in $1; do
    case "$word" in
      '${DOMAIN_ARGS}') out+=("${DOMAIN_ARGS[@]}") ;;
      '${RUN_ARGS}') out+=("${RUN_ARGS[@]}") ;;
      *) word=${word//'${BIN}'/$BIN}; word=${word//'${URL}'/$URL}; word=${word//'${DB}'/$DB}
         word=${word//'${WORKERS}'/$WORKERS}; word=${word//'${I}'/$2}; out+=("$word") ;;
    esac
  done
  printf '%s\0' "${out[@]}"
}

start() {  # NAME ARGV...
  local name=$1; shift
  if [ -n "$logs" ]; then "$@" >"$logs/$name.log" 2>&1 & else "$@" & fi
  pids+=($!); names+=("$name")
  printf 'launch: started %-16s pid %d\n' "$name" "$!"
}

mapfile -t lines < <(grep -Ev '^\s*(#|$)' "$launch_file")
[ ${#lines[@]} -ge 1 ] || die "$launch_file lists no process"
last=$(( ${#lines[@]} - 1 ))
for ((n = 0; n < last; n++)); do
  read -r name rest <<<"${lines[n]}"
  if [[ $name == *'*' ]]; then
    for ((i = 0; i < WORKERS; i++)); do
      mapfile -d '' -t argv < <(expand "$rest" "$i")
      start "${name%\*}-$i" "${argv[@]}"
    done
  else
    mapfile -d '' -t argv < <(expand "$rest" 0)
    start "$name" "${argv[@]}"
  fi
done

# The last process is the designer: it runs in the foreground; its exit
# status is the session's.
read -r name rest <<<"${lines[last]}"
mapfile -d '' -t argv < <(expand "$rest" 0)
printf 'launch: running %s: %s\n' "$name" "${argv[*]}"
set +e
"${argv[@]}"
status=$?
set -e
printf 'launch: %s exited with status %d; stopping the other processes\n' "$name" "$status"
# The recorder may still be committing the last round the designer published.
sleep 1
exit "$status"
