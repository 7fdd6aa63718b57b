#!/usr/bin/env python
"""PEBBLE's first reward update on button-press: how the epochs are counted, and what it does.

    python bench/pebble_reward_epochs.py [--steps 10000] [--labels 50] [--seeds 0 1 2 3 4]
        [--epochs 10 50] [--loop-epochs 10] [--bounded 100]
        [--out bench/results/pebble_reward_epochs.csv]

Set-up (the issue's measurement): ``--steps`` random steps of Meta-world button-press-v3, then
per seed ``--labels`` pairs of 50-step segments (each within one episode, uniform) labelled by
the rational oracle on the true segment return, and 300 held-out pairs drawn the same way.
Each condition trains a fresh ensemble of PEBBLE's shape (3 members, 3 x 256 LeakyReLU, tanh
output, one Adam at 3e-4, minibatches of 128) and is scored by

- held-out pair accuracy (strict pairs), and
- Spearman's rho between the member-mean predicted reward and the true reward of every step.

Conditions:

- ``bpref_loop_<E>``: B-Pref's ``train_reward`` counting, written out here independently of
  :class:`~agents.common.reward_models.RewardEnsemble.train`: ``reward_update`` = E outer
  passes, each of ``ceil(N / 128)`` minibatches (B-Pref calls these inner steps "epochs"),
  every member its own permutation, the members' losses summed per step, stop once the
  pass's mean training accuracy exceeds 0.97;
- ``ours_full_<E>``: ``RewardEnsemble.train(max_epochs=E)`` (PEBBLE's ``reward_update="full"``);
- ``ours_bounded_<B>``: ``max_minibatches=B`` (PEBBLE's ``reward_update="bounded"``).

E = 10 is B-Pref's Meta-world ``reward_update``; 50 its DeepMind-Control one. The CSV has one row
per (condition, seed): accuracy, spearman, adam_steps, epochs, seconds; the table below it
gives means with 95 % t-intervals over seeds.
"""

from __future__ import annotations

import argparse
import csv
import time
from pathlib import Path

import numpy as np

SEGMENT = 50
HELD_OUT = 300


def collect(steps: int, seed: int) -> dict[str, np.ndarray]:
    """Random button-press-v3 steps: rows (obs, action), true rewards, episode ids."""
    import gymnasium as gym
    import metaworld  # noqa: F401  (registers Meta-World/MT1)

    env = gym.make("Meta-World/MT1", env_name="button-press-v3")
    env.action_space.seed(seed)
    obs, _ = env.reset(seed=seed)
    rows, rewards, episodes = [], [], []
    episode = 0
    for _ in range(steps):
        action = env.action_space.sample()
        nxt, reward, term, trunc, _ = env.step(action)
        rows.append(np.concatenate([obs, action]).astype(np.float32))
        rewards.append(float(reward))
        episodes.append(episode)
        obs = nxt
        if term or trunc:
            obs, _ = env.reset()
            episode += 1
    env.close()
    return {"rows": np.stack(rows), "rewards": np.asarray(rewards, np.float32),
            "episodes": np.asarray(episodes)}


def sample_pairs(data: dict[str, np.ndarray], n: int, rng: np.random.Generator):
    """``n`` labelled pairs (seg0, seg1, mu) of segments within one episode each."""
    ep = data["episodes"]
    starts = np.flatnonzero(ep[: len(ep) - SEGMENT + 1] == ep[SEGMENT - 1:])
    pick = starts[rng.integers(len(starts), size=(2, n))][..., None] + np.arange(SEGMENT)
    seg = data["rows"][pick]
    ret = data["rewards"][pick].sum(-1)
    mu = np.where(ret[1] > ret[0], 1.0, np.where(ret[1] < ret[0], 0.0, 0.5)).astype(np.float32)
    return seg[0], seg[1], mu


def bpref_loop(model, seg0, seg1, mu, reward_update: int, batch: int = 128) -> tuple[int, int]:
    """B-Pref's ``train_reward`` counting on ``model``'s members and optimizer.

    Returns (Adam steps, outer passes run).
    """
    import torch as th

    n = len(mu)
    t0, t1 = th.as_tensor(seg0), th.as_tensor(seg1)
    labels = th.as_tensor(mu)
    steps = 0
    model.members.train()
    outer = 0
    for outer in range(1, reward_update + 1):  # noqa: B007  (returned: passes run)
        perms = [model.rng.permutation(n) for _ in model.members]
        inner = int(np.ceil(n / batch))
        correct = np.zeros(len(model.members))
        for b in range(inner):
            model.optimizer.zero_grad()
            loss = th.zeros(())
            for m, net in enumerate(model.members):
                idx = th.as_tensor(perms[m][b * batch:(b + 1) * batch])
                r0 = net(t0[idx]).squeeze(-1).sum(-1)
                r1 = net(t1[idx]).squeeze(-1).sum(-1)
                logits = th.stack([r0, r1], dim=1)
                target = labels[idx]
                loss = loss - (target * th.log_softmax(logits, 1)[:, 1]
                               + (1 - target) * th.log_softmax(logits, 1)[:, 0]).mean()
                correct[m] += float(((r1 > r0).float() == target).sum())
            loss.backward()
            model.optimizer.step()
            steps += 1
        if np.mean(correct / n) > 0.97:
            break
    model.members.eval()
    return steps, outer


def score(model, data, held) -> tuple[float, float]:
    from scipy.stats import spearmanr

    r0 = model.segment_returns(held[0]).mean(0)  # member means, (B,)
    r1 = model.segment_returns(held[1]).mean(0)
    strict = held[2] != 0.5
    acc = float(np.mean(((r1 > r0) == (held[2] > 0.5))[strict]))
    rho = float(spearmanr(model.predict(data["rows"]), data["rewards"]).statistic)
    return acc, rho


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--steps", type=int, default=10_000)
    p.add_argument("--labels", type=int, default=50)
    p.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4])
    p.add_argument("--epochs", type=int, nargs="+", default=[10, 50])
    p.add_argument("--loop-epochs", type=int, nargs="+", default=None,
                   help="epochs of B-Pref's loop written out (default: those of --epochs)")
    p.add_argument("--bounded", type=int, nargs="+", default=[100])
    p.add_argument("--out", type=Path, default=Path(__file__).parent / "results"
                   / "pebble_reward_epochs.csv")
    args = p.parse_args()

    import torch as th

    from agents.common.reward_models import RewardEnsemble
    from prefenvs.experiments.stats import mean_ci

    th.set_num_threads(1)
    data = collect(args.steps, seed=0)
    dim = data["rows"].shape[1]
    rows = []
    for seed in args.seeds:
        rng = np.random.default_rng(seed)
        train = sample_pairs(data, args.labels, rng)
        held = sample_pairs(data, HELD_OUT, rng)
        loop_epochs = args.epochs if args.loop_epochs is None else args.loop_epochs
        conditions = [(f"bpref_loop_{e}", "loop", e) for e in loop_epochs]
        conditions += [(f"ours_full_{e}", "full", e) for e in args.epochs]
        conditions += [(f"ours_bounded_{b}", "bounded", b) for b in args.bounded]
        for name, kind, value in conditions:
            model = RewardEnsemble(dim, precision="float32", seed=seed)
            start = time.perf_counter()
            if kind == "loop":
                steps, epochs = bpref_loop(model, *train, reward_update=value)
            elif kind == "full":
                res = model.train(*train, batch_size=128, max_epochs=value)
                steps, epochs = res.minibatches, res.epochs
            else:
                res = model.train(*train, batch_size=128, max_epochs=10**6,
                                  max_minibatches=value)
                steps, epochs = res.minibatches, res.epochs
            seconds = time.perf_counter() - start
            acc, rho = score(model, data, held)
            rows.append({"condition": name, "seed": seed, "labels": args.labels,
                         "steps_collected": args.steps, "accuracy": acc, "spearman": rho,
                         "adam_steps": steps, "epochs": epochs, "seconds": seconds})
            print(f"{name:18s} seed {seed}: acc {acc:.3f} rho {rho:.3f} steps {steps}",
                  flush=True)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    with args.out.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    print(f"\n{args.steps} random button-press-v3 steps, {args.labels} oracle labels, "
          f"{HELD_OUT} held-out pairs, {len(args.seeds)} seeds (mean, 95% t-interval)\n")
    print("| condition | Adam steps | held-out accuracy | Spearman |")
    print("|---|---|---|---|")
    for name in dict.fromkeys(r["condition"] for r in rows):
        sel = [r for r in rows if r["condition"] == name]
        cells = []
        for key in ("accuracy", "spearman"):
            mean, half = mean_ci(np.array([r[key] for r in sel]))
            cells.append(f"{float(mean):.3f} ± {float(half):.3f}")
        steps = np.mean([r["adam_steps"] for r in sel])
        print(f"| {name} | {steps:.0f} | {cells[0]} | {cells[1]} |")
    print(f"\nwrote {args.out}")


if __name__ == "__main__":
    main()
