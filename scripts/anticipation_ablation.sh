#!/usr/bin/env bash
# The anticipation experiment's learner ablations (docs/experiments.md, "Learners on the
# experiments"): PPO with its recipe (agents/config/zoo/ppo.yml: gamma 0.99, the terrain
# map observed), the same recipe with the discounts of GAMMAS (docs/experiments/ppo_gamma.yml,
# its gamma replaced), and the recipe with the map masked (SlopeTractionAnticipationNoMap-v0:
# the same episodes and rewards, no preview); five seeds each at the recipe's budget, each
# scored on the 100-episode suite against the hindsight bound (evaluate.py's report.md).
# About 2 minutes of CPU per run.
#   bash scripts/anticipation_ablation.sh [output folder, default runs/anticipation_ablation]
set -euo pipefail
cd "$(dirname "$0")/.."
PY="${PYTHON:-.venv/bin/python}"
OUT="${1:-runs/anticipation_ablation}"
SEEDS=(0 1 2 3 4)
GAMMAS=(0 0.9 0.95)
MAP=SlopeTractionAnticipation-v0
NOMAP=SlopeTractionAnticipationNoMap-v0
mkdir -p "$OUT"
"$PY" train.py --env "$MAP" --seed "${SEEDS[@]}" --output "$OUT/gamma_0.99" --no-progress
for g in "${GAMMAS[@]}"; do
    sed "s/^  gamma: .*/  gamma: $g/" docs/experiments/ppo_gamma.yml > "$OUT/ppo_gamma_$g.yml"
    "$PY" train.py --env "$MAP" --seed "${SEEDS[@]}" --output "$OUT/gamma_$g" --no-progress \
        --hyperparams "$OUT/ppo_gamma_$g.yml"
done
"$PY" train.py --env "$NOMAP" --seed "${SEEDS[@]}" --output "$OUT/no_map" --no-progress
# the map masked under gamma 0 too (the recipe's entry for the no-map id, its gamma 0)
sed -e "s/^  gamma: .*/  gamma: 0/" -e "s/^SlopeTractionAnticipation-v0:/$NOMAP:/" \
    docs/experiments/ppo_gamma.yml > "$OUT/ppo_no_map_gamma_0.yml"
"$PY" train.py --env "$NOMAP" --seed "${SEEDS[@]}" --output "$OUT/no_map_gamma_0" --no-progress \
    --hyperparams "$OUT/ppo_no_map_gamma_0.yml"
for g in 0.99 "${GAMMAS[@]}"; do
    "$PY" evaluate.py --env "$MAP" --model "$OUT/gamma_$g/ppo/$MAP"/seed_* --output "$OUT/eval_gamma_$g"
done
for v in no_map no_map_gamma_0; do
    "$PY" evaluate.py --env "$NOMAP" --model "$OUT/$v/ppo/$NOMAP"/seed_* --output "$OUT/eval_$v"
done
"$PY" scripts/ablation_table.py "$OUT"
