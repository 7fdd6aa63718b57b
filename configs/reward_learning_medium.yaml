# The reward_learning experiment (configs/reward_learning.yaml) at a medium size for 2 shared
# CPU cores: Pendulum-v1 and MO-ButtonPress with all six B-Pref teachers, Reacher-v5 (SAC at
# 1,000 and 3,000 steps) with the oracle and noisy teachers; budgets of 10, 100 and 1,000
# answers and 10 person-minutes; seeds 0-19 (1,120 cells of 4 fits; about 3.6 s a cell at a
# load of 4 on 2 cores, 63 minutes of wall time here); the pools, ensemble and bounded fit of
# configs/reward_learning_2core.yaml. Cut from configs/reward_learning.yaml to finish here in
# the time we had (8 budgets took ~7 s a cell): text (a text cell takes minutes in the offline
# parser), the corridor, the mistake, skip, myopic and equal teachers on Reacher, the budgets
# 30 and 300 answers and 2, 30 and 100 person-minutes.
# docs/reward_learning.md says what ran.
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
  - env_id: Reacher-v5                # MuJoCo, closed-form reward for EPIC
    teachers: [oracle, noisy]
    behaviours:
      - {kind: random}
      - {kind: sac, steps: 1000}
      - {kind: sac, steps: 3000}       # configs/reward_learning.yaml: 2,000, 5,000, 15,000
kinds: [comparison, rating, choice, ranking]
teachers: [oracle, noisy, mistake, skip, myopic, equal]
budgets: [10, 100, 1000]
person_minutes: [10]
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
workers: 1
