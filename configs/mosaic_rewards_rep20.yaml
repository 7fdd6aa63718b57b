# A second, larger replication of configs/mosaic_rewards.yaml: the same primary (seeds 0-5 on
# pools 0-1, its cells copied from that run, so its verdicts are the committed ones) and 20 new
# held-out seeds (200-219) on the held-out pools 2-3. Declared at 21:01 UTC, after the primary's
# verdicts and its 3-seed replication were seen, when the machine's load fell and a cell took
# about 25 s: the seeds are new and no claim is made on them; this checks every primary claim
# with 20 seeds instead of 3. Nothing else differs.
#   cp -r runs/mosaic_rewards/cells runs/mosaic_rewards_rep20/   (the primary's cells)
#   prefenvs run configs/mosaic_rewards_rep20.yaml --out runs/mosaic_rewards_rep20
experiment: mosaic_rewards
tasks:
  - env_id: prefenvs/SocialNav-v0          # task, goal, humans, speed, walls
    weights: [0.2, 0.3, 0.3, -0.1, 0.1]    # configs/mosaic_ablation.yaml's cautious person
    behaviours:                            # the reward-learning ladder's corridor pool
      - {kind: random}
      - {kind: sac, steps: 1000}
      - {kind: sac, steps: 3000}
teachers: [oracle]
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
replication:                               # 20 new seeds on the held-out pools
  seeds: [200, 201, 202, 203, 204, 205, 206, 207, 208, 209, 210, 211, 212, 213, 214, 215, 216,
          217, 218, 219]
  pool_seeds: [2, 3]
cache_dir: runs/mosaic_pools
workers: 1
