#!/usr/bin/env python
"""SAC's training step: FastSAC, SB3 and sbx-rl (SB3 on JAX) in one process, one core.

    taskset -c 0 SBX_VENV/bin/python bench/sac_step_sbx.py [--tasks pendulum buttonpress]
        [--repeats 21] [--steps 6] [--out bench/results/sac_step_sbx.csv]
    python bench/sac_step_sbx.py --from-csv bench/results/sac_step_sbx.csv   # the summary only

sbx-rl is not a dependency: run this from a throwaway venv that sees the project's packages,
e.g. ``python -m venv --system-site-packages /tmp/sbxvenv``, a ``.pth`` file there naming
``.venv/lib/python3.11/site-packages``, then ``/tmp/sbxvenv/bin/pip install sbx-rl``.

The three take the same networks with SB3's actor (sbx has no tanh-bounded log-std): Pendulum-v1
256 x 256, batch 256, and button-press-v3's networks 3 x 256, batch 512. Each is timed as
``bench/sac_step_speed.py`` times (``train(1, batch_size)`` on a buffer filled by
``learning_starts`` random steps, alternating turns, median of the per-turn ratios against
SB3). The summary (``sac_step_sbx_summary.csv`` beside the per-turn CSV, remade from it by
``--from-csv`` without sbx) gives per task the median and quartiles of the per-turn ratios of
FastSAC and sbx against SB3 and of sbx against FastSAC. sbx's step is one jitted update
(compiled before the timing) and logs its losses with ``.item()``, so each timed call waits
for its result. JAX runs on one thread (``XLA_FLAGS``).
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import warnings
from pathlib import Path

os.environ.setdefault("XLA_FLAGS", "--xla_cpu_multi_thread_eigen=false "
                      "intra_op_parallelism_threads=1")
os.environ.setdefault("JAX_PLATFORMS", "cpu")

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(HERE))

TASKS = {"pendulum": ("Pendulum-v1", [256, 256], 256),
         "buttonpress": ("button-press-v3", [256, 256, 256], 512)}


def build(task: str, path: str):
    """SB3's SAC, FastSAC or sbx's SAC on ``task``'s networks, buffer filled, warmed up."""
    from sac_step_speed import _buttonpress, _pendulum

    _, arch, batch = TASKS[task]
    env = _pendulum() if task == "pendulum" else _buttonpress()
    kwargs = dict(batch_size=batch, learning_starts=2 * batch, buffer_size=100_000, seed=0,
                  verbose=0, policy_kwargs={"net_arch": list(arch)})
    if path == "sbx":
        from sbx import SAC as SbxSAC

        model = SbxSAC("MlpPolicy", env, **kwargs)
    elif path == "fast":
        from agents.common.fast_sac import FastSAC

        model = FastSAC("MlpPolicy", env, **kwargs)
    else:
        from stable_baselines3 import SAC

        model = SAC("MlpPolicy", env, **kwargs)
    model.learn(model.learning_starts)
    for _ in range(3):  # sbx compiles here
        model.train(1, model.batch_size)
    return model


PAIRS = (("fast", "sb3"), ("sbx", "sb3"), ("sbx", "fast"))
"""(path, against) of the summary's ratios."""


def summarize(rows: list[dict]) -> list[dict]:
    """Per task and pair of PAIRS: median and quartiles of the per-turn steps/s ratios.

    ``rows``: the per-turn rows (task, networks, batch, path, repeat, steps_per_s, ...); a turn
    of one path is paired with the same repeat of the other. Quartiles are
    ``statistics.quantiles(n=4)`` (its default, exclusive method), as ``sac_step_speed.py``.
    """
    summary = []
    for task in dict.fromkeys(r["task"] for r in rows):
        of_task = [r for r in rows if r["task"] == task]
        speed = {(r["path"], int(r["repeat"])): float(r["steps_per_s"]) for r in of_task}
        repeats = sorted({int(r["repeat"]) for r in of_task})
        for path, against in PAIRS:
            ratios = [speed[path, k] / speed[against, k] for k in repeats]
            q1, _, q3 = statistics.quantiles(ratios, n=4)
            summary.append({"task": task, "networks": of_task[0]["networks"],
                            "batch": of_task[0]["batch"], "path": path, "against": against,
                            "median_ratio": statistics.median(ratios), "ratio_q1": q1,
                            "ratio_q3": q3, "turns": len(repeats)})
    return summary


def _summary_path(out: Path) -> Path:
    return out.with_name(out.stem + "_summary.csv")


def main() -> None:
    from sac_step_speed import _cpu_name, time_turns, write_csv

    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--tasks", nargs="+", choices=sorted(TASKS), default=list(TASKS))
    parser.add_argument("--repeats", type=int, default=21)
    parser.add_argument("--steps", type=int, default=6, help="updates per turn")
    parser.add_argument("--out", type=Path, default=HERE / "results" / "sac_step_sbx.csv")
    parser.add_argument("--from-csv", type=Path, metavar="CSV",
                        help="only remake the summary from a per-turn CSV (no sbx needed)")
    args = parser.parse_args()
    if args.from_csv is not None:
        import csv

        with args.from_csv.open(newline="") as fh:
            write_csv(_summary_path(args.from_csv), summarize(list(csv.DictReader(fh))))
        return
    from importlib.metadata import version

    import jax
    import torch

    torch.set_num_threads(1)
    warnings.filterwarnings("ignore")
    versions = {k: version(k) for k in ("stable-baselines3", "sbx-rl", "jax", "torch")}
    print(f"SAC training step, {_cpu_name()}, one core, load {os.getloadavg()[0]:.2f}; "
          f"{versions}; jax devices {jax.devices()}\n")
    print("| task | networks, batch | SB3 steps/s | FastSAC steps/s | FastSAC / SB3 | "
          "sbx steps/s | sbx / SB3 |")
    print("|---|---|---|---|---|---|---|")
    rows = []
    for task in args.tasks:
        name, arch, batch = TASKS[task]
        models = {p: build(task, p) for p in ("sb3", "fast", "sbx")}
        turns = time_turns(models, args.repeats, args.steps)
        by_path = {p: [r["steps_per_s"] for r in turns if r["path"] == p] for p in models}
        cells = []
        for p in ("fast", "sbx"):
            ratio = statistics.median(a / b for a, b in zip(by_path[p], by_path["sb3"],
                                                            strict=True))
            cells.append(f"{statistics.median(by_path[p]):.1f} | {ratio:.2f}x")
        print(f"| {name} | {'x'.join(map(str, arch))}, {batch} | "
              f"{statistics.median(by_path['sb3']):.1f} | " + " | ".join(cells) + " |",
              flush=True)
        rows += [{"task": name, "networks": "x".join(map(str, arch)), "batch": batch, **r,
                  **versions} for r in turns]
    print(f"\nload average at end {os.getloadavg()[0]:.2f} (1 min)")
    write_csv(args.out, rows)
    write_csv(_summary_path(args.out), summarize(rows))


if __name__ == "__main__":
    main()
