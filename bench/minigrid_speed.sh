#!/usr/bin/env bash
# The speed target of the categorical RL work: PPO on MiniGrid-DoorKey-5x5-v0 with the paper's settings
# (examples/configs/ppo_MiniGrid.json), 1M steps, timed REPEATS times; prints each run's wall time and
# where it went (summary.json's time_breakdown), then the median.
#
#   bench/minigrid_speed.sh [gbrl_train] [repeats] [steps]
set -euo pipefail
program=${1:-build/release/examples/gbrl_train}
repeats=${2:-3}
steps=${3:-1000000}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
times=()
for ((k = 0; k < repeats; k++)); do
  "$program" --env MiniGrid-DoorKey-5x5-v0 --algo ppo --steps "$steps" --quiet --eval-episodes 0 --out "$work/run$k"
  line=$(python3 -c "
import json, sys
s = json.load(open('$work/run$k/summary.json'))
b = s['time_breakdown']
print(f\"{s['seconds']:.2f} s, return {s['mean_return_last_100']:.3f}, trees {s['trees']}; \" +
      ', '.join(f'{k} {v:.2f}' for k, v in b.items()))")
  echo "run $k: $line"
  times+=("${line%% s,*}")
done
printf '%s\n' "${times[@]}" | sort -g | awk '{a[NR]=$1} END {printf "median of %d runs: %.2f s\n", NR, (NR%2 ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2)}'
