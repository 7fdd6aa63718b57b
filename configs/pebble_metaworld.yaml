# Paper-scale PEBBLE on Meta-world button-press-v3 (1M steps, the paper's networks and schedule).
# Too slow for a 2-core CPU: bench/pebble_overhead.py --metaworld measures its steps/s; at about
# 10 steps/s this is more than a day per seed. Run it on a larger machine.
experiment: pebble
env_id: Meta-World/MT1
env_kwargs:
  env_name: button-press-v3
env_imports: [metaworld]
total_timesteps: 1000000
seeds: [0, 1, 2]
teacher:
  preset: oracle
pebble:
  max_feedback: 20000
  reward_batch: 50
  num_interact: 5000
  segment_len: 50
  query_selection: disagreement
  large_batch: 10
  unsup_steps: 9000
  reward_hidden: [256, 256, 256]
  reward_max_epochs: 10  # the PEBBLE scripts' reward_update for Meta-world
sac:
  learning_rate: 0.0003
  learning_starts: 1000
  batch_size: 512
  buffer_size: 1000000
  net_arch: [256, 256, 256]
eval_freq: 10000
eval_episodes: 10
