#!/usr/bin/env python
"""Steps per second of the learners on CUDA beside the CPU, in one process.

    python bench/gpu_speed.py [--steps 1500] [--learners fast_sac pebble]

Each learner is built with the same seed and the PEBBLE paper's networks (SAC 256x256, batch
256, Pendulum-v1; one gradient step per env step), then trained for ``--steps`` env steps on
each device after a warm-up of ``learning_starts`` steps; the table gives env steps per second
of the trained part (the warm-up excluded) and the ratio CUDA / CPU. ``bench/gpu_check.sh``
runs it after the CUDA tests; without CUDA it prints the CPU row only.
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

WARMUP = 300
"""Random steps before the first update (``learning_starts``); not timed."""


def _build(learner: str, device: str, tmp: Path):
    import gymnasium as gym

    kwargs = dict(learning_starts=WARMUP, batch_size=256, seed=0, verbose=0, device=device,
                  policy_kwargs={"net_arch": [256, 256]})
    env = gym.make("Pendulum-v1")
    if learner == "fast_sac":
        from agents.common.fast_sac import FastSAC

        return FastSAC("MlpPolicy", env, **kwargs)
    from agents import PEBBLE
    from oracles import ScriptedTeacher

    return PEBBLE("MlpPolicy", env, ScriptedTeacher("oracle", rng=0), unsup_steps=WARMUP,
                  num_interact=1000, reward_batch=20, max_feedback=200, **kwargs)


def _steps_per_second(learner: str, device: str, steps: int, tmp: Path) -> float:
    import torch as th

    model = _build(learner, device, tmp)
    model.learn(WARMUP)
    if device == "cuda":
        th.cuda.synchronize()
    start = time.perf_counter()
    model.learn(steps, reset_num_timesteps=False)
    if device == "cuda":
        th.cuda.synchronize()
    return steps / (time.perf_counter() - start)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=1500)
    parser.add_argument("--learners", nargs="+", default=["fast_sac", "pebble"],
                        choices=["fast_sac", "pebble"])
    args = parser.parse_args(argv)
    import tempfile

    import torch as th

    devices = ["cpu", "cuda"] if th.cuda.is_available() else ["cpu"]
    name = th.cuda.get_device_name() if th.cuda.is_available() else "no CUDA device"
    print(f"torch {th.__version__}, {name}, {th.get_num_threads()} CPU threads")
    print(f"| learner | {' | '.join(d + ' steps/s' for d in devices)} | cuda / cpu |")
    print(f"|---|{'---|' * len(devices)}---|")
    with tempfile.TemporaryDirectory() as tmp, warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for learner in args.learners:
            rates = {d: _steps_per_second(learner, d, args.steps, Path(tmp)) for d in devices}
            ratio = f"{rates['cuda'] / rates['cpu']:.2f}" if "cuda" in rates else "-"
            cells = " | ".join(f"{rates[d]:.0f}" for d in devices)
            print(f"| {learner} | {cells} | {ratio} |", flush=True)


if __name__ == "__main__":
    main()
