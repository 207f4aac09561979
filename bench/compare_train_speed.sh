#!/usr/bin/env bash
# Times two gbrl_train builds on the same run, alternating them, and prints each one's median wall
# time and the ratio (candidate / baseline): how a change moved the end-to-end training speed.
#
#   bench/compare_train_speed.sh BASELINE_GBRL_TRAIN CANDIDATE_GBRL_TRAIN [REPEATS] [gbrl_train args...]
#   bench/compare_train_speed.sh /work/baseline/build/release/examples/gbrl_train \
#       build/release/examples/gbrl_train 5 --env CartPole-v1 --algo ppo
#
# Both binaries train with the same arguments (default: PPO on CartPole-v1, the paper's settings, 1M
# steps) into throw-away folders; each repeat runs baseline then candidate, so drifts of the machine
# hit both alike.
set -euo pipefail
baseline=$1
candidate=$2
repeats=${3:-5}
shift $(($# < 3 ? $# : 3))
args=("$@")
[ ${#args[@]} -eq 0 ] && args=(--env CartPole-v1 --algo ppo)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
run() { # binary label -> seconds
  local start end
  start=$(date +%s.%N)
  "$1" "${args[@]}" --quiet --eval-episodes 0 --out "$work/$2" >/dev/null
  end=$(date +%s.%N)
  echo "$end - $start" | bc -l
}
base_times=()
cand_times=()
for ((k = 0; k < repeats; k++)); do
  base_times+=("$(run "$baseline" base$k)")
  cand_times+=("$(run "$candidate" cand$k)")
  printf 'repeat %d: baseline %.2f s, candidate %.2f s\n' "$k" "${base_times[-1]}" "${cand_times[-1]}"
done
median() { printf '%s\n' "$@" | sort -g | awk '{a[NR]=$1} END {print (NR%2 ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2)}'; }
b=$(median "${base_times[@]}")
c=$(median "${cand_times[@]}")
printf 'median over %d repeats: baseline %.2f s, candidate %.2f s, ratio %.3f\n' "$repeats" "$b" "$c" \
  "$(echo "$c / $b" | bc -l)"
