#!/usr/bin/env bash
# Sanitizer stages of CI, each in its own build folder:
#   tests/sanitize.sh address   build-asan/: the whole test suite with ASan + UBSan (gcc), ctest
#   tests/sanitize.sh thread    build-tsan/: the tests that start threads with TSan (ctest -L threads;
#                               CMakeLists.txt threads_filter_<suite> says which)
#   tests/sanitize.sh all       both
#   SRAM_ASAN_SUITES="app web"  the address stage builds and runs only these suites (test_<suite>,
#                               ctest -L suite_<suite>); default: all of them
# Any sanitizer report stops the test that made it (halt_on_error / abort) and fails the stage.
# Uses ccache when it is installed; SRAM_JOBS sets the build parallelism (default: nproc).
set -uo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
jobs="${SRAM_JOBS:-$(nproc)}"
launcher=()
command -v ccache >/dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)

# Suppressions are for third-party code only, each with its reason (tests/tsan.supp: GDAL;
# tests/lsan.supp: fontconfig and libltdl under PLplot).
export ASAN_OPTIONS="halt_on_error=1:abort_on_error=1:detect_leaks=1:detect_stack_use_after_return=0:strict_string_checks=1${ASAN_OPTIONS:+:$ASAN_OPTIONS}"
export LSAN_OPTIONS="suppressions=$root/tests/lsan.supp${LSAN_OPTIONS:+:$LSAN_OPTIONS}"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1${UBSAN_OPTIONS:+:$UBSAN_OPTIONS}"
export TSAN_OPTIONS="halt_on_error=1:second_deadlock_stack=1:suppressions=$root/tests/tsan.supp${TSAN_OPTIONS:+:$TSAN_OPTIONS}"
# libgomp (OpenMP inside PCL/FLANN) is not built with TSan and its barriers look like races: one
# OpenMP thread, so only our own threads are checked.
export OMP_NUM_THREADS=1

stage() {
  local kind="$1" dir="$root/build-$2"
  echo "== sanitize $kind: configure and build $dir"
  # -O1: the sanitizer builds compile about twice as fast as at -O3 and the tests run nearly as
  # fast (the instrumentation dominates); -g1 (CMakeLists.txt) keeps file:line in the reports.
  cmake -S "$root" -B "$dir" -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_FLAGS_RELEASE="-O1 -DNDEBUG" \
    -DSRAM_SANITIZE="$kind" "${launcher[@]}" >/dev/null || return 1
  local t0=$SECONDS targets=() labels=()
  if [ "$kind" = address ] && [ -n "${SRAM_ASAN_SUITES:-}" ]; then
    for s in $SRAM_ASAN_SUITES; do targets+=(--target "test_$s"); labels+=("suite_$s"); done
  fi
  cmake --build "$dir" "${targets[@]}" -j"$jobs" >"$dir.build.log" 2>&1 || { tail -40 "$dir.build.log"; return 1; }
  echo "== sanitize $kind: built in $((SECONDS - t0)) s; tests"
  t0=$SECONDS
  if [ "$kind" = thread ]; then
    ctest --test-dir "$dir" -L threads --output-on-failure -j"$jobs"
  elif [ ${#labels[@]} -gt 0 ]; then
    local IFS='|'
    ctest --test-dir "$dir" -L "^(${labels[*]})\$" --output-on-failure -j"$jobs"
  else
    ctest --test-dir "$dir" --output-on-failure -j"$jobs"
  fi
  local rc=$?
  echo "== sanitize $kind: tests ran in $((SECONDS - t0)) s"
  return $rc
}

case "${1:-all}" in
  address) stage address asan ;;
  thread) stage thread tsan ;;
  all) stage address asan; a=$?; stage thread tsan; t=$?; [ $a -eq 0 ] && [ $t -eq 0 ] ;;
  *) echo "usage: tests/sanitize.sh [address|thread|all]"; exit 2 ;;
esac
