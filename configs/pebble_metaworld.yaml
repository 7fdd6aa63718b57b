# Paper-scale PEBBLE on Meta-world button-press-v3 (1M steps): B-Pref's
# scripts/button_press/20000/oracle/run_PEBBLE.sh, its SAC included (the paper's networks and schedule).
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
  max_feedback: 20000      # scripts/button_press/20000/*/run_PEBBLE.sh
  reward_batch: 100
  num_interact: 5000
  segment_len: 50
  query_selection: disagreement
  large_batch: 10
  unsup_steps: 9000
  reward_hidden: [256, 256, 256]
  reward_max_epochs: 10    # the PEBBLE scripts' reward_update for Meta-world
  reset_update: 100        # gradient steps after the critic reset
  query_episodes: 100      # the reward model's max_size: recent episodes
  intrinsic_input: observation
sac:                       # B-Pref's SAC for Meta-world (agents/common/bpref_sac.py)
  learning_rate: 0.0003    # actor_lr = critic_lr in every Meta-world run_PEBBLE.sh
  learning_starts: 1000    # num_seed_steps
  batch_size: 512
  buffer_size: 1000000
  net_arch: [256, 256, 256]
  ent_coef: auto_0.1       # init_temperature 0.1, learned
  ent_coef_lr: 0.0001      # alpha_lr
  target_update_interval: 2  # critic_target_update_frequency
  tau: 0.005
  gamma: 0.99
  log_std_bounds: [-5, 2]  # tanh-squashed (SB3 clamps to [-20, 2])
eval_freq: 10000
eval_episodes: 10
