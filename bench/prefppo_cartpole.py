#!/usr/bin/env python
"""PrefPPO against PPO on the true reward, CartPole-v1, same PPO, same env steps, several seeds.

    python bench/prefppo_cartpole.py run --out bench/results/prefppo_cartpole.csv
    python bench/prefppo_cartpole.py summary bench/results/prefppo_cartpole.csv \
        bench/results/prefppo_cartpole_summary.csv
    python bench/prefppo_cartpole.py figure bench/results/prefppo_cartpole.csv \
        docs/images/prefppo_cartpole.png
    python bench/prefppo_cartpole.py power bench/results/prefppo_cartpole.csv
    python bench/prefppo_cartpole.py ablation NAME=CSV:LEARNER ... --at 50000 --out X.csv
    python bench/prefppo_cartpole.py tables  # the summary and the docs' two variant tables
    python tools/doc_tables.py  # docs/prefppo.md's tables from the summary CSVs

Both learners run the same PPO (rl-baselines3-zoo's CartPole-v1 hyperparameters: 8 envs,
``n_steps=32``, ``batch_size=256``, ``gae_lambda=0.8``, ``gamma=0.98``, ``n_epochs=20``,
``ent_coef=0``, learning rate 1e-3 and clip range 0.2, both decayed linearly; 64x64 networks)
for ``--steps`` env steps (default 100000), seeds 0-4 by default:

- ``ppo`` trains on CartPole-v1 and its true reward;
- ``prefppo`` trains on ``--env`` (default ``prefenvs/CartPoleAbsorbing-v0``: CartPole-v1
  without its termination signal, which fixed-length segments cannot see, the fall an
  absorbing state; see :mod:`prefenvs.envs.fixed_horizon`) with the rational scripted teacher
  (``ScriptedTeacher("oracle")``) comparing 25-step segments, a reward of ``--reward-inputs``
  (default the observation), at most ``--labels`` queries (400), ``--batch`` (40) per round
  every ``--interact`` (8192) steps, no pre-training;
- ``ppo_env`` trains SB3's PPO on the true reward of ``--env`` (the control that tells an
  env that PPO cannot learn from one whose learned reward is at fault).

Every ``--eval-every`` steps each policy plays ``--eval-episodes`` deterministic episodes of
CartPole-v1 itself (seeded apart from training); the CSV holds one row per (learner, seed,
evaluation). ``summary`` writes, per learner, the final evaluation's mean over seeds with a
95% t interval and its ratio to PPO's (the CSV of the docs table). ``power`` gives the seeds
a one-sided test of "PrefPPO >= 90% of PPO" needs at the pilot's variance. ``ablation`` puts
runs of several settings side by side at one env step.
"""

from __future__ import annotations

import argparse
import csv
import math
import time
from pathlib import Path
from typing import Any

import numpy as np

FIELDS = ["learner", "seed", "timestep", "labels", "eval_return", "seconds"]
LEARNERS = {"ppo": "PPO (true reward)", "prefppo": "PrefPPO (scripted teacher)",
            "ppo_env": "PPO (true reward of PrefPPO's env)"}


def _ppo_kwargs(seed: int) -> dict[str, Any]:
    from stable_baselines3.common.utils import LinearSchedule

    return dict(n_steps=32, batch_size=256, gae_lambda=0.8, gamma=0.98, n_epochs=20,
                ent_coef=0.0, learning_rate=LinearSchedule(1e-3, 0.0, 1.0),
                clip_range=LinearSchedule(0.2, 0.0, 1.0),
                policy_kwargs={"net_arch": [64, 64]}, seed=seed, verbose=0)


def run_one(learner: str, seed: int, args: argparse.Namespace) -> list[dict[str, Any]]:
    """Train one learner for one seed; its evaluation rows."""
    import gymnasium as gym
    import torch as th
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.evaluation import evaluate_policy
    from stable_baselines3.common.logger import Logger
    from stable_baselines3.common.monitor import Monitor

    import prefenvs  # noqa: F401  (registers prefenvs/ ids)
    from agents import PrefPPO
    from oracles import ScriptedTeacher

    th.set_num_threads(1)
    eval_env = Monitor(gym.make("CartPole-v1"))
    eval_env.reset(seed=seed + 10_000)
    rows: list[dict[str, Any]] = []
    start = time.perf_counter()

    class Evaluate(BaseCallback):
        def _on_step(self) -> bool:
            if self.num_timesteps % args.eval_every < self.training_env.num_envs:
                mean, _ = evaluate_policy(self.model, eval_env, args.eval_episodes)
                rows.append({"learner": learner, "seed": seed, "timestep": self.num_timesteps,
                             "labels": getattr(self.model, "labeled_feedback", 0),
                             "eval_return": float(mean),
                             "seconds": round(time.perf_counter() - start, 1)})
            return True

    if learner in ("ppo", "ppo_env"):
        env_id = "CartPole-v1" if learner == "ppo" else args.env
        model: Any = PPO("MlpPolicy", make_vec_env(env_id, n_envs=8, seed=seed),
                         **_ppo_kwargs(seed))
    else:
        env = make_vec_env(args.env, n_envs=8, seed=seed)
        model = PrefPPO("MlpPolicy", env, ScriptedTeacher("oracle", rng=seed),
                        reward_inputs=args.reward_inputs,
                        max_feedback=args.labels, reward_batch=args.batch,
                        num_interact=args.interact, segment_len=25, unsup_steps=0,
                        reward_hidden=(64, 64, 64), reward_max_epochs=50, **_ppo_kwargs(seed))
    model.set_logger(Logger(folder=None, output_formats=[]))  # no SB3-<date> folder in /tmp
    model.learn(args.steps, callback=Evaluate())
    return rows


def cmd_run(args: argparse.Namespace) -> None:
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    done = set()
    if out.is_file():  # resume: skip (learner, seed) pairs already written
        with out.open() as f:
            done = {(r["learner"], int(r["seed"])) for r in csv.DictReader(f)}
    for seed in args.seeds:
        for learner in args.learners:
            if (learner, seed) in done:
                continue
            rows = run_one(learner, seed, args)
            new = not out.is_file()
            with out.open("a", newline="") as f:
                writer = csv.DictWriter(f, FIELDS)
                if new:
                    writer.writeheader()
                writer.writerows(rows)
            print(f"{learner} seed {seed}: final {rows[-1]['eval_return']:.1f} "
                  f"({rows[-1]['seconds']:.0f} s, {rows[-1]['labels']} labels)", flush=True)


def _finals(path: str, at: int | None = None) -> dict[str, dict[int, dict[str, float]]]:
    """learner -> seed -> the row of its last evaluation (the last at or before step ``at``)."""
    with open(path) as f:
        rows = [r for r in csv.DictReader(f) if at is None or int(r["timestep"]) <= at]
    out: dict[str, dict[int, dict[str, float]]] = {}
    for r in rows:
        seeds = out.setdefault(r["learner"], {})
        seed = int(r["seed"])
        if seed not in seeds or int(r["timestep"]) >= seeds[seed]["timestep"]:
            seeds[seed] = {k: float(r[k]) for k in ("timestep", "labels", "eval_return",
                                                      "seconds")}
    return out


def _ci(values: list[float]) -> tuple[float, float]:
    from scipy import stats

    v = np.asarray(values, dtype=float)
    if len(v) < 2:
        return float(v.mean()), float("nan")
    return float(v.mean()), float(stats.t.ppf(0.975, len(v) - 1) * v.std(ddof=1) / np.sqrt(len(v)))


SUMMARY_FIELDS = ["learner", "seeds", "env_steps", "labels", "final_return_mean",
                  "final_return_ci95", "ratio_to_ppo"]


def summary_rows(path: str) -> list[dict[str, Any]]:
    """Per learner: seeds, steps, labels, the last evaluation's mean with its 95% t half-width
    over seeds, and the ratio of its mean to PPO's."""
    finals = _finals(path)
    means = {k: float(np.mean([r["eval_return"] for r in v.values()])) for k, v in finals.items()}
    rows = []
    for learner in [k for k in LEARNERS if k in finals]:
        per_seed = finals[learner]
        mean, half = _ci([r["eval_return"] for r in per_seed.values()])
        rows.append({"learner": LEARNERS[learner], "seeds": len(per_seed),
                     "env_steps": int(max(r["timestep"] for r in per_seed.values())),
                     "labels": int(max(r["labels"] for r in per_seed.values())),
                     "final_return_mean": round(mean, 1), "final_return_ci95": round(half, 1),
                     "ratio_to_ppo": round(mean / means["ppo"], 3) if "ppo" in means else ""})
    return rows


def write_summary(path: str, out: str) -> None:
    """Write :func:`summary_rows` as the CSV the docs table is generated from
    (``python tools/doc_tables.py``)."""
    with open(out, "w", newline="") as f:
        writer = csv.DictWriter(f, SUMMARY_FIELDS)
        writer.writeheader()
        writer.writerows(summary_rows(path))


def power(path: str, alpha: float = 0.05, target: float = 0.8) -> str:
    """Seeds a one-sided t test of mean(PrefPPO) - 0.9 mean(PPO) > 0 needs (normal approx.)."""
    from scipy import stats

    finals = _finals(path)
    ppo = np.array([r["eval_return"] for r in finals["ppo"].values()])
    pref = np.array([r["eval_return"] for r in finals["prefppo"].values()])
    effect = pref.mean() - 0.9 * ppo.mean()
    sd = math.sqrt(pref.var(ddof=1) + 0.81 * ppo.var(ddof=1)) if len(pref) > 1 else float("nan")
    z = stats.norm.ppf(1 - alpha) + stats.norm.ppf(target)
    if effect <= 0:
        verdict = "PrefPPO is below 90% of PPO: no number of seeds shows it reaching it"
    elif sd == 0:
        verdict = "no variance across the seeds: the floor of 3 seeds suffices"
    else:
        verdict = f"{math.ceil((z * sd / effect) ** 2)} seeds suffice (we run at least 3)"
    return (f"Power analysis (one-sided test of mean PrefPPO - 0.9 mean PPO > 0, alpha {alpha}, "
            f"power {target}, from these {len(pref)} seeds): PrefPPO {pref.mean():.1f} "
            f"(sd {pref.std(ddof=1):.1f}), PPO {ppo.mean():.1f} (sd {ppo.std(ddof=1):.1f}), "
            f"margin over 90% {effect:.1f}; {verdict}.")


ABLATION_FIELDS = ["variant", "seeds", "env_steps", "labels", "return_mean", "return_ci95",
                   "reached_450"]


def ablation_rows(variants: list[str], at: int) -> list[dict[str, Any]]:
    """One row per ``"NAME=CSV:LEARNER"``: the evaluation at env step ``at`` (the last one at or
    before it) over the seeds, mean with 95% t half-width, and how many seeds were >= 450."""
    rows = []
    for spec in variants:
        name, _, rest = spec.partition("=")
        path, _, learner = rest.rpartition(":")
        last = _finals(path, at).get(learner)
        if not last:
            raise ValueError(f"{path} has no {learner!r} evaluation at or before step {at}")
        values = [r["eval_return"] for r in last.values()]
        mean, half = _ci(values)
        rows.append({"variant": name, "seeds": len(values),
                     "env_steps": max(int(r["timestep"]) for r in last.values()),
                     "labels": max(int(r["labels"]) for r in last.values()),
                     "return_mean": round(mean, 1),
                     "return_ci95": round(half, 1) if len(values) >= 3 else "n < 3",
                     "reached_450": f"{sum(v >= 450 for v in values)}/{len(values)}"})
    return rows


RESULTS = Path(__file__).resolve().parent / "results"
VARIANTS = "prefppo_cartpole_variants"
ABLATION_50K = [
    ("PPO, CartPole-v1", "prefppo_cartpole.csv", "ppo"),
    ("PPO, true reward of the fixed horizon", f"{VARIANTS}/ppo_fixed_horizon.csv", "ppo_env"),
    ("PPO, true reward of the absorbing env", f"{VARIANTS}/ppo_absorbing.csv", "ppo_env"),
    ("PrefPPO, fixed horizon, r(s, a), 200 labels",
     f"{VARIANTS}/prefppo_fixed_horizon_action_reward_200_every4096.csv", "prefppo"),
    ("PrefPPO, absorbing, r(s, a), 200 labels",
     f"{VARIANTS}/prefppo_action_reward_200_every4096.csv", "prefppo"),
    ("PrefPPO, absorbing, r(s), 200 labels", f"{VARIANTS}/prefppo_200_every4096.csv", "prefppo"),
]
"""The docs' 50000-step table: (row name, CSV under bench/results, learner)."""
BUDGET_100K = [
    ("PPO, CartPole-v1", "prefppo_cartpole.csv", "ppo"),
    ("PrefPPO, 200 labels, 20 every 4096 steps", f"{VARIANTS}/prefppo_200_every4096.csv",
     "prefppo"),
    ("PrefPPO, 200 labels, 20 every 8192 steps", f"{VARIANTS}/prefppo_200_every8192.csv",
     "prefppo"),
    ("PrefPPO, 400 labels, 40 every 8192 steps", "prefppo_cartpole.csv", "prefppo"),
]
"""The docs' 100000-step table of label budgets."""
TABLES = {"prefppo_cartpole_ablation_50k.csv": (ABLATION_50K, 50_000),
          "prefppo_cartpole_budget_100k.csv": (BUDGET_100K, 100_000)}


def write_tables(results: Path = RESULTS, out: Path = RESULTS) -> None:
    """Write the summary and both variant tables of docs/prefppo.md from the raw CSVs.

    The variant runs are ``run`` with other ``--env``, ``--reward-inputs``, ``--labels``,
    ``--batch``, ``--interact``, ``--steps`` and ``--learners`` (their names say which).
    """
    write_summary(str(results / "prefppo_cartpole.csv"), str(out / "prefppo_cartpole_summary.csv"))
    for name, (variants, at) in TABLES.items():
        specs = [f"{row}={results / path}:{learner}" for row, path, learner in variants]
        with (out / name).open("w", newline="") as f:
            writer = csv.DictWriter(f, ABLATION_FIELDS)
            writer.writeheader()
            writer.writerows(ablation_rows(specs, at))


def figure(path: str, image: str) -> None:
    """Learning curves: CartPole-v1 return against env steps, mean and seeds per learner."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    with open(path) as f:
        rows = list(csv.DictReader(f))
    fig, ax = plt.subplots(figsize=(6, 4))
    for learner, colour in [("ppo", "tab:gray"), ("prefppo", "tab:blue")]:
        mine = [r for r in rows if r["learner"] == learner]
        seeds = sorted({int(r["seed"]) for r in mine})
        for seed in seeds:
            curve = [r for r in mine if int(r["seed"]) == seed]
            ax.plot([int(r["timestep"]) for r in curve], [float(r["eval_return"]) for r in curve],
                    color=colour, alpha=0.3, lw=0.8)
        steps = sorted({int(r["timestep"]) for r in mine})
        ax.plot(steps, [np.mean([float(r["eval_return"]) for r in mine
                                 if int(r["timestep"]) == t]) for t in steps],
                color=colour, lw=2, label=f"{LEARNERS[learner]}, mean of {len(seeds)}")
    ax.set_xlabel("env steps")
    ax.set_ylabel("CartPole-v1 return (deterministic)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(image, dpi=100)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    sub = parser.add_subparsers(dest="cmd", required=True)
    run = sub.add_parser("run")
    run.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4])
    run.add_argument("--learners", nargs="+", default=list(LEARNERS), choices=list(LEARNERS))
    run.add_argument("--steps", type=int, default=100_000)
    run.add_argument("--labels", type=int, default=400)
    run.add_argument("--batch", type=int, default=40)
    run.add_argument("--interact", type=int, default=8192)
    run.add_argument("--eval-every", type=int, default=10_000)
    run.add_argument("--eval-episodes", type=int, default=5)
    run.add_argument("--env", default="prefenvs/CartPoleAbsorbing-v0",
                     help="PrefPPO's training env (the earlier one: "
                          "prefenvs/CartPoleFixedHorizon-v0)")
    run.add_argument("--reward-inputs", default="observation",
                     choices=["observation", "observation_action"],
                     help="what the learned reward reads (B-Pref's: observation_action)")
    run.add_argument("--out", default="bench/results/prefppo_cartpole.csv")
    sub.add_parser("power").add_argument("csv")
    sub.add_parser("tables", help="the docs' summary and variant tables from bench/results")
    abl = sub.add_parser("ablation", help="one row per variant NAME=CSV:LEARNER at --at steps")
    abl.add_argument("variants", nargs="+")
    abl.add_argument("--at", type=int, required=True)
    abl.add_argument("--out", required=True)
    table = sub.add_parser("summary")
    table.add_argument("csv")
    table.add_argument("out")
    fig = sub.add_parser("figure")
    fig.add_argument("csv")
    fig.add_argument("image")
    args = parser.parse_args()
    if args.cmd == "run":
        cmd_run(args)
    elif args.cmd == "summary":
        write_summary(args.csv, args.out)
    elif args.cmd == "tables":
        write_tables()
    elif args.cmd == "ablation":
        with open(args.out, "w", newline="") as f:
            writer = csv.DictWriter(f, ABLATION_FIELDS)
            writer.writeheader()
            writer.writerows(ablation_rows(args.variants, args.at))
    elif args.cmd == "power":
        print(power(args.csv))
    else:
        figure(args.csv, args.image)


if __name__ == "__main__":
    main()
