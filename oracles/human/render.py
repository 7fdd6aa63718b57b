"""Rendering queries for people: videos of segments and roll-outs, trajectory plots.

A person compares or rates what they can see. An environment with ``rgb_array`` rendering gives
frames, shape (T, H, W, 3) uint8, which :func:`encode_video` turns into a WebM (VP8) clip that
every Chromium plays. For an environment without rendering, :func:`plot_frames` draws the
trajectory as a line plot of its d coordinates over time with a cursor that moves along, one
frame per time step, so the clip plays in step with the segment. The clips of one query share
one y-scale (so a person compares heights, not axes), are titled as the page names them
("Left segment", "Option 1", see :func:`clip_title`), and name their lines by the columns'
meanings when the caller knows them (``labels``, or a query's ``context["dimension_names"]``,
see :data:`DIMENSION_NAMES_KEY`; ``x0, x1, ...`` otherwise).

Media live in a folder beside the label store, one sub-folder per query id
(``labels.sqlite.media/<query_id>/seg0.webm``); :func:`media_dir` names it and
:func:`ensure_media` writes whatever is missing, so a learner may render real frames ahead and
the labelling page renders plots for the rest.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable, Mapping
from pathlib import Path

import numpy as np

from oracles.queries import Choice, Comparison, Query, Ranking, Rating, shows_segments

__all__ = [
    "DIMENSION_NAMES_KEY",
    "Renderer",
    "VIDEO_EXT",
    "clip_names",
    "clip_title",
    "clips_of",
    "encode_video",
    "ensure_media",
    "equal_options",
    "position_axes",
    "media_dir",
    "plot_clips",
    "plot_frames",
    "shared_ylim",
]

VIDEO_EXT = ".webm"
"""File extension of the clips (WebM, VP8)."""

Renderer = Callable[[Query], Mapping[str, np.ndarray]]
"""Maps a query to frames per clip name (see :func:`clip_names`), each (T, H, W, 3) uint8."""

DIMENSION_NAMES_KEY = "dimension_names"
"""Query-context key of the d names of a clip array's columns (e.g. a segment's observation and
action coordinates, ``["cos θ", "sin θ", "θ̇ [rad/s]", "torque [N m]"]``)."""


def clip_names(query: Query) -> tuple[str, ...]:
    """Names of the clips a query is shown with.

    ``seg0, seg1`` (comparison), ``rollout`` (rating), ``option0 .. option<k-1>`` (a choice or
    ranking of segments, :func:`oracles.queries.shows_segments`), or none (a choice or ranking
    of reproductions, which the page plots itself).

    Raises:
        TypeError: if ``query`` is not a query.
    """
    if isinstance(query, Comparison):
        return ("seg0", "seg1")
    if isinstance(query, Rating):
        return ("rollout",)
    if isinstance(query, (Choice, Ranking)):
        return tuple(f"option{i}" for i in range(len(query.options))) \
            if shows_segments(query) else ()
    raise TypeError(
        f"query must be a Choice, Rating, Comparison or Ranking, got {type(query).__name__}")


def clip_title(name: str) -> str:
    """How the page names a clip: ``seg0`` -> "Left segment", ``option2`` -> "Option 3".

    The page numbers options from 1 (its cards and keys), so a clip's title does too.
    """
    if name in ("seg0", "seg1"):
        return "Left segment" if name == "seg0" else "Right segment"
    if name == "rollout":
        return "Roll-out"
    if name.startswith("option") and name[6:].isdigit():
        return f"Option {int(name[6:]) + 1}"
    return name


def clips_of(query: Query) -> dict[str, np.ndarray]:
    """The arrays behind each clip, (T, d) each.

    ``seg0``/``seg1``, ``rollout``, or ``option<i>``: the i-th option's trajectory.
    """
    if isinstance(query, (Choice, Ranking)):
        return {name: opt.trajectory
                for name, opt in zip(clip_names(query), query.options, strict=False)}
    return {name: getattr(query, name) for name in clip_names(query)}


def equal_options(query: Choice | Ranking, rtol: float = 1e-6, atol: float = 1e-9
                  ) -> list[tuple[int, ...]]:
    """Groups of a choice's or ranking's options that a person cannot tell apart.

    Two options are equal when their trajectories (and, where both have them, their objective
    values) agree within ``rtol``/``atol``; the page then says so instead of asking the person
    to guess between them.

    Returns:
        Each group of two or more equal options, as sorted 0-based indices, in index order.
    """
    opts = query.options
    seen: set[int] = set()
    groups = []
    for i, a in enumerate(opts):
        if i in seen:
            continue
        group = [i]
        for j in range(i + 1, len(opts)):
            b = opts[j]
            if j in seen or a.trajectory.shape != b.trajectory.shape:
                continue
            same = np.allclose(a.trajectory, b.trajectory, rtol=rtol, atol=atol)
            if same and a.objectives.shape == b.objectives.shape:
                same = np.allclose(a.objectives, b.objectives, rtol=rtol, atol=atol)
            if same:
                group.append(j)
        if len(group) > 1:
            seen.update(group)
            groups.append(tuple(group))
    return groups


def position_axes(query: Query, d: int) -> list[str]:
    """Axis titles of a d-dimensional position plot: the context's names, else x, y, z [m].

    Elastic-map demonstrations are positions in metres (:mod:`prefenvs.elmap.demos`); a
    producer with other coordinates names them in ``context["dimension_names"]``.
    """
    named = _dimension_names(query, d)
    if named is not None:
        return list(named)
    return [f"{c} [m]" for c in "xyz"][:d] if d <= 3 else [f"x{j}" for j in range(d)]


def media_dir(store_path: str | os.PathLike[str], query_id: str) -> Path:
    """Folder of the media of one query: ``<store_path>.media/<query_id>``."""
    if not query_id or not all(c in "0123456789abcdef" for c in query_id):
        raise ValueError(f"query_id must be a hex content id, got {query_id!r}")
    return Path(f"{os.fspath(store_path)}.media") / query_id


def _check_frames(name: str, frames: np.ndarray) -> np.ndarray:
    frames = np.asarray(frames)
    if frames.ndim != 4 or frames.shape[-1] != 3 or frames.shape[0] < 1:
        raise ValueError(f"{name} must have shape (T, H, W, 3) with T >= 1, got {frames.shape}")
    if frames.dtype != np.uint8:
        raise ValueError(f"{name} must have dtype uint8 (rgb_array frames), got {frames.dtype}")
    return frames


def encode_video(frames: np.ndarray, path: str | os.PathLike[str], *, fps: float = 20.0) -> Path:
    """Write frames as a WebM (VP8) clip, atomically (a reader never sees half a file).

    Args:
        frames: shape (T, H, W, 3), uint8 RGB, e.g. ``env.render()`` results stacked. Odd sizes
            are padded to even ones (the codec needs even sizes).
        path: output file; its folder is created.
        fps: frames per second, > 0 (default 20).

    Returns:
        The path written.

    Raises:
        ValueError: if the frames have the wrong shape or dtype, or ``fps <= 0``.
    """
    import imageio.v3 as iio

    frames = _check_frames("frames", frames)
    if not fps > 0:
        raise ValueError(f"fps must be > 0, got {fps}")
    pad_h, pad_w = frames.shape[1] % 2, frames.shape[2] % 2
    if pad_h or pad_w:
        frames = np.pad(frames, ((0, 0), (0, pad_h), (0, pad_w), (0, 0)), mode="edge")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(suffix=VIDEO_EXT, dir=path.parent)
    os.close(fd)
    try:
        iio.imwrite(
            tmp,
            frames,
            extension=VIDEO_EXT,
            fps=fps,
            codec="libvpx",
            quality=None,
            macro_block_size=1,
            # libvpx's defaults (good deadline, look-ahead of 25 frames) spend seconds per clip;
            # realtime without look-ahead is about 10x faster at 1 Mbit/s.
            output_params=[
                "-deadline", "realtime", "-cpu-used", "8", "-b:v", "1M",
                "-auto-alt-ref", "0", "-lag-in-frames", "0",
            ],
            ffmpeg_log_level="error",
        )
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return path


def plot_frames(
    trajectory: np.ndarray,
    *,
    labels: tuple[str, ...] | None = None,
    title: str = "",
    size: tuple[int, int] = (480, 270),
    ylim: tuple[float, float] | None = None,
) -> np.ndarray:
    """Frames of a line plot of a trajectory with a moving time cursor, one frame per step.

    The plot is drawn once with matplotlib; the cursor is painted into copies of it, so a
    100-step clip costs one figure, not a hundred.

    Args:
        trajectory: shape (T, d), any units (each coordinate is one line against the step).
        labels: d names for the legend (at most 8 lines are labelled); None for ``x0, x1, ...``.
        title: figure title.
        size: (width, height) of each frame in pixels.
        ylim: (low, high) of the value axis; None fits this trajectory (pass
            :func:`shared_ylim` of all clips of a query so that they share one scale).

    Returns:
        Frames, shape (T, height, width, 3), uint8.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.ticker import MaxNLocator

    traj = np.asarray(trajectory, dtype=float)
    if traj.ndim != 2 or traj.shape[0] < 1:
        raise ValueError(f"trajectory must have shape (T, d) with T >= 1, got {traj.shape}")
    T, d = traj.shape
    if labels is not None and len(labels) != d:
        raise ValueError(f"labels must name the d={d} coordinates, got {len(labels)}")
    width, height = size
    dpi = 100
    fig = Figure(figsize=(width / dpi, height / dpi), dpi=dpi)
    canvas = FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    steps = np.arange(T)
    for j in range(d):
        name = (labels[j] if labels else f"x{j}") if j < 8 else None
        ax.plot(steps, traj[:, j], lw=1.2, label=name)
    ax.set_xlim(0, max(T - 1, 1))
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))  # steps are counted
    if ylim is not None:
        ax.set_ylim(*ylim)
    ax.set_xlabel("time step")
    ax.set_ylabel("value (units in the legend)" if labels else "value")
    if title:
        ax.set_title(title, fontsize=9)
    if d <= 8:
        ax.legend(fontsize=6, loc="upper right", ncols=min(d, 4))
    fig.tight_layout()
    canvas.draw()
    background = np.asarray(canvas.buffer_rgba())[..., :3].copy()
    # Pixel column of each time step and the axes' vertical extent (image rows grow downwards).
    x_px = ax.transData.transform(np.column_stack([steps, np.zeros(T)]))[:, 0]
    bbox = ax.get_window_extent()
    height_px = background.shape[0]
    top, bottom = int(round(height_px - bbox.y1)), int(round(height_px - bbox.y0))
    frames = np.repeat(background[None], T, axis=0)
    for t in range(T):
        col = int(np.clip(round(x_px[t]), 0, background.shape[1] - 2))
        frames[t, top:bottom, col : col + 2] = (220, 30, 30)
    return frames


def shared_ylim(arrays: list[np.ndarray], pad: float = 0.05) -> tuple[float, float]:
    """One value range for several trajectories: their joint min and max, padded by ``pad``.

    Non-finite values are ignored; a constant (or empty) range becomes +-1 around its value.
    """
    values = np.concatenate([np.asarray(a, dtype=float).ravel() for a in arrays]) \
        if arrays else np.zeros(0)
    values = values[np.isfinite(values)]
    if values.size == 0:
        return -1.0, 1.0
    lo, hi = float(values.min()), float(values.max())
    if hi - lo <= 1e-12 * max(1.0, abs(lo), abs(hi)):
        return lo - 1.0, hi + 1.0
    margin = pad * (hi - lo)
    return lo - margin, hi + margin


def _dimension_names(query: Query, d: int) -> tuple[str, ...] | None:
    names = query.context.get(DIMENSION_NAMES_KEY)
    if isinstance(names, (list, tuple)) and len(names) == d \
            and all(isinstance(n, str) for n in names):
        return tuple(names)
    return None


def plot_clips(
    query: Query,
    *,
    labels: tuple[str, ...] | None = None,
    names: tuple[str, ...] | None = None,
    size: tuple[int, int] = (480, 270),
) -> dict[str, np.ndarray]:
    """Line-plot frames of a query's clips, all on one y-scale, titled as the page names them.

    Args:
        query: the query whose clips (:func:`clips_of`, each (T, d)) are drawn.
        labels: d names of the columns; None takes ``query.context["dimension_names"]`` when it
            has d strings, else ``x0, x1, ...``.
        names: which clips to draw (default all of :func:`clip_names`).
        size: (width, height) of each frame in pixels.

    Returns:
        Frames per clip name, each (T, height, width, 3) uint8.
    """
    arrays = clips_of(query)
    ylim = shared_ylim(list(arrays.values()))  # over every clip, drawn now or not
    out = {}
    for name in names if names is not None else tuple(arrays):
        arr = np.asarray(arrays[name], dtype=float)
        names_here = labels if labels is not None else _dimension_names(query, arr.shape[1])
        out[name] = plot_frames(arr, labels=names_here, title=clip_title(name), size=size,
                                ylim=ylim)
    return out


def ensure_media(
    store_path: str | os.PathLike[str],
    query: Query,
    render: Renderer | None = None,
    *,
    fps: float = 20.0,
) -> dict[str, Path]:
    """Write the clips of ``query`` that are missing from its media folder.

    Args:
        store_path: the label store's file; media go to ``<store_path>.media/<query_id>/``.
        query: the query to show.
        render: gives real frames per clip name (e.g. from an env's ``rgb_array`` rendering);
            clips it does not return, or all when None, become trajectory plots.
        fps: frames per second of the clips.

    Returns:
        Path of each clip by name (none for a choice or ranking of reproductions, which the
        page plots itself).
    """
    folder = media_dir(store_path, query.query_id)
    names = clip_names(query)
    paths = {name: folder / f"{name}{VIDEO_EXT}" for name in names}
    missing = [name for name in names if not paths[name].exists()]
    if not missing:
        return paths
    rendered = dict(render(query)) if render is not None else {}
    unknown = set(rendered) - set(names)
    if unknown:
        raise ValueError(
            f"render returned clips {sorted(unknown)} that a {query.kind} query does not have; "
            f"expected names among {list(names)}"
        )
    plotted = plot_clips(query, names=tuple(n for n in missing if n not in rendered))
    for name in missing:
        frames = _check_frames(f"render(query)[{name!r}]", rendered[name]) \
            if name in rendered else plotted[name]
        encode_video(frames, paths[name], fps=fps)
    return paths
