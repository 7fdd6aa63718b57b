# Secondary to configs/mosaic_rewards.yaml: the same corridor, pools, fit and conditions under
# B-Pref's stochastic teacher (MultiObjectiveTeacher beta = 1 on w.R; per-objective labels and
# text as the oracle's, mention="all", so no_inheritance is not fitted). Declared before it ran,
# on cost: started at 20:58 UTC after the other two runs, seeds 0-5 in order, keeping the seeds
# finished by 21:15 UTC (at least 3); no replication (no held-out seeds fit in the time), so its
# verdicts are not replicated and claim only what its n says.
#   prefenvs run configs/mosaic_rewards_noisy.yaml --out runs/mosaic_rewards_noisy
experiment: mosaic_rewards
tasks:
  - env_id: prefenvs/SocialNav-v0          # task, goal, humans, speed, walls
    weights: [0.2, 0.3, 0.3, -0.1, 0.1]    # configs/mosaic_ablation.yaml's cautious person
    behaviours:                            # the reward-learning ladder's corridor pool
      - {kind: random}
      - {kind: sac, steps: 1000}
      - {kind: sac, steps: 3000}
teachers: [noisy]
conditions: [preference, mosaic_no_highlights, mosaic, oracle_weights, uniform_weights,
             no_inheritance, fitted_weights, mu_weights]
budgets: [10, 30, 100]
person_minutes: [10]
seeds: [0, 1, 2, 3, 4, 5]
pool_seeds: [0, 1]
pool:
  segments_per_behaviour: 100
  heldout_per_behaviour: 50
  segment_len: 25
fit:                                       # the ladder's bounded fit
  n_members: 3
  hidden: [32, 32]
  batch_size: 64
  max_epochs: 50
  max_minibatches: 60
mosaic:
  highlight_lambda: 0.9
  highlight_len: 10
  highlight_weight: 1.0
teacher:                                   # configs/mosaic_ablation.yaml's teacher
  highlight_len: 10
  highlight_fraction: 0.25
  max_reasons: 2
alpha: 0.05
effect_of_interest: {spearman: 0.05, pair_accuracy: 0.05, epic: 0.05}
family: [spearman]                         # one Holm family: every Spearman contrast
cache_dir: runs/mosaic_pools
workers: 1
