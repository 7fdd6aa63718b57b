# MOSAIC tier 1 under B-Pref's imperfect teachers (issue 37): the stochastic one (noisy,
# MultiObjectiveTeacher beta = 1 on w.R) and the mistake one (eps_mistake = 0.1: every strict
# label, the overall one and each per-objective one independently, flipped with probability
# 0.1; the text explains the label as given), on the three tasks: the corridor and
# configs/mosaic_rewards_tasks.yaml's MO-ButtonPress and mo-hopper-v5 (weights, pools), with
# its converged fits (0.97 training accuracy or 2,000 minibatches; stop reasons in metrics.csv).
#
# Declared before the run (2026-12-24 03:41 UTC), before any cell of it ran:
# - questions, per task and teacher: does MOSAIC w/o highlights tie or beat Preference under
#   an imperfect teacher? does the highlight term add anything? oracle against text weights?
#   The noisy teacher draws only mu at random (its per-objective labels are rational), so it
#   asks how MOSAIC's per-objective channel fares when only the click is noisy; the mistake
#   teacher errs in every label at the same rate, so neither channel is cleaner.
# - the smallest difference that matters: 0.05 held-out Spearman, one Holm family over every
#   Spearman contrast of all tasks and both teachers.
# - seeds and pools no tier-1 config used: primary seeds 940-951 on pools 24-25 (n = 12); the
#   held-out replication, declared here, seeds 960-965 on pools 26-27 (n = 6).
# - size, on cost (not on any score): budgets 30 and 100 answers only (no 10-answer or
#   minute rung), n = 12 + 6. A (task, teacher, seed) costs about 30 CPU-s on MO-ButtonPress
#   and mo-hopper-v5 and 75 on the corridor (the timing cell and the converged corridor run),
#   so about 40 min on 2 workers. n = 12 tells apart only differences of about 0.9 seed SDs.
#   (A commit at 03:42 UTC dropped the corridor on a misread clock; it was restored at 03:44,
#   before any cell ran. Nothing else changed.)
#   prefenvs run configs/mosaic_rewards_teachers.yaml --out runs/mosaic_rewards_teachers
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
seeds: [940, 941, 942, 943, 944, 945, 946, 947, 948, 949, 950, 951]
pool_seeds: [24, 25]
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
  seeds: [960, 961, 962, 963, 964, 965]
  pool_seeds: [26, 27]
cache_dir: runs/mosaic_pools
workers: 2
