# MOSAIC tier 2: is 5,000 steps SAC's plateau on the corridor? (issue 37: "pick the tasks where
# SAC on w.r reaches 80 % of its ceiling within a budget that runs here, and state the budget
# and the ceiling"). The Table I run's task, teacher and settings (configs/mosaic_policies.yaml)
# at four times its budget, 20,000 steps, evaluated every 1,000: SAC on w.r's curve says where
# it levels off and when it reaches 80 % of that level, so whether Table I's normalizer (SAC at
# 5,000 steps) is SAC's ceiling. Preference and MOSAIC w/o highlights ride along (their 60
# answers all come by step 2,500, as in Table I; the 17,500 steps after train on their last
# reward), to show descriptively whether their order at 5,000 steps persists.
# Declared before the run (2026-12-24 06:32 UTC): a descriptive probe, no claim is made on it
# (no replication block; its tests.csv at n = 6 is for description only). Seeds 1600-1605,
# used by no other config. Cost: about 4 times Table I's 8 CPU-s a run, 3 runs a seed: about
# 10 min on 2 workers.
#   prefenvs run configs/mosaic_policies_budget_probe.yaml --out runs/mosaic_policies_budget_probe
experiment: mosaic_policies
tasks:
  - env_id: prefenvs/SocialNav-v0          # task, goal, humans, speed, walls
    weights: [0.2, 0.3, 0.3, -0.1, 0.1]    # a cautious person: keep away from people, not fast
conditions: [preference, mosaic_no_highlights]
contrasts: [[mosaic_no_highlights, preference]]
seeds: [1600, 1601, 1602, 1603, 1604, 1605]
total_timesteps: 20000
teacher:
  highlight_len: 10
  highlight_fraction: 0.25
mosaic:
  highlight_lambda: 0.9
  highlight_len: 10
pebble:
  max_feedback: 60
  reward_batch: 15
  num_interact: 500
  segment_len: 25
  large_batch: 5
  unsup_steps: 500
  reward_hidden: [64, 64]
  reward_max_epochs: 50
sac:
  learning_rate: 0.001
  learning_starts: 500
  batch_size: 128
  buffer_size: 100000
  net_arch: [64, 64]
eval_freq: 1000
eval_episodes: 5
effect_of_interest: {normalized_return: 0.1, weighted_total: 40.0, total: 100.0}
family: [normalized_return]
workers: 2
