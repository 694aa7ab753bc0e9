#!/usr/bin/env bash
# The test command (README; .ci/run calls it). Steps, each timed ("== step NAME: N s"):
#   1. release  packages + Release build + the whole ctest suite (scripts/setup.sh)
#   2. fuzz     every libFuzzer target for UNSTACK_CI_FUZZ_SECONDS s (preset fuzz, scripts/fuzz.sh)
#   3. asan     the whole suite under AddressSanitizer + UBSan (preset asan: the libraries, `unstack`
#               and the test programs; no benchmarks, fuzzers, hand-run tools or soak)
#   4. tsan     the pipeline tests (pipeline, background, replan, live, faults) under ThreadSanitizer
#               (preset tsan, only their targets; oneTBB instrumented too: scripts/tbb-tsan.sh)
# Sanitizer builds run several times slower: their presets set UNSTACK_TEST_TIME_SCALE (asan 5,
# tsan 10), which multiplies every test's CTest timeout and, through the environment CTest gives
# each test, every time bound inside the tests (tests/test_support.hpp, docs/HARDENING.md).
# The Release suite keeps its bounds exactly (scale 1).
# Switches (environment):
#   UNSTACK_CI_SANITIZERS=1    run steps 2-4 (default 0: the Release suite only)
#   UNSTACK_CI_FUZZ / UNSTACK_CI_ASAN / UNSTACK_CI_TSAN = 0 or 1   one step (.ci/run: fuzz on)
#   UNSTACK_CI_FUZZ_SECONDS=N  seconds per fuzz target (default 30)
#   UNSTACK_SOAK_SECONDS=N     run the soak test in step 1 for N s (unset: it skips)
# Extra arguments go to the Release ctest (e.g. -R test_io). docs/HARDENING.md has the timings.
set -euo pipefail
cd "$(dirname "$0")/.."

all="${UNSTACK_CI_SANITIZERS:-0}"
do_fuzz="${UNSTACK_CI_FUZZ:-$all}"
do_asan="${UNSTACK_CI_ASAN:-$all}"
do_tsan="${UNSTACK_CI_TSAN:-$all}"
jobs="$(nproc)"
start_all=$(date +%s)
timings=()
step_start=0
begin() { step_start=$(date +%s); echo "== step $1: start $(date -u +%H:%M:%S)"; }
end() {
  local s=$(( $(date +%s) - step_start ))
  timings+=("$1 ${s}s")
  echo "== step $1: ${s} s"
}

# Clang and its sanitizer / libFuzzer runtimes are needed only by the fuzz step.
extra=""
[ "$do_fuzz" = "1" ] && extra="clang libclang-rt-14-dev"
# curl fetches oneTBB's source from Debian's archive for the tsan step (scripts/tbb-tsan.sh) and
# tar unpacks it with xz (xz-utils is of "standard" priority: a minimal image can lack it).
[ "$do_tsan" = "1" ] && extra="$extra curl xz-utils"

begin release
UNSTACK_EXTRA_PACKAGES="${UNSTACK_EXTRA_PACKAGES:-} $extra" scripts/setup.sh
build_dir="${UNSTACK_BUILD_DIR:-build}"
ctest --test-dir "$build_dir" --output-on-failure --timeout 600 -j "$jobs" "$@"
end release

if [ "$do_fuzz" = "1" ]; then
  begin fuzz
  UNSTACK_FUZZ_JOBS="$jobs" UNSTACK_FUZZ_PARALLEL="$jobs" \
    scripts/fuzz.sh "${UNSTACK_CI_FUZZ_SECONDS:-30}"
  end fuzz
fi

if [ "$do_asan" = "1" ]; then
  begin asan
  cmake --preset asan >/dev/null  # (re)applies the preset's cache, UNSTACK_TEST_TIME_SCALE included
  cmake --build build-asan -j "$jobs"
  # detect_leaks: LeakSanitizer too. The soak test measures the Release binary's memory; under ASan
  # it would measure ASan's quarantine, so the asan build leaves it out (and -E, for an old tree).
  # No strict_string_checks: Debian's fakenect library (loaded into unstack by the live tests) calls
  # strchr on a frame buffer that is not NUL-terminated, which strict checking reports as a
  # heap-buffer-overflow in freenect_process_events (docs/HARDENING.md, "Sanitizers").
  # tests/lsan.supp: leaks inside system libraries only (libdbus, loaded by Qt for `unstack view`).
  ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:detect_stack_use_after_return=1" \
  LSAN_OPTIONS="suppressions=$PWD/tests/lsan.supp:print_suppressions=0" \
  UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1" \
    ctest --test-dir build-asan --output-on-failure --timeout 900 -j "$jobs" -E '^test_soak\.'
  end asan
fi

if [ "$do_tsan" = "1" ]; then
  begin tsan
  cmake --preset tsan >/dev/null
  # Debian's libtbb.so is not built with -fsanitize=thread: the flow graph's hand-overs would be
  # invisible to TSan. scripts/tbb-tsan.sh builds an instrumented libtbb.so.12 of the same
  # version from Debian's source archive (about 1 min here); the tests run with it first on
  # LD_LIBRARY_PATH, so tsan.supp names no oneTBB frame (docs/HARDENING.md, "Sanitizers").
  # Both are exported before the build: gtest discovery runs every test program once.
  scripts/tbb-tsan.sh build-tsan/tbb-tsan
  export TSAN_OPTIONS="suppressions=$PWD/tests/unit/pipeline/tsan.supp:halt_on_error=1:second_deadlock_stack=1"
  export LD_LIBRARY_PATH="$PWD/build-tsan/tbb-tsan/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
  # Only what the pipeline tests need: the CLI they run and their test programs.
  cmake --build build-tsan -j "$jobs" --target unstack test_pipeline test_background_stage test_replan test_live test_faults fakenect_probe
  ctest --test-dir build-tsan --output-on-failure --timeout 900 -j "$jobs" \
    -R '^(test_pipeline|test_background_stage|test_replan|test_live|test_faults)\.'
  end tsan
fi

echo "== timings: ${timings[*]}; total $(( $(date +%s) - start_all )) s"
