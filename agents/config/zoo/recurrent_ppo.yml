# RecurrentPPO (sb3-contrib: pip install -e ".[contrib]") in RL Baselines3 Zoo format.
# `python train.py --algo recurrent_ppo`. A PPO recipe (Tanh, gamma 0.2, 10 epochs; not
# ppo.yml's ReLU recipe) with an LSTM policy; the task is Markov in (slope reading, slip,
# e, H), so the LSTM is a test of the machinery (state and episode starts carried in evaluation) more
# than a gain. Measured on seed 0 (docs/agents.md, "Other algorithms"): normalised score
# 0.9907, gain over the paper's rule 0.820, in 82 s of CPU; not tuned further.
SlopeTraction-v0: &slope_traction
  n_envs: 64
  n_timesteps: !!float 3e5
  policy: 'MlpLstmPolicy'
  normalize: "dict(norm_obs=True, norm_reward=True)"
  n_steps: 64
  batch_size: 1024
  n_epochs: 10
  gamma: 0.2
  gae_lambda: 0.8
  learning_rate: lin_1e-3
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs: "dict(log_std_init=-0.5, net_arch=dict(pi=[64], vf=[64]), lstm_hidden_size=32)"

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
