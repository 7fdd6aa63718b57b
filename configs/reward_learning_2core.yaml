# The reward_learning experiment (configs/reward_learning.yaml) at the size that ran on 2
# shared CPU cores within an hour (at nice 19 beside 8 other agents, about a tenth of a core):
# Pendulum-v1 and MO-ButtonPress, the oracle teacher, three label budgets and
# one person-minute budget, seeds 0-19 (the run here finished seeds 0-9 by its deadline, see
# docs/reward_learning.md), smaller pools, a smaller ensemble and a bounded fit.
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
kinds: [comparison, rating, choice, ranking]
teachers: [oracle]
budgets: [10, 100, 1000]
person_minutes: [20]
seeds: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19]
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
workers: 2
