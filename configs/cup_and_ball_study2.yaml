# Study 2 of the cup-and-ball study (seed 001): the camera, no person.
# Absolute: PIBB whose cost is the camera's distance itself, as in the paper (camera_cost
# answers minus the distance in 0.1 mm on its own rating scale; PIBB's cost is -answer).
# Preference: random optimization taught by "the lower camera distance is better".
# configs/cup_and_ball_study2_stars.yaml turns the distance into stars first (a separate condition).
experiment: cup_and_ball_study
title: "Cup-and-ball Study 2: camera costs"
runs: 30
seed: 0
max_rollouts: 80
stop_hits: 5
sigma0: null          # null: the recorded start's (rad; 0.01: the rate as an SD, 0.1: as a variance)
decay_on: null        # null: the recorded start's (sigma: Table I's rate read as an SD)
workers: null         # null: every core
# the camera answers at once and replays nothing
times: {rollout: 10.0, rating: 0.0, comparison: 0.0, replay: 10.0, replays_per_rating: 0.0,
        replays_per_comparison: 0.0}
conditions:
  - name: absolute
    learner: pibb
    teacher: {name: camera_cost}
  - name: preference
    learner: random_optimization
    teacher: {name: objective_comparer}
