#!/usr/bin/env bash
# One call on the device machine (16 CPU cores, its GPU unused): the MiniGrid learning-quality sweep
# of bench/learning_quality_minigrid.sh, 16 runs at a time, one thread each, written under $OUT.
# The machine has no package registry: carry the header-only dependencies (see cuda_device_run.sh):
#   run(command="LONG_STEPS=2000000 bash bench/minigrid_device_sweep.sh", carry=["build/device-deps"])
# Runs still going when SWEEP_SECONDS pass are stopped; their progress.csv and last checkpoint remain.
set -uo pipefail
OUT=${OUT:-/tmp/out}
mkdir -p "$OUT"
tar -xzf build/device-deps/deps.tar.gz -C / 2>/dev/null
echo "cores: $(nproc), $(grep -m1 'model name' /proc/cpuinfo)"
cmake -S . -B build/sweep -DCMAKE_BUILD_TYPE=Release -DGBRL_ENABLE_CUDA=OFF -DGBRL_BUILD_TESTS=OFF \
  -DGBRL_BUILD_BENCHMARKS=OFF -DGBRL_INSTALL=OFF > "$OUT/configure.log" 2>&1 || { tail -30 "$OUT/configure.log"; exit 1; }
cmake --build build/sweep -j16 --target gbrl_train > "$OUT/build.log" 2>&1 || { grep -E "error" "$OUT/build.log" | head -30; exit 1; }
echo "built at ${SECONDS}s"
rm -rf runs && ln -s "$OUT" runs
timeout "${SWEEP_SECONDS:-400}" bench/learning_quality_minigrid.sh build/sweep 16 "${LONG_STEPS:-2000000}" "${SEEDS:-0 1 2}"
echo "sweep ended at ${SECONDS}s (rc $?)"
for f in "$OUT"/quality-minigrid/*/; do
  s="$f/summary.json"
  if [ -f "$s" ]; then echo "$(basename "$f") $(tr -d '\n ' < "$s" | grep -o '"mean_return_last_100":[^,]*') $(tr -d '\n ' < "$s" | grep -o '"seconds":[^,]*')"
  else echo "$(basename "$f") unfinished: $(tail -1 "$f/progress.csv" | cut -d, -f1,2,4)"; fi
done
