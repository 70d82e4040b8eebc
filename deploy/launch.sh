#!/usr/bin/env bash
# Starts a CRED session as separate processes on this host, as a launch file
# lists them (default deploy/one-host.launch), supervises them until the
# designer (the last line) finishes, then stops every other process cleanly
# (SIGTERM, and SIGKILL after a grace period).
#
#   deploy/launch.sh [--workers W] [--db FILE] [--url URL] [--plan-port PORT]
#                    [--key-file FILE] [--launch FILE] [--logs DIR] [--no-restart]
#                    [-- CRED_RUN_ARGS...]
#   deploy/launch.sh --resume [--session ID] [--db FILE] [...]
#
# --resume continues an interrupted or aborted session of --db (the newest
# unfinished one, or --session ID) at its next round, after everything died
# (a power cut): the services start again, the workers with the session's own
# domain config, and the designer runs `cred run --resume`.
#
# A service that dies is restarted with the same arguments, after 0.5 s and
# then twice as long each time it dies again within 30 s (at most 10 s); a
# designer killed by a signal other than SIGINT/SIGTERM is restarted with
# --resume DB --session ID, so the session goes on where it was
# (docs/protocol.md). --no-restart turns this off. Ctrl-C (or SIGTERM) reaches
# the designer, which marks the session interrupted; `cred run --resume DB`
# continues it. The launcher's exit status is the designer's.
#
# CRED_RUN_ARGS go to `cred run` (e.g. --rounds 10 --method CRED --seed 3);
# the domain flags among them (--domain, --map, --start, --goal,
# --terrain-set, --segments, --domain-config) go to the planner workers too,
# and --user web|terminal, --web-port, --web-listen, --hide-features and --user-think-ms to
# the preference collector: with --user web the participant answers at the
# collector's page (docs/web-collector.md); --user terminal cannot work here,
# as no service has the launcher's terminal.
# Without --session-id the launcher picks a unique one (needed to resume).
# Every process signs its messages with a session key (docs/security.md):
# --key-file FILE, or a new random one the launcher writes with mode 0600 and
# removes at the end.
# --logs DIR sends each service's output to DIR/NAME.log; the designer's
# progress always goes to the terminal.
# --plan-port PORT puts plan traffic on ports of its own, on --url's group and
# options: the designer hears PLAN_RESULTs on PORT and worker I takes its
# PLAN_REQUESTs on PORT + 1 + I, so each plan datagram wakes only the process
# it is for (docs/pipeline.md, "Plan traffic"). The recorder then does not
# store plan messages, and lcm-spy on --url does not show them.
# The default URL is host-only (ttl=0); a lab network needs --url with ttl=1
# (docs/deploy.md). Environment: CRED_BUILD_DIR (default build/). udpm needs a
# multicast route; see docs/pipeline.md ("Multi-process sessions").
set -euo pipefail

repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BIN=${CRED_BUILD_DIR:-$repo/build}
WORKERS=2
DB=cred-session.db
URL='udpm://239.255.76.67:7667?ttl=0'
PLAN_PORT=""
launch_file=$repo/deploy/one-host.launch
logs=""
KEY=""
supervise=1
resume=0
resume_session=""
die() { printf 'launch: error: %s\n' "$*" >&2; exit 2; }
say() { printf 'launch: %s\n' "$*"; }

while [ $# -gt 0 ]; do
  case "$1" in
    --workers) WORKERS=${2:?}; shift 2 ;;
    --db) DB=${2:?}; shift 2 ;;
    --url) URL=${2:?}; shift 2 ;;
    --plan-port) PLAN_PORT=${2:?}; shift 2 ;;
    --launch) launch_file=${2:?}; shift 2 ;;
    --key-file) KEY=${2:?}; shift 2 ;;
    --logs) logs=${2:?}; shift 2 ;;
    --no-restart) supervise=0; shift ;;
    --resume) resume=1; shift ;;
    --session) resume_session=${2:?}; shift 2 ;;
    -h|--help) awk 'NR > 1 && !/^#/ { exit } NR > 1 { sub(/^# ?/, ""); print }' "${BASH_SOURCE[0]}"; exit 0 ;;
    --) shift; break ;;
    *) die "unknown option '$1' (see --help)" ;;
  esac
done
[[ $WORKERS =~ ^[1-9][0-9]*$ ]] || die "--workers must be a positive integer, got '$WORKERS'"
if [ -n "$PLAN_PORT" ]; then
  [[ $URL =~ ^(udpm://[^:/?]+):([0-9]+)(.*)$ ]] ||
    die "--plan-port needs a udpm://GROUP:PORT --url, got '$URL'"
  plan_head=${BASH_REMATCH[1]} url_port=${BASH_REMATCH[2]} plan_tail=${BASH_REMATCH[3]}
  [[ $PLAN_PORT =~ ^[1-9][0-9]*$ ]] && [ "$PLAN_PORT" -le $((65535 - WORKERS)) ] ||
    die "--plan-port must be a port with $WORKERS more after it, got '$PLAN_PORT'"
  [ "$url_port" -ge "$PLAN_PORT" ] && [ "$url_port" -le $((PLAN_PORT + WORKERS)) ] &&
    die "--url's port $url_port is among the plan ports $PLAN_PORT..$((PLAN_PORT + WORKERS))"
fi
# plan_url PORT: --url with its port replaced by PORT.
plan_url() { printf '%s:%s%s' "$plan_head" "$1" "$plan_tail"; }
[ -r "$launch_file" ] || die "cannot read launch file $launch_file"
[ -x "$BIN/tools/cred" ] || die "no build in $BIN (run deploy/setup.sh, or set CRED_BUILD_DIR)"
RUN_ARGS=("$@")
DOMAIN_ARGS=()
COLLECTOR_ARGS=()
SESSION_ID=""
for ((k = 0; k < ${#RUN_ARGS[@]}; k++)); do
  case "${RUN_ARGS[k]}" in
    --domain|--map|--start|--goal|--terrain-set|--segments|--domain-config)
      DOMAIN_ARGS+=("${RUN_ARGS[k]}" "${RUN_ARGS[k + 1]:-}"); k=$((k + 1)) ;;
    --user)
      case "${RUN_ARGS[k + 1]:-}" in
        web) COLLECTOR_ARGS+=(--user web) ;;
        terminal) die "--user terminal needs the collector on a terminal, which the launcher's services have not; use --user web (docs/web-collector.md)" ;;
      esac
      k=$((k + 1)) ;;
    --web-port|--web-listen) COLLECTOR_ARGS+=("${RUN_ARGS[k]}" "${RUN_ARGS[k + 1]:-}"); k=$((k + 1)) ;;
    --hide-features) COLLECTOR_ARGS+=(--hide-features) ;;
    --user-think-ms) COLLECTOR_ARGS+=(--user-think-ms "${RUN_ARGS[k + 1]:-}"); k=$((k + 1)) ;;
    --session-id) SESSION_ID=${RUN_ARGS[k + 1]:-}; k=$((k + 1)) ;;
    --resume) die "resume a session with: cred run --resume DB (after starting the services), or rerun this launcher with the same --session-id" ;;
  esac
done
# Reads wait for the recorder's transactions rather than fail.
sqlite3() { command sqlite3 -cmd '.timeout 10000' "$@"; }
sql_quote() { printf "'%s'" "${1//\'/\'\'}"; }
if [ $resume = 1 ]; then
  [ -r "$DB" ] || die "--resume: cannot read the session database $DB (--db)"
  command -v sqlite3 >/dev/null || die "--resume needs the sqlite3 command (Debian package sqlite3)"
  [ -z "$SESSION_ID" ] || die "--resume takes --session ID, not --session-id"
  if [ -z "$resume_session" ]; then
    resume_session=$(sqlite3 "$DB" "select id from sessions where status != 'completed' and
      placeholder = 0 order by started_utime desc limit 1")
    [ -n "$resume_session" ] || die "--resume: $DB holds no unfinished session"
  fi
  domain=$(sqlite3 "$DB" "select json_extract(config, '\$.domain') from sessions where id =
    $(sql_quote "$resume_session")")
  [ -n "$domain" ] || die "--resume: $DB holds no session '$resume_session'"
  SESSION_ID=$resume_session
  DOMAIN_ARGS=(--domain-config "$domain")
elif [ -z "$SESSION_ID" ]; then
  SESSION_ID=launch-$(date -u +%Y%m%dT%H%M%S)-$(od -An -N3 -tx1 /dev/urandom | tr -d ' \n')
  RUN_ARGS+=(--session-id "$SESSION_ID")
fi
[ -n "$logs" ] && mkdir -p "$logs"
key_dir=""
if [ -z "$KEY" ]; then
  key_dir=$(mktemp -d)
  KEY=$key_dir/session.key
  (umask 077 && head -c 32 /dev/urandom >"$KEY") || die "cannot write a session key in $key_dir"
fi
[ -r "$KEY" ] || die "cannot read the key file $KEY"

declare -A pid_of argv_of extra_of started_at backoff_of
names=()
cleanup() {
  local pid
  local name live=()
  for name in "${names[@]}"; do [ "${pid_of[$name]}" != 0 ] && live+=("${pid_of[$name]}"); done
  for pid in "${live[@]}"; do kill -TERM "$pid" 2>/dev/null || true; done
  for _ in $(seq 50); do
    local alive=0
    for pid in "${live[@]}"; do kill -0 "$pid" 2>/dev/null && alive=1; done
    [ $alive = 0 ] && break
    sleep 0.1
  done
  for pid in "${live[@]}"; do kill -KILL "$pid" 2>/dev/null || true; done
  wait 2>/dev/null || true
  if [ -n "${key_dir:-}" ]; then rm -rf "$key_dir"; fi
}
trap cleanup EXIT
interrupted=""
trap 'interrupted=INT' INT
trap 'interrupted=TERM' TERM

# Expands one launch-file line into words, with the variables above.
expand() {
  local word out=()
  for word in $1; do
    case "$word" in
      '${DOMAIN_ARGS}') out+=("${DOMAIN_ARGS[@]}") ;;
      '${COLLECTOR_ARGS}') out+=("${COLLECTOR_ARGS[@]}") ;;
      '${RUN_ARGS}') out+=("${RUN_ARGS[@]}") ;;
      '${PLAN_ARGS}') [ -n "$PLAN_PORT" ] && out+=(--plan-url "$(plan_url "$PLAN_PORT")") ;;
      '${WORKER_PLAN_ARGS}')
        [ -n "$PLAN_PORT" ] && out+=(--plan-url "$(plan_url $((PLAN_PORT + 1 + $2)))") ;;
      *) word=${word//'${BIN}'/$BIN}; word=${word//'${URL}'/$URL}; word=${word//'${DB}'/$DB}
         word=${word//'${KEY}'/$KEY}
         word=${word//'${WORKERS}'/$WORKERS}; word=${word//'${I}'/$2}; out+=("$word") ;;
    esac
  done
  printf '%s\0' "${out[@]}"
}

run() {  # NAME: (re)starts NAME with its argv; the designer in the foreground process group
  local name=$1
  local -a argv
  eval "argv=(${argv_of[$name]} ${extra_of[$name]:-})"
  # The designer's progress goes to the terminal; the services' to their logs.
  if [ -n "$logs" ] && [ "$name" != "${designer:-}" ]; then
    "${argv[@]}" >>"$logs/$name.log" 2>&1 &
  else
    "${argv[@]}" &
  fi
  pid_of[$name]=$!
  started_at[$name]=$SECONDS
}

start() {  # NAME ARGV...
  local name=$1; shift
  argv_of[$name]=$(printf '%q ' "$@")
  backoff_of[$name]=0.5
  names+=("$name")
  run "$name"
  say "started $(printf '%-16s' "$name") pid ${pid_of[$name]}"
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

# The last process is the designer; its exit status is the session's.
read -r designer rest <<<"${lines[last]}"
mapfile -d '' -t argv < <(expand "$rest" 0)
say "running $designer (session $SESSION_ID): ${argv[*]}"
[ $resume = 1 ] && extra_of[$designer]="--resume $(printf '%q' "$DB") --session $(printf '%q' "$SESSION_ID")"
start "$designer" "${argv[@]}"

status=""
while [ -z "$status" ]; do
  sleep 0.2 || true
  if [ -n "$interrupted" ]; then
    say "SIG$interrupted: the designer marks session $SESSION_ID interrupted"
    kill -INT "${pid_of[$designer]}" 2>/dev/null || true
    interrupted=""
  fi
  for name in "${names[@]}"; do
    pid=${pid_of[$name]}
    [ "$pid" = 0 ] && continue  # died, not restarted
    kill -0 "$pid" 2>/dev/null && continue
    set +e
    wait "$pid"
    code=$?
    set -e
    if [ "$name" = "$designer" ]; then
      # Killed by a signal other than SIGINT/SIGTERM: resume where it was.
      if [ $supervise = 1 ] && [ $code -gt 128 ] && [ $code -ne 130 ] && [ $code -ne 143 ]; then
        if [ "$(sqlite3 "$DB" "select count(*) from sessions where id = $(sql_quote "$SESSION_ID")" 2>/dev/null)" = 1 ]; then
          say "$name died (status $code); resuming session $SESSION_ID from $DB"
          extra_of[$name]="--resume $(printf '%q' "$DB") --session $(printf '%q' "$SESSION_ID")"
        else
          say "$name died (status $code) before session $SESSION_ID was stored; starting it again"
        fi
        sleep 0.5
        run "$name"
        continue
      fi
      status=$code
      break
    fi
    if [ $supervise = 0 ]; then
      say "$name exited (status $code); not restarted (--no-restart)"
      pid_of[$name]=0
      continue
    fi
    # Back-off: doubles while it keeps dying within 30 s of its start.
    if [ $((SECONDS - started_at[$name])) -ge 30 ]; then backoff_of[$name]=0.5; fi
    say "$name exited (status $code); restarting in ${backoff_of[$name]} s"
    sleep "${backoff_of[$name]}"
    backoff_of[$name]=$(awk "BEGIN {b = ${backoff_of[$name]} * 2; print (b > 10 ? 10 : b)}")
    run "$name"
    say "restarted $(printf '%-14s' "$name") pid ${pid_of[$name]}"
  done
done
say "$designer exited with status $status; stopping the other processes"
exit "$status"
