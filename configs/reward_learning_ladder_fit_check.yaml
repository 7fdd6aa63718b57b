# The reward-learning ladder's conclusions checked at a second, larger fit budget on every task
# and teacher (issue 35: "every conclusion is checked at a second, larger fit budget; one that
# changes with the budget is reported as depending on it"). configs/reward_learning_converged.yaml
# made that check for Pendulum-v1 and the oracle only (Reacher-v5 and MO-ButtonPress cells took
# 60-200 CPU-s each at convergence, out of reach on 2 cores); this config is the ladder
# (configs/reward_learning_ladder.yaml, its tasks, teachers, kinds, budgets, seeds and pool,
# unchanged) plus a fit_check block: every cell is fitted again at B-Pref-like convergence
# (2,000 minibatches, 1,000 epochs) into fit_check/, and fit_check_claims.csv says per claim
# whether it holds at that budget.
# Declared 2026-12-24, not run: the ladder's own cells regenerate as committed (same seeds and
# pool), and no claim is made on the fit check before it runs. Cost: the ladder's capped cells
# (76 minutes on 2 cores) plus the second fits, which on Reacher-v5 and MO-ButtonPress took
# 60-200 CPU-s a cell: for the ladder's cells on those tasks some 20-70 CPU-hours, about 1-2
# hours with workers: 32.
#   prefenvs run configs/reward_learning_ladder_fit_check.yaml --out runs/reward_learning_ladder_fit_check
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
workers: 32
fit_check:
  max_minibatches: 2000
  max_epochs: 1000
