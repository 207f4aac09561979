#!/usr/bin/env bash
# The pictures of docs/explain.md: trains PPO on CartPole-v1 and MiniGrid-DoorKey-5x5-v0 with the
# paper's settings (1M steps each, about 10 and 16 s on 2 cores), explains both with gbrl_explain,
# and renders the drawings with graphviz's dot (apt-get install graphviz) into docs/plots/explain/.
# Usage: bench/explain_pictures.sh [BUILD_DIR]   (default build/release; needs gbrl_train and gbrl_explain)
set -euo pipefail
build=${1:-build/release}
runs=${RUNS:-runs/explain}
out=docs/plots/explain
mkdir -p "$runs" "$out"
for env in CartPole-v1 MiniGrid-DoorKey-5x5-v0; do
  "$build/examples/gbrl_train" --env "$env" --algo ppo --quiet --out "$runs/$env"
  "$build/examples/gbrl_explain" "$runs/$env" --out "$runs/$env/explain" --episodes 40 --samples 1000 --trees 1 \
    | tee "$runs/$env/explain.txt"
  cp "$runs/$env/explain/shap_summary.svg" "$out/$env-shap-summary.svg"
  cp "$runs/$env/explain/importance.csv" "$out/$env-importance.csv"
  [[ -f "$runs/$env/explain/shap_view.svg" ]] && cp "$runs/$env/explain/shap_view.svg" "$out/$env-shap-view.svg"
  dot -Tsvg "$runs/$env/explain/trees.dot" -o "$out/$env-tree-0.svg"
  dot -Tsvg "$runs/$env/explain/summary.dot" -o "$out/$env-summary.svg"
done
