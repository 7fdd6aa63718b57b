"""Benchmark: preference recovery of the paper's presenter/EMA vs ours, on every kind of user.

Run: ``nice python bench/preference_recovery.py [--users 100] [--out runs/recovery]
[--space before]``. For simulated users whose p* is on the front, near it, uniform in the cube,
or shifting between two tasks, at several Luce temperatures, it reports after each execution
the mean and 95% CI of the estimate error ||p_i - p*||, the error to the front point nearest
p* (how far the estimate is from the best option the front offers) and the regret of the
executed option, and whether ours meets the goal (never worse than the paper, the paper's
5-execution error within 2 executions); and the paper's validation (dominated options are
picked less often). Same as ``prefenvs run configs/preference_recovery.yaml``. ``--space
before`` uses the space before issue 14 (per-axis extrema as key points, the whole front).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from prefenvs.experiments.config import load_config
from prefenvs.experiments.option_study.recovery import RecoveryConfig, run_recovery

CONFIG = Path(__file__).resolve().parents[1] / "configs" / "preference_recovery.yaml"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--users", type=int, default=None, help="override n_users")
    parser.add_argument("--out", type=Path, default=Path("runs/preference_recovery"))
    parser.add_argument("--space", choices=("now", "before"), default="now")
    parser.add_argument("--kinds", nargs="*", default=None, help="override user_kinds")
    parser.add_argument("--temperatures", nargs="*", type=float, default=None)
    args = parser.parse_args()
    config = load_config(CONFIG, RecoveryConfig)
    if args.users is not None:
        config = config.model_copy(update={"n_users": args.users})
    if args.space == "before":
        config = config.model_copy(update={"space": config.space.model_copy(
            update={"key_points": "extrema", "min_separation": 0.0})})
    if args.kinds:
        config = config.model_copy(update={"user_kinds": args.kinds})
    if args.temperatures:
        config = config.model_copy(update={"temperatures": args.temperatures})
    start = time.perf_counter()
    run_recovery(config, args.out, verbose=1)
    print(f"wall time {time.perf_counter() - start:.1f} s; figure: {args.out / 'recovery.png'}")


if __name__ == "__main__":
    main()
