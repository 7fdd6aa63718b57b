experiment: cup_and_ball_study
title: 'Cup-and-ball Study 2 variant: camera distance as stars'
runs: 30
seed: 0
max_rollouts: 80
allow_more_rollouts: false
stop_hits: 5
sigma0: null
decay_on: null
workers: 1
times:
  rollout: 10.0
  rating: 0.0
  comparison: 0.0
  replay: 10.0
  replays_per_rating: 0.0
  replays_per_comparison: 0.0
conditions:
- name: absolute_stars
  learner: pibb
  teacher:
    name: objective_rater
    params: {}
  times: null
- name: preference
  learner: random_optimization
  teacher:
    name: objective_comparer
    params: {}
  times: null
