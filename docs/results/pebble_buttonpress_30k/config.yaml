experiment: pebble
learner: pebble
eval_env_id: null
ppo:
  n_envs: 1
  n_steps: 2048
  batch_size: 64
  n_epochs: 10
  learning_rate: 0.0003
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  use_sde: false
  linear_decay: false
  net_arch:
  - 64
  - 64
  unsup_n_epochs: 50
  segment_buffer_size: 100000
env_id: Meta-World/MT1
env_kwargs:
  env_name: button-press-v3
env_imports:
- metaworld
reward_weights: null
total_timesteps: 30000
seeds:
- 0
teacher:
  preset: oracle
  beta: null
  gamma: null
  eps_mistake: null
  eps_skip: null
  eps_equal: null
pebble:
  max_feedback: 1000
  reward_batch: 50
  num_interact: 5000
  segment_len: 50
  query_selection: disagreement
  large_batch: 10
  query_episodes: 100
  unsup_steps: 9000
  knn_k: 5
  intrinsic_input: observation
  reward_inputs: observation_action
  reward_members: 3
  reward_hidden:
  - 256
  - 256
  - 256
  reward_lr: 0.0003
  reward_batch_size: 128
  reward_max_epochs: 10
  reward_target_accuracy: 0.97
  reward_precision: auto
  reward_update: full
  reward_minibatches: 100
  reset_critic: true
  reset_update: 100
sac:
  learning_rate: 0.0003
  buffer_size: 100000
  learning_starts: 1000
  batch_size: 512
  tau: 0.005
  gamma: 0.99
  train_freq: 1
  gradient_steps: 1
  net_arch:
  - 256
  - 256
  - 256
  ent_coef: auto_0.1
  ent_coef_lr: 0.0001
  target_update_interval: 2
  log_std_bounds:
  - -5.0
  - 2.0
  sac_core: fast
  sac_precision: float32
  device: auto
eval_freq: 5000
eval_episodes: 10
workers: null
torch_threads: 1
checkpoint_rounds: 1
sac_baseline: true
