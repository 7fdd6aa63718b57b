# Preference recovery: every presenter judged on every kind of simulated user (issue 14).
# Run: prefenvs run configs/preference_recovery.yaml --out runs/recovery
#  (or nice python bench/preference_recovery.py)
experiment: preference_recovery
demo:
  source: synthetic:reach
  n: 200
front:
  algorithm: nsga2
  n_evals: 1000
  pop_size: 100
  seed: 0
space:
  key_points: paper         # the paper's start, end, per-axis extrema (ends: start and end, ours)
  min_separation: 0.02      # options differ by >= 2 % of the demo's extent (0: whole front)
  min_points: 6
presenters: [paper, infogain]
user_kinds: [on_front, near_front, uniform, shifting]
n_users: 100
temperatures: [0.02, 0.05, 0.1]   # Luce temperatures of the simulated users (unit-cube distance)
near_front_noise: 0.05
shift: 0.15                # std of the step of p* between the shifting user's two tasks
executions: 5
validation_screens: 3000
seed: 0
