SlopeTractionAnticipation-v3:
  n_envs: 16
  n_timesteps: 600000
  policy: MlpPolicy
  normalize: dict(norm_obs=True, norm_reward=True)
  n_steps: 200
  batch_size: 800
  n_epochs: 10
  gamma: 0.9
  gae_lambda: 0.9
  learning_rate: lin_1e-3
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs: dict(log_std_init=-0.5, net_arch=dict(pi=[64, 64], vf=[64, 64]))
