# MOSAIC tier 1 beyond the corridor (issue 37): MO-ButtonPress and mo-hopper-v5, the two other
# tasks the issue names, with the converged fits of configs/mosaic_rewards_converged.yaml
# (every ensemble trains to 0.97 training accuracy or a cap of 2,000 minibatches; each fit's
# stop reason and steps land in metrics.csv, fit_stopped / fit_minibatches).
#
# Declared before the run (2026-12-24 03:37 UTC):
# - questions, per task: does MOSAIC w/o highlights tie or beat Preference (held-out Spearman
#   of the combined reward against w.r)? does the highlight term add anything (mosaic against
#   mosaic_no_highlights)? is a gap in the weight estimate (oracle_weights against
#   mosaic_no_highlights) or in the per-objective rewards' scales (fitted_weights)?
# - the smallest difference that matters: 0.05 held-out Spearman (and pair accuracy), as
#   every tier-1 config; one Holm family over every Spearman contrast of both tasks.
# - weights: MO-ButtonPress the reward-learning ladder's [0.6, 0.3, 0.1] and its pool
#   (random and Meta-world's scripted policy at three noise levels); mo-hopper-v5
#   configs/mosaic_ablation.yaml's [0.5, 0.2, 0.3] with a pool of random and SAC at 1,000 and
#   3,000 steps, as the corridor's. Hopper episodes that fall before 25 steps give no segment
#   (prefenvs.experiments.common.segment_pools._rollouts skips them).
# - seeds and pools no tier-1 config used (seeds 0-5, 100-102, 200-219, 300-311, 320-325;
#   pools 0-3, 10-13): primary seeds 900-919 on pools 20-21 (n = 20); the held-out
#   replication, declared here, seeds 920-929 on pools 22-23.
# - size, on cost: one timing cell (seed 399, pool 19, budgets [30, 100], both tasks; not
#   reused) took 28 s wall a task on 2 workers. Its scores were printed with its timings
#   (no setting here was chosen from them: the budgets, bound, conditions and fit are those
#   of the corridor's configs). The ladder's 10-answer rung and a 10-person-minute rung
#   are added; about 45 CPU-s a (task, seed), 30 seeds x 2 tasks, ~25 min on 2 workers.
#   prefenvs run configs/mosaic_rewards_tasks.yaml --out runs/mosaic_rewards_tasks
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
  - env_id: mo-hopper-v5                   # speed, height, control
    weights: [0.5, 0.2, 0.3]               # configs/mosaic_ablation.yaml's
    env_kwargs: {max_episode_steps: 200}
    behaviours:
      - {kind: random}
      - {kind: sac, steps: 1000}
      - {kind: sac, steps: 3000}
teachers: [oracle]
conditions: [preference, mosaic_no_highlights, mosaic, oracle_weights, uniform_weights,
             fitted_weights, mu_weights]
budgets: [10, 30, 100]
person_minutes: [10]
seeds: [900, 901, 902, 903, 904, 905, 906, 907, 908, 909, 910, 911, 912, 913, 914, 915, 916,
        917, 918, 919]
pool_seeds: [20, 21]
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
  seeds: [920, 921, 922, 923, 924, 925, 926, 927, 928, 929]
  pool_seeds: [22, 23]
cache_dir: runs/mosaic_pools
workers: 2
