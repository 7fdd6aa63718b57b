experiment: cup_and_ball_sensitivity
title: 'Cup-and-ball Study 1: sensitivity to the rater models'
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
base:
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
variants:
- name: none
  description: 'no behaviour: fixed scale [near, 4 near], exact'
  absolute:
    name: human_star_rater
    params:
      anchor_rollouts: 0
      drift: 0.0
      strategy_change: false
      perception: 0.0
      near: 0.02794
      switch_after: 1
  preference: null
- name: anchoring
  description: anchoring alone (scale from the first 5 roll-outs)
  absolute:
    name: human_star_rater
    params:
      anchor_rollouts: 5
      drift: 0.0
      strategy_change: false
      perception: 0.0
      near: 0.02794
      switch_after: 1
  preference: null
- name: drift
  description: drift alone (5-star end moves to the best seen, 0.05 per roll-out)
  absolute:
    name: human_star_rater
    params:
      anchor_rollouts: 0
      drift: 0.05
      strategy_change: false
      perception: 0.0
      near: 0.02794
      switch_after: 1
  preference: null
- name: strategy
  description: strategy change alone (5 near the cup, then 5 only for hits)
  absolute:
    name: human_star_rater
    params:
      anchor_rollouts: 0
      drift: 0.0
      strategy_change: true
      perception: 0.0
      near: 0.02794
      switch_after: 1
  preference: null
- name: noise0.15
  description: perception noise 15 % alone
  absolute:
    name: human_star_rater
    params:
      anchor_rollouts: 0
      drift: 0.0
      strategy_change: false
      perception: 0.15
      near: 0.02794
      switch_after: 1
  preference: null
- name: noise0.30
  description: perception noise 30 % alone
  absolute:
    name: human_star_rater
    params:
      anchor_rollouts: 0
      drift: 0.0
      strategy_change: false
      perception: 0.3
      near: 0.02794
      switch_after: 1
  preference: null
- name: all-but-strategy
  description: anchoring + drift + noise 15 %
  absolute:
    name: human_star_rater
    params:
      anchor_rollouts: 5
      drift: 0.05
      strategy_change: false
      perception: 0.15
      near: 0.02794
      switch_after: 1
  preference: null
- name: all
  description: all four (the Study 1 rater)
  absolute:
    name: human_star_rater
    params:
      anchor_rollouts: 5
      drift: 0.05
      strategy_change: true
      perception: 0.15
      near: 0.02794
      switch_after: 1
  preference: null
- name: all-noise0.30
  description: all four, noise 30 %
  absolute:
    name: human_star_rater
    params:
      anchor_rollouts: 5
      drift: 0.05
      strategy_change: true
      perception: 0.3
      near: 0.02794
      switch_after: 1
  preference: null
- name: comparer-exact
  description: Study 1 rater vs an exact comparer (lower distance)
  absolute: null
  preference:
    name: objective_comparer
    params: {}
- name: comparer-noise2x
  description: Study 1 rater vs the comparer with twice the noise
  absolute: null
  preference:
    name: human_comparer
    params:
      noise: 0.02
      similar_noise: 0.06
      similar_scale: 0.05
      jnd: 0.003
      lapse: 0.02
