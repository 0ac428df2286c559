algo: ppo
env_id: SlopeTraction-v0
seed: 0
n_envs: 64
n_timesteps: 600000
normalize: true
env_kwargs:
  initial_mechanism: random
  max_episode_steps: 20
  slip_mode: log_steps
  slip_range:
  - 0.035
  - 0.55
hyperparams_file: /work/main/agents/config/zoo/ppo.yml
hyperparams:
  SlopeTraction-v0:
    n_envs: 64
    n_timesteps: 600000.0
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
train_config:
  algo: ppo
  env_id: SlopeTraction-v0
  seed: 0
  total_timesteps: null
  n_envs: null
  output_dir: runs
  hyperparams_file: null
  env_kwargs:
    initial_mechanism: random
    max_episode_steps: 20
    slip_mode: log_steps
    slip_range:
    - 0.035
    - 0.55
  eval_freq: 20000
  n_eval_episodes: 16
  checkpoint_freq: 50000
  keep_checkpoints: 2
  torch_threads: 1
  progress_bar: false
  tensorboard: true
  resume: false
  overwrite: false
  device: cpu
versions:
  stable_baselines3: 2.9.2
  gymnasium: 1.4.0
  torch: 2.13.0+cpu
