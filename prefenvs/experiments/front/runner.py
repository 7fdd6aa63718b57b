"""The Pareto-front experiment: demonstration in, run folder with front, figures, summary out."""

from __future__ import annotations

import csv
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from prefenvs.elmap.figures import plot_generalization, write_front_figures
from prefenvs.elmap.front import ParetoFront, pareto_front
from prefenvs.elmap.generalize import generalization_targets
from prefenvs.elmap.keypoints import gripper_events, key_points
from prefenvs.elmap.objectives import OBJECTIVE_NAMES
from prefenvs.elmap.solver import WEIGHT_NAMES
from prefenvs.experiments.common.demos import load_demo_and_gripper
from prefenvs.experiments.front.config import FrontConfig
from prefenvs.experiments.runs import (
    open_output,
    start_run_folder,
    write_csv,
    write_summary,
    written_aside,
)


@dataclass
class FrontRun:
    """What :func:`run_front_experiment` produced."""

    front: ParetoFront
    """The computed front."""
    out_dir: Path
    """The run folder."""
    seconds: float
    """Wall time of the meta-optimization alone, in seconds."""
    files: list[Path]
    """Every file written into the run folder."""


def run_front_experiment(config: FrontConfig, out_dir: str | Path, verbose: int = 0) -> FrontRun:
    """Compute the front for a config and write the run folder.

    Writes ``config.yaml`` (resolved), ``front.npz`` (:meth:`ParetoFront.load` reads it),
    ``front.csv`` (weights, objectives and preference coordinates per point),
    ``metrics.csv``, three PNG figures and ``summary.md``.

    Args:
        config: the experiment config.
        out_dir: run folder (created).
        verbose: 0 silent, 1 print where the results are, 2 also pymoo's generation table.
    """
    demo, gripper = load_demo_and_gripper(config.demo)
    keys = key_points(demo, gripper=gripper, extra=config.key_points or None,
                      extrema=config.key_point_set != "ends")
    opt = config.optimizer
    start = time.perf_counter()
    front = pareto_front(
        demo,
        n_evals=opt.n_evals,
        pop_size=opt.pop_size,
        algorithm=opt.algorithm,
        seed=opt.seed,
        key_points=keys,
        log10_bounds=(opt.log10_low, opt.log10_high),
        weight_scale=opt.weight_scale,
        gripper_key_points=None if gripper is None else gripper_events(gripper),
        verbose=verbose >= 2,
    )
    seconds = time.perf_counter() - start
    out = start_run_folder(out_dir, config)
    with written_aside(out) as aside:  # the front and its figures are written by path
        front.save(aside / "front.npz")
        figures = [out / p.name for p in write_front_figures(front, aside)]
        for i, moved in enumerate(config.generalize):
            targets = generalization_targets(demo, front.key_points, *moved.endpoints(demo))
            figures.append(out / plot_generalization(
                front, targets, aside / f"generalization-{i}.png").name)
    files = [out / "config.yaml", out / "front.npz"]
    files.append(_write_front_csv(front, out / "front.csv"))
    metrics = {
        "n_points": demo.shape[0],
        "dims": demo.shape[1],
        "n_key_points": len(keys),
        "n_evals": front.n_evals,
        "front_size": len(front),
        "hypervolume": front.hypervolume(),
        "seconds": seconds,
    }
    files.append(write_csv(out / "metrics.csv",
                           [{"metric": f"elmap/{k}", "value": v} for k, v in metrics.items()]))
    files.extend(figures)
    files.append(_write_summary(config, front, metrics, files, out / "summary.md"))
    if verbose >= 1:
        print(f"front of {len(front)} points in {seconds:.2f} s")
    return FrontRun(front=front, out_dir=out, seconds=seconds, files=files)


def _write_front_csv(front: ParetoFront, path: Path) -> Path:
    header = [*WEIGHT_NAMES, *OBJECTIVE_NAMES, *(f"pref_{n}" for n in OBJECTIVE_NAMES)]
    with open_output(path, "w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(header)
        for row in np.hstack([front.weights, front.objectives, front.preference]):
            writer.writerow([f"{v:.10g}" for v in row])
    return path


def _write_summary(
    config: FrontConfig, front: ParetoFront, metrics: dict, files: list[Path], path: Path
) -> Path:
    lines = [
        "# Elastic-map Pareto front",
        "",
        f"- demonstration: `{config.demo.source}` ({metrics['n_points']} points, "
        f"{metrics['dims']}-D, {metrics['n_key_points']} key points, "
        f"{len(front.gripper_key_points)} of them gripper events)",
        f"- optimizer: {front.algorithm.upper()}, population {config.optimizer.pop_size}, "
        f"{front.n_evals} evaluations, seed {front.seed}",
        f"- front: {len(front)} non-dominated reproductions, "
        f"hypervolume {metrics['hypervolume']:.4f} (preference space, reference 1.1)",
        f"- time: {metrics['seconds']:.3f} s",
        "",
        "## Extremes of the front",
        "",
        "| point | " + " | ".join(WEIGHT_NAMES) + " | " + " | ".join(OBJECTIVE_NAMES) + " |",
        "|---" * (1 + len(WEIGHT_NAMES) + len(OBJECTIVE_NAMES)) + "|",
    ]
    for name, i in front.extremes().items():
        label = f"best {name}" if name != "knee" else "knee"
        cells = [f"{v:.3g}" for v in (*front.weights[i], *front.objectives[i])]
        lines.append(f"| {label} (#{i}) | " + " | ".join(cells) + " |")
    lines += ["", "## Files", ""]
    lines += [f"- `{f.name}`" for f in files] + ["- `summary.md`", ""]
    return write_summary(path, lines)
