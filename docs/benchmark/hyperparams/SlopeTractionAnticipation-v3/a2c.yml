SlopeTractionAnticipation-v3:
  n_envs: 64
  n_timesteps: 600000
  policy: MlpPolicy
  normalize: dict(norm_obs=True, norm_reward=True)
  n_steps: 8
  gamma: 0.99
  gae_lambda: 0.8
  learning_rate: lin_1e-3
  ent_coef: 0.0
  policy_kwargs: dict(log_std_init=-0.5, net_arch=dict(pi=[64, 64], vf=[64, 64]))
