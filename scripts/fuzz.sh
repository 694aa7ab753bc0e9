#!/usr/bin/env bash
# Builds the libFuzzer targets (preset `fuzz`: clang, ASan + UBSan) and runs each for a while.
#   scripts/fuzz.sh                  every target, 60 s each
#   scripts/fuzz.sh 300              every target, 300 s each
#   scripts/fuzz.sh 60 pnm pcd       only fuzz_pnm and fuzz_pcd
#   UNSTACK_FUZZ_PARALLEL=2 scripts/fuzz.sh 30   two targets at a time (CI: one per core)
# Seeds: tests/fuzz/corpus/<target>/ (checked in) plus, when ../shared/data/real is there, a few
# real files (used up to the target's -max_len). The growing corpus is kept in
# build-fuzz/corpus/<target>/, crashing inputs go to build-fuzz/crashes/<target>-*, logs to
# build-fuzz/fuzz-logs/. Exit status 1 when any target found something. docs/HARDENING.md.
set -euo pipefail
cd "$(dirname "$0")/.."

seconds="${1:-60}"
shift || true
all=(pnm dump_name fakenect tum pcd calibration relations)
targets=("$@")
((${#targets[@]})) || targets=("${all[@]}")

# -max_len per target: big enough for a small real-shaped input (4x4 frames; 640x480 PNGs for TUM,
# whose default calibration fixes that size), small enough to keep executions fast.
declare -A max_len=([pnm]=4096 [dump_name]=128 [fakenect]=8192 [tum]=16384 [pcd]=8192
                    [calibration]=4096 [relations]=8192)

# The project's packages plus clang and its libFuzzer / sanitizer runtimes.
UNSTACK_SKIP_BUILD=1 UNSTACK_EXTRA_PACKAGES="clang libclang-rt-14-dev" scripts/setup.sh

build=build-fuzz
[ -f "$build/build.ninja" ] || cmake --preset fuzz >/dev/null
cmake --build "$build" --target unstack_fuzzers -j "${UNSTACK_FUZZ_JOBS:-$(nproc)}"

# Real files as extra seeds, copied at run time (never into the repository).
real=../shared/data/real
seeds="$build/fuzz-seeds"
rm -rf "$seeds"
mkdir -p "$seeds"/{pnm,fakenect,pcd} "$build/crashes" "$build/fuzz-logs"
if [ -d "$real" ]; then
  for f in "$real"/nyu-basement/NYU_depth.pgm "$real"/nyu-basement/NYU_color.ppm; do
    [ -f "$f" ] && cp "$f" "$seeds/pnm/"
  done
  [ -f "$real/openiss-desk/INDEX.txt" ] && head -c 4096 "$real/openiss-desk/INDEX.txt" > "$seeds/fakenect/real-index"
  [ -f "$real/osd-learn/learn0.pcd" ] && cp "$real/osd-learn/learn0.pcd" "$seeds/pcd/"
fi

# One target: fuzz for $seconds, then one summary line into $build/fuzz-logs/$t.result.
run_target() {
  local t="$1" exe="$build/fuzz/fuzz_$1" corpus="$build/corpus/$1" log="$build/fuzz-logs/$1.log"
  mkdir -p "$corpus"
  local dirs=("$corpus" "tests/fuzz/corpus/$t")
  [ -d "$seeds/$t" ] && [ -n "$(ls -A "$seeds/$t")" ] && dirs+=("$seeds/$t")
  local rc=0
  "$exe" -max_total_time="$seconds" -max_len="${max_len[$t]}" -timeout=10 -rss_limit_mb=2048 \
    -print_final_stats=1 -artifact_prefix="$build/crashes/$t-" "${dirs[@]}" >"$log" 2>&1 || rc=$?
  local execs rate last cov ft size result=ok
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -1)
  last=$(grep -E '^#[0-9]+' "$log" | tail -1 || true)
  cov=$(sed -n 's/.* cov: \([0-9]*\).*/\1/p' <<<"$last")
  ft=$(sed -n 's/.* ft: \([0-9]*\).*/\1/p' <<<"$last")
  size=$(find "$corpus" -type f | wc -l)
  [ "$rc" -ne 0 ] && result="FOUND (exit $rc; see $log)"
  printf '%-12s %10s %8s %6s %7s %6s %s\n' "$t" "${execs:-?}" "${rate:-?}" "${cov:-?}" "${ft:-?}" \
    "$size" "$result" >"$build/fuzz-logs/$t.result"
}

for t in "${targets[@]}"; do
  [ -x "$build/fuzz/fuzz_$t" ] || { echo "fuzz.sh: no target $t (one of: ${all[*]})" >&2; exit 2; }
  rm -f "$build/fuzz-logs/$t.result"
done
# UNSTACK_FUZZ_PARALLEL targets at a time (default 1; CI uses one per core).
parallel="${UNSTACK_FUZZ_PARALLEL:-1}"
start=$(date +%s)
running=0
for t in "${targets[@]}"; do
  if ((running >= parallel)); then
    wait -n || true
    running=$((running - 1))
  fi
  run_target "$t" &
  running=$((running + 1))
done
wait || true

status=0
printf '%-12s %10s %8s %6s %7s %6s %s\n' target execs exec/s cov ft corpus result
for t in "${targets[@]}"; do
  if [ -f "$build/fuzz-logs/$t.result" ]; then
    cat "$build/fuzz-logs/$t.result"
    grep -q ' ok$' "$build/fuzz-logs/$t.result" || status=1
  else
    echo "$t: no result (see $build/fuzz-logs/$t.log)"
    status=1
  fi
done
echo "fuzz.sh: ${#targets[@]} target(s) of ${seconds} s, ${parallel} at a time, $(( $(date +%s) - start )) s wall; crashes in $build/crashes/"
exit "$status"
