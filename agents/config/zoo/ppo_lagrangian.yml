# PPO-Lagrangian hyperparameters in RL Baselines3 Zoo format (keyed by env id), for
# agents/training/lagrangian.py: the PPO keys are those of ppo.yml; the Lagrange multiplier's
# settings sit in the one extra key `lagrangian` (a dict(...) string, as the Zoo writes
# dict values), which agents.config.lagrangian_settings.split_lagrangian_hyperparams removes before the
# rest goes to PPO.
#
# PPO as ppo.yml. Tried once on a prototype of the task (docs/constrained.md, "Preview"):
# lambda settled at 0.085, zero cost on the evaluation, gain over the paper's rule 0.96.
# cost_limit is per episode of the env's registered length (200 steps, the env's own
# cost_limit); train.py scales it to the 20-step training episodes of agents/environments.py
# (x 20/200 = 0.2 per episode; agents.training.lagrangian.training_cost_limit, in config.yml).
# cost = 1 per step with W_f < (0.2 - 0.002) W (slope_env.model.constrained
# .front_load_cost); cost_limit = 2 violating steps per 200-step episode (1 %).
# Scale of λ: the reward is T_D / W per step (<= ~0.12), and crossing the constraint to
# the unconstrained corner gains <= ~0.05 per step, so any λ above ~0.05 makes a
# violation unprofitable; ki = 1e-3 moves λ by 0.1 for an excess of 100 violating steps
# per episode, per rollout; lambda_max = 1 (a violating step then costs ~10 steps of
# reward). kp = 0.01 adds the PID Lagrangian's proportional term (Stooke et al. 2020),
# which damps the oscillation of plain dual ascent.
SlopeTractionStable-v0: &stable_v0
  n_envs: 64
  n_timesteps: !!float 6e5
  policy: 'MlpPolicy'
  normalize: "dict(norm_obs=True, norm_reward=True)"
  n_steps: 64
  batch_size: 1024
  n_epochs: 10
  gamma: 0.2
  gae_lambda: 0.8
  learning_rate: lin_1e-3
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs: "dict(log_std_init=-0.5, net_arch=dict(pi=[64, 64], vf=[64, 64]))"
  lagrangian: "dict(cost_limit=2.0, ki=1e-3, kp=1e-2, kd=0.0, lambda_init=0.0, lambda_max=1.0, normalize_by_lambda=False)"

# v1 of the wide and the constrained task (their reward and cost rules changed;
# CHANGELOG): the v0 recipe, not tuned again
SlopeTractionStable-v1:
  <<: *stable_v0
