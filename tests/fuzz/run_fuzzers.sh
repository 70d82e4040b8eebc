#!/usr/bin/env bash
# Runs the libFuzzer harnesses of tests/fuzz (docs/testing.md, "Fuzzing").
#
#   tests/fuzz/run_fuzzers.sh [--seconds S | --runs N] [--build DIR] [--keep DIR] [HARNESS ...]
#
# For each harness (default: every tests/fuzz/*_fuzzer.cc), in turn:
#   1. replays every input of tests/fuzz/regressions/HARNESS/ once (a plain
#      libFuzzer run on the files);
#   2. fuzzes for S seconds (default 10) or N inputs, in one process (no
#      -fork), from a copy of the seed corpus DIR/tests/fuzz/corpus/HARNESS/
#      (written by the fuzz build) plus the regression inputs, in a work
#      directory outside the repository, with -rss_limit_mb=2048 and a
#      -max_len per harness.
# Then prints one line per harness: inputs executed, crashes, exec/s and the
# final corpus size. A crash stops that harness (libFuzzer without -fork); its
# input and log are kept in DIR/tests/fuzz/artifacts/HARNESS/. Exits 1 when a
# regression input or a fuzz run crashed, 2 on a usage error or a missing build.
#
#   --build DIR   the fuzz build directory (default: $CRED_FUZZ_BUILD_DIR, else
#                 build-fuzz/ in the repository); build it with
#                 cmake -S . -B DIR -DCRED_BUILD_FUZZERS=ON -DCMAKE_CXX_COMPILER=clang++-14
#                 cmake --build DIR --target cred_fuzzers
#   --keep DIR    keep the work directory (the grown corpora) in DIR instead of
#                 removing it
set -euo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
repo=$(cd "$here/../.." && pwd)
build=${CRED_FUZZ_BUILD_DIR:-$repo/build-fuzz}
seconds=10
runs=
keep=

usage() { awk 'NR > 1 && !/^#/ { exit } NR > 1' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; }
die() { printf 'run_fuzzers: error: %s\n' "$*" >&2; exit 2; }

harnesses=()
while [ $# -gt 0 ]; do
  case "$1" in
    --seconds) [ $# -ge 2 ] || die "--seconds needs a value"; seconds=$2; runs=; shift 2 ;;
    --runs) [ $# -ge 2 ] || die "--runs needs a value"; runs=$2; shift 2 ;;
    --build) [ $# -ge 2 ] || die "--build needs a directory"; build=$2; shift 2 ;;
    --keep) [ $# -ge 2 ] || die "--keep needs a directory"; keep=$2; shift 2 ;;
    -h|--help) usage; exit 0 ;;
    -*) usage >&2; die "unknown option '$1'" ;;
    *) harnesses+=("$1"); shift ;;
  esac
done
[[ "$seconds" =~ ^[1-9][0-9]*$ ]] || die "--seconds wants a positive integer, got '$seconds'"
[ -z "$runs" ] || [[ "$runs" =~ ^[1-9][0-9]*$ ]] ||
  die "--runs wants a positive integer, got '$runs'"
if [ ${#harnesses[@]} -eq 0 ]; then
  for source in "$here"/*_fuzzer.cc; do
    name=$(basename "$source" _fuzzer.cc)
    harnesses+=("$name")
  done
fi
for h in "${harnesses[@]}"; do
  [ -f "$here/${h}_fuzzer.cc" ] || die "no harness '$h' (no tests/fuzz/${h}_fuzzer.cc)"
  [ -x "$build/tests/fuzz/${h}_fuzzer" ] ||
    die "$build/tests/fuzz/${h}_fuzzer is not built (see --help)"
done

if [ -n "$keep" ]; then
  mkdir -p "$keep"
  work=$(cd "$keep" && pwd)
else
  work=$(mktemp -d "${TMPDIR:-/tmp}/cred_fuzz.XXXXXX")
  trap 'rm -rf "$work"' EXIT
fi

# Inputs past these sizes teach nothing new and slow every execution: a
# message of a session is a few KB, a map or a config a few.
max_len() {
  case "$1" in
    osm_import) echo 65536 ;;
    domain_config) echo 8192 ;;
    *) echo 16384 ;;
  esac
}

status=0
rows=()
for h in "${harnesses[@]}"; do
  binary=$build/tests/fuzz/${h}_fuzzer
  artifacts=$build/tests/fuzz/artifacts/$h
  regressions=$here/regressions/$h
  corpus=$work/$h/corpus
  mkdir -p "$corpus" "$work/$h/artifacts"

  crashes=0
  mapfile -t replay < <(find "$regressions" -type f 2>/dev/null | sort)
  if [ ${#replay[@]} -gt 0 ]; then
    if ! "$binary" -rss_limit_mb=2048 "${replay[@]}" >"$work/$h/replay.log" 2>&1; then
      crashes=$((crashes + 1))
      mkdir -p "$artifacts"
      cp "$work/$h/replay.log" "$artifacts/"
      printf 'run_fuzzers: %s: a regression input crashes again (log: %s/replay.log)\n' \
        "$h" "$artifacts" >&2
    fi
    cp "${replay[@]}" "$corpus/"
  fi
  [ -d "$build/tests/fuzz/corpus/$h" ] && cp "$build/tests/fuzz/corpus/$h"/* "$corpus/"

  limit=(-max_total_time="$seconds")
  [ -z "$runs" ] || limit=(-runs="$runs")
  log=$work/$h/fuzz.log
  if ! "$binary" "${limit[@]}" -max_len="$(max_len "$h")" -rss_limit_mb=2048 -timeout=60 \
      -print_final_stats=1 -artifact_prefix="$work/$h/artifacts/" "$corpus" >"$log" 2>&1; then
    crashes=$((crashes + 1))
    mkdir -p "$artifacts"
    cp "$log" "$work/$h/artifacts/"* "$artifacts/" 2>/dev/null || true
    printf 'run_fuzzers: %s: crashed; input and log in %s:\n' "$h" "$artifacts" >&2
    grep -E '^(==[0-9]+==ERROR|SUMMARY|.*runtime error|.*Test unit written)' "$log" >&2 ||
      tail -n 20 "$log" >&2
  fi
  [ "$crashes" -eq 0 ] || status=1
  inputs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -n 1)
  rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -n 1)
  rows+=("$(printf '%-14s %12s %8s %9s %8s' "$h" "${inputs:-?}" "$crashes" "${rate:-?}" \
    "$(find "$corpus" -type f | wc -l)")")
done

printf '%-14s %12s %8s %9s %8s\n' harness inputs crashes exec/s corpus
printf '%s\n' "${rows[@]}"
exit "$status"
