# A2C in RL Baselines3 Zoo format (keyed by env id; drop-in for rl-baselines3-zoo/hyperparams).
# `python train.py --algo a2c`. The PPO recipe's env side (64 native envs, normalised
# observations and rewards) with A2C's short rollouts, gamma 0 (the optimum is reachable
# greedily). Over the benchmark matrix's five seeds (docs/agents.md, "Other algorithms"):
# gamma 0 scored 0.9670 / 0.9800 / 0.8702 on the default / random-soil / wide task,
# gamma 0.2 0.9632 / 0.9591 / 0.8676; A2C varies across seeds more than either (a seed
# that settles at H = 35 cm everywhere scores 0.8988). ReLU units, which help PPO, settle
# there on seed 0 already.
SlopeTraction-v0: &slope_traction
  n_envs: 64
  n_timesteps: !!float 6e5
  policy: 'MlpPolicy'
  normalize: "dict(norm_obs=True, norm_reward=True)"
  n_steps: 8
  gamma: 0.0
  gae_lambda: 0.8
  learning_rate: lin_1e-3
  ent_coef: 0.0
  policy_kwargs: "dict(log_std_init=-0.5, net_arch=dict(pi=[64, 64], vf=[64, 64]))"

SlopeTractionWide-v0: &wide_v0
  <<: *slope_traction

SlopeTractionRandomSoil-v0: &random_soil
  <<: *slope_traction

# the constrained task (W_f >= 0.2 W): the same recipe; its cost is reported, not in the
# reward (agents/config/zoo/ppo_lagrangian.yml prices it)
SlopeTractionStable-v0: &stable_v0
  <<: *slope_traction

# v1 of the wide and the constrained task (their reward and cost rules changed;
# CHANGELOG): the v0 recipe, not tuned again
SlopeTractionWide-v1:
  <<: *wide_v0
SlopeTractionStable-v1:
  <<: *stable_v0

# The experiments (docs/experiments.md): sequential tasks on their own 200-step episodes;
# the Stable-v1 recipe with gamma 0.99 (not tuned yet).
SlopeTractionAnticipation-v0: &experiment
  <<: *stable_v0
  gamma: 0.99
SlopeTractionEstimation-v0:
  <<: *experiment
SlopeTractionAnticipationNoMap-v0:
  <<: *experiment
SlopeTractionAnticipation-v1:
  <<: *experiment
SlopeTractionAnticipationNoMap-v1:
  <<: *experiment
SlopeTractionAnticipation-v2:
  <<: *experiment
SlopeTractionAnticipationNoMap-v2:
  <<: *experiment
SlopeTractionAnticipation-v3:
  <<: *experiment
SlopeTractionAnticipationNoMap-v3:
  <<: *experiment
SlopeTractionEnergy-v0:
  <<: *experiment
SlopeTractionEnergy-v1:
  <<: *experiment
# generalisation: the random-soil recipe, trained on the training soils (pool seed 0)
SlopeTractionHeldOutSoil-v0:
  <<: *random_soil
