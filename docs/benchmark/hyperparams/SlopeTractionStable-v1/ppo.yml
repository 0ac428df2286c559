SlopeTractionStable-v1:
  n_envs: 64
  n_timesteps: 600000
  policy: MlpPolicy
  normalize: dict(norm_obs=True, norm_reward=True)
  n_steps: 128
  batch_size: 2048
  n_epochs: 30
  gamma: 0.0
  gae_lambda: 0.8
  learning_rate: lin_1e-3
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs: dict(activation_fn=nn.ReLU, log_std_init=-0.5, net_arch=dict(pi=[64,
    64], vf=[64, 64]))
