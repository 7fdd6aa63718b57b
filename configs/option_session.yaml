# The main job (`prefenvs demo` runs exactly these defaults): one simulated user teaches two
# tasks in turn with each presenter; the estimate carries over to the second task.
experiment: option_session
teacher: simulated         # simulated (the user below) | web (the labelling page) | terminal
labeller: ""               # a person's labeller id ("" : the page asks; terminal: "terminal")
tasks:
  - source: synthetic:reach
  - source: synthetic:press
presenters: [paper, infogain]
executions: 5
user:
  preference: null         # null: drawn as `kind` says, from user.seed
  kind: near_front         # near_front (a front point + noise) | uniform (in the unit cube)
  noise: 0.05
  temperature: 0.05
  mode: luce
  shift: 0.0
  seed: 0
front:
  n_evals: 1000
  pop_size: 100
seed: 0
