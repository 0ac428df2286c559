# The anticipation recipe for actions as position targets (docs/experiments.md, "Actions as
# position targets"): docs/experiments/ppo_gamma.yml with the longer pilots' learning rate
# (linear from 1e-3) and gae_lambda 0.9; scripts/anticipation_ablation.sh (RECIPE=this
# file) writes one copy per variant, its `gamma:` line replaced and its key set to the id.
SlopeTractionAnticipation-v0:
  n_envs: 16
  n_timesteps: !!float 5e5
  policy: 'MlpPolicy'
  normalize: "dict(norm_obs=True, norm_reward=True)"
  n_steps: 200
  batch_size: 800
  n_epochs: 10
  gamma: 0.0
  gae_lambda: 0.9
  learning_rate: lin_1e-3
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs: "dict(log_std_init=-0.5, net_arch=dict(pi=[64, 64], vf=[64, 64]))"
