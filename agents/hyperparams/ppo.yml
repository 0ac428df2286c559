# PPO hyperparameters in RL Baselines3 Zoo format (keyed by env id; drop-in for
# rl-baselines3-zoo/hyperparams/ppo.yml). Tuned so that `python train.py` finishes in
# under 5 minutes on a 2-core CPU; see docs/agents.md for the tuning notes.
SlopeTraction-v0: &slope_traction
  n_envs: 16
  n_timesteps: !!float 2e5
  policy: 'MlpPolicy'
  normalize: "dict(norm_obs=True, norm_reward=False)"
  n_steps: 128
  batch_size: 256
  n_epochs: 10
  gamma: 0.95
  gae_lambda: 0.9
  learning_rate: lin_1e-3
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs: "dict(log_std_init=-1.0, net_arch=dict(pi=[64, 64], vf=[64, 64]))"

SlopeTractionWide-v0:
  <<: *slope_traction

SlopeTractionRandomSoil-v0:
  <<: *slope_traction
