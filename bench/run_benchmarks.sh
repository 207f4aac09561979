#!/usr/bin/env bash
# Builds gbrl_bench and runs the whole sweep of docs/benchmarks.md, from any directory:
#
#   bench/run_benchmarks.sh [extra gbrl_bench options]     e.g. --repetitions 3
#
# Writes bench_results/benchmarks_{t1,t2,small_batches,limits}.json under the repository root, then
# docs/plots/*.svg and docs/benchmark-cases.md (bench/benchmark_report.py). The build is Release in
# build/bench, without tests or examples, with two jobs. About 15 minutes on the 2-core machine; run
# it on a machine that is otherwise idle, since other work moves every figure (two-thread ones most).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="$root/build/bench"
results="$root/bench_results"

cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release \
  -DGBRL_BUILD_TESTS=OFF -DGBRL_BUILD_EXAMPLES=OFF -DGBRL_BUILD_BENCHMARKS=ON -DGBRL_INSTALL=OFF
cmake --build "$build" --target gbrl_bench -j2
bench="$build/bench/gbrl_bench"

echo "load before the run: $(cat /proc/loadavg)"
"$bench" --threads 1 --repetitions 5 --budget 10 --exclude ppo/ --exclude limits/ --exclude categorical/ \
  --out "$results/benchmarks_t1.json" "$@"
"$bench" --threads 2 --repetitions 5 --budget 10 --exclude ppo/ --exclude limits/ --exclude categorical/ \
  --out "$results/benchmarks_t2.json" "$@"
"$bench" --threads 1,2 --repetitions 5 --budget 10 --filter /N16/ --filter ppo/ --exclude categorical/ \
  --out "$results/benchmarks_small_batches.json" "$@"
"$bench" --threads 1 --repetitions 5 --filter limits/ --out "$results/benchmarks_limits.json" "$@"
# The categorical cases (docs/benchmarks.md, "Categorical hot paths") are run on their own:
#   "$bench" --threads 1 --repetitions 9 --budget 20 --filter categorical/ --filter limits/read_bandwidth \
#     --out "$results/categorical_t1_run1.json"      (three runs, then bench/categorical_report.py)
python3 "$root/bench/benchmark_report.py" "$results"/benchmarks_{t1,t2,small_batches,limits}.json
