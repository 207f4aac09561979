#!/usr/bin/env bash
# One call on the GPU machine: unpack the header-only dependencies carried from the
# development machine, build the CUDA library, its tests, gbrl_train and the CUDA benchmark, run
# the GPU tests, compute-sanitizer (memcheck, racecheck) and the benchmarks. Stages are picked by
# the arguments: tests, sanitize, bench, profile (ncu, per kernel), ppo. Logs go to $OUT.
#
# The device machine has no package registry: make the dependency archive here first and carry it
#   tar -czf build/device-deps/deps.tar.gz /usr/include/eigen3 /usr/share/eigen3 /usr/include/nlohmann \
#       /usr/share/cmake/nlohmann_json /usr/include/catch2 /usr/lib/cmake/Catch2 /usr/lib/libCatch2WithMain.a \
#       /usr/include/CLI /usr/share/cmake/CLI11
# then: run(command="bash bench/cuda_device_run.sh tests bench ppo sanitize", carry=["build/device-deps"]).
# SANITIZE_TESTS picks the Catch2 tests run under compute-sanitizer (default: all but [rl]);
# BENCH_ONLY (fit, predict or cache) runs one group of gbrl_bench_cuda's cases.
set -uo pipefail
OUT=${OUT:-/tmp/out}
mkdir -p "$OUT"
stages=" $* "
tar -xzf build/device-deps/deps.tar.gz -C / 2>/dev/null
nvidia-smi --query-gpu=name,driver_version,memory.total,clocks.max.sm --format=csv 
targets="gbrl_cuda_tests"
[[ $stages == *" bench "* ]] && targets="$targets gbrl_bench_cuda gbrl_bench_atomics"
[[ $stages == *" profile "* ]] && targets="$targets gbrl_bench_cuda"
[[ $stages == *" ppo "* ]] && targets="$targets gbrl_train"
# A warm machine keeps build/dev from an earlier call, and the copied sources may carry older
# timestamps than its objects: touch them so that nothing stale is linked (a fresh machine builds all anyway).
find cuda include tests bench examples -type f -exec touch {} +
cmake -S . -B build/dev -DCMAKE_BUILD_TYPE=Release -DGBRL_INSTALL=OFF > /tmp/configure.log 2>&1 || { tail -30 /tmp/configure.log; exit 1; }
grep "gbrl:" /tmp/configure.log
cmake --build build/dev -j16 --target $targets > /tmp/build.log 2>&1 || { grep -E "error" /tmp/build.log | head -40; exit 1; }
echo "built at ${SECONDS}s"
if [[ $stages == *" tests "* ]]; then
  timeout 200 build/dev/tests/gbrl_cuda_tests --durations yes > "$OUT/tests.log" 2>&1
  echo "gpu tests rc=$?"; grep -E "passed|failed|FAILED|SKIPPED|on NVIDIA|with expansion|REQUIRE|CHECK|mean return|s: cuda" "$OUT/tests.log" | head -60
fi
if [[ $stages == *" bench "* ]]; then
  timeout 200 build/dev/bench/gbrl_bench_cuda ${BENCH_ONLY:+--only "$BENCH_ONLY"} --out "$OUT/cuda.json" 2>&1 | tee "$OUT/bench.log" | tail -40
  timeout 60 build/dev/bench/gbrl_bench_atomics --out "$OUT/atomics.json" 2>&1 | tee "$OUT/atomics.log"
  # Which instructions the shared-memory adds compile to (a native ATOMS.ADD or a compare-and-swap loop).
  cuobjdump=$(command -v cuobjdump || echo /usr/local/cuda/bin/cuobjdump)
  [[ -x $cuobjdump ]] && "$cuobjdump" -sass build/dev/bench/gbrl_bench_atomics > "$OUT/atomics.sass" 2>&1 &&
    awk '/Function :/ {name = $3} match($0, /(ATOMS|ATOMG|ATOM|RED)\.[A-Z0-9.]+/) {print name, substr($0, RSTART, RLENGTH)}' \
      "$OUT/atomics.sass" | sort | uniq -c
fi
if [[ $stages == *" profile "* ]]; then
  # Per-kernel device time of tree growth (ncu replays each kernel; clocks left as they are).
  timeout 240 ncu --clock-control none --section SpeedOfLight --print-summary per-kernel \
    build/dev/bench/gbrl_bench_cuda --profile > "$OUT/profile.log" 2>&1
  echo "ncu rc=$?"; grep -E "^  [a-z_:<>, ]+\(|Duration|Memory Throughput|Compute \(SM\)" "$OUT/profile.log" | head -120
fi
if [[ $stages == *" ppo "* ]]; then
  for device in cuda cpu; do
    timeout 150 build/dev/examples/gbrl_train --env CartPole-v1 --algo ppo --device $device --quiet --eval-episodes 0 \
      --out "build/runs/ppo-$device" > "$OUT/ppo_$device.log" 2>&1
    echo "ppo $device rc=$?"; cat "build/runs/ppo-$device/summary.json"; cp "build/runs/ppo-$device/summary.json" "$OUT/ppo_$device.json" 2>/dev/null
  done
fi
if [[ $stages == *" sanitize "* ]]; then
  for tool in memcheck racecheck; do
    timeout $(( (570 - SECONDS) / 2 > 20 ? (570 - SECONDS) / 2 : 20 )) compute-sanitizer --tool $tool --error-exitcode 9 build/dev/tests/gbrl_cuda_tests ${SANITIZE_TESTS:-"~[rl]"} > "$OUT/sanitizer_$tool.log" 2>&1
    echo "compute-sanitizer $tool rc=$? (at ${SECONDS}s)"; tail -4 "$OUT/sanitizer_$tool.log"
  done
fi
