"""Gripper channels recorded beside a demonstration's positions: loading and alignment."""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from oracles.errors import DemonstrationError
from prefenvs.elmap.demos.loading import _open, _pick, _select_columns, load_demonstration
from prefenvs.elmap.demos.resampling import resample, resample_signal
from prefenvs.elmap.demos.validation import MIN_POINTS

__all__ = ["load_demonstration_and_gripper", "load_gripper"]

_COLUMN_FILES = (".csv", ".txt", ".npy")  # files whose gripper channel is a column


def load_gripper(
    path: str | os.PathLike[str], channel: int | str, index: int = 0
) -> np.ndarray:
    """Load the gripper signal that a demonstration file records beside the positions.

    Args:
        path: the demonstration's file (any of :data:`SUPPORTED_SUFFIXES`).
        channel: where the signal is. ``.csv``/``.txt``/``.npy``: a column of the file's
            ``(n, d)`` array, by index or (text files with a header row) by name.
            ``.npz``/``.h5``/``.mat``: the name of an array, a dataset path or a struct field
            (``"gripper"``, ``"demos/0/gripper"``, ``"dataset/gripper"``) holding ``(n,)`` or
            ``(n, 1)`` values.
        index: which demonstration of a file that holds several, as in
            :func:`load_demonstration`.

    Returns:
        float64 array of shape ``(n,)`` with the file's ``n`` (before any resampling: pass it
        with the positions to :func:`resample_signal`); binary or continuous (e.g. the finger
        opening in metres), see :func:`prefenvs.elmap.keypoints.gripper_events`.

    Raises:
        DemonstrationError: if the channel is not in the file, is not one value per point, has
            fewer than :data:`MIN_POINTS` values or holds NaN/inf.
        TypeError: if ``channel`` names a column of a file that has named arrays instead.
    """
    suffix = Path(path).suffix.lower() if isinstance(path, (str, os.PathLike)) else ""
    by_column = suffix in _COLUMN_FILES
    if not by_column and not isinstance(channel, str):
        raise TypeError(
            f"channel must name an array, dataset or struct field of a {suffix or 'this'} "
            f"file, got {channel!r}"
        )
    _, source, collection = _open(path, None if by_column else channel)
    raw, name = _pick(collection, index, source)
    if by_column:
        raw = _select_columns(raw, channel, collection.names, name)
        name = f"{name}, gripper column {channel!r}"
    else:
        name = f"{name}, gripper"
    try:
        signal = np.asarray(raw, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise DemonstrationError(f"{name}: must be numeric ({exc})") from exc
    if signal.ndim == 2 and 1 in signal.shape:
        signal = signal.ravel()
    if signal.ndim != 1:
        raise DemonstrationError(
            f"{name}: must hold one value per point, shape (n,) or (n, 1), got {signal.shape}"
        )
    if signal.size < MIN_POINTS:
        raise DemonstrationError(f"{name}: has {signal.size} values, needs {MIN_POINTS}")
    bad = np.flatnonzero(~np.isfinite(signal))
    if bad.size:
        raise DemonstrationError(
            f"{name}: holds NaN or inf at point {int(bad[0])} ({bad.size} in all)"
        )
    return signal


def load_demonstration_and_gripper(
    path: str | os.PathLike[str],
    gripper: int | str,
    n: int | None = None,
    index: int = 0,
    *,
    key: str | None = None,
    columns: int | str | Sequence[int | str] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Load a demonstration's positions and its gripper channel, aligned and resampled alike.

    Args:
        path: the file, as for :func:`load_demonstration`.
        gripper: the gripper channel, as ``channel`` of :func:`load_gripper`.
        n: resample both to this many points (arc length); ``None`` keeps the file's.
        index: which demonstration of a file that holds several.
        key: where the positions are in a ``.npz``/``.h5``/``.mat`` file, as for
            :func:`load_demonstration`.
        columns: the position columns; ``None`` takes all, except that in a
            ``.csv``/``.txt``/``.npy`` file the gripper column is left out.

    Returns:
        Positions, shape (n, d), and the gripper signal, shape (n,) (resampled with
        :func:`resample_signal` when ``n`` is given).

    Raises:
        DemonstrationError: as :func:`load_demonstration` and :func:`load_gripper`, and when
            the channel does not hold one value per waypoint.
    """
    signal = load_gripper(path, gripper, index=index)
    suffix = Path(path).suffix.lower()
    if columns is None and suffix in _COLUMN_FILES:
        _, source, collection = _open(path, None)
        raw, _ = _pick(collection, index, source)
        width = np.shape(raw)[1]  # 2-D: load_gripper selected a column of it
        # load_gripper found the channel, so a name is in the header and an index in range
        drop = (collection.names or []).index(gripper) if isinstance(gripper, str) \
            else int(gripper) % width
        columns = [c for c in range(width) if c != drop]
    demo = load_demonstration(path, index=index, key=key, columns=columns)
    if signal.shape != (demo.shape[0],):
        raise DemonstrationError(
            f"demonstration file '{path}': the gripper channel {gripper!r} has {signal.size} "
            f"values for {demo.shape[0]} waypoints; it must hold one per waypoint"
        )
    if n is None:
        return demo, signal
    return resample(demo, n), resample_signal(demo, signal, n)
