SlopeTractionEstimation-v0:
  n_envs: 16
  n_timesteps: 100000
  policy: MlpPolicy
  normalize: dict(norm_obs=True, norm_reward=False)
  learning_rate: 0.001
  buffer_size: 100000
  learning_starts: 2000
  batch_size: 256
  train_freq: 1
  gradient_steps: 1
  gamma: 0.99
  tau: 0.02
  noise_type: normal
  noise_std: 0.2
  policy_kwargs: dict(net_arch=[64, 64])
