# MOSAIC's own question, tier 1 (issue 37): on fixed segment pools, is MOSAIC's reward (one
# ensemble per objective from per-objective labels, combined with Omega_w from the text) closer
# to w.r than PEBBLE's single ensemble from the same answers? And is a gap in the weight
# estimate (oracle_weights), in the per-objective rewards' scales (fitted_weights) or in the
# per-objective rewards themselves?
#
# What was cut, and why (decided on cost, before any score of this config was seen; the only
# scores seen before were a 3-seed smoke run on a random-only pool, which set nothing here):
# a cell (task, teacher, seed; every condition at the four rungs) costs about 90 CPU-s; on the
# share this run gets of the shared 2-core machine (5 objective ensembles x 2 MOSAIC fits
# + 1 preference fit per rung, each 60 bounded Adam steps of 3 members, plus the parser) few
# cells fit before the 21:20 UTC deadline. Hence:
# - one task, the corridor, with the weights of configs/mosaic_ablation.yaml (the run whose
#   seeds 7-9 showed MOSAIC w/o highlights behind Preference, the gap to diagnose), not the
#   ladder's [0.3, 0.3, 0.2, 0.1, 0.1]; MO-ButtonPress and mo-hopper-v5 are not run;
# - one teacher, the oracle (noisy and "reasons", the one where mu inheritance acts, not run;
#   under the oracle every objective has a label, so no_inheritance is not fitted);
# - 6 seeds (0-5) over 2 pools, not 20+; the replication 3 held-out seeds (100-102) on 2
#   held-out pools (2, 3), run beside the primary in a second process. The first cells ran at
#   about 0.15 core each (the machine's load was 8-11), so 12 + 4 seeds, the size first
#   chosen, would have ended after the deadline; the cut was made then, before any cell had
#   finished. n = 6 (3 per pool) detects only large differences: read the verdicts with it.
# Budgets are the issue's cut-down ladder [10, 30, 100] answers and one equal-time rung of
# 10 person-minutes. EPIC needs the true reward as a function of transitions, which no
# multi-objective task has: it is not computed (the column stays empty).
#   prefenvs run configs/mosaic_rewards.yaml --out runs/mosaic_rewards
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
replication:
  seeds: [100, 101, 102]
  pool_seeds: [2, 3]
cache_dir: runs/mosaic_pools
workers: 1
