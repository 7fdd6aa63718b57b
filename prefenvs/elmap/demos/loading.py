"""Opening a demonstration file and picking one demonstration (and columns) out of it."""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from oracles.errors import DemonstrationError
from prefenvs.elmap.demos.readers import _READERS, SUPPORTED_SUFFIXES, _Collection
from prefenvs.elmap.demos.resampling import resample
from prefenvs.elmap.demos.validation import _check_n, validate_demonstration

__all__ = ["count_demonstrations", "load_demonstration"]


def _open(path: str | os.PathLike[str], key: str | None) -> tuple[Path, str, _Collection]:
    """Check ``path`` and ``key`` and read the file with the reader of its suffix.

    Returns:
        The path, the name error messages use for the file, and what it holds (unvalidated).
    """
    if isinstance(path, (str, os.PathLike)):
        p = Path(path)
    else:
        raise TypeError(
            f"path must be a str or os.PathLike, got {type(path).__name__}; "
            "for an array use validate_demonstration(array)"
        )
    if key is not None and not isinstance(key, str):
        raise TypeError(f"key must be a str or None, got {key!r} ({type(key).__name__})")
    source = f"demonstration file '{p}'"
    suffix = p.suffix.lower()
    reader = _READERS.get(suffix)
    if reader is None:
        raise DemonstrationError(
            f"{source}: unknown file type {p.suffix or '(no suffix)'!r}; supported suffixes: "
            f"{', '.join(SUPPORTED_SUFFIXES)}"
        )
    if not p.exists():
        raise DemonstrationError(f"{source}: file not found")
    if not p.is_file():
        raise DemonstrationError(f"{source}: not a regular file")
    return p, source, reader(p, key, source)


def _select_columns(
    array: Any, columns: int | str | Sequence[int | str], names: list[str] | None, source: str
) -> np.ndarray:
    """Columns ``columns`` (indices, or header ``names``) of a 2-D ``(n, d)`` array, in order.

    An array that is not 2-D is returned as it is, for :func:`validate_demonstration` to report.
    """
    arr = np.asarray(array)
    if arr.ndim != 2:
        return arr  # validate_demonstration reports the shape
    width = arr.shape[1]
    wanted = [columns] if isinstance(columns, (int, np.integer, str)) else list(columns)
    if not wanted:
        raise ValueError("columns must select at least one column, got an empty sequence")
    idx: list[int] = []
    for c in wanted:
        if isinstance(c, str):
            if names is None:
                raise DemonstrationError(
                    f"{source}: column name {c!r} given, but the file has no header row; "
                    "select columns by index"
                )
            if c not in names:
                raise DemonstrationError(
                    f"{source}: no column named {c!r}; the header has {', '.join(names)}"
                )
            idx.append(names.index(c))
        elif isinstance(c, (int, np.integer)) and not isinstance(c, (bool, np.bool_)):
            if not -width <= c < width:
                raise DemonstrationError(
                    f"{source}: column {c} is out of range; the data has {width} columns"
                )
            idx.append(int(c))
        else:
            raise TypeError(f"columns must hold ints or str, got {c!r} ({type(c).__name__})")
    return arr[:, idx]



def count_demonstrations(path: str | os.PathLike[str], key: str | None = None) -> int:
    """Count the demonstrations a file holds.

    Args:
        path: a file with one of :data:`SUPPORTED_SUFFIXES`.
        key: which array/dataset/variable or field, as for :func:`load_demonstration`;
            ``None`` picks the default.

    Returns:
        ``k`` for a 3-D ``(k, n, d)`` array, an object/cell array or a MATLAB struct array of
        ``k`` elements; ``1`` for a single 2-D array or a text file. The demonstrations
        themselves are not checked.

    Raises:
        DemonstrationError: if the file is missing, of an unknown type or unreadable, or
            ``key`` matches nothing in it.
    """
    _, _, collection = _open(path, key)
    return collection.count


def load_demonstration(
    path: str | os.PathLike[str],
    n: int | None = None,
    index: int = 0,
    *,
    key: str | None = None,
    columns: int | str | Sequence[int | str] | None = None,
) -> np.ndarray:
    """Load one demonstration from a file, check it and optionally resample it.

    Args:
        path: file to read, by suffix (see the module docstring): ``.npy``, ``.npz``,
            ``.csv``/``.txt``, ``.h5``/``.hdf5`` or ``.mat``.
        n: number of points to resample to, equally spaced in arc length (see
            :func:`resample`), an integer ``>= 5``. ``None`` (default) keeps the file's points.
        index: which demonstration of a file that holds several (a 3-D array's first axis, an
            object or cell array, a MATLAB struct array such as RAIL's ``dataset``); negative
            values count from the end. Default 0.
        key: ``.npz``: the array's name (default: the only, or else the first array).
            ``.h5``: the path of a dataset, e.g. ``"demos/0/pos"`` (default: the only 2-D
            dataset). ``.mat``: a struct field (default ``"pos"``), a variable name, or
            ``"variable/field"`` (default variable: ``dataset`` if present). Not allowed for
            ``.npy`` and text files.
        columns: column index, header name (text files with a header row), or a sequence of
            them, selecting columns of the loaded ``(n, d)`` array before it is checked, in the
            given order. ``None`` (default) keeps all columns.

    Returns:
        float64 array of shape ``(n, d)`` (``n`` from the file when ``n`` is None), in the
        file's units (metres for RAIL positions).

    Raises:
        DemonstrationError: if the file is missing, of an unknown type, unreadable or
            malformed, holds non-numeric text, ``key`` or ``columns`` match nothing, ``index``
            is out of range (the message says how many demonstrations the file holds), or the
            demonstration is invalid (see :func:`validate_demonstration`).
        TypeError: if ``n``, ``index``, ``key`` or ``columns`` has the wrong type.
        ValueError: if ``n < 5``.

    Note:
        ``.npy``/``.npz`` object arrays (pickles) are refused: unpickling can run code.
    """
    if n is not None:
        n = _check_n(n)
    _, source, collection = _open(path, key)
    raw, name = _pick(collection, index, source)
    if columns is not None:
        raw = _select_columns(raw, columns, collection.names, name)
    demo = validate_demonstration(raw, name=name)
    return resample(demo, n) if n is not None else demo


def _pick(collection: _Collection, index: int, source: str) -> tuple[Any, str]:
    """Demonstration ``index`` of a file's collection and the name error messages use."""
    if isinstance(index, (bool, np.bool_)) or not isinstance(index, (int, np.integer)):
        raise TypeError(f"index must be an integer, got {index!r} ({type(index).__name__})")
    count = collection.count
    if not -count <= index < count:
        held = (
            "holds no demonstrations"
            if count == 0
            else f"holds {count} demonstration{'s' if count != 1 else ''} "
            f"(valid indices 0 to {count - 1})"
        )
        raise DemonstrationError(f"{source}: index {index} is out of range; the file {held}")
    i = int(index) % count
    details = [collection.what] if collection.what else []
    if count > 1:
        details.append(f"index {i}")
    name = f"{source} ({', '.join(details)})" if details else source
    raw = collection.get(i)
    if hasattr(raw, "toarray"):
        raw = raw.toarray()
    return raw, name
