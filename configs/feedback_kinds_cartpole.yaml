# Tier 2 of "results that conclude" on a task where learning shows within a 2-core budget:
# which kind of feedback teaches PrefPPO CartPole fastest. PrefPPO on CartPole-v1 without its
# termination signal (prefenvs/CartPoleAbsorbing-v0; the return is CartPole-v1's), the rational
# B-Pref teacher, 400 answers in 10 rounds every 5000 env steps, 60000 env steps; the `sac` kind
# is PPO on the true reward with the same settings (the normalizer). PPO: rl-baselines3-zoo's
# CartPole-v1 settings, as configs/prefppo_cartpole.yaml. A pilot of 3 seeds: its variance gives
# the power analysis (docs/feedback_kinds.md).
experiment: feedback_kinds
learner: prefppo
tasks:
  - env_id: prefenvs/CartPoleAbsorbing-v0
    rating_range: [0.0, 1.0]
kinds: [comparison, rating, choice, ranking]
budgets: [400]
rounds: 10
seeds: [0, 1, 2]
total_timesteps: 60000
feedback_k: 4
rating_classes: 5
teacher:
  preset: oracle
pebble:
  num_interact: 5000
  segment_len: 25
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
eval_episodes: 5
workers: 2
