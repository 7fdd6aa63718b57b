experiment: cup_and_ball_study
title: 'Cup-and-ball Study 1: human-like teachers'
runs: 30
seed: 1000
max_rollouts: 80
allow_more_rollouts: false
stop_hits: 5
sigma0: null
decay_on: null
workers: 1
times:
  rollout: 10.0
  rating: 4.0
  comparison: 6.0
  replay: 10.0
  replays_per_rating: 0.02
  replays_per_comparison: 0.28
conditions:
- name: absolute
  learner: pibb
  teacher:
    name: human_star_rater
    params:
      anchor_rollouts: 5
      drift: 0.05
      switch_after: 1
      perception: 0.15
      near: 0.02794
      strategy_change: true
  times: null
- name: preference
  learner: random_optimization
  teacher:
    name: human_comparer
    params:
      noise: 0.01
      similar_noise: 0.03
      similar_scale: 0.05
      jnd: 0.003
      lapse: 0.02
  times: null
