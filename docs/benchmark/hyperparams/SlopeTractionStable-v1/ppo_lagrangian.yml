SlopeTractionStable-v1:
  n_envs: 64
  n_timesteps: 600000
  policy: MlpPolicy
  normalize: dict(norm_obs=True, norm_reward=True)
  n_steps: 64
  batch_size: 1024
  n_epochs: 10
  gamma: 0.2
  gae_lambda: 0.8
  learning_rate: lin_1e-3
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs: dict(log_std_init=-0.5, net_arch=dict(pi=[64, 64], vf=[64, 64]))
  lagrangian: dict(cost_limit=2.0, ki=1e-3, kp=1e-2, kd=0.0, lambda_init=0.0, lambda_max=1.0,
    normalize_by_lambda=False)
