#!/usr/bin/env python
"""MOSAIC's μ inheritance at the reward level, with a teacher that mentions only some objectives.

    python bench/mosaic_inheritance.py [--seeds 0 1 2 3 4] [--labels 60] [--steps 6000]
                                       [--out bench/results/mosaic_inheritance.csv]

Set-up: ``--steps`` random steps of the paper's corridor (``prefenvs/SocialNavPaper-v0``: goal,
humans, speed, walls), hidden weights (0.4, 0.4, -0.1, 0.1); per seed ``--labels`` pairs of
25-step segments answered by :class:`oracles.MultiObjectiveTeacher` with ``mention="reasons"``
(per-objective labels only for the at most 2 objectives its reasons name) and 500 held-out pairs.
Each objective's labels are what :meth:`agents.mosaic.MOSAIC._answer_labels` makes of the
answers, with ``inherit_mu`` True (the paper: unlabelled objectives take μ) or False (they are
dropped); each objective then trains its own ensemble (3 members, 64 x 64, up to 50 epochs,
:class:`~agents.common.reward_models.RewardEnsemble`). Scores on the held-out pairs:

- ``objective_accuracy``: mean over objectives of the share of pairs whose better segment on
  that objective (goodness sign(w_i) r_i) the objective's model ranks higher;
- ``utility_accuracy``: the share of pairs whose hidden utility w·R ordering
  r_Ω = Σ_i |w_i| r̂_i / Σ|w| gets right (Ω_w fixed to the true magnitudes, so that only the
  labels differ between the two conditions);
- ``labels_per_objective``: the mean training-set size of an objective.

This isolates what inheritance changes (the per-objective training data); it does not train a
policy (``configs/mosaic_inheritance.yaml`` is that run, too slow for the shared 2-core CPU here).
"""

from __future__ import annotations

import argparse
import csv
import time
from pathlib import Path

import numpy as np

ENV_ID = "prefenvs/SocialNavPaper-v0"
WEIGHTS = np.array([0.4, 0.4, -0.1, 0.1])
SEGMENT = 25
HELD_OUT = 500


def collect(steps: int, seed: int) -> dict[str, np.ndarray]:
    """Random steps: rows (obs, action), vector rewards (N, k), episode ids."""
    import prefenvs  # noqa: F401
    from prefenvs.envs.multi_objective import make_mosaic_env

    env = make_mosaic_env(ENV_ID, WEIGHTS)
    env.action_space.seed(seed)
    obs, _ = env.reset(seed=seed)
    rows, vecs, episodes, episode = [], [], [], 0
    for _ in range(steps):
        action = env.action_space.sample()
        nxt, _, term, trunc, info = env.step(action)
        rows.append(np.concatenate([obs, action]).astype(np.float32))
        vecs.append(np.asarray(info["vector_reward"], dtype=np.float64))
        episodes.append(episode)
        obs = nxt
        if term or trunc:
            obs, _ = env.reset()
            episode += 1
    return {"rows": np.stack(rows), "vecs": np.stack(vecs), "episodes": np.asarray(episodes)}


def pairs(data, n: int, rng: np.random.Generator):
    """Segments (2, n, T, D) and their per-step vector rewards (2, n, T, k)."""
    ep = data["episodes"]
    starts = np.flatnonzero(ep[: len(ep) - SEGMENT + 1] == ep[SEGMENT - 1:])
    pick = starts[rng.integers(len(starts), size=(2, n))][..., None] + np.arange(SEGMENT)
    return data["rows"][pick], data["vecs"][pick]


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4])
    p.add_argument("--labels", type=int, default=60)
    p.add_argument("--steps", type=int, default=6000)
    p.add_argument("--out", type=Path, default=Path(__file__).parent / "results"
                   / "mosaic_inheritance.csv")
    args = p.parse_args()

    import torch as th

    from agents.common.reward_models import RewardEnsemble
    from agents.mosaic import MOSAIC
    from oracles import Comparison
    from oracles.simulated.multi_objective import MultiObjectiveTeacher
    from prefenvs.envs.multi_objective import make_mosaic_env
    from prefenvs.envs.social_nav import PAPER_OBJECTIVES
    from prefenvs.experiments.stats import mean_ci

    th.set_num_threads(1)
    data = collect(args.steps, seed=0)
    k, dim = len(PAPER_OBJECTIVES), data["rows"].shape[1]
    goodness = np.sign(WEIGHTS)
    rows = []
    for seed in args.seeds:
        rng = np.random.default_rng(seed)
        segs, vecs = pairs(data, args.labels, rng)
        held_segs, held_vecs = pairs(data, HELD_OUT, rng)
        teacher = MultiObjectiveTeacher(WEIGHTS, PAPER_OBJECTIVES, mention="reasons",
                                        highlight_fraction=0.0, text=False, seed=seed)
        answers = [teacher.compare(Comparison(segs[0, i], segs[1, i], features=PAPER_OBJECTIVES,
                                              context={"vector_rewards": vecs[:, i].tolist()}))
                   for i in range(args.labels)]
        held_R = held_vecs.sum(axis=2)  # (2, n, k)
        for inherit in (True, False):
            learner = MOSAIC("MlpPolicy", make_mosaic_env(ENV_ID, WEIGHTS), teacher,
                             features=PAPER_OBJECTIVES, inherit_mu=inherit, use_text=False,
                             policy_kwargs={"net_arch": [8]}, reward_hidden=(8,), seed=seed)
            labels = np.array([[np.nan if lab is None else lab
                                for lab in learner._answer_labels(a)[0]] for a in answers])
            start = time.perf_counter()
            predicted = np.zeros((2, HELD_OUT, k))
            sizes = []
            for i in range(k):
                keep = ~np.isnan(labels[:, i])
                sizes.append(int(keep.sum()))
                model = RewardEnsemble(dim, hidden_sizes=(64, 64), precision="float32",
                                       seed=seed * 10 + i)
                if keep.any():
                    model.train(segs[0][keep], segs[1][keep], labels[keep, i], max_epochs=50)
                for s in (0, 1):
                    predicted[s, :, i] = model.segment_returns(held_segs[s]).mean(axis=0)
            better = (goodness * (held_R[1] - held_R[0])) > 0  # (n, k)
            strict = (held_R[1] - held_R[0]) != 0
            correct = (predicted[1] > predicted[0]) == better
            objective_acc = float(np.mean([correct[strict[:, i], i].mean() for i in range(k)]))
            w = np.abs(WEIGHTS) / np.abs(WEIGHTS).sum()
            utility = held_R @ WEIGHTS  # (2, n)
            r_omega = predicted @ w
            u_strict = utility[1] != utility[0]
            utility_acc = float(np.mean(((r_omega[1] > r_omega[0]) == (utility[1] > utility[0])
                                         )[u_strict]))
            rows.append({"condition": "inherit_mu" if inherit else "no_inheritance",
                         "seed": seed, "labels": args.labels,
                         "objective_accuracy": objective_acc, "utility_accuracy": utility_acc,
                         "labels_per_objective": float(np.mean(sizes)),
                         "seconds": time.perf_counter() - start})
            print(rows[-1], flush=True)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    with args.out.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    print("\n| condition | labels per objective | objective accuracy | utility accuracy |")
    print("|---|---|---|---|")
    for name in ("inherit_mu", "no_inheritance"):
        sel = [r for r in rows if r["condition"] == name]
        cells = []
        for key in ("labels_per_objective", "objective_accuracy", "utility_accuracy"):
            mean, half = mean_ci(np.array([r[key] for r in sel]))
            cells.append(f"{float(mean):.3f} ± {float(half):.3f}")
        print(f"| {name} | " + " | ".join(cells) + " |")
    print(f"\nwrote {args.out}")


if __name__ == "__main__":
    main()
