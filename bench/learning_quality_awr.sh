#!/usr/bin/env bash
# AWR with the reference's settings (examples/configs/awr_*.json: one environment, a 50k replay
# buffer) on the paper's environments, and PPO and A2C on LunarLander-v2 (where Box2D was found),
# 3 seeds each, several runs at a time, one thread each. Runs that reach their time limit keep the
# progress they logged. Results: runs/quality-awr/<env>-<algo>-shared-seed<k>/; then
#   python3 bench/learning_quality_report.py runs/quality-awr docs/curves
#
#   bench/learning_quality_awr.sh [build-dir] [parallel-runs] [seconds-per-run] [job-filter-regex]
set -uo pipefail
cd "$(dirname "$0")/.."
build=${1:-build/release}
parallel=${2:-2}
limit=${3:-100000}
filter=${4:-.}
program=$build/examples/gbrl_train
[ -x "$program" ] || { echo "build gbrl_train first (cmake --build --preset release)" >&2; exit 1; }
jobs=()
for env in CartPole-v1 Acrobot-v1 MountainCar-v0 MountainCarContinuous-v0 Pendulum-v1 LunarLander-v2; do
  for seed in 0 1 2; do jobs+=("awr $env $seed"); done
done
for algo in ppo a2c; do
  for seed in 0 1 2; do jobs+=("$algo LunarLander-v2 $seed"); done
done
printf '%s\n' "${jobs[@]}" | grep -E -- "$filter" | xargs -P "$parallel" -L 1 bash -c '
  algo=$0 env=$1 seed=$2
  out=runs/quality-awr/$env-$algo-shared-seed$seed
  [ -f "$out/summary.json" ] && exit 0
  timeout '"$limit"' '"$program"' --env "$env" --algo "$algo" --seed "$seed" --set n_threads=1 \
    --out "$out" --quiet --eval-episodes 10
  echo "$out: exit $?"'
