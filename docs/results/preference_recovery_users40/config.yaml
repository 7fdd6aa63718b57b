experiment: preference_recovery
demo:
  source: synthetic:reach
  index: 0
  key: null
  n: 200
  noise: 0.002
  seed: 0
  gripper: null
front:
  algorithm: nsga2
  n_evals: 1000
  pop_size: 100
  seed: 0
  log10_low: -6.0
  log10_high: 6.0
  weight_scale: log10
space:
  key_points: paper
  min_separation: 0.02
  min_points: 6
presenters:
- paper
- infogain
user_kinds:
- on_front
- near_front
- uniform
- shifting
n_users: 40
temperatures:
- 0.02
- 0.05
- 0.1
near_front_noise: 0.05
shift: 0.15
executions: 5
validation_screens: 3000
workers: 1
seed: 0
