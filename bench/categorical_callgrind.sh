#!/usr/bin/env bash
# Instructions per call of the categorical/ cases' phase functions, counted by callgrind (this
# machine's hardware counters are not exposed: `perf stat -e instructions true` says <not supported>).
# Each case runs alone under callgrind with --quick --repetitions 5 (no warm-up, 5 timed calls); the
# phase function's inclusive count is divided by its calls (a sixth call of binning and
# histogram_root makes the parts' shared batch). Valgrind hides AVX-512 from the program, so
# predict and cache_update take the scalar walk here; their counts are not the vectorised path's.
#
#   bench/categorical_callgrind.sh [build/bench/bench/gbrl_bench] > bench_results/categorical_callgrind.txt
set -euo pipefail
bench=${1:-build/bench/bench/gbrl_bench}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
# filter | phase function | calls
cases="categorical/fit/step/N512/C51/D8/|categorical_phase::step|5
categorical/fit/step/N512/C51/D1/|categorical_phase::step|5
categorical/fit/numeric_step/N512/F51/D8/|categorical_phase::numeric_step|5
categorical/fit/part/checks/|categorical_phase::checks|5
categorical/fit/part/candidates/|categorical_phase::candidates|5
categorical/fit/part/binning/|categorical_phase::binning|6
categorical/fit/what_if/flat_binning/|what_if::flat_bin_categorical|6
categorical/fit/part/histogram_root/|categorical_phase::histogram_root|6
categorical/fit/part/scan_root/|categorical_phase::scan_root|5
categorical/fit/part/grow/|categorical_phase::grow|5
categorical/fit_cache/step_cache_rows/R4096/N512/C51/|categorical_phase::step_cache_rows|5
categorical/cache_update/R4096/C51/|categorical_phase::cache_update|5"
printf '%-56s %-40s %14s %6s %14s\n' filter function instructions calls per_call
while IFS='|' read -r filter function calls; do
  out="$work/callgrind.out"
  valgrind --tool=callgrind --callgrind-out-file="$out" "$bench" --quick --repetitions 5 --threads 1 \
    --filter "$filter" --out "$work/result.json" > "$work/log" 2>&1
  total=$(callgrind_annotate --inclusive=yes "$out" 2>/dev/null |
    grep -E "gbrl::bench::${function}( \[clone [^]]*\])?( |\()" | head -1 | awk '{gsub(",", "", $1); print $1}')
  printf '%-56s %-40s %14s %6s %14.0f\n' "$filter" "$function" "$total" "$calls" "$(echo "$total / $calls" | bc -l)"
done <<< "$cases"
