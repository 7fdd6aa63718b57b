#!/usr/bin/env python
"""Where SAC's time goes on this CPU, and how fast the fast core is: SB3's SAC beside FastSAC.

    python bench/sac_speed.py [--tasks pendulum hopper buttonpress] [--threads 1 2]
                              [--rounds 4] [--chunk 100] [--no-split]
                              [--csv bench/results/sac_speed.csv]

For each task, SB3's SAC as it is (the anchor), :class:`agents.common.fast_sac.FastSAC` in float32
and FastSAC in bfloat16 are built with the same seed, networks, batch and one gradient step per
env step, and then trained in turns, ``--chunk`` steps each, ``--rounds`` times, in one process:
load from other programs on the machine hits all of them alike, so the ratios hold under load
(the load average is printed). Networks: the PEBBLE paper's (SAC 256x256, batch 256 for the
DeepMind-Control-like tasks; 256x256x256, batch 512 for Meta-world, as
``configs/pebble_metaworld.yaml``).

- ``pendulum``: Pendulum-v1.
- ``hopper``: mo-hopper-v5 through ``make_mosaic_env`` with w = (1, 0, 1e-3) (Hopper-v5's reward).
- ``buttonpress``: Meta-world button-press-v3 (``Meta-World/MT1``), the env under
  ``prefenvs/MO-ButtonPress-v0``.

The split (SB3's SAC, one thread) times env steps, action sampling, buffer writes, the SB3 loop
around them, and inside the gradient step a line-by-line copy of SB3 2.9.2's ``SAC.train`` with
timers (its total is printed beside the real ``train``'s). The floor is the FLOPs of one
update's matrix products (the fast step's, which skips the critic weight gradients SB3 computes
in the actor loss) over the measured matmul throughput at the networks' main shape, plus the
env step.

``--csv PATH`` also writes what it prints: PATH the steps/s of each implementation and their
ratios to SB3 (one row per task and thread count), ``PATH_split.csv`` the split (milliseconds
per env step and share, per part) and ``PATH_floor.csv`` the floor (per arithmetic), each with
the CPU, torch's version and the load average at start and end.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
import warnings
from collections import defaultdict
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(HERE))


@dataclass(frozen=True)
class Task:
    """One benchmark task: how to make its env and the paper's networks for it."""

    name: str
    make: Callable[[], object]
    net_arch: tuple[int, ...]
    batch_size: int


def _pendulum():
    import gymnasium as gym

    return gym.make("Pendulum-v1")


def _hopper():
    import prefenvs  # noqa: F401
    from prefenvs.envs.multi_objective import make_mosaic_env

    return make_mosaic_env("mo-hopper-v5", [1.0, 0.0, 1e-3])


def _buttonpress():
    import gymnasium as gym
    import metaworld  # noqa: F401

    return gym.make("Meta-World/MT1", env_name="button-press-v3", seed=0)


TASKS = {
    "pendulum": Task("Pendulum-v1", _pendulum, (256, 256), 256),
    "hopper": Task("mo-hopper-v5 (w.r)", _hopper, (256, 256), 256),
    "buttonpress": Task("button-press-v3", _buttonpress, (256, 256, 256), 512),
}

KINDS = ("SB3 SAC", "FastSAC float32", "FastSAC bfloat16")
CSV_NAMES = {"SB3 SAC": "sb3_steps_per_s", "FastSAC float32": "fast_float32_steps_per_s",
             "FastSAC bfloat16": "fast_bfloat16_steps_per_s"}
"""Each implementation's column in ``--csv``'s table."""


def build(kind: str, task: Task, seed: int = 0):
    from stable_baselines3 import SAC

    from agents.common.fast_sac import FastSAC

    kwargs = dict(
        learning_starts=2 * task.batch_size,
        batch_size=task.batch_size,
        buffer_size=100_000,
        policy_kwargs={"net_arch": list(task.net_arch)},
        seed=seed,
        verbose=0,
    )
    env = task.make()
    if kind == "SB3 SAC":
        return SAC("MlpPolicy", env, **kwargs)
    precision = "bfloat16" if "bfloat16" in kind else "float32"
    model = FastSAC("MlpPolicy", env, precision=precision, **kwargs)
    assert model.uses_fast_step
    return model


def side_by_side(task: Task, threads: int, rounds: int, chunk: int) -> dict[str, float]:
    """Steps/s of the training phase of each kind, trained in turns in this process."""
    import torch

    torch.set_num_threads(threads)
    models = {k: build(k, task) for k in KINDS}
    for m in models.values():  # random steps, then a short warm-up of the training phase
        m.learn(m.learning_starts + chunk // 4)
    seconds: dict[str, float] = defaultdict(float)
    for _ in range(rounds):
        for kind, m in models.items():
            start = time.perf_counter()
            m.learn(chunk, reset_num_timesteps=False)
            seconds[kind] += time.perf_counter() - start
    return {k: rounds * chunk / seconds[k] for k in KINDS}


# ----------------------------------------------------------------------------------- the split
def _timed(parts: dict[str, float], name: str, fn):
    def wrapper(*a, **k):
        t = time.perf_counter()
        try:
            return fn(*a, **k)
        finally:
            parts[name] += time.perf_counter() - t

    return wrapper


def timed_sb3_train(model, batch_size: int, parts: dict[str, float]) -> None:
    """One gradient step of SB3 2.9.2's ``SAC.train``, line for line, with timers.

    (gSDE, n-step discounts other than gamma and batch norm are left out: the benchmark's
    models use none of them.)
    """
    import numpy as np
    import torch as th
    from stable_baselines3.common.utils import polyak_update
    from torch.nn import functional as F

    clock = [time.perf_counter()]

    def mark(name: str) -> None:
        now = time.perf_counter()
        parts[name] += now - clock[0]
        clock[0] = now

    model.policy.set_training_mode(True)
    optimizers = [model.actor.optimizer, model.critic.optimizer, model.ent_coef_optimizer]
    model._update_learning_rate(optimizers)
    mark("train: set-up (mode, learning rate)")
    data = model.replay_buffer.sample(batch_size, env=model._vec_normalize_env)
    mark("train: replay sample")
    actions_pi, log_prob = model.actor.action_log_prob(data.observations)
    log_prob = log_prob.reshape(-1, 1)
    mark("train: actor forward (obs)")
    ent_coef = th.exp(model.log_ent_coef.detach())
    ent_coef_loss = -(model.log_ent_coef * (log_prob + model.target_entropy).detach()).mean()
    ent_loss_value = ent_coef_loss.item()
    ent_value = ent_coef.item()
    model.ent_coef_optimizer.zero_grad()
    ent_coef_loss.backward()
    mark("entropy update (loss, backward)")
    model.ent_coef_optimizer.step()
    mark("optimizer steps (3 Adam)")
    with th.no_grad():
        next_actions, next_log_prob = model.actor.action_log_prob(data.next_observations)
        next_q = th.cat(model.critic_target(data.next_observations, next_actions), dim=1)
        next_q, _ = th.min(next_q, dim=1, keepdim=True)
        next_q = next_q - ent_coef * next_log_prob.reshape(-1, 1)
        target_q = data.rewards + (1 - data.dones) * model.gamma * next_q
    mark("critic update: TD target (actor + target critics)")
    current_q = model.critic(data.observations, data.actions)
    critic_loss = 0.5 * sum(F.mse_loss(q, target_q) for q in current_q)
    critic_value = critic_loss.item()
    mark("critic update: forward + loss")
    model.critic.optimizer.zero_grad()
    critic_loss.backward()
    mark("critic update: backward")
    model.critic.optimizer.step()
    mark("optimizer steps (3 Adam)")
    q_pi = th.cat(model.critic(data.observations, actions_pi), dim=1)
    min_q_pi, _ = th.min(q_pi, dim=1, keepdim=True)
    actor_loss = (ent_coef * log_prob - min_q_pi).mean()
    actor_value = actor_loss.item()
    mark("actor update: forward (critics on pi) + loss")
    model.actor.optimizer.zero_grad()
    actor_loss.backward()
    mark("actor update: backward")
    model.actor.optimizer.step()
    mark("optimizer steps (3 Adam)")
    polyak_update(model.critic.parameters(), model.critic_target.parameters(), model.tau)
    polyak_update(model.batch_norm_stats, model.batch_norm_stats_target, 1.0)
    mark("target update (Polyak)")
    model._n_updates += 1
    model.logger.record("train/n_updates", model._n_updates, exclude="tensorboard")
    model.logger.record("train/ent_coef", np.mean([ent_value]))
    model.logger.record("train/actor_loss", np.mean([actor_value]))
    model.logger.record("train/critic_loss", np.mean([critic_value]))
    model.logger.record("train/ent_coef_loss", np.mean([ent_loss_value]))
    mark("train: logger")


def split(task: Task, steps: int) -> tuple[dict[str, float], float, float]:
    """Seconds per env step by part for SB3's SAC (one thread); also real and timed train."""
    import torch

    torch.set_num_threads(1)
    model = build("SB3 SAC", task)
    model.learn(model.learning_starts + 50)
    real: dict[str, float] = defaultdict(float)
    model.train = _timed(real, "train", model.train)
    model.learn(steps, reset_num_timesteps=False)
    parts: dict[str, float] = defaultdict(float)
    env = model.env
    env.step = _timed(parts, "env step", env.step)
    model._sample_action = _timed(parts, "action sampling", model._sample_action)
    model._store_transition = _timed(parts, "replay buffer write", model._store_transition)
    model.train = lambda gradient_steps, batch_size: timed_sb3_train(model, batch_size, parts)
    start = time.perf_counter()
    model.learn(steps, reset_num_timesteps=False)
    total = time.perf_counter() - start
    parts["SB3 loop (callbacks, bookkeeping, logger)"] = total - sum(parts.values())
    return {k: v / steps for k, v in parts.items()}, real["train"] / steps, total / steps


# ----------------------------------------------------------------------------------- the floor
def update_flops(obs_dim: int, act_dim: int, arch: tuple[int, ...], batch: int,
                 n_critics: int = 2) -> tuple[float, float]:
    """FLOPs of the matrix products of one SAC update: (fast step's, SB3's).

    Forward 2·B·in·out per layer; backward 2·B·in·out for the weight gradient and as much for
    the input gradient (none into a network's input, except the critics' in the actor loss).
    """
    actor = [(obs_dim, arch[0]), *zip(arch[:-1], arch[1:], strict=True), (arch[-1], 2 * act_dim)]
    critic = [(obs_dim + act_dim, arch[0]), *zip(arch[:-1], arch[1:], strict=True), (arch[-1], 1)]

    def fw(layers):
        return sum(2 * batch * i * o for i, o in layers)

    def dw(layers):
        return fw(layers)

    def dx(layers, into_input: bool):
        return fw(layers if into_input else layers[1:])

    actor_f, critic_f = fw(actor), fw(critic)
    common = (
        2 * actor_f  # actor on obs and next obs
        + n_critics * critic_f  # target critics
        + n_critics * (critic_f + dw(critic) + dx(critic, False))  # critic loss
        + n_critics * (critic_f + dx(critic, True))  # critics in the actor loss
        + dw(actor) + dx(actor, False)  # actor
    )
    sb3 = common + n_critics * dw(critic)  # SB3 also computes the critics' weight gradients
    return float(common), float(sb3)


def matmul_throughput(batch: int, width: int, dtype_name: str, seconds: float = 0.5) -> float:
    """Measured FLOP/s of one (batch x width) @ (width x width) product (one thread)."""
    import torch

    torch.set_num_threads(1)
    dtype = getattr(torch, dtype_name)
    a = torch.randn(batch, width).to(dtype)
    b = torch.randn(width, width).to(dtype)
    for _ in range(10):
        a @ b
    n, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        a @ b
        n += 1
    return 2 * batch * width * width * n / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--tasks", nargs="+", choices=sorted(TASKS), default=list(TASKS))
    parser.add_argument("--threads", nargs="+", type=int, default=[1, 2])
    parser.add_argument("--rounds", type=int, default=4)
    parser.add_argument("--chunk", type=int, default=100, help="steps per turn")
    parser.add_argument("--split-steps", type=int, default=200)
    parser.add_argument("--no-split", action="store_true")
    parser.add_argument("--csv", type=Path, help="also write the tables to this CSV (and two "
                        "beside it: _split, _floor)")
    args = parser.parse_args()
    warnings.filterwarnings("ignore")
    load0 = os.getloadavg()
    seeds = "/".join(str(TASKS[t].batch_size * 2) for t in args.tasks)
    print(f"SAC speed, SB3 {_version('stable_baselines3')} vs FastSAC, {os.cpu_count()} cores; "
          f"load average at start {load0[0]:.2f} (1 min); {args.rounds} turns of "
          f"{args.chunk} steps per implementation after {seeds} random steps; one gradient "
          "step per env step\n")
    print("| task | networks, batch | threads | " + " | ".join(f"{k} steps/s" for k in KINDS)
          + " | fast float32 / SB3 | fast bfloat16 / SB3 |")
    print("|---" * (5 + len(KINDS)) + "|")
    results = {}
    tables: dict[str, list[dict]] = {"": [], "_split": [], "_floor": []}
    for name in args.tasks:
        task = TASKS[name]
        for threads in args.threads:
            sps = side_by_side(task, threads, args.rounds, args.chunk)
            results[name, threads] = sps
            base = sps["SB3 SAC"]
            tables[""].append({"task": task.name, "networks": "x".join(map(str, task.net_arch)),
                               "batch": task.batch_size, "threads": threads,
                               **{CSV_NAMES[k]: sps[k] for k in KINDS},
                               "float32_vs_sb3": sps["FastSAC float32"] / base,
                               "bfloat16_vs_sb3": sps["FastSAC bfloat16"] / base})
            print(f"| {task.name} | {'x'.join(map(str, task.net_arch))}, {task.batch_size} | "
                  f"{threads} | " + " | ".join(f"{sps[k]:.1f}" for k in KINDS)
                  + f" | {sps['FastSAC float32'] / base:.2f}x | "
                  f"{sps['FastSAC bfloat16'] / base:.2f}x |", flush=True)
    if args.no_split:
        print(f"\nload average at end {os.getloadavg()[0]:.2f}")
        _write_tables(args.csv, tables, load0[0])
        return
    for name in args.tasks:
        task = TASKS[name]
        parts, real_train, per_step = split(task, args.split_steps)
        env = task.make()
        obs_dim = int(_prod(env.observation_space.shape))
        act_dim = int(_prod(env.action_space.shape))
        fast_flops, sb3_flops = update_flops(obs_dim, act_dim, task.net_arch, task.batch_size)
        in_train = ("train", "critic", "actor", "entropy", "optimizer", "target")
        timed_train = sum(v for k, v in parts.items() if k.startswith(in_train))
        print(f"\n{task.name}: SB3 SAC, one thread, {args.split_steps} training steps: "
              f"{per_step * 1e3:.2f} ms per env step (train, timed copy {timed_train * 1e3:.2f} "
              f"ms; real train {real_train * 1e3:.2f} ms)\n")
        print("| part | ms per env step | share |")
        print("|---|---|---|")
        for k, v in sorted(parts.items(), key=lambda kv: -kv[1]):
            print(f"| {k} | {v * 1e3:.2f} | {v / per_step:.1%} |")
            tables["_split"].append({"task": task.name, "part": k, "ms_per_step": v * 1e3,
                                     "share": v / per_step, "step_ms": per_step * 1e3,
                                     "real_train_ms": real_train * 1e3,
                                     "timed_train_ms": timed_train * 1e3})
        env_ms = parts["env step"] * 1e3
        width = task.net_arch[0]
        print(f"\nFloor: one update's products are {fast_flops / 1e6:.0f} MFLOP "
              f"(SB3 computes {sb3_flops / 1e6:.0f}); env step {env_ms:.2f} ms")
        print("| arithmetic | measured matmul throughput (B x w x w, one thread) | update floor "
              "[ms] | floor steps/s (with the env step) |")
        print("|---|---|---|---|")
        for dtype in ("float32", "bfloat16"):
            flops = matmul_throughput(task.batch_size, width, dtype)
            floor_ms = fast_flops / flops * 1e3
            print(f"| {dtype} | {flops / 1e9:.0f} GFLOP/s | {floor_ms:.2f} | "
                  f"{1e3 / (floor_ms + env_ms):.0f} |")
            tables["_floor"].append({"task": task.name, "arithmetic": dtype,
                                     "update_mflop": fast_flops / 1e6,
                                     "sb3_update_mflop": sb3_flops / 1e6,
                                     "matmul_gflop_per_s": flops / 1e9, "floor_ms": floor_ms,
                                     "env_step_ms": env_ms,
                                     "floor_steps_per_s": 1e3 / (floor_ms + env_ms)})
        for threads in args.threads:
            sps = results.get((name, threads))
            if sps:
                print(f"measured ({threads} thread{'s' if threads > 1 else ''}): "
                      + ", ".join(f"{k} {sps[k]:.0f}" for k in KINDS) + " steps/s")
    print(f"\nload average at end {os.getloadavg()[0]:.2f} (1 min)")
    _write_tables(args.csv, tables, load0[0])


def _write_tables(path: Path | None, tables: dict[str, list[dict]], load_start: float) -> None:
    """Each table of ``tables`` (suffix: rows) as ``path`` + suffix, with the machine's state."""
    if path is None:
        return
    import torch
    from sac_step_speed import _cpu_name, write_csv

    machine = {"cpu": _cpu_name(), "cores": os.cpu_count(), "torch": torch.__version__,
               "stable_baselines3": _version("stable_baselines3"),
               "load_start": round(load_start, 2), "load_end": round(os.getloadavg()[0], 2)}
    for suffix, rows in tables.items():
        if rows:
            write_csv(path.with_name(path.stem + suffix + path.suffix),
                      [{**row, **machine} for row in rows])


def _prod(shape) -> int:
    out = 1
    for s in shape:
        out *= int(s)
    return out


def _version(module: str) -> str:
    from importlib.metadata import version

    return version(module.replace("_", "-"))


if __name__ == "__main__":
    main()
