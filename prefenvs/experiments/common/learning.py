"""What every learning run shares: its SB3 logger and the evaluation of its policy."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["evaluate_with_success", "run_logger"]


def run_logger(folder: Path, verbose: int = 0):
    """SB3 logger of a learning run: ``progress.csv`` and TensorBoard events in ``folder``.

    ``tensorboard --logdir RUN_DIR/logs`` (or a sweep folder) shows every run while it
    learns; ``verbose >= 2`` also prints SB3's tables.
    """
    from stable_baselines3.common.logger import configure

    formats = ["csv", "tensorboard"] + (["stdout"] if verbose >= 2 else [])
    return configure(str(folder), formats)


def evaluate_with_success(model: Any, env: Any, episodes: int) -> tuple[float, float]:
    """Mean return and success rate of ``episodes`` deterministic episodes.

    An episode succeeds when any step's ``info["success"]`` is true (Meta-world's flag); the
    rate is NaN for an env that never reports one. SB3's ``evaluate_policy`` runs the episodes.
    """
    from stable_baselines3.common.evaluation import evaluate_policy

    flags: list[bool] = []
    state = {"now": False, "reported": False}

    def track(local: dict[str, Any], _globals: dict[str, Any]) -> None:
        info = local["info"]
        if "success" in info:
            state["reported"] = True
            state["now"] = state["now"] or bool(info["success"])
        if local["done"]:
            flags.append(state["now"])
            state["now"] = False

    mean, _ = evaluate_policy(model, env, n_eval_episodes=episodes, callback=track)
    rate = float(np.mean(flags)) if state["reported"] and flags else float("nan")
    return float(mean), rate
