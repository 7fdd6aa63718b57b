experiment: preference_analysis
tasks:
- source: synthetic:reach
  index: 0
  key: null
  n: 200
  noise: 0.0
  seed: 0
  gripper: null
- source: synthetic:push
  index: 0
  key: null
  n: 200
  noise: 0.0
  seed: 0
  gripper: null
- source: synthetic:figure8
  index: 0
  key: null
  n: 200
  noise: 0.0
  seed: 0
  gripper: null
tasks_per_user: 2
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
presenter: paper
executions: 5
n_users: 20
populations:
- name: shift
  user_kind: on_front
  task_shift:
  - 0.0
  - 0.0
  - 0.4
  temperature: 0.05
- name: none
  user_kind: on_front
  task_shift:
  - 0.0
  - 0.0
  - 0.0
  temperature: 0.05
labels: null
paper_tasks:
- pick & place
- pushing
- erasing
alpha: 0.05
seed: 0
