experiment: mosaic_policies
tasks:
- env_id: prefenvs/SocialNavPaper-v0
  weights:
  - 0.4
  - 0.4
  - -0.1
  - 0.1
  env_kwargs: {}
  objectives: null
conditions:
- weighted_mosaic
- weighted_mosaic_no_inheritance
seeds:
- 1300
- 1301
- 1302
- 1303
- 1304
- 1305
- 1306
- 1307
- 1308
- 1309
- 1310
- 1311
- 1312
- 1313
- 1314
- 1315
- 1316
- 1317
- 1318
- 1319
- 1320
- 1321
- 1322
- 1323
- 1324
- 1325
- 1326
- 1327
- 1328
- 1329
- 1330
- 1331
- 1332
- 1333
- 1334
- 1335
- 1336
- 1337
- 1338
- 1339
total_timesteps: 5000
teacher:
  beta: null
  highlight_len: 10
  highlight_fraction: 0.25
  max_reasons: 2
  mention: reasons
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
- - weighted_mosaic_no_inheritance
  - weighted_mosaic
normalizer_margin: 0.1
replication: null
workers: 2
torch_threads: 1
checkpoint_rounds: 1
