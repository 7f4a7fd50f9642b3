#!/usr/bin/env bash
# Builds the libFuzzer targets if needed (build-fuzz/, clang, -DSRAM_FUZZ=ON) and runs every one of
# them (or the ones named) for SECONDS each. Exits non-zero if any target finds a crash, a
# sanitizer report, an uncaught exception, a hang (-timeout), a leak or an out-of-memory.
#
#   tests/fuzz/run.sh SECONDS [TARGET...]        e.g. tests/fuzz/run.sh 15   or   run.sh 600 dxf
#   SRAM_FUZZ_RUNS=1000000 tests/fuzz/run.sh 3600 dxf   stops after that many executions
#   SRAM_FUZZ_MAX_LEN (default 8192): largest generated input, bytes (seeds are longer)
#   SRAM_FUZZ_TIMEOUT_S (default 60): one input running longer (wall clock) is a hang. The costliest
#   input the readers accept, a 944-byte DXF whose curves use the 100 000-chord budget, takes
#   0.4 CPU-s in release and 5.9 under this build, 29 s of wall time at load 10 on 2 cores.
#
# Each target starts from its seeds (tests/fuzz/corpus/<target>/, read-only) and a working corpus
# build-fuzz/corpus/<target>/ that keeps what earlier runs found. A finding is written to
# build-fuzz/artifacts/<target>/ (crash-*, timeout-*, leak-*, oom-*); reproduce it with
#   build-fuzz/tests/fuzz/fuzz_<target> build-fuzz/artifacts/<target>/crash-...
set -uo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
seconds="${1:?usage: tests/fuzz/run.sh SECONDS [TARGET...]}"
shift
build="${SRAM_FUZZ_BUILD:-$root/build-fuzz}"

launcher=()
command -v ccache >/dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
if [ ! -f "$build/CMakeCache.txt" ]; then
  CC=clang CXX=clang++ cmake -S "$root" -B "$build" -DSRAM_FUZZ=ON -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    "${launcher[@]}" >/dev/null || exit 2
fi
targets=("$@")
build_targets=()
for t in "${targets[@]}"; do build_targets+=("fuzz_$t"); done
[ ${#targets[@]} -eq 0 ] && build_targets=(fuzz_all)
# Only the targets to run are built (all of them without names).
cmake --build "$build" --target "${build_targets[@]}" -j"${SRAM_JOBS:-2}" >"$build/fuzz-build-$$.log" 2>&1 ||
  { tail -40 "$build/fuzz-build-$$.log"; echo "fuzz: build failed"; exit 2; }
rm -f "$build/fuzz-build-$$.log"
if [ ${#targets[@]} -eq 0 ]; then
  for f in "$here"/fuzz_*.cpp; do n="$(basename "$f" .cpp)"; targets+=("${n#fuzz_}"); done
fi

# malloc_context_size=8 and quarantine_size_mb=16 halve the CPU time per execution (ASan's
# defaults, 30 frames per allocation and a 256 MB quarantine, cost more than the readers: stack
# depot and fresh-page faults, measured with perf on fuzz_scenario: 6.4 -> 3.2 CPU s per 5000
# runs). Reports still carry 8 frames of the allocating stack; a use after free of memory freed
# more than 16 MB of allocations earlier is missed. Reproduce a finding with the defaults.
export ASAN_OPTIONS="detect_leaks=1:halt_on_error=1:abort_on_error=0:allocator_may_return_null=0:malloc_context_size=8:quarantine_size_mb=16${ASAN_OPTIONS:+:$ASAN_OPTIONS}"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1${UBSAN_OPTIONS:+:$UBSAN_OPTIONS}"
runs=()
[ -n "${SRAM_FUZZ_RUNS:-}" ] && runs=(-runs="$SRAM_FUZZ_RUNS")

failed=0
TIMEFORMAT='%U %S'   # bash's time: user and system seconds of the fuzzer
# exec/s is per wall second; cpu-s is the target's user+sys time, and exec/cpu-s its rate on a
# core of its own (the shared machine gives a nice-19 fuzzer a small share of a core).
printf '%-18s %10s %8s %8s %8s %10s  %s\n' target execs seconds exec/s cpu-s exec/cpu-s result
for t in "${targets[@]}"; do
  exe="$build/tests/fuzz/fuzz_$t"
  [ -x "$exe" ] || { echo "fuzz: no target '$t' ($exe)"; failed=1; continue; }
  work="$build/corpus/$t" art="$build/artifacts/$t" log="$build/logs/$t.log"
  mkdir -p "$work" "$art" "$(dirname "$log")"
  seeds=("$here/corpus/$t")
  [ -d "$here/regressions/$t" ] && seeds+=("$here/regressions/$t")
  # Third-party drawings next to the checkout (some GPL, so not copied into the repository).
  [ "$t" = dxf ] && [ -d "$root/../shared/data/dxf" ] && seeds+=("$root/../shared/data/dxf")
  start=$(date +%s%N)
  { time "$exe" -max_total_time="$seconds" "${runs[@]}" -max_len="${SRAM_FUZZ_MAX_LEN:-8192}" -rss_limit_mb=2048 \
    -malloc_limit_mb=2048 -timeout="${SRAM_FUZZ_TIMEOUT_S:-60}" \
    -print_final_stats=1 -artifact_prefix="$art/" "$work" "${seeds[@]}" >"$log" 2>&1; } 2>"$log.cpu"
  rc=$?
  ms=$((($(date +%s%N) - start) / 1000000))
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' | tail -1)
  execs=${execs:-0}
  rate=$((execs * 1000 / (ms > 0 ? ms : 1)))
  cpu_ms=$(awk 'END { printf "%d", ($1 + $2) * 1000 }' "$log.cpu" 2>/dev/null)
  cpu_ms=${cpu_ms:-0}
  cpu_rate=$((execs * 1000 / (cpu_ms > 0 ? cpu_ms : 1)))
  if [ $rc -eq 0 ]; then
    result=ok
  else
    result="FOUND (exit $rc): $(grep -m1 -oE 'ERROR: (AddressSanitizer|LeakSanitizer|libFuzzer)[^$]*|runtime error:.*|terminate called.*' "$log" | head -c 160)"
    failed=1
  fi
  printf '%-18s %10s %8s %8s %8s %10s  %s\n' "$t" "$execs" "$((ms / 1000)).$((ms % 1000 / 100))" "$rate" \
    "$((cpu_ms / 1000)).$((cpu_ms % 1000 / 100))" "$cpu_rate" "$result"
  if [ $rc -ne 0 ]; then
    grep -A25 -m1 -E '==ERROR|runtime error|terminate called|ALARM|out-of-memory' "$log" | head -40
    ls -t "$art" | head -3 | sed "s|^|  artifact: $art/|"
  fi
done
exit $failed
