# PEBBLE on Meta-world button-press-v3 for 100k steps: B-Pref's button_press/10000 script
# (networks, feedback interval, reward_batch, SAC) at a reduced step and label budget, scripted
# oracle teacher, 3 seeds, beside SAC on the true reward (sac_baseline, the same SAC) for the same
# seeds: return and success rate against env steps in learning_curve.png. B-Pref's tanh-bounded
# log-std and its target every 2 updates take FastSAC's step (1.30x SB3's step on this policy,
# bench/results/sac_step_speed_summary.csv; SB3's step moved the target every update, as the
# 30k run below did); at about 12 steps/s per process on SB3's step (one thread, 2-core
# Xeon at 2.0 GHz) the 6 runs are about 14 core-hours, so give it a bigger machine or several
# sessions: a re-run into the same folder resumes every run from its last checkpoint.
# At 30k steps and seed 0 (35 min on 2 cores) PEBBLE has not started where SAC succeeds: docs/pebble.md,
# docs/results/pebble_buttonpress_30k/ (re-run with these settings; the run before them used SB3's SAC).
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
  reward_batch: 50         # as B-Pref's button_press/10000 scripts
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
  buffer_size: 100000
  net_arch: [256, 256, 256]
  ent_coef: auto_0.1       # init_temperature 0.1, learned
  ent_coef_lr: 0.0001      # alpha_lr
  target_update_interval: 2  # critic_target_update_frequency
  tau: 0.005
  gamma: 0.99
  log_std_bounds: [-5, 2]  # tanh-squashed (SB3 clamps to [-20, 2])
sac_baseline: true         # SAC on the true reward, same SAC, per seed
eval_freq: 5000
eval_episodes: 10
torch_threads: 1
