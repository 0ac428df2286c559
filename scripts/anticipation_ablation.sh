#!/usr/bin/env bash
# The anticipation experiment's learner ablations (docs/experiments.md, "Learners on the
# experiments"): PPO with the experiments' recipe (agents/config/zoo/ppo.yml) and each
# discount of GAMMAS (docs/experiments/ppo_gamma.yml, its gamma replaced) on the experiment
# id MAP, and with each discount of NOMAP_GAMMAS on its control NOMAP (the same episodes
# and rewards, the terrain map masked); five seeds each at the recipe's budget, each scored
# on the 100-episode suite against the hindsight bound (evaluate.py's report.md).
# About 2 minutes of CPU per run.
#   bash scripts/anticipation_ablation.sh [output folder, default runs/anticipation_ablation]
# The ids and discounts are environment variables, e.g. for the v0 ablation:
#   MAP=SlopeTractionAnticipation-v0 NOMAP=SlopeTractionAnticipationNoMap-v0 \
#   GAMMAS="0 0.9 0.95 0.99" NOMAP_GAMMAS="0 0.99" bash scripts/anticipation_ablation.sh
# RECIPE names another hyperparameter file of the same form (its gamma line and its key
# replaced), ENV_KWARGS the env keywords of training and suite, e.g. actions as position
# targets (docs/experiments.md, "Actions as position targets"):
#   RECIPE=docs/experiments/ppo_target.yml ENV_KWARGS="action_mode=target" \
#   SEEDS="0 1 2" NOMAP_GAMMAS="" bash scripts/anticipation_ablation.sh runs/target
# TIMESTEPS replaces the recipe's budget (train.py --timesteps), e.g. TIMESTEPS=2000000.
set -euo pipefail
cd "$(dirname "$0")/.."
PY="${PYTHON:-.venv/bin/python}"
OUT="${1:-runs/anticipation_ablation}"
read -r -a SEEDS <<< "${SEEDS:-0 1 2 3 4}"
read -r -a GAMMAS <<< "${GAMMAS-0 0.9}"  # GAMMAS="": none
read -r -a NOMAP_GAMMAS <<< "${NOMAP_GAMMAS-0.9}"  # NOMAP_GAMMAS="": none
read -r -a ENV_KWARGS <<< "${ENV_KWARGS:-}"
MAP="${MAP:-SlopeTractionAnticipation-v1}"
NOMAP="${NOMAP:-SlopeTractionAnticipationNoMap-v1}"
RECIPE="${RECIPE:-docs/experiments/ppo_gamma.yml}"
KWARGS=()
if [ "${#ENV_KWARGS[@]}" -gt 0 ]; then KWARGS=(--env-kwargs "${ENV_KWARGS[@]}"); fi
BUDGET=()
if [ -n "${TIMESTEPS:-}" ]; then BUDGET=(--timesteps "$TIMESTEPS"); fi
mkdir -p "$OUT"
run() {  # run <variant> <id> <gamma>: train the seeds, then score them on the suite
    sed -e "s/^  gamma: .*/  gamma: $3/" -e "s/^SlopeTractionAnticipation-v0:/$2:/" \
        "$RECIPE" > "$OUT/ppo_$1.yml"
    "$PY" train.py --env "$2" --seed "${SEEDS[@]}" --output "$OUT/$1" --no-progress \
        --hyperparams "$OUT/ppo_$1.yml" "${BUDGET[@]}" "${KWARGS[@]}"
    "$PY" evaluate.py --env "$2" --model "$OUT/$1/ppo/$2"/seed_* --output "$OUT/eval_$1" \
        "${KWARGS[@]}"
}
for g in "${GAMMAS[@]}"; do run "gamma_$g" "$MAP" "$g"; done
for g in "${NOMAP_GAMMAS[@]}"; do run "no_map_gamma_$g" "$NOMAP" "$g"; done
"$PY" scripts/ablation_table.py "$OUT"
