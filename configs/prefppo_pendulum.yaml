# PrefPPO on Pendulum-v1 (continuous actions) with the rational scripted teacher, beside PPO on
# the true reward, with B-Pref's unsupervised pre-training (8192 steps of state entropy).
# PPO: rl-baselines3-zoo's Pendulum-v1 hyperparameters (without gSDE's sample frequency) with
# 64x64 networks; a reduced budget (the zoo trains 1e5 steps; B-Pref's tasks 1-4M).
experiment: pebble
learner: prefppo
env_id: Pendulum-v1
total_timesteps: 100000
seeds: [0, 1, 2]
sac_baseline: true  # with learner prefppo: the same PPO on the true reward
teacher:
  preset: oracle
pebble:
  max_feedback: 400
  reward_batch: 40
  num_interact: 8192
  segment_len: 50
  query_selection: disagreement
  large_batch: 10
  unsup_steps: 8192
  reward_hidden: [64, 64, 64]
  reward_max_epochs: 50
ppo:
  n_envs: 4
  n_steps: 1024
  batch_size: 64
  n_epochs: 10
  learning_rate: 0.001
  clip_range: 0.2
  gamma: 0.9
  gae_lambda: 0.95
  ent_coef: 0.0
  use_sde: true
  unsup_n_epochs: 10
  net_arch: [64, 64]
eval_freq: 8192
eval_episodes: 5
