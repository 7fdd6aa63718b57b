# The main job (`prefenvs demo` runs the same settings embedded): the Pareto front of the
# bundled generated reaching demonstration. Run with: prefenvs run configs/elmap_front.yaml --out runs/front
experiment: front
demo:
  source: synthetic:reach   # or a file: .npy .npz .csv .txt .h5 .hdf5 .mat
  n: 200                    # resample to 200 points by arc length (null keeps the file's)
  noise: 0.002              # metres of Gaussian noise on the synthetic demo
  seed: 0
  # gripper: grip           # a file's gripper column / array / field: its open/close events are key points
key_point_set: paper       # the paper's: start, end, per-axis extrema, gripper events (ends: start, end, gripper; ours)
key_points: []              # extra constrained indices besides the named set
optimizer:
  algorithm: nsga2          # or nsga3
  n_evals: 1000
  pop_size: 100
  seed: 0
  log10_low: -6.0           # search box of log10(weight)
  log10_high: 6.0
generalize:                 # reuse the front's weights on a new start and end: generalization-<i>.png
  - start_shift: [0.0, 0.15, 0.05]   # metres, relative to the demonstration's start
    end_shift: [0.1, -0.1, 0.0]
