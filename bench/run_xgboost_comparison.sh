#!/usr/bin/env bash
# Builds and runs the XGBoost comparison (docs/benchmarks.md), from any directory:
#
#   bench/run_xgboost_comparison.sh [result.json] [repetitions]
#
# The result defaults to bench_results/xgboost_comparison.json under the repository root. The build
# uses one job: benchmarks are run on shared machines, where a parallel build would slow the others.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
result="${1:-$root/bench_results/xgboost_comparison.json}"
repetitions="${2:-5}"

"$root/.ci/install-deps" libxgboost-dev
cmake -S "$root" -B "$root/build/bench" -DCMAKE_BUILD_TYPE=Release \
  -DGBRL_BUILD_TESTS=OFF -DGBRL_BUILD_EXAMPLES=OFF -DGBRL_BUILD_BENCHMARKS=ON -DGBRL_INSTALL=OFF
cmake --build "$root/build/bench" --target gbrl_bench_xgboost -j1
echo "load before the run: $(cat /proc/loadavg)"
"$root/build/bench/bench/gbrl_bench_xgboost" "$result" "$repetitions"
