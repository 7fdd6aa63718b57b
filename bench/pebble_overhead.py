#!/usr/bin/env python
"""Overhead of PEBBLE over the plain SB3 SAC it wraps: same env, steps and network sizes.

    python bench/pebble_overhead.py [--schedule paper|dense] [--precision auto|float32|bfloat16]
                                    [--metaworld] [--sac-core fast|sb3]
                                    [--sac-precision float32|bfloat16]
                                    [--reward-update full|bounded] [--reward-minibatches 100]

Both runs go at the same time in two processes (one torch thread each), so load from other
programs on the machine hits both alike. REDUCED budgets (stated in the output), Pendulum-v1,
SAC 256x256 and a 3 x 256 reward ensemble with PEBBLE's defaults (up to 50 epochs per update),
1,000 seed steps and 1,000 pre-training steps (the paper: 9,000), then

- ``paper`` (default): the feedback interval of the paper's Meta-world runs, 50 queries every
  5,000 steps; 12,000 steps, three rounds, 150 labels.
- ``dense``: a stress case, 50 queries every 500 steps; 3,000 steps, three rounds, 150 labels
  (ten times the paper's feedback density).

PEBBLE's time is broken down by part so that the reward-learning cost (which grows with the
labels) can be told apart from the per-step bookkeeping. ``--metaworld`` measures steps/s of
PEBBLE and SAC on Meta-world button-press-v3 with the paper's networks (900 steps, 300 of them
random), times one reward minibatch there, and projects the wall time of the paper's full
1M-step schedule (a round of 50 every 5,000 steps, 10 epochs per round at most, as its scripts),
with the paper's full retrain and with ``reward_update="bounded"`` (at most
``--reward-minibatches`` minibatches per round).

The SAC baseline and PEBBLE use the same SAC core (``--sac-core``, default the fast one, and
``--sac-precision``), so the ratio is PEBBLE's own overhead.
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import os
import sys
import time
from collections import defaultdict
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))


def _make(env_id: str):
    import gymnasium as gym

    if env_id.startswith("Meta-World"):
        import metaworld  # noqa: F401

        return gym.make(env_id, env_name="button-press-v3", seed=0)
    return gym.make(env_id)


def _sac_kwargs(args: argparse.Namespace) -> dict:
    return dict(
        learning_starts=args.learning_starts,
        batch_size=args.batch_size,
        buffer_size=args.steps,
        policy_kwargs={"net_arch": args.net_arch},
        seed=0,
        verbose=0,
    )


def run(job: tuple) -> dict:
    kind, env_id, args = job
    import tempfile

    import torch

    torch.set_num_threads(1)
    from stable_baselines3.common.callbacks import BaseCallback

    class MarkTrainingStart(BaseCallback):
        """Notes when the random seed steps end, for the steps/s of the training phase."""

        def _on_step(self) -> bool:
            if self.num_timesteps == args.learning_starts:
                marks["train_start"] = time.perf_counter()
            return True

    marks: dict[str, float] = {}
    env = _make(env_id)
    if kind == "sac":
        from agents.common.fast_sac import FastSAC

        model = FastSAC("MlpPolicy", env, core=args.sac_core, precision=args.sac_precision,
                        **_sac_kwargs(args))
        start = time.perf_counter()
        model.learn(args.steps, callback=MarkTrainingStart())
        end = time.perf_counter()
        return {"kind": kind, "seconds": end - start, "parts": {},
                "train_sps": (args.steps - args.learning_starts) / (end - marks["train_start"])}

    import agents.common.preference_learner as base
    import agents.pebble as P
    from agents.common.reward_models import RewardEnsemble
    from oracles import RecordingTeacher, ScriptedTeacher

    parts: dict[str, float] = defaultdict(float)

    def timed(name, fn):
        def wrapper(*a, **k):
            t = time.perf_counter()
            try:
                return fn(*a, **k)
            finally:
                parts[name] += time.perf_counter() - t

        return wrapper

    P.PEBBLE._intrinsic_reward = timed("k-NN intrinsic reward", P.PEBBLE._intrinsic_reward)
    P.PEBBLE._transition_reward = timed("reward of each new step", P.PEBBLE._transition_reward)
    RewardEnsemble.train = timed("reward training", RewardEnsemble.train)
    base.relabel_replay_buffer = timed("relabelling", base.relabel_replay_buffer)
    base.select_queries = timed("query selection", base.select_queries)
    base.sample_segment_pairs = timed("segment sampling", base.sample_segment_pairs)
    RecordingTeacher.compare = timed("teacher + label store", RecordingTeacher.compare)
    with tempfile.TemporaryDirectory() as tmp:
        model = P.PEBBLE(
            "MlpPolicy", env,
            RecordingTeacher(ScriptedTeacher("oracle", rng=0), Path(tmp) / "labels.sqlite"),
            max_feedback=args.max_feedback,
            reward_batch=args.reward_batch, num_interact=args.num_interact,
            unsup_steps=args.unsup_steps, reward_precision=args.precision,
            sac_core=args.sac_core, sac_precision=args.sac_precision,
            reward_update=args.reward_update, reward_minibatches=args.reward_minibatches,
            **_sac_kwargs(args),
        )
        start = time.perf_counter()
        model.learn(args.steps, callback=MarkTrainingStart())
        end = time.perf_counter()
    return {"kind": kind, "seconds": end - start, "parts": dict(parts), "labels": model.feedback,
            "train_sps": (args.steps - args.learning_starts) / (end - marks["train_start"]),
            "train_dtype": model.reward_model.train_dtype,
            "minibatch_s": _minibatch_seconds(_obs_act_dim(env), args.precision)}


def _obs_act_dim(env) -> int:
    from gymnasium import spaces

    return spaces.flatdim(env.observation_space) + spaces.flatdim(env.action_space)


def _minibatch_seconds(input_dim: int, precision: str, pairs: int = 1280) -> float:
    """Seconds per reward-training minibatch (128 pairs of 50 steps, 3 x 256 members)."""
    import numpy as np

    from agents.common.reward_models import RewardEnsemble

    rng = np.random.default_rng(0)
    seg = rng.normal(size=(2, pairs, 50, input_dim)).astype(np.float32)
    mu = (rng.random(pairs) < 0.5).astype(np.float32)
    model = RewardEnsemble(input_dim, seed=0, precision=precision)  # type: ignore[arg-type]
    model.train(seg[0, :128], seg[1, :128], mu[:128], max_epochs=1)  # warm-up
    start = time.perf_counter()
    model.train(seg[0], seg[1], mu, max_epochs=1, target_accuracy=2.0)
    return (time.perf_counter() - start) / (pairs // 128)


def _child(job: tuple, queue) -> None:
    queue.put(run(job))


def compare(env_id: str, args: argparse.Namespace) -> tuple[dict, dict]:
    """Run SAC and PEBBLE at the same time, one process each."""
    ctx = mp.get_context("fork")
    queue = ctx.Queue()
    procs = [ctx.Process(target=_child, args=((k, env_id, args), queue)) for k in ("sac", "pebble")]
    for p in procs:
        p.start()
    results = {r["kind"]: r for r in (queue.get() for _ in procs)}
    for p in procs:
        p.join()
    return results["sac"], results["pebble"]


SCHEDULES = {
    "paper": {"steps": 12000, "num_interact": 5000},
    "dense": {"steps": 3000, "num_interact": 500},
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--schedule", choices=sorted(SCHEDULES), default="paper")
    parser.add_argument("--precision", choices=["auto", "float32", "bfloat16"], default="auto")
    parser.add_argument("--steps", type=int, help="env steps (default: the schedule's)")
    parser.add_argument("--learning-starts", type=int, default=1000)
    parser.add_argument("--unsup-steps", type=int, default=1000)
    parser.add_argument("--num-interact", type=int, help="default: the schedule's")
    parser.add_argument("--reward-batch", type=int, default=50)
    parser.add_argument("--max-feedback", type=int, default=150)
    parser.add_argument("--batch-size", type=int, default=256)
    parser.add_argument("--net-arch", type=int, nargs="+", default=[256, 256])
    parser.add_argument("--metaworld", action="store_true")
    parser.add_argument("--mw-steps", type=int, default=900)
    parser.add_argument("--sac-core", choices=["fast", "sb3"], default="fast")
    parser.add_argument("--sac-precision", choices=["float32", "bfloat16"], default="float32")
    parser.add_argument("--reward-update", choices=["full", "bounded"], default="full")
    parser.add_argument("--reward-minibatches", type=int, default=100)
    args = parser.parse_args()
    for key, value in SCHEDULES[args.schedule].items():
        if getattr(args, key) is None:
            setattr(args, key, value)

    sac, pebble = compare("Pendulum-v1", args)
    print(f"PEBBLE vs SAC overhead on Pendulum-v1, {args.schedule} schedule (REDUCED budget: "
          f"{args.steps} steps, SAC {'x'.join(map(str, args.net_arch))}, batch "
          f"{args.batch_size}, {args.learning_starts} seed + {args.unsup_steps} pre-training "
          f"steps, {pebble['labels']} queries, {args.reward_batch} every {args.num_interact} "
          f"steps; reward training in {pebble['train_dtype']} (precision={args.precision}), "
          f"reward_update={args.reward_update}; SAC core {args.sac_core} "
          f"({args.sac_precision}) in both; run side by side on {os.cpu_count()} cores, load "
          f"average {os.getloadavg()[0]:.2f})\n")
    print("| run | wall [s] | steps/s (all) | steps/s (after random steps) |")
    print("|---|---|---|---|")
    for r, name in ((sac, f"SAC ({args.sac_core} core)"), (pebble, "PEBBLE")):
        print(f"| {name} | {r['seconds']:.1f} | {args.steps / r['seconds']:.1f} | "
              f"{r['train_sps']:.1f} |")
    ratio = pebble["seconds"] / sac["seconds"]
    print(f"\nratio PEBBLE / SAC: {ratio:.3f} (target <= 1.15)")
    reward_learning = sum(
        v for k, v in pebble["parts"].items()
        if k in ("reward training", "relabelling", "query selection", "segment sampling",
                 "teacher + label store")
    )
    per_step = pebble["seconds"] - reward_learning
    print(f"ratio without the feedback rounds (per-step bookkeeping only): "
          f"{per_step / sac['seconds']:.3f}\n")
    print("| PEBBLE part | seconds | share of PEBBLE wall |")
    print("|---|---|---|")
    for k, v in sorted(pebble["parts"].items(), key=lambda kv: -kv[1]):
        print(f"| {k} | {v:.2f} | {v / pebble['seconds']:.1%} |")

    if args.metaworld:
        mw = argparse.Namespace(**{**vars(args), "steps": args.mw_steps, "learning_starts": 300,
                                   "unsup_steps": 300, "num_interact": 5000, "reward_batch": 50,
                                   "max_feedback": 50, "batch_size": 512,
                                   "net_arch": [256, 256, 256]})
        sac, pebble = compare("Meta-World/MT1", mw)
        print(f"\nMeta-world button-press-v3, paper networks (SAC 256x256x256, batch 512, "
              f"reward 3 x 256), {mw.steps} steps ({mw.learning_starts} random), one feedback "
              f"round of 50; steps/s of the training phase (after the random steps):")
        print("| run | steps/s | hours per 1M steps |")
        print("|---|---|---|")
        for r, name in ((sac, f"SAC ({args.sac_core} core)"), (pebble, "PEBBLE")):
            sps = r["train_sps"]
            print(f"| {name} | {sps:.1f} | {1e6 / sps / 3600:.0f} |")
        project_paper_run(sac, pebble, max_feedback=10000)
        project_paper_run(sac, pebble, max_feedback=10000, bound=args.reward_minibatches)


def project_paper_run(sac: dict, pebble: dict, max_feedback: int, steps: int = 1_000_000,
                      first: int = 10_000, interval: int = 5000, batch: int = 50,
                      epochs: int = 10, bound: int | None = None) -> None:
    """Print the projected wall time of the paper's Meta-world schedule from measured rates.

    Reward training is costed as if every round ran all ``epochs`` (an upper bound: a round
    stops early once the training accuracy passes 0.97), or ``bound`` minibatches per round
    (``reward_update="bounded"``).
    """
    import math

    rounds = 1 + (steps - first) // interval
    minibatches = sum(
        min(epochs * math.ceil(min(batch * r, max_feedback) / 128), bound or math.inf)
        for r in range(1, rounds + 1)
    )
    sac_h = steps / sac["train_sps"] / 3600
    step_h = steps / pebble["train_sps"] / 3600
    reward_h = minibatches * pebble["minibatch_s"] / 3600
    mode = f"bounded, <= {bound} minibatches per round" if bound else "full retrain"
    print(f"\nProjected paper schedule, {mode} (1M steps, {rounds} rounds of {batch}, up to "
          f"{max_feedback} labels, <= {epochs} epochs per round; one reward minibatch = "
          f"{pebble['minibatch_s'] * 1e3:.0f} ms in {pebble['train_dtype']}): SAC {sac_h:.1f} h, "
          f"PEBBLE {step_h:.1f} h of steps + {reward_h:.1f} h of reward training "
          f"= {(step_h + reward_h) / sac_h:.2f}x SAC")


if __name__ == "__main__":
    main()
