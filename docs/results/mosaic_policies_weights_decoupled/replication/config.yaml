experiment: mosaic_policies
tasks:
- env_id: prefenvs/SocialNav-v0
  weights:
  - 0.2
  - 0.3
  - 0.3
  - -0.1
  - 0.1
  env_kwargs: {}
  objectives: null
conditions:
- preference
- mosaic_no_highlights
- mosaic_oracle_weights
seeds:
- 1100
- 1101
- 1102
- 1103
- 1104
- 1105
- 1106
- 1107
- 1108
- 1109
- 1110
- 1111
- 1112
- 1113
- 1114
- 1115
- 1116
- 1117
- 1118
- 1119
- 1120
- 1121
- 1122
- 1123
total_timesteps: 5000
teacher:
  beta: null
  highlight_len: 10
  highlight_fraction: 0.25
  max_reasons: 2
  mention: all
mosaic:
  highlight_lambda: 0.9
  highlight_weight: 1.0
  highlight_len: 10
  inherit_mu: true
  text_highlights: true
pebble:
  max_feedback: 60
  reward_batch: 15
  num_interact: 500
  segment_len: 25
  query_selection: disagreement
  large_batch: 5
  query_episodes: 100
  unsup_steps: 500
  knn_k: 5
  intrinsic_input: observation
  reward_inputs: observation_action
  reward_members: 3
  reward_hidden:
  - 64
  - 64
  reward_lr: 0.0003
  reward_batch_size: 128
  reward_max_epochs: 50
  reward_target_accuracy: 0.97
  reward_precision: auto
  reward_member_pass: sequential
  reward_update: full
  reward_minibatches: 100
  reset_critic: true
  reset_update: 100
sac:
  learning_rate: 0.001
  buffer_size: 100000
  learning_starts: 500
  batch_size: 128
  tau: 0.005
  gamma: 0.99
  train_freq: 1
  gradient_steps: 1
  net_arch:
  - 64
  - 64
  ent_coef: auto
  ent_coef_lr: null
  target_update_interval: 1
  log_std_bounds: null
  sac_core: fast
  sac_precision: float32
  device: auto
eval_freq: 1000
eval_episodes: 5
alpha: 0.05
effect_of_interest:
  normalized_return: 0.1
  weighted_total: 40.0
  total: 100.0
family:
- normalized_return
contrasts:
- - mosaic_oracle_weights
  - mosaic_no_highlights
- - mosaic_oracle_weights
  - preference
- - mosaic_no_highlights
  - preference
normalizer_margin: 0.1
replication: null
workers: 2
torch_threads: 1
checkpoint_rounds: 1
