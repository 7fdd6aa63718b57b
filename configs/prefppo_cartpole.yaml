# PrefPPO on CartPole with the rational scripted teacher, beside PPO on the true reward: the
# settings of bench/prefppo_cartpole.py (docs/prefppo.md). PrefPPO learns on CartPole-v1
# without its termination signal (prefenvs/CartPoleAbsorbing-v0: a fall leads to an absorbing
# state rewarded 0, kept 25 steps and then truncated, so fixed-length segments see it and PPO
# bootstraps it), with a reward of the observation alone (reward_inputs: observation, a
# departure from B-Pref's r(s, a)); both learners are evaluated on CartPole-v1 itself.
# PPO: rl-baselines3-zoo's CartPole-v1 hyperparameters with 64x64 networks.
experiment: pebble
learner: prefppo
env_id: prefenvs/CartPoleAbsorbing-v0
eval_env_id: CartPole-v1
total_timesteps: 100000
seeds: [0, 1, 2, 3, 4]
sac_baseline: true  # with learner prefppo: the same PPO on CartPole-v1's true reward
teacher:
  preset: oracle
pebble:
  max_feedback: 400
  reward_batch: 40
  num_interact: 8192
  segment_len: 25
  query_selection: disagreement
  large_batch: 10
  unsup_steps: 0
  reward_inputs: observation
  reward_hidden: [64, 64, 64]
  reward_max_epochs: 50
ppo:
  n_envs: 8
  n_steps: 32
  batch_size: 256
  n_epochs: 20
  learning_rate: 0.001
  clip_range: 0.2
  linear_decay: true
  gamma: 0.98
  gae_lambda: 0.8
  ent_coef: 0.0
  net_arch: [64, 64]
eval_freq: 10000
eval_episodes: 5
