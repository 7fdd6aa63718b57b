# The paper's validation study (Section 2.5, Fig. 9): per task, five reproductions (min-SSE,
# min-angular, min-jerk extremes, the mix, a non-Pareto one) in random order, ranked by users.
# Run: prefenvs run configs/validation_study.yaml --out runs/validation
#   people at the labelling page: --set teacher=web ; recorded rankings: --set labels=PATH
experiment: validation_study
tasks:
  - {source: synthetic:reach, n: 200}
  - {source: synthetic:press, n: 200}
front: {algorithm: nsga2, n_evals: 1000, pop_size: 100, seed: 0}
key_points: paper       # start, end, per-axis extrema (the paper's; ends: start and end, ours)
np_margin: 0.1          # NP is worse than the mix by >= 0.1 on every normalized objective
teacher: simulated
n_users: 10             # per task (the paper had 10 people)
populations:            # each a study of its own
  - {user_kind: uniform, utility: distance, temperature: 0.05}    # the paper's user model
  - {user_kind: on_front, utility: distance, temperature: 0.05}
  - {user_kind: uniform, utility: shortfall, temperature: 0.05}   # never prefers dominated
seed: 0
