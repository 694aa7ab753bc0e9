#!/usr/bin/env bash
# Builds (Release) and runs every Google Benchmark; medians of 5 repetitions, pinned to one core.
#   scripts/bench.sh [benchmark-name-filter]
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
filter="${1:-}"
for b in build/bench/bench_*; do
  [ -x "$b" ] || continue
  [ -n "$filter" ] && [[ "$(basename "$b")" != *"$filter"* ]] && continue
  echo "== $(basename "$b")"
  taskset -c 0 "$b" --benchmark_repetitions=5 --benchmark_report_aggregates_only=true \
    --benchmark_display_aggregates_only=true
done
