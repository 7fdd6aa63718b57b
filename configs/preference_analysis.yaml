# The paper's preference analysis (Sections 3.3-3.4, Tables 2-3, Figs. 10-11), with the paper's
# design: 20 users, each does two of the three tasks in a counterbalanced order (every ordered
# pair of tasks 3-4 times), five executions per task, the estimate carried from the first task
# into the second. Generated stand-ins for the paper's tasks: reach (pick & place), push
# (pushing), a figure eight (erasing the letter "S").
# Per-task and overall means and covariances of the selections; per task the largest distance
# between two users' selections; t-tests between tasks and between each user's first and second
# task, with min/max/mean distances; PCA + linear SVC separability.
# Two simulated populations: one whose p* shifts between a user's first and second task
# (smoothness +0.4), one whose does not (the tasks' fronts differ, so "no shift" still leaves
# differences between tasks). Measured at full size (docs/option_studies.md,
# docs/results/preference_analysis/): on these generated fronts the smoothness coordinate is
# almost always 0, so the smoothness shift does not reach the selections and is not found.
# Run: prefenvs run configs/preference_analysis.yaml --out runs/analysis
#   recorded sessions (the page): --set labels=PATH/labels.sqlite
#   every user doing every task (our earlier design): --set tasks_per_user=3
experiment: preference_analysis
tasks:                    # task-0, task-1, task-2
  - {source: synthetic:reach, n: 200}
  - {source: synthetic:push, n: 200}
  - {source: synthetic:figure8, n: 200}
tasks_per_user: 2
front: {algorithm: nsga2, n_evals: 1000, pop_size: 100, seed: 0}
space: {key_points: paper, min_separation: 0.02, min_points: 6}
presenter: paper
executions: 5
n_users: 20
populations:
  - {name: shift, user_kind: on_front, task_shift: [0.0, 0.0, 0.4], temperature: 0.05}
  - {name: none, user_kind: on_front, task_shift: [0.0, 0.0, 0.0], temperature: 0.05}
alpha: 0.05
seed: 0
