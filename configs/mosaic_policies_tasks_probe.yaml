# MOSAIC tier 2 beyond the corridor (issue 37): where does SAC on w.r level off on
# MO-ButtonPress and mo-hopper-v5, and within what budget? The corridor's probe
# (configs/mosaic_policies_budget_probe.yaml) found SAC's plateau by 4,000 steps there; on these
# two tasks SAC needs tens of thousands of steps (B-Pref's button-press: SAC succeeds on 8 of 10
# episodes at 15,000 steps, docs/results/pebble_buttonpress_30k/), more than 2 cores run in a
# session. This probe is for a machine with many cores (or a cluster node): SAC on w.r,
# Preference and MOSAIC w/o highlights for 100,000 steps, evaluated every 5,000, on 4 seeds per
# task, the tier-1 tasks' weights (configs/mosaic_rewards_tasks.yaml) and 200 answers (20 every
# 5,000 steps after 5,000 of pre-training).
# Declared 2026-12-24 before any of these seeds ran: a descriptive probe, no claim is made on it
# (no replication block; its tests.csv at n = 4 is for description only). Seeds 1900-1903, used
# by no other config. Its SAC curve gives the budget at which SAC reaches 80 % of its plateau
# (the run's conclusions.md); a Table I run on these tasks then takes that budget, a pilot's
# power.csv for its seeds, and held-out seeds, as configs/mosaic_policies.yaml did.
# Cost (not run here): SAC 256 x 256 at about 25-30 steps/s a core, 100,000 steps, 24 runs:
# about 25 CPU-hours, about 1.2 hours with workers: 24.
#   prefenvs run configs/mosaic_policies_tasks_probe.yaml --out runs/mosaic_policies_tasks_probe
experiment: mosaic_policies
tasks:
  - env_id: prefenvs/MO-ButtonPress-v0     # task, closeness, avoid_left
    weights: [0.6, 0.3, 0.1]               # the reward-learning ladder's and tier 1's
    env_kwargs: {max_episode_steps: 150}
  - env_id: mo-hopper-v5                   # speed, height, control
    weights: [0.5, 0.2, 0.3]               # configs/mosaic_ablation.yaml's and tier 1's
    env_kwargs: {max_episode_steps: 200}
conditions: [preference, mosaic_no_highlights]
contrasts: [[mosaic_no_highlights, preference]]
seeds: [1900, 1901, 1902, 1903]
total_timesteps: 100000
teacher:
  highlight_len: 10
  highlight_fraction: 0.25
pebble:
  max_feedback: 200
  reward_batch: 20
  num_interact: 5000
  segment_len: 25
  large_batch: 5
  unsup_steps: 5000
  reward_hidden: [256, 256, 256]
  reward_max_epochs: 50
sac:
  learning_rate: 0.0003
  learning_starts: 1000
  batch_size: 256
  buffer_size: 100000
  net_arch: [256, 256]
eval_freq: 5000
eval_episodes: 5
effect_of_interest: {normalized_return: 0.1, weighted_total: 40.0, total: 100.0}
family: [normalized_return]
workers: 24
