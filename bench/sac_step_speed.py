#!/usr/bin/env python
"""SAC's training step alone, FastSAC's against SB3's with the same policy, in one process.

    taskset -c 0 python bench/sac_step_speed.py [--tasks buttonpress pendulum] [--repeats 21]
        [--steps 10] [--precisions float32 [bfloat16]] [--compare-kernels]
        [--out bench/results/sac_step_speed.csv]

Times ``model.train(1, batch_size)`` (one gradient step, as ``learn`` calls it once per env step)
on a replay buffer filled by ``learning_starts`` random steps; the env, action sampling and
SB3's loop are left out (``bench/sac_speed.py`` times whole ``learn`` calls). One torch thread.
The paths are timed in turns, ``--steps`` updates each, ``--repeats`` times, in alternating
order (A B, B A, ...), so load from other processes hits both alike; the ratio is taken per
turn and its median reported. ``--compare-kernels`` adds FastSAC float32 with oneDNN's fused
linear + ReLU in its hidden layers (the fast step before ``agents.common.relu_mlp`` kept
``addmm`` + ReLU for float32).

- ``buttonpress``: Meta-world button-press-v3 with B-Pref's SAC as
  ``configs/pebble_buttonpress_100k.yaml`` sets it (``bpref_sac_kwargs("metaworld")``:
  3 x 256, batch 512, alpha from 0.1 at learning rate 1e-4, the target every 2 updates,
  ``BPrefSACPolicy``'s tanh-bounded log-std). SB3's step is ``FastSAC(core="sb3")``, i.e.
  SB3's ``SAC.train`` on the same policy (SB3 counts the target interval within a call, so
  with one update per call it moves the target every update: about 0.3 % of its step).
- ``pendulum``: Pendulum-v1, SB3's ``MlpPolicy`` (256 x 256, batch 256): SB3's own ``SAC``
  beside ``FastSAC``, for reference.

bfloat16 is timed where asked, or by default where the CPU multiplies it in hardware
(:func:`agents.common.fast_sac.cpu_has_bfloat16`).
"""

from __future__ import annotations

import argparse
import csv
import os
import platform
import statistics
import sys
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))


@dataclass(frozen=True)
class Case:
    """One benchmark case: the env, the policy's name and the SAC keyword arguments."""

    task: str
    policy: str
    make: Callable[[], object]
    kwargs: dict
    bpref: bool


def _buttonpress():
    import gymnasium as gym
    import metaworld  # noqa: F401

    return gym.make("Meta-World/MT1", env_name="button-press-v3", seed=0)


def _pendulum():
    import gymnasium as gym

    return gym.make("Pendulum-v1")


def cases() -> dict[str, Case]:
    """The benchmark cases by name."""
    from agents.common.bpref_sac import BPREF_LOG_STD_BOUNDS, bpref_sac_kwargs

    bpref = {**bpref_sac_kwargs("metaworld"), "log_std_bounds": BPREF_LOG_STD_BOUNDS}
    return {
        "buttonpress": Case("button-press-v3", "B-Pref (BPrefSACPolicy)", _buttonpress, bpref,
                            True),
        "pendulum": Case("Pendulum-v1", "SB3 MlpPolicy", _pendulum,
                         {"batch_size": 256, "learning_starts": 512,
                          "policy_kwargs": {"net_arch": [256, 256]}}, False),
    }


def build(case: Case, path: str, precision: str = "float32"):
    """A model of ``case`` on ``path`` ("sb3" or "fast"), its buffer filled, warmed up."""
    from stable_baselines3 import SAC

    from agents.common.fast_sac import FastSAC

    kwargs = {**case.kwargs, "buffer_size": 100_000, "seed": 0, "verbose": 0}
    env = case.make()
    if path == "sb3" and not case.bpref:
        model = SAC("MlpPolicy", env, **kwargs)
    else:
        model = FastSAC("MlpPolicy", env, core=path, precision=precision, **kwargs)
        assert model.uses_fast_step == (path == "fast")
    model.learn(model.learning_starts)  # random steps only: no update yet
    for _ in range(3):
        model.train(1, model.batch_size)
    return model


def networks(model) -> str:
    """The actor's hidden widths, e.g. "256x256"."""
    return "x".join(str(m.out_features) for m in model.actor.latent_pi if hasattr(m, "weight"))


FUSED = " (oneDNN fused float32)"
"""Suffix of a path whose float32 layers run oneDNN's fused linear + ReLU (the step before)."""


def time_turns(models: dict[str, object], repeats: int, steps: int) -> list[dict]:
    """Seconds of ``steps`` one-update ``train`` calls per path, in alternating order."""
    import torch

    from agents.common import relu_mlp

    default = relu_mlp.FUSED_DTYPES
    rows = []
    names = list(models)
    for repeat in range(repeats):
        for name in names if repeat % 2 == 0 else names[::-1]:
            model = models[name]
            relu_mlp.FUSED_DTYPES = default | {torch.float32} if name.endswith(FUSED) else default
            start = time.perf_counter()
            for _ in range(steps):
                model.train(1, model.batch_size)
            seconds = time.perf_counter() - start
            rows.append({"path": name, "repeat": repeat, "steps": steps, "seconds": seconds,
                         "steps_per_s": steps / seconds})
    relu_mlp.FUSED_DTYPES = default
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    all_cases = cases()
    parser.add_argument("--tasks", nargs="+", choices=sorted(all_cases),
                        default=["buttonpress", "pendulum"])
    parser.add_argument("--repeats", type=int, default=21)
    parser.add_argument("--steps", type=int, default=10, help="updates per turn")
    parser.add_argument("--precisions", nargs="+", choices=["float32", "bfloat16"], default=None,
                        help="fast-step precisions (default: float32, and bfloat16 where the "
                             "CPU has it in hardware)")
    parser.add_argument("--compare-kernels", action="store_true",
                        help="also time FastSAC float32 with oneDNN's fused linear + ReLU "
                             "(the step before it kept addmm + ReLU for float32)")
    parser.add_argument("--out", type=Path, default=HERE / "results" / "sac_step_speed.csv")
    args = parser.parse_args()
    import torch

    from agents.common.fast_sac import cpu_has_bfloat16

    torch.set_num_threads(1)
    warnings.filterwarnings("ignore")
    precisions = args.precisions or (["float32", "bfloat16"] if cpu_has_bfloat16()
                                     else ["float32"])
    if args.compare_kernels:
        precisions = [*precisions, "float32" + FUSED]
    cpu = _cpu_name()
    affinity = sorted(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else []
    print(f"SAC training step (train(1) on a filled buffer), torch {torch.__version__}, "
          f"{cpu}, cores {affinity}, 1 thread, load {os.getloadavg()[0]:.2f}; {args.repeats} "
          f"alternating turns of {args.steps} updates per path\n")
    print("| task | policy | networks, batch | SB3 step steps/s | " +
          " | ".join(f"FastSAC {p} steps/s | {p} / SB3 (median of turns)" for p in precisions)
          + " |")
    print("|---|---|---|---|" + "---|---|" * len(precisions))
    rows, summary, kernel_notes = [], [], []
    for name in args.tasks:
        case = all_cases[name]
        models = {"sb3": build(case, "sb3")}
        for p in precisions:
            models[f"fast {p}"] = build(case, "fast", p.removesuffix(FUSED))
        turns = time_turns(models, args.repeats, args.steps)
        arch = networks(models["sb3"])
        batch = models["sb3"].batch_size
        for row in turns:
            rows.append({"task": case.task, "policy": case.policy, "networks": arch,
                         "batch": batch, **row, "cpu": cpu, "torch": torch.__version__})
        by_path = {k: [r for r in turns if r["path"] == k] for k in models}
        sb3_sps = statistics.median(r["steps_per_s"] for r in by_path["sb3"])
        cells = []
        for p in precisions:
            fast = by_path[f"fast {p}"]
            ratios = [f["steps_per_s"] / s["steps_per_s"]
                      for f, s in zip(fast, by_path["sb3"], strict=True)]
            fast_sps = statistics.median(r["steps_per_s"] for r in fast)
            ratio = statistics.median(ratios)
            q1, _, q3 = statistics.quantiles(ratios, n=4)
            cells.append(f"{fast_sps:.1f} | {ratio:.2f}x (IQR {q1:.2f}-{q3:.2f})")
            summary.append({"task": case.task, "policy": case.policy, "networks": arch,
                            "batch": batch, "precision": p, "sb3_steps_per_s": sb3_sps,
                            "fast_steps_per_s": fast_sps, "median_ratio": ratio,
                            "ratio_q1": q1, "ratio_q3": q3, "turns": args.repeats,
                            "steps_per_turn": args.steps, "cpu": cpu,
                            "torch": torch.__version__})
        print(f"| {case.task} | {case.policy} | {arch}, {batch} | {sb3_sps:.1f} | "
              + " | ".join(cells) + " |", flush=True)
        if args.compare_kernels:
            kept = zip(by_path["fast float32"], by_path["fast float32" + FUSED], strict=True)
            ratios = [a["steps_per_s"] / b["steps_per_s"] for a, b in kept]
            q1, _, q3 = statistics.quantiles(ratios, n=4)
            kernel_notes.append(f"{case.task}: float32 addmm + ReLU / oneDNN fused, per turn: "
                                f"median {statistics.median(ratios):.3f}x (IQR {q1:.3f}-{q3:.3f})")
            summary.append({**summary[-1], "precision": "float32 addmm / fused",
                            "sb3_steps_per_s": float("nan"),
                            "fast_steps_per_s": float("nan"),
                            "median_ratio": statistics.median(ratios), "ratio_q1": q1,
                            "ratio_q3": q3})
    for note in kernel_notes:
        print(note)
    print(f"\nload average at end {os.getloadavg()[0]:.2f} (1 min)")
    write_csv(args.out, rows)
    write_csv(args.out.with_name(args.out.stem + "_summary.csv"), summary)


def write_csv(path: Path, rows: list[dict]) -> None:
    """Write ``rows`` (dicts with the same keys) to ``path`` with a header; say so."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    print(f"wrote {path}")


def _cpu_name() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


if __name__ == "__main__":
    main()
