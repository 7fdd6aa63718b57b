# The replication check of configs/reward_learning_medium.yaml: its oracle rows on seeds the
# medium run never used (20-39), on its three tasks, everything else the same (the same
# cached pools). The ordering of the kinds
# per task and question is compared with seeds 0-19 by
# prefenvs.experiments.reward_learning_replication (docs/reward_learning.md).
experiment: reward_learning
tasks:
  - env_id: Pendulum-v1
    rating_range: [-16.2736044, 0.0]
    behaviours:
      - {kind: random}
      - {kind: sac, steps: 1000}
      - {kind: sac, steps: 2500}
  - env_id: prefenvs/MO-ButtonPress-v0
    weights: [0.6, 0.3, 0.1]
    env_kwargs: {max_episode_steps: 150}
    seconds_per_step: 0.04
    behaviours:
      - {kind: random}
      - {kind: expert, noise: 1.0}
      - {kind: expert, noise: 0.3}
      - {kind: expert, noise: 0.1}
  - env_id: Reacher-v5
    behaviours:
      - {kind: random}
      - {kind: sac, steps: 1000}
      - {kind: sac, steps: 3000}
kinds: [comparison, rating, choice, ranking]
teachers: [oracle]
budgets: [10, 100, 1000]
person_minutes: [10]
seeds: [20, 21, 22, 23, 24, 25, 26, 27, 28, 29, 30, 31, 32, 33, 34, 35, 36, 37, 38, 39]
feedback_k: 4
rating_classes: 5
pool:
  segments_per_behaviour: 100
  heldout_per_behaviour: 50
  segment_len: 25
  seed: 0
reward:
  n_members: 3
  hidden: [32, 32]
  batch_size: 64
  max_epochs: 50
  max_minibatches: 60
epic:
  gamma: 0.99
  transitions: 300
  mean_samples: 32
cache_dir: runs/rl_pools
workers: 1
