# MOSAIC tier 1 under B-Pref's imperfect teachers at the size issue 37 asks (20+ seeds):
# configs/mosaic_rewards_teachers.yaml (noisy teacher beta = 1, mistake teacher eps = 0.1; the
# corridor, MO-ButtonPress and mo-hopper-v5 with their pools' behaviours and weights; converged
# fits; budgets 30 and 100 answers) unchanged but for its seeds and pools. That run had n = 12,
# fewer than the issue's 20, declared on cost; this one has the issue's size on seeds and pools
# no earlier config used, so it also re-tests the n = 12 run's verdicts where no claim was made.
#
# Declared before the run (2026-12-24 06:18 UTC), before any cell of it ran:
# - questions, per task and teacher (as the n = 12 run): does MOSAIC w/o highlights tie or
#   beat Preference under an imperfect teacher? does the highlight term add anything? oracle
#   against text weights (the weight estimate's share of the gap)?
# - the smallest difference that matters: 0.05 held-out Spearman, one Holm family over every
#   Spearman contrast of all tasks and both teachers (as before).
# - seeds and pools: primary seeds 1500-1519 on pools 34-35 (n = 20); the held-out
#   replication, declared here, seeds 1520-1529 on pools 36-37 (n = 10).
# - cost: about 270 CPU-s a seed for both teachers (the n = 12 run's timing), so about 70 min
#   on 2 workers. Neither size nor settings were chosen from any score.
#   prefenvs run configs/mosaic_rewards_teachers20.yaml --out runs/mosaic_rewards_teachers20
experiment: mosaic_rewards
tasks:
  - env_id: prefenvs/SocialNav-v0          # task, goal, humans, speed, walls
    weights: [0.2, 0.3, 0.3, -0.1, 0.1]    # configs/mosaic_ablation.yaml's cautious person
    behaviours:                            # the reward-learning ladder's corridor pool
      - {kind: random}
      - {kind: sac, steps: 1000}
      - {kind: sac, steps: 3000}
  - env_id: prefenvs/MO-ButtonPress-v0     # task, closeness, avoid_left
    weights: [0.6, 0.3, 0.1]               # the reward-learning ladder's
    env_kwargs: {max_episode_steps: 150}
    seconds_per_step: 0.04                 # played at 25 steps/s for a person, as the ladder
    behaviours:                            # the ladder's MO-ButtonPress pool
      - {kind: random}
      - {kind: expert, noise: 1.0}
      - {kind: expert, noise: 0.3}
      - {kind: expert, noise: 0.1}
  - env_id: mo-hopper-v5                   # speed, height, control
    weights: [0.5, 0.2, 0.3]               # configs/mosaic_ablation.yaml's
    env_kwargs: {max_episode_steps: 200}
    behaviours:
      - {kind: random}
      - {kind: sac, steps: 1000}
      - {kind: sac, steps: 3000}
teachers: [noisy, mistake]
conditions: [preference, mosaic_no_highlights, mosaic, oracle_weights, uniform_weights,
             fitted_weights, mu_weights]
budgets: [30, 100]
person_minutes: []
seeds: [1500, 1501, 1502, 1503, 1504, 1505, 1506, 1507, 1508, 1509, 1510, 1511, 1512, 1513, 1514, 1515, 1516, 1517, 1518, 1519]
pool_seeds: [34, 35]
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
  seeds: [1520, 1521, 1522, 1523, 1524, 1525, 1526, 1527, 1528, 1529]
  pool_seeds: [36, 37]
cache_dir: runs/mosaic_pools
workers: 2
