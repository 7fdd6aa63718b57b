"""Rendering queries for people: videos of segments and roll-outs, trajectory plots.

A person compares or rates what they can see. An environment with ``rgb_array`` rendering gives
frames, shape (T, H, W, 3) uint8, which :func:`encode_video` turns into a WebM (VP8) clip that
every Chromium plays. For an environment without rendering, :func:`plot_frames` draws the
trajectory as a line plot of its d coordinates over time with a cursor that moves along, one
frame per time step, so the clip plays in step with the segment.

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
    "Renderer",
    "VIDEO_EXT",
    "clip_names",
    "clips_of",
    "encode_video",
    "ensure_media",
    "media_dir",
    "plot_frames",
]

VIDEO_EXT = ".webm"
"""File extension of the clips (WebM, VP8)."""

Renderer = Callable[[Query], Mapping[str, np.ndarray]]
"""Maps a query to frames per clip name (see :func:`clip_names`), each (T, H, W, 3) uint8."""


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


def clips_of(query: Query) -> dict[str, np.ndarray]:
    """The arrays behind each clip, (T, d) each.

    ``seg0``/``seg1``, ``rollout``, or ``option<i>``: the i-th option's trajectory.
    """
    if isinstance(query, (Choice, Ranking)):
        return {name: opt.trajectory
                for name, opt in zip(clip_names(query), query.options, strict=False)}
    return {name: getattr(query, name) for name in clip_names(query)}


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
) -> np.ndarray:
    """Frames of a line plot of a trajectory with a moving time cursor, one frame per step.

    The plot is drawn once with matplotlib; the cursor is painted into copies of it, so a
    100-step clip costs one figure, not a hundred.

    Args:
        trajectory: shape (T, d), any units (each coordinate is one line against the step).
        labels: d names for the legend (at most 8 lines are labelled); None for ``x0, x1, ...``.
        title: figure title.
        size: (width, height) of each frame in pixels.

    Returns:
        Frames, shape (T, height, width, 3), uint8.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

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
    ax.set_xlabel("time step")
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
    arrays = clips_of(query)
    features = getattr(query, "features", None)
    for name in missing:
        if name in rendered:
            frames = _check_frames(f"render(query)[{name!r}]", rendered[name])
        else:
            arr = arrays[name]
            labels = tuple(features) if features and len(features) == arr.shape[1] else None
            frames = plot_frames(arr, labels=labels, title=name)
        encode_video(frames, paths[name], fps=fps)
    return paths
