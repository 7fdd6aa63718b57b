"""Figures of option-selection sessions and of the preference-recovery evaluation."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from prefenvs.elmap.front import ParetoFront
from prefenvs.experiments.plotting import band_note, integer_ticks, mean_band
from prefenvs.experiments.runs import pyplot, save_figure


def plot_session(front: ParetoFront, records: list, truth: np.ndarray | None, path: Path,
                 title: str = "") -> Path:
    """Plot one session like the paper's Figure 3.

    Left: the front in preference space with the shown and executed options, the estimate
    after each execution and the true p*. Right: the executed reproductions against the
    demonstration. ``truth`` None (a person taught: p* unknown) leaves p* out.
    """
    fig = pyplot().figure(figsize=(12, 5.5))
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    p = front.preference
    ax.scatter(*p.T, s=4, c="0.75", label="Pareto front")
    shown = np.unique(np.concatenate([np.concatenate(r.shown) for r in records]))
    ax.scatter(*p[shown].T, s=18, c="tab:blue", label="shown options")
    executed = np.array([r.executed for r in records])
    ax.scatter(*p[executed].T, s=50, c="tab:orange", marker="s", label="executed")
    est = np.stack([r.estimate for r in records])
    ax.plot(*est.T, "-o", c="tab:green", ms=4, label="estimate after each execution")
    if truth is not None:
        ax.scatter(*np.asarray(truth)[:, None], s=120, c="tab:red", marker="*",
                   label="true p*")
    ax.set_xlabel("SSE")
    ax.set_ylabel("angular")
    ax.set_zlabel("jerk")
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1)
    ax.set_zlim(0, 1)
    ax.legend(fontsize=7, loc="upper left")
    ax.set_title("preference space (lower is better)", fontsize=9)
    ax2 = fig.add_subplot(1, 2, 2, projection="3d" if front.demo.shape[1] >= 3 else None)
    demo = front.demo
    dims = min(demo.shape[1], 3)
    ax2.plot(*demo[:, :dims].T, c="k", lw=2.2, label="demonstration")
    for r, y in zip(records, front.reproductions(executed), strict=True):
        ax2.plot(*y[:, :dims].T, lw=1.0, label=f"execution {r.execution}")
    for name, set_label in zip(("x [m]", "y [m]", "z [m]"),
                               (ax2.set_xlabel, ax2.set_ylabel,
                                getattr(ax2, "set_zlabel", None)), strict=True):
        if set_label is not None:
            set_label(name)  # elastic-map demonstrations are positions in metres
    ax2.legend(fontsize=7, loc="upper left")
    ax2.set_title("executed reproductions", fontsize=9)
    fig.suptitle(title)
    return save_figure(fig, Path(path), dpi=100)


def plot_recovery(results: dict[tuple, dict[str, dict[str, np.ndarray]]], path: Path) -> Path:
    """Error, error to the nearest front point and regret vs executions (95% CI).

    One row of panels per (user kind, temperature), one line per presenter: the mean over the
    simulated users with its 95 % CI band (:func:`~prefenvs.experiments.plotting.mean_band`).
    Distances are in preference space (each objective min-max normalized over the front, so
    unitless, the unit cube's diagonal is 1.73).
    """
    keys = [("error", "||estimate - p*||"), ("error_front", "||estimate - nearest front point||"),
            ("regret", "regret of the executed option")]
    cells = list(results)
    fig, axes = pyplot().subplots(len(cells), 3, figsize=(13, 2.9 * len(cells)), squeeze=False)
    for row, cell in zip(axes, cells, strict=True):
        kind, temperature = cell
        for ax, (key, label) in zip(row, keys, strict=True):
            counts = []
            for presenter, res in results[cell].items():
                x = np.arange(1, res[key].shape[1] + 1)
                mean_band(ax, x, res[key], presenter, marker="o", ms=3)
                counts.append(res[key].shape[0])
            ax.set_title(f"{kind}, τ={temperature:g}: {label}", fontsize=8)
            ax.set_xlabel("executions")
            ax.set_ylabel("distance in preference space\n(normalized, unitless)", fontsize=8)
            integer_ticks(ax)
            ax.legend(fontsize=7, title=band_note(counts, unit="users"), title_fontsize=7)
    return save_figure(fig, Path(path), dpi=90)
