# A lead of configs/mosaic_rewards_teachers.yaml tested on new seeds and pools (issue 37):
# under B-Pref's mistake teacher on MO-ButtonPress, MOSAIC's means were ahead of Preference's
# at 100 answers (+0.07 without highlights, +0.08 with them; n = 12, `undecided` after Holm).
# The lead was picked from that run's results, so it is tested here on seeds and pools no
# tier-1 run used, with the same task, teacher, pool recipe and converged fits.
# Declared before the run (2026-12-24 04:48 UTC): the bound 0.05 held-out Spearman; one Holm
# family over the run's Spearman contrasts (each of mosaic_no_highlights, mosaic and
# oracle_weights against Preference, the highlight term, oracle against text weights); 100
# answers only; n = 30 (seeds 1400-1429 on pools 30-31), from the lead run's spread (paired
# SD about 0.09: n = 30 gives a CI half-width about 0.03, so a true +0.07 would read
# `better`); held-out replication 15 seeds (1430-1444) on pools 32-33.
# Cost: about 15 CPU-s a cell, 45 cells: under 10 min on 2 workers.
#   prefenvs run configs/mosaic_rewards_mistake_buttonpress.yaml --out runs/mosaic_rewards_mistake_buttonpress
experiment: mosaic_rewards
tasks:
  - env_id: prefenvs/MO-ButtonPress-v0     # task, closeness, avoid_left
    weights: [0.6, 0.3, 0.1]               # the reward-learning ladder's
    env_kwargs: {max_episode_steps: 150}
    seconds_per_step: 0.04                 # played at 25 steps/s for a person, as the ladder
    behaviours:                            # the ladder's MO-ButtonPress pool
      - {kind: random}
      - {kind: expert, noise: 1.0}
      - {kind: expert, noise: 0.3}
      - {kind: expert, noise: 0.1}
teachers: [mistake]
conditions: [preference, mosaic_no_highlights, mosaic, oracle_weights]
budgets: [100]
person_minutes: []
seeds: [1400, 1401, 1402, 1403, 1404, 1405, 1406, 1407, 1408, 1409, 1410, 1411, 1412, 1413, 1414, 1415, 1416, 1417, 1418, 1419, 1420, 1421, 1422, 1423, 1424, 1425, 1426, 1427, 1428, 1429]
pool_seeds: [30, 31]
pool:
  segments_per_behaviour: 100
  heldout_per_behaviour: 50
  segment_len: 25
fit:                                       # to convergence: target accuracy or a high cap
  n_members: 3
  hidden: [32, 32]
  batch_size: 64
  max_epochs: 2000
  max_minibatches: 2000
  target_accuracy: 0.97
  validation_fraction: 0.0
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
replication:                               # held-out seeds and pools, declared before the run
  seeds: [1430, 1431, 1432, 1433, 1434, 1435, 1436, 1437, 1438, 1439, 1440, 1441, 1442, 1443, 1444]
  pool_seeds: [32, 33]
cache_dir: runs/mosaic_pools
workers: 2
