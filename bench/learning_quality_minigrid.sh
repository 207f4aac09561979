#!/usr/bin/env bash
# Trains the paper's MiniGrid tasks with gbrl_train (paper presets, examples/configs/*_MiniGrid.json),
# 3 seeds each: PPO on DoorKey-5x5, Empty-Random-5x5 and GoToDoor-5x5 for 1M steps, A2C on DoorKey-5x5
# and Empty-Random-5x5 for 1M, PPO on Fetch-5x5-N2 and FourRooms for LONG_STEPS (the paper: 10M).
# Runs in parallel, one thread each. Results: runs/quality-minigrid/<env>-<algo>-seed<k>/.
# Then: python3 bench/learning_quality_report.py runs/quality-minigrid docs/curves
#
#   bench/learning_quality_minigrid.sh [build-dir] [parallel-runs] [long-steps] [seeds]
# ONLY=short runs the 1M-step jobs alone, ONLY=long the Fetch and FourRooms ones.
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build/release}
parallel=${2:-2}
long_steps=${3:-10000000}
seeds=${4:-"0 1 2"}
program=${PROGRAM:-$build/examples/gbrl_train}
[ -x "$program" ] || { echo "build gbrl_train first (cmake --build --preset release)" >&2; exit 1; }
jobs=()
only=${ONLY:-all}
for seed in $seeds; do
  if [ "$only" != short ]; then
    for env in MiniGrid-Fetch-5x5-N2-v0 MiniGrid-FourRooms-v0; do jobs+=("ppo $env $seed $long_steps"); done
  fi
  if [ "$only" != long ]; then
    for env in MiniGrid-DoorKey-5x5-v0 MiniGrid-Empty-Random-5x5-v0 MiniGrid-GoToDoor-5x5-v0; do
      jobs+=("ppo $env $seed 1000000")
    done
    for env in MiniGrid-DoorKey-5x5-v0 MiniGrid-Empty-Random-5x5-v0; do jobs+=("a2c $env $seed 1000000"); done
  fi
done
printf '%s\n' "${jobs[@]}" | xargs -P "$parallel" -L 1 bash -c '
  algo=$0 env=$1 seed=$2 steps=$3
  out=runs/quality-minigrid/$env-$algo-seed$seed
  [ -f "$out/summary.json" ] && exit 0
  if [ -f "$out/checkpoint/manifest.json" ] || [ -f "$out/checkpoint/trainer.cbor" ]; then
    '"$program"' --resume --out "$out" --steps "$steps" --quiet --eval-episodes 100 && echo "done $out"
  else
    '"$program"' --env "$env" --algo "$algo" --seed "$seed" --steps "$steps" --set n_threads=1 --set log_interval_seconds=0.25 \
      --set checkpoint_interval=500000 --out "$out" --quiet --eval-episodes 100 && echo "done $out"
  fi'
