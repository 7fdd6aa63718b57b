# PEBBLE on Meta-world button-press-v3 for 100k steps, the paper's networks and feedback
# interval, scripted oracle teacher, 3 seeds, beside SAC on the true reward (sac_baseline) for
# the same seeds: return and success rate against env steps in learning_curve.png. With the fast
# SAC core at 16.4 steps/s per process (bench/sac_speed.py, one thread, 2-core Xeon at 2.0 GHz
# without AMX) the 6 runs are about 10 core-hours, so give it a bigger machine or several
# sessions: a re-run into the same folder resumes every run from its last checkpoint.
#   nice -n 10 prefenvs run configs/pebble_buttonpress_100k.yaml --out runs/pebble_bp100k
experiment: pebble
env_id: Meta-World/MT1
env_kwargs:
  env_name: button-press-v3
env_imports: [metaworld]
total_timesteps: 100000
seeds: [0, 1, 2]
teacher:
  preset: oracle
pebble:
  max_feedback: 1000       # 19 rounds of 50 (one at 10k steps, then every 5,000 steps)
  reward_batch: 50
  num_interact: 5000
  segment_len: 50
  query_selection: disagreement
  large_batch: 10
  unsup_steps: 9000
  reward_hidden: [256, 256, 256]
  reward_max_epochs: 10    # the PEBBLE scripts' reward_update for Meta-world
sac:
  learning_rate: 0.0003
  learning_starts: 1000
  batch_size: 512
  buffer_size: 100000
  net_arch: [256, 256, 256]
sac_baseline: true         # SAC on the true reward, same SAC, per seed
eval_freq: 5000
eval_episodes: 10
torch_threads: 1
