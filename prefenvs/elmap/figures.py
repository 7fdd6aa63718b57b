"""Figures of a Pareto front (matplotlib, written as PNG), in the spirit of the paper's Figure 3."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only; never needs a display

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from prefenvs.elmap.front import ParetoFront  # noqa: E402
from prefenvs.elmap.objectives import OBJECTIVE_NAMES  # noqa: E402

_LABELS = {"sse": "spatial SSE", "angular": "angular distance", "jerk": "total jerk",
           "knee": "knee (closest to ideal)"}
_UNITS = {"sse": "spatial SSE [m²]", "angular": "angular distance (unitless)",
          "jerk": "total jerk [m²]"}  # squared third differences per sample
"""Axis titles with units (:mod:`prefenvs.elmap.objectives`: metres for positions)."""


def _label_positions(ax, d: int) -> None:
    """Name a trajectory plot's axes: x, y, z in metres (a 1-D one: node index and x)."""
    names = ["node index", "x [m]"] if d == 1 else ["x [m]", "y [m]", "z [m]"][:min(d, 3)]
    for name, set_label in zip(names, (ax.set_xlabel, ax.set_ylabel,
                                       getattr(ax, "set_zlabel", None)), strict=False):
        if set_label is not None:
            set_label(name)


def _axes_for(demo: np.ndarray, fig):
    if demo.shape[1] >= 3:
        return fig.add_subplot(projection="3d")
    return fig.add_subplot()


def _plot_curve(ax, points: np.ndarray, **style) -> None:
    coords = [points[:, j] for j in range(min(points.shape[1], 3))]
    if len(coords) == 1:
        coords = [np.arange(points.shape[0]), coords[0]]
    ax.plot(*coords, **style)


def plot_reproductions(front: ParetoFront, path: str | Path) -> Path:
    """Demonstration against the front's extreme and knee reproductions (3-D, or 2-D when d<3).

    Args:
        front: the Pareto front.
        path: output PNG file.

    Returns:
        The written path.
    """
    picks = front.extremes()
    fig = plt.figure(figsize=(7, 6))
    ax = _axes_for(front.demo, fig)
    _plot_curve(ax, front.demo, color="k", lw=2.5, label="demonstration")
    reproductions = front.reproductions(list(picks.values()))
    for (name, _), y in zip(picks.items(), reproductions, strict=True):
        _plot_curve(ax, y, lw=1.4, label=f"best {_LABELS[name]}" if name != "knee" else
                    _LABELS[name])
    _mark_key_points(ax, front, front.demo[front.key_points])
    _label_positions(ax, front.demo.shape[1])
    ax.set_title("Demonstration and Pareto-front reproductions")
    ax.legend(loc="best", fontsize=8)
    return _save(fig, path)


def _scatter(ax, points: np.ndarray, **style) -> None:
    if points.shape[0] == 0:
        return
    coords = [points[:, j] for j in range(min(points.shape[1], 3))]
    if len(coords) == 1:
        return  # a 1-D demonstration is drawn against the node index; no marker is placed
    ax.scatter(*coords, **style)


def _mark_key_points(ax, front: ParetoFront, positions: np.ndarray, moved: bool = False) -> None:
    """Mark key points at ``positions`` (k, d).

    Gripper events are triangles and the others dots; moved ones (generalization targets)
    are hollow.
    """
    gripper = np.isin(front.key_points, front.gripper_key_points)
    label = " (moved)" if moved else ""
    for mask, colour, marker, name in ((~gripper, "r", "o", "key points"),
                                       (gripper, "m", "^", "gripper open/close")):
        style = {"facecolors": "none", "edgecolors": colour, "linewidths": 1.5} if moved \
            else {"color": colour}
        _scatter(ax, positions[mask], marker=marker, s=60 if moved else 30,
                 label=name + label, **style)


def plot_generalization(front: ParetoFront, targets: np.ndarray, path: str | Path,
                        indices: list[int] | None = None) -> Path:
    """The front's weights reused on moved key points.

    Draws the demonstration, its reproductions (thin, dashed) and the generalized
    reproductions (solid) of the same front points.

    Args:
        front: the Pareto front.
        targets: key-point targets, shape (k, d), e.g. from
            :func:`prefenvs.elmap.generalize.generalization_targets`.
        path: output PNG file.
        indices: front points to draw; default the extremes and the knee.

    Returns:
        The written path.
    """
    picks = front.extremes() if indices is None else {f"#{i}": int(i) for i in indices}
    idx = list(picks.values())
    fig = plt.figure(figsize=(7, 6))
    ax = _axes_for(front.demo, fig)
    _plot_curve(ax, front.demo, color="k", lw=2.5, label="demonstration")
    colours = plt.cm.tab10(np.arange(len(idx)) % 10)
    for name, here, moved, c in zip(picks, front.reproductions(idx),
                                    front.reproductions(idx, targets), colours, strict=True):
        label = _LABELS.get(name, name)
        label = f"best {label}" if name in OBJECTIVE_NAMES else label
        _plot_curve(ax, here, color=c, lw=0.8, ls="--")
        _plot_curve(ax, moved, color=c, lw=1.6, label=f"{label}, generalized")
    _mark_key_points(ax, front, front.demo[front.key_points])
    _mark_key_points(ax, front, np.asarray(targets, dtype=np.float64), moved=True)
    _label_positions(ax, front.demo.shape[1])
    ax.set_title("Front weights reused on a new start and end")
    ax.legend(loc="best", fontsize=7)
    return _save(fig, path)


def plot_front_3d(front: ParetoFront, path: str | Path) -> Path:
    """The front in objective space as a 3-D scatter coloured by distance to the ideal."""
    fig = plt.figure(figsize=(7, 6))
    ax = fig.add_subplot(projection="3d")
    f = front.objectives
    colour = np.linalg.norm(front.preference, axis=1)
    sc = ax.scatter(f[:, 0], f[:, 1], f[:, 2], c=colour, cmap="viridis", s=12)
    ax.set_xlabel(_UNITS["sse"])
    ax.set_ylabel(_UNITS["angular"])
    ax.set_zlabel(_UNITS["jerk"])
    fig.colorbar(sc, ax=ax, shrink=0.6, label="distance to ideal (preference space)")
    ax.set_title(f"Pareto front ({len(front)} points, {front.algorithm.upper()})")
    return _save(fig, path)


def plot_parallel_coordinates(front: ParetoFront, path: str | Path) -> Path:
    """Parallel-coordinates plot of the front's preference coordinates (unit cube)."""
    fig, ax = plt.subplots(figsize=(7, 4))
    p = front.preference
    colour = plt.cm.viridis(np.linalg.norm(p, axis=1) / np.sqrt(3))
    xs = np.arange(len(OBJECTIVE_NAMES))
    for row, c in zip(p, colour, strict=True):
        ax.plot(xs, row, color=c, alpha=0.35, lw=0.8)
    ax.set_xticks(xs, [_LABELS[name] for name in OBJECTIVE_NAMES])
    ax.set_xlabel("objective")
    ax.set_ylim(-0.02, 1.02)
    ax.set_ylabel("normalized objective (lower is better)")
    ax.set_title("Preference space: the front normalized to the unit cube")
    return _save(fig, path)


def write_front_figures(front: ParetoFront, out_dir: str | Path) -> list[Path]:
    """Write all front figures into ``out_dir``; returns the written paths."""
    out = Path(out_dir)
    return [
        plot_reproductions(front, out / "reproductions.png"),
        plot_front_3d(front, out / "front_3d.png"),
        plot_parallel_coordinates(front, out / "front_parallel.png"),
    ]


def _save(fig, path: str | Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
