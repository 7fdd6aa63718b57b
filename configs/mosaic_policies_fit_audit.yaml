# An audit of configs/mosaic_policies.yaml's reward fits (issue 37: its runs did not record
# whether each reward update reached its 0.97 training-accuracy target or its 50-epoch cap).
# The same config on its first 8 primary seeds (500-507), re-run now that every learner keeps
# its fits' records (reward_fits.csv, reward_fit_stops.csv). No claim is made on it: its seeds
# are the primary's, and its tests (n = 8) are descriptive. Its curves show whether the
# committed runs reproduce on this machine (they were trained on an AVX2-only CPU; this one
# has AVX512), so whether these fits are the committed runs' own or runs like them.
#   nice -n 19 prefenvs run configs/mosaic_policies_fit_audit.yaml --out runs/mosaic_policies_fit_audit
experiment: mosaic_policies
tasks:
  - env_id: prefenvs/SocialNav-v0          # task, goal, humans, speed, walls
    weights: [0.2, 0.3, 0.3, -0.1, 0.1]    # a cautious person: keep away from people, not fast
conditions: [preference, mosaic_no_highlights, mosaic, weighted_mosaic]
seeds: [500, 501, 502, 503, 504, 505, 506, 507]
total_timesteps: 5000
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
# Declared before the run: 0.1 of the normalized return (the feedback-kinds bound); in the
# corridor's units about a tenth of SAC's gain over random (w·R about 370, Total about 1,000).
effect_of_interest: {normalized_return: 0.1, weighted_total: 40.0, total: 100.0}
family: [normalized_return]
workers: 2
