#!/usr/bin/env bash
# Trains every environment of the paper with gbrl_train (PPO, paper settings), 3 seeds each, for the
# shared and the separate actor-critic, plus A2C on CartPole; two runs at a time, one thread each.
# Results: runs/quality/<env>-<algo>-<layout>-seed<k>/ (summary.json, progress.csv, curve.svg).
# Then: python3 bench/learning_quality_report.py runs/quality > docs/results-table.md
#
#   bench/learning_quality.sh [build-dir] [parallel-runs]
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build/release}
parallel=${2:-2}
program=$build/examples/gbrl_train
[ -x "$program" ] || { echo "build gbrl_train first (cmake --build --preset release)" >&2; exit 1; }
jobs=()
for layout in shared separate; do
  for env in CartPole-v1 Acrobot-v1 MountainCar-v0 MountainCarContinuous-v0 Pendulum-v1; do
    for seed in 0 1 2; do jobs+=("ppo $env $layout $seed"); done
  done
done
for seed in 0 1 2; do jobs+=("a2c CartPole-v1 shared $seed"); done
printf '%s\n' "${jobs[@]}" | xargs -P "$parallel" -L 1 bash -c '
  algo=$0 env=$1 layout=$2 seed=$3
  out=runs/quality/$env-$algo-$layout-seed$seed
  [ -f "$out/summary.json" ] && exit 0
  '"$program"' --env "$env" --algo "$algo" --seed "$seed" --set actor_critic="$layout" --set n_threads=1 \
    --out "$out" --quiet --eval-episodes 10 && echo "done $out"'
