# The anticipation experiment's PPO recipe (agents/config/zoo/ppo.yml, the experiments'
# entry) with another discount: scripts/anticipation_ablation.sh writes one copy per variant,
# its `gamma:` line replaced and its key set to the variant's id (docs/experiments.md,
# "Learners on the experiments"). As it stands: gamma 0, the control of "the task is
# sequential".
SlopeTractionAnticipation-v0:
  n_envs: 16
  n_timesteps: !!float 5e5
  policy: 'MlpPolicy'
  normalize: "dict(norm_obs=True, norm_reward=True)"
  n_steps: 200
  batch_size: 800
  n_epochs: 10
  gamma: 0.0
  gae_lambda: 0.95
  learning_rate: !!float 3e-4
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs: "dict(log_std_init=-0.5, net_arch=dict(pi=[64, 64], vf=[64, 64]))"
