#!/usr/bin/env bash
# Builds gbrl_bench and runs its full sweep, from any directory:
#
#   bench/run_benchmarks.sh [gbrl_bench options]      e.g. --filter fit/ --threads 1 --exclude ppo/
#
# Results go to bench_results/benchmarks.json under the repository root unless --out is given. The
# build is Release in build/bench, without tests or examples, with two jobs. The full sweep takes a
# long while (the fit and predict sweeps, then two PPO runs of 1M steps per thread count); run it
# on a machine that is otherwise idle, since other work moves every figure.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="$root/build/bench"

cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release \
  -DGBRL_BUILD_TESTS=OFF -DGBRL_BUILD_EXAMPLES=OFF -DGBRL_BUILD_BENCHMARKS=ON -DGBRL_INSTALL=OFF
cmake --build "$build" --target gbrl_bench -j2

out=(--out "$root/bench_results/benchmarks.json")
for argument in "$@"; do
  case "$argument" in
    --out | --out=*) out=() ;;
  esac
done
echo "load before the run: $(cat /proc/loadavg)"
"$build/bench/gbrl_bench" "${out[@]}" "$@"
