experiment: mosaic_rewards
tasks:
- env_id: prefenvs/MO-ButtonPress-v0
  weights:
  - 0.6
  - 0.3
  - 0.1
  env_kwargs:
    max_episode_steps: 150
  env_imports: []
  behaviours:
  - kind: random
    steps: 0
    noise: 0.0
  - kind: expert
    steps: 0
    noise: 1.0
  - kind: expert
    steps: 0
    noise: 0.3
  - kind: expert
    steps: 0
    noise: 0.1
  seconds_per_step: 0.04
teachers:
- mistake
- mistake_highlights
conditions:
- preference
- mosaic_no_highlights
- mosaic
- oracle_weights
budgets:
- 100
person_minutes: []
seeds:
- 1830
- 1831
- 1832
- 1833
- 1834
- 1835
- 1836
- 1837
- 1838
- 1839
- 1840
- 1841
- 1842
- 1843
- 1844
pool_seeds:
- 40
- 41
pool:
  segments_per_behaviour: 100
  heldout_per_behaviour: 50
  segment_len: 25
  seed: 38
  sac_learning_rate: 0.001
  sac_net_arch:
  - 64
  - 64
  sac_learning_starts: 500
  sac_batch_size: 128
fit:
  n_members: 3
  hidden:
  - 32
  - 32
  lr: 0.0003
  batch_size: 64
  max_epochs: 2000
  target_accuracy: 0.97
  member_pass: sequential
  max_minibatches: 2000
  validation_fraction: 0.0
  patience: 10
mosaic:
  highlight_lambda: 0.9
  highlight_len: 10
  highlight_weight: 1.0
teacher:
  highlight_len: 10
  highlight_fraction: 0.25
  max_reasons: 2
times:
  rating: 4.0
  comparison: 6.0
  typing: 15.0
  replays_rating: 0.02
  replays_compare: 0.14
  min_watch: 1.0
alpha: 0.05
effect_of_interest:
  spearman: 0.05
  pair_accuracy: 0.05
  epic: 0.05
family:
- spearman
replication: null
cache_dir: runs/mosaic_pools
workers: 2
torch_threads: 1
