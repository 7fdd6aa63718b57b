# MOSAIC's μ inheritance (Sec. IV-B: "in case a feature is not present, it simply inherits the
# overall preference") measured where it acts: a teacher that labels only the objectives its
# reasons name (teacher.mention: reasons, at most 2 of the 4), as people do, on the corridor
# with the paper's four features (prefenvs/SocialNavPaper-v0). Weighted MOSAIC with inheritance
# (the paper) vs without (unlabelled objectives dropped); 3 seeds at half the ablation's steps
# (configs/mosaic_ablation.yaml: 3000) with its 60 queries, four rounds of 15, so that it runs in
# well under an hour on a shared 2-core CPU. Add weighted_mosaic_literal_variance to the
# conditions to measure the paper's variance formula read literally as the query score.
#   nice -n 19 prefenvs run configs/mosaic_inheritance.yaml --out runs/mosaic_inheritance
experiment: mosaic_ablation
tasks:
  - env_id: prefenvs/SocialNavPaper-v0     # goal, humans, speed, walls
    weights: [0.4, 0.4, -0.1, 0.1]         # a cautious person: reach the star, keep away from people
conditions: [weighted_mosaic, weighted_mosaic_no_inheritance]
seeds: [0, 1, 2]
total_timesteps: 1500
teacher:
  highlight_len: 10
  highlight_fraction: 0.25
  max_reasons: 2
  mention: reasons
mosaic:
  highlight_lambda: 0.9
  highlight_len: 10
pebble:
  max_feedback: 60
  reward_batch: 15
  num_interact: 200         # rounds at 500, 700, 900, 1100 steps
  segment_len: 25
  large_batch: 5
  unsup_steps: 200
  reward_hidden: [64, 64]
  reward_max_epochs: 50
sac:
  learning_rate: 0.001
  learning_starts: 300
  batch_size: 128
  buffer_size: 100000
  net_arch: [64, 64]
eval_freq: 750
eval_episodes: 3
workers: 2
