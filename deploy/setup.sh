#!/usr/bin/env bash
# cred set-up: installs the Debian packages cred needs (deploy/packages.txt),
# configures and builds with CMake, then optionally runs the main job or the
# test suite. Idempotent: packages already present are not reinstalled and an
# existing build directory is reused.
#
#   deploy/setup.sh [build]      install what is missing and build
#   deploy/setup.sh run [ARGS]   ... then `cred run ARGS` (a full CRED session)
#   deploy/setup.sh test         ... then the whole test suite (ctest), and a
#                                short run of every fuzz harness with clang in
#                                CRED_FUZZ_BUILD_DIR (docs/testing.md, "Fuzzing")
#
# Environment: CRED_BUILD_DIR (default: build/ in the repository),
#              CRED_FUZZ_BUILD_DIR (default: build-fuzz/ in the repository),
#              CRED_BUILD_TYPE (default: Release), CRED_JOBS (default: nproc).
set -euo pipefail

repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build_dir=${CRED_BUILD_DIR:-$repo/build}
fuzz_dir=${CRED_FUZZ_BUILD_DIR:-$repo/build-fuzz}
build_type=${CRED_BUILD_TYPE:-Release}
jobs=${CRED_JOBS:-$(nproc)}

say() { printf 'setup: %s\n' "$*"; }
die() { printf 'setup: error: %s\n' "$*" >&2; exit 1; }

usage() {
  awk 'NR > 1 && !/^#/ { exit } NR > 1 { sub(/^# ?/, ""); print }' "${BASH_SOURCE[0]}"
}

mode=build
if [ $# -gt 0 ]; then
  case "$1" in
    run|test) mode=$1; shift ;;
    build) shift ;;
    -h|--help) usage; exit 0 ;;
    *) usage >&2; printf "setup: error: unknown command '%s' (expected build, run, test or nothing)\n" "$1" >&2
       exit 2 ;;
  esac
fi
if [ "$mode" = test ] && [ $# -gt 0 ]; then
  die "'test' takes no arguments (run one test by hand: see docs/testing.md)"
fi

install_packages() {
  [ -r /etc/debian_version ] || die "this script installs Debian packages; this is not a Debian system"
  local wanted missing=()
  mapfile -t wanted < <(grep -Ev '^\s*(#|$)' "$repo/deploy/packages.txt")
  for p in "${wanted[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
  done
  if [ ${#missing[@]} -eq 0 ]; then
    say "all ${#wanted[@]} Debian packages are installed"
    return
  fi
  say "installing ${#missing[@]} missing Debian packages: ${missing[*]}"
  local sudo=()
  if [ "$(id -u)" -ne 0 ]; then
    command -v sudo >/dev/null || die "not root and no sudo: install as root: apt-get install ${missing[*]}"
    sudo=(sudo)
  fi
  export DEBIAN_FRONTEND=noninteractive
  "${sudo[@]}" apt-get update -q || die "apt-get update failed (is a Debian mirror reachable?)"
  "${sudo[@]}" apt-get install -y -q --no-install-recommends "${missing[@]}" \
    || die "apt-get install failed for: ${missing[*]}"
}

build() {
  say "configuring $build_type build in $build_dir"
  cmake -S "$repo" -B "$build_dir" -DCMAKE_BUILD_TYPE="$build_type" >"$build_dir/configure.log" 2>&1 \
    || { cat "$build_dir/configure.log" >&2; die "CMake configure failed (log above)"; }
  say "building with $jobs jobs"
  cmake --build "$build_dir" -j "$jobs" || die "build failed"
}

# The libFuzzer harnesses need clang and a build of their own (every library
# instrumented); only the harnesses and what they link are built, at -O1 with
# line tables only (libFuzzer's advice; it builds in about 4 min on 2 cores,
# against 10 with RelWithDebInfo).
fuzz() {
  say "configuring the fuzz build in $fuzz_dir"
  mkdir -p "$fuzz_dir"
  cmake -S "$repo" -B "$fuzz_dir" -DCRED_BUILD_FUZZERS=ON -DCMAKE_CXX_COMPILER=clang++-14 \
    -DCMAKE_BUILD_TYPE=None "-DCMAKE_CXX_FLAGS=-O1 -gline-tables-only" \
    >"$fuzz_dir/configure.log" 2>&1 \
    || { cat "$fuzz_dir/configure.log" >&2; say "error: fuzz configure failed"; return 1; }
  say "building the fuzz harnesses with $jobs jobs"
  cmake --build "$fuzz_dir" --target cred_fuzzers -j "$jobs" \
    || { say "error: fuzz build failed"; return 1; }
  # 2 s each (libFuzzer adds about 1.5 s of start and stop to each) keeps the
  # 16 harnesses within a minute.
  say "replaying the fuzz regressions and fuzzing every harness for 2 s"
  "$repo/tests/fuzz/run_fuzzers.sh" --build "$fuzz_dir" --seconds 2
}

install_packages
mkdir -p "$build_dir"
build

case "$mode" in
  build) say "built: $build_dir/tools/cred (try: $build_dir/tools/cred run --help)" ;;
  run) exec "$build_dir/tools/cred" run "$@" ;;
  test)
    say "running the test suite"
    status=0
    (cd "$build_dir" && ctest --output-on-failure -j "$jobs" --timeout 900) || status=1
    fuzz || status=1
    exit "$status"
    ;;
esac
