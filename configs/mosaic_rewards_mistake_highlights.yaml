# Does the mistake teacher's one MOSAIC lead survive highlights that err? (issue 37)
# configs/mosaic_rewards_mistake_buttonpress.yaml found MOSAIC with highlights `better` than
# Preference on MO-ButtonPress under B-Pref's mistake teacher (+0.12, held on its held-out
# seeds), but that teacher flips labels while its highlights come from the true returns, so
# the highlight channel is free of mistakes. Here the same task, pool recipe, fits and
# conditions under two teachers on the same seeds and pools: `mistake` (as before: a re-test
# on new seeds) and `mistake_highlights` (the same flips, and each objective's highlights
# follow its label as given: a flipped objective's highlights point the wrong way).
# Declared before the run (2026-12-24 07:22 UTC): the bound 0.05 held-out Spearman; one Holm
# family over the run's Spearman contrasts, both teachers; 100 answers only; n = 30 (seeds
# 1800-1829 on pools 38-39), as the earlier lead test; held-out replication 15 seeds
# (1830-1844) on pools 40-41. The question is read from the `mistake_highlights` rows
# (MOSAIC minus Preference, and the highlight term minus none) beside the `mistake` rows.
# Cost: about 15 CPU-s a cell, 90 cells: about 15 min on 2 workers.
#   prefenvs run configs/mosaic_rewards_mistake_highlights.yaml --out runs/mosaic_rewards_mistake_highlights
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
teachers: [mistake, mistake_highlights]
conditions: [preference, mosaic_no_highlights, mosaic, oracle_weights]
budgets: [100]
person_minutes: []
seeds: [1800, 1801, 1802, 1803, 1804, 1805, 1806, 1807, 1808, 1809, 1810, 1811, 1812, 1813, 1814, 1815, 1816, 1817, 1818, 1819, 1820, 1821, 1822, 1823, 1824, 1825, 1826, 1827, 1828, 1829]
pool_seeds: [38, 39]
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
  seeds: [1830, 1831, 1832, 1833, 1834, 1835, 1836, 1837, 1838, 1839, 1840, 1841, 1842, 1843, 1844]
  pool_seeds: [40, 41]
cache_dir: runs/mosaic_pools
workers: 2
