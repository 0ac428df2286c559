# SAC in RL Baselines3 Zoo format. `python train.py --algo sac`. SAC at its defaults does
# ~83 env steps/s here (one gradient step per env step); 16 native envs with 2 gradient
# steps per 16 transitions trade sample efficiency for wall time. gamma 0.2.
# Measured on seed 0 (docs/agents.md, "Other algorithms"): 1.5e5 steps score 0.9956 in
# 122 s of CPU; the benchmark matrix runs 1e5 (0.9917, 71 s) to fit its hour; one gradient
# step instead of 2 at 1.5e5: 0.9899 in 60 s.
SlopeTraction-v0: &slope_traction
  n_envs: 16
  n_timesteps: !!float 1.5e5
  policy: 'MlpPolicy'
  normalize: "dict(norm_obs=True, norm_reward=False)"
  learning_rate: !!float 1e-3
  buffer_size: 100000
  learning_starts: 2000
  batch_size: 256
  train_freq: 1
  gradient_steps: 2
  gamma: 0.2
  tau: 0.02
  policy_kwargs: "dict(net_arch=[64, 64])"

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
