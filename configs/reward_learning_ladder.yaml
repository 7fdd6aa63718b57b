# Tier 1 of "results that conclude" at the issue's size on 2 CPU cores: the whole budget ladder
# (10, 30, 100, 300 and 1,000 answers; 2, 10, 30 and 100 person-minutes), every B-Pref teacher
# on Pendulum-v1, Reacher-v5 and MO-ButtonPress, 20 seeds, and text on both multi-objective
# tasks (MultiObjectiveTeacher writes text as the oracle and noisy teachers only): on
# MO-ButtonPress beside every kind, on the corridor (SocialNav) against comparisons.
# Pools, ensemble and bounded fit as configs/reward_learning_medium.yaml (the fit settings that
# run here; configs/reward_learning.yaml keeps the larger pools and networks). Its wall time is
# in docs/reward_learning.md.
experiment: reward_learning
tasks:
  - env_id: Pendulum-v1
    rating_range: [-16.2736044, 0.0]
    behaviours:
      - {kind: random}
      - {kind: sac, steps: 1000}
      - {kind: sac, steps: 2500}
  - env_id: Reacher-v5                # MuJoCo, closed-form reward for EPIC
    behaviours:
      - {kind: random}
      - {kind: sac, steps: 1000}
      - {kind: sac, steps: 3000}
  - env_id: prefenvs/MO-ButtonPress-v0
    weights: [0.6, 0.3, 0.1]
    env_kwargs: {max_episode_steps: 150}
    seconds_per_step: 0.04
    behaviours:
      - {kind: random}
      - {kind: expert, noise: 1.0}
      - {kind: expert, noise: 0.3}
      - {kind: expert, noise: 0.1}
  - env_id: prefenvs/SocialNav-v0       # the corridor: [task, goal, humans, speed, walls]
    weights: [0.3, 0.3, 0.2, 0.1, 0.1]
    kinds: [comparison, text]          # here for text, against its baseline
    teachers: [oracle, noisy]          # the teachers that write text
    behaviours:
      - {kind: random}
      - {kind: sac, steps: 1000}
      - {kind: sac, steps: 3000}
kinds: [comparison, rating, choice, ranking, text]
teachers: [oracle, noisy, mistake, skip, myopic, equal]
budgets: [10, 30, 100, 300, 1000]
person_minutes: [2, 10, 30, 100]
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
