# PPO hyperparameters in RL Baselines3 Zoo format (keyed by env id; drop-in for
# rl-baselines3-zoo/hyperparams/ppo.yml). Tuned so that `python train.py` finishes in
# about a minute of CPU on a 2-core machine; tuning notes in docs/agents.md ("The default
# recipe on ten seeds": this recipe passes the policy-map acceptance on 9 of 10 seeds).
#
# Why these values: the best (e, H) is reachable greedily (T_D is monotone in e and H
# along the way), so the immediate reward is the whole signal: gamma 0 (advantage =
# T_D/W - V(s); 0.2 before, whose next-state value only added the slip and slope
# innovations to the advantages). The cells the acceptance found hard sit next to the
# T_D = 0 line, where the sign of dT_D/dH -- so where H must go -- flips across a line in
# (slope, slip) and the whole H range moves T_D by only 9-23 N: ReLU units (Tanh before)
# draw that line sharply; 8192-sample rollouts (64 envs x 128 steps) in 2048-sample
# minibatches and 30 passes over each rollout (10, then 20 before) average the few-newton
# advantages there. 6e5 steps: the policy map's cells next to the T_D = 0 line need them.
# train.py runs the training copies with agents.environments.TRAINING_ENV_KWARGS (Zoo: pass them
# as --env-kwargs, see docs/agents.md).
SlopeTraction-v0: &slope_traction
  n_envs: 64
  n_timesteps: !!float 6e5
  policy: 'MlpPolicy'
  normalize: "dict(norm_obs=True, norm_reward=True)"
  n_steps: 128
  batch_size: 2048
  n_epochs: 30
  gamma: 0.0
  gae_lambda: 0.8
  learning_rate: lin_1e-3
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs: "dict(activation_fn=nn.ReLU, log_std_init=-0.5, net_arch=dict(pi=[64, 64], vf=[64, 64]))"

# The wide and the random-soil task: the recipe before (Tanh units, 64-step rollouts in
# 1024-sample minibatches, 20 epochs, gamma 0.2), which scores better on both (measured in
# docs/agents.md, "The default recipe on ten seeds"). Wide: its optimum sits on the safety
# box's edge (e = 1/6) and a step a hair outside costs 0.1 (588 N); the ReLU recipe above
# learns to hover on the edge and its deterministic policy drifts 1e-5 over it and stays
# there (seed 0: cost 190 per 200-step episode, normalised score -0.76, with gamma 0 or
# 0.2); this one keeps inside (seed 0: cost 0, 0.9612). Random soil: gain over the
# paper's rule 0.870 with this recipe (3 seeds), 0.78 with the one above (5 seeds).
SlopeTractionWide-v0: &tanh_recipe
  <<: *slope_traction
  n_steps: 64
  batch_size: 1024
  n_epochs: 20
  gamma: 0.2
  policy_kwargs: "dict(log_std_init=-0.5, net_arch=dict(pi=[64, 64], vf=[64, 64]))"

SlopeTractionRandomSoil-v0: &random_soil
  <<: *tanh_recipe

# the constrained task (W_f >= 0.2 W): the same recipe; its cost is reported, not in the
# reward (agents/config/zoo/ppo_lagrangian.yml prices it)
SlopeTractionStable-v0: &stable_v0
  <<: *slope_traction

# v1 of the wide and the constrained task (their reward and cost rules changed;
# CHANGELOG): the v0 recipe, not tuned again
SlopeTractionWide-v1:
  <<: *tanh_recipe
SlopeTractionStable-v1:
  <<: *stable_v0

# The experiments (docs/experiments.md): sequential tasks (what the mechanism does now
# pays later), trained on their own 200-step episodes: gamma 0.99 over whole-episode
# rollouts (200 steps per copy). A starting recipe, not tuned yet.
SlopeTractionAnticipation-v0: &experiment
  n_envs: 16
  n_timesteps: !!float 5e5
  policy: 'MlpPolicy'
  normalize: "dict(norm_obs=True, norm_reward=True)"
  n_steps: 200
  batch_size: 800
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: !!float 3e-4
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs: "dict(log_std_init=-0.5, net_arch=dict(pi=[64, 64], vf=[64, 64]))"
SlopeTractionEstimation-v0:
  <<: *experiment
SlopeTractionAnticipationNoMap-v0:
  <<: *experiment
SlopeTractionAnticipation-v1:
  <<: *experiment
SlopeTractionAnticipationNoMap-v1:
  <<: *experiment
# v2 (actions as position targets): docs/experiments/ppo_target.yml, the recipe of the
# anticipation ablation with targets (docs/experiments.md)
SlopeTractionAnticipation-v2: &target
  <<: *experiment
  gamma: 0.9
  gae_lambda: 0.9
  learning_rate: lin_1e-3
SlopeTractionAnticipationNoMap-v2:
  <<: *target
# v3 (docs/experiments.md, "What the map carries, and anticipation v3"): v2's recipe,
# the ablation's gamma 0.9 row
SlopeTractionAnticipation-v3:
  <<: *target
SlopeTractionAnticipationNoMap-v3:
  <<: *target
SlopeTractionEnergy-v0:
  <<: *experiment
SlopeTractionEnergy-v1:
  <<: *experiment
# generalisation: the random-soil recipe, trained on the training soils (pool seed 0)
SlopeTractionHeldOutSoil-v0:
  <<: *random_soil
