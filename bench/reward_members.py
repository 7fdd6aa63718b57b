#!/usr/bin/env python
"""Reward fits with the members batched into one pass against one after another, same run.

    python bench/reward_members.py [--answers 10 100 1000] [--hidden 32,32 64,64,64]
        [--kinds comparison choice] [--epochs 10] [--repeats 3] [--no-ladder]
        [--out bench/results/reward_members.csv]

Set-up: Pendulum-v1's rows (D = 4: observation and action) and the reward-learning ladder's
segments (T = 25), random rows labelled by a linear true reward; 3 members, minibatches of 64,
Adam at 3e-4, float32. A fit is ``RewardEnsemble.train`` for comparisons (PEBBLE's path) and
``train_feedback`` for best-of-4 choices, ``--epochs`` epochs with no early stop, so both paths
take the same steps. Each (kind, hidden, answers) fits ``member_pass="sequential"`` and
``"batched"`` in turns (A B A B ...) ``--repeats`` times from the same seed; the ratio is the
median over repeats of sequential seconds / batched seconds, so load from other processes
falls on both. ``max_dpred`` is the largest difference of the two fits' predictions over 2,000
rows.

The ladder rows (``--no-ladder`` leaves them out) fit 1,000 answers with the reward settings of
``configs/reward_learning_converged.yaml`` (hidden [32, 32], batch 64, to training accuracy
0.97 or 2,000 minibatches / 1,000 epochs), on these synthetic answers, not the ladder's pools:
the wall time of one fit of that config's cell at 1,000 answers, before (sequential) and
after (batched).

Pinned to one core (``taskset -c 1``, one torch thread): run it as
``taskset -c 1 python bench/reward_members.py``.
"""

from __future__ import annotations

import argparse
import os
import platform
import time
from pathlib import Path

import numpy as np
import torch as th

from agents.common.reward_models import RewardEnsemble, SegmentFeedback
from prefenvs.experiments.runs import write_csv

D, T, BATCH, MEMBERS = 4, 25, 64, 3


def answers(kind: str, n: int, seed: int = 0) -> SegmentFeedback:
    """n answers of ``kind`` (comparison or best-of-4 choice) on random rows."""
    rng = np.random.default_rng(seed)
    w = rng.normal(size=D)
    S = 2 if kind == "comparison" else 4
    segs = rng.normal(size=(n, S, T, D)).astype(np.float32)
    returns = (segs @ w).sum(-1)
    if kind == "comparison":
        return SegmentFeedback(kind, segs, (returns[:, 1] > returns[:, 0]).astype(np.float32))
    return SegmentFeedback(kind, segs, returns.argmax(1))


def fit(fb: SegmentFeedback, hidden: tuple[int, ...], member_pass: str,
        **settings) -> tuple[float, RewardEnsemble, int, str]:
    """(seconds, model, minibatches, stop) of one fit from seed 0."""
    model = RewardEnsemble(D, n_members=MEMBERS, hidden_sizes=hidden, precision="float32",
                           seed=0, member_pass=member_pass)
    start = time.perf_counter()
    if fb.kind == "comparison":
        result = model.train(fb.segments[:, 0], fb.segments[:, 1], fb.labels,
                             batch_size=BATCH, **settings)
    else:
        result = model.train_feedback([fb], batch_size=BATCH, **settings)
    return time.perf_counter() - start, model, result.minibatches, result.stopped


def compare(fb: SegmentFeedback, hidden: tuple[int, ...], repeats: int,
            **settings) -> dict[str, object]:
    """Both paths in turns; medians and the median paired ratio."""
    times: dict[str, list[float]] = {"sequential": [], "batched": []}
    models, steps, stops = {}, {}, {}
    for _ in range(repeats):
        for path in ("sequential", "batched"):
            seconds, models[path], steps[path], stops[path] = fit(fb, hidden, path, **settings)
            times[path].append(seconds)
    rows = np.random.default_rng(1).normal(size=(2000, D)).astype(np.float32)
    dpred = float(np.abs(models["sequential"].predict(rows, members=True)
                         - models["batched"].predict(rows, members=True)).max())
    ratio = np.median(np.array(times["sequential"]) / np.array(times["batched"]))
    return {
        "seq_s": float(np.median(times["sequential"])), "bat_s": float(np.median(times["batched"])),
        "ratio": float(ratio), "seq_steps": steps["sequential"], "bat_steps": steps["batched"],
        "seq_stop": stops["sequential"], "bat_stop": stops["batched"], "max_dpred": dpred,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--answers", type=int, nargs="+", default=[10, 100, 1000])
    parser.add_argument("--hidden", nargs="+", default=["32,32", "64,64,64"])
    parser.add_argument("--kinds", nargs="+", default=["comparison", "choice"])
    parser.add_argument("--epochs", type=int, default=10)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--no-ladder", action="store_true")
    parser.add_argument("--out", type=Path, default=Path("bench/results/reward_members.csv"))
    args = parser.parse_args()
    th.set_num_threads(1)
    cpu = platform.processor() or platform.machine()
    affinity = sorted(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else []
    out_rows = []
    cases = [("fixed", kind, tuple(int(h) for h in hidden.split(",")), n)
             for kind in args.kinds for hidden in args.hidden for n in args.answers]
    if not args.no_ladder:
        cases += [("ladder", kind, (32, 32), 1000) for kind in args.kinds]
    print(f"{'case':7s} {'kind':10s} {'hidden':10s} {'answers':>7s} {'steps':>6s} "
          f"{'seq fits/s':>10s} {'bat fits/s':>10s} {'ratio':>6s} {'max_dpred':>9s}")
    for case, kind, hidden, n in cases:
        fb = answers(kind, n)
        if case == "fixed":
            settings = {"max_epochs": args.epochs, "target_accuracy": 1.1}
        else:  # configs/reward_learning_converged.yaml's reward section
            settings = {"max_epochs": 1000, "target_accuracy": 0.97, "max_minibatches": 2000}
        res = compare(fb, hidden, args.repeats if case == "fixed" else 2, **settings)
        row = {"case": case, "kind": kind, "hidden": "x".join(map(str, hidden)), "answers": n,
               "members": MEMBERS, "batch_size": BATCH, "segment_len": T, "input_dim": D,
               **res, "seq_fits_per_s": 1 / res["seq_s"], "bat_fits_per_s": 1 / res["bat_s"],
               "threads": 1, "cpu_affinity": " ".join(map(str, affinity)), "cpu": cpu,
               "torch": th.__version__}
        out_rows.append(row)
        print(f"{case:7s} {kind:10s} {row['hidden']:10s} {n:7d} {res['seq_steps']:6d} "
              f"{row['seq_fits_per_s']:10.2f} {row['bat_fits_per_s']:10.2f} "
              f"{res['ratio']:6.2f} {res['max_dpred']:9.1e}", flush=True)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    write_csv(args.out, out_rows)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
