#!/usr/bin/env bash
# One call on the GPU machine's 16 CPU cores (no GPU used): unpack the header-only dependencies and
# Box2D carried from the development machine (build/device-deps: deps.tar.gz as in cuda_device_run.sh,
# box2d.tar.gz from `dpkg -L libbox2d-dev libbox2d2`), build gbrl_train without CUDA, and run
# bench/learning_quality_awr.sh with 16 runs at a time; the runs' summaries and progress logs go to $OUT.
#
#   run(command="bash bench/awr_device_sweep.sh SECONDS_PER_RUN JOB_REGEX", carry=["build/device-deps"])
set -uo pipefail
OUT=${OUT:-/tmp/out}
limit=${1:-480}
filter=${2:-.}
mkdir -p "$OUT"
tar -xzf build/device-deps/deps.tar.gz -C / 2>/dev/null
tar -xzf build/device-deps/box2d.tar.gz -C / 2>/dev/null && ldconfig
lscpu | grep -E "Model name|^CPU\(s\)"
cmake -S . -B build/sweep -DCMAKE_BUILD_TYPE=Release -DGBRL_ENABLE_CUDA=OFF -DGBRL_INSTALL=OFF > /tmp/configure.log 2>&1 ||
  { tail -30 /tmp/configure.log; exit 1; }
grep "gbrl:" /tmp/configure.log
cmake --build build/sweep -j16 --target gbrl_train > /tmp/build.log 2>&1 || { grep -E "error" /tmp/build.log | head -40; exit 1; }
echo "built at ${SECONDS}s"
bash bench/learning_quality_awr.sh build/sweep 16 "$limit" "$filter"
for run in runs/quality-awr/*/; do
  name=$(basename "$run")
  mkdir -p "$OUT/$name"
  cp "$run"/{summary.json,progress.csv,config.json} "$OUT/$name/" 2>/dev/null
done
echo "finished at ${SECONDS}s"
