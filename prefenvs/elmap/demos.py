"""Loading, checking and resampling demonstrations for the elastic-map skill model.

A demonstration is a float64 array of shape ``(n, d)``: ``n >= 5`` waypoints in ``d >= 1``
dimensions (positions in metres for the bundled and RAIL demonstrations). Files are read by
suffix:

========================  =====================================================================
suffix                    content
========================  =====================================================================
``.npy``                  a 2-D ``(n, d)`` array; a 3-D ``(k, n, d)`` array or a 1-D object
                          array of ``(n_i, d)`` arrays holds ``k`` demonstrations (``index``)
``.npz``                  ``key`` names the array (default: the only, or else the first one)
``.csv``, ``.txt``        numbers separated by commas or whitespace; an optional header row is
                          skipped (its names may be used in ``columns``); ``#`` lines are
                          comments
``.h5``, ``.hdf5``        ``key`` is the path of a dataset inside the file (``"demos/0/pos"``);
                          a 3-D dataset holds ``k`` demonstrations (``index``)
``.mat``                  MATLAB (``scipy.io.loadmat``, files up to v7): a struct array such as
                          the RAIL dataset's ``dataset`` (``index`` picks the element, ``key``
                          the field, default ``"pos"``), a cell array of demonstrations, or a
                          plain 2-D/3-D numeric variable
========================  =====================================================================

Every problem raises :class:`oracles.errors.DemonstrationError` with a message that names the
source (the file path, or ``"demonstration"`` for an array passed directly) and the problem.
"""

from __future__ import annotations

import os
import zipfile
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from oracles.errors import DemonstrationError

__all__ = [
    "MAX_MAGNITUDE",
    "MIN_EXTENT",
    "MIN_POINTS",
    "SUPPORTED_SUFFIXES",
    "count_demonstrations",
    "load_demonstration",
    "load_demonstration_and_gripper",
    "load_gripper",
    "resample",
    "resample_signal",
    "validate_demonstration",
]

MIN_POINTS = 5
"""Fewest waypoints a demonstration may have (the elastic map needs third differences)."""

MAX_MAGNITUDE = 1e100
"""Largest |value| a demonstration may hold. The objectives square differences (SSE, jerk), so
values near 1e300 overflow them to inf; at 1e100 the squares (1e200, times the jerk stencil's
64 and the number of points) stay far inside float64."""
MIN_EXTENT = 1e-100
"""Smallest extent (largest ``max - min`` over the columns) a moving demonstration may have.
Near 1e-300 the squared differences underflow to 0 and every objective reads 0; at 1e-100 the
squared third differences of a million points (1e-236) are still normal floats."""

SUPPORTED_SUFFIXES: tuple[str, ...] = (".npy", ".npz", ".csv", ".txt", ".h5", ".hdf5", ".mat")
"""File suffixes :func:`load_demonstration` reads (compared case-insensitively)."""

_MAT_DEFAULT_VARIABLE = "dataset"  # the RAIL LfD dataset's struct array
_MAT_DEFAULT_FIELD = "pos"
_MAX_LISTED = 20  # datasets / variables named in an error message


# --------------------------------------------------------------------------------------------
# Validation and resampling of arrays
# --------------------------------------------------------------------------------------------


def validate_demonstration(array: Any, name: str = "demonstration") -> np.ndarray:
    """Check a demonstration and return it as a fresh C-contiguous float64 array.

    Use this for arrays that users pass directly; :func:`load_demonstration` applies it to
    everything it reads.

    Args:
        array: waypoints, array-like of shape ``(n, d)`` with ``n >= 5`` and ``d >= 1``, any
            real numeric dtype (units are kept; metres for positions).
        name: how error messages name the source, e.g. a file path. Default
            ``"demonstration"``.

    Returns:
        A copy of ``array`` as float64, shape ``(n, d)``; the caller's array is never aliased.

    Raises:
        DemonstrationError: if ``array`` is not numeric, not 2-D (a 1-D array of shape ``(n,)``
            should be reshaped with ``reshape(-1, 1)``), has fewer than 5 points or no columns,
            holds NaN or inf (the message gives the first bad row), if all points are
            identical, or if its values are too large (beyond :data:`MAX_MAGNITUDE`) or it moves
            too little (less than :data:`MIN_EXTENT`) for finite, non-zero objectives.
    """
    if isinstance(array, (str, bytes, os.PathLike)):
        raise DemonstrationError(
            f"{name}: expected an array of shape (n, d), got the path {os.fsdecode(array)!r}; "
            "use load_demonstration(path) to read a file"
        )
    try:
        arr = np.asarray(array)
    except (TypeError, ValueError) as exc:
        raise DemonstrationError(
            f"{name}: cannot be converted to an array of shape (n, d) "
            f"(rows of different lengths?): {exc}"
        ) from exc
    if arr.dtype.kind == "c":
        raise DemonstrationError(f"{name}: must be real-valued, got complex dtype {arr.dtype}")
    if arr.dtype.kind == "O":
        try:
            arr = arr.astype(np.float64)
        except (TypeError, ValueError) as exc:
            raise DemonstrationError(
                f"{name}: must be numeric, got an object array that cannot be converted to "
                f"float64 ({exc})"
            ) from exc
    elif arr.dtype.kind not in "iuf":
        raise DemonstrationError(f"{name}: must be numeric, got dtype {arr.dtype}")

    if arr.ndim == 1:
        raise DemonstrationError(
            f"{name}: must be a 2-D array of shape (n, d), got a 1-D array of shape {arr.shape}; "
            "for a one-dimensional signal use array.reshape(-1, 1)"
        )
    if arr.ndim != 2:
        raise DemonstrationError(
            f"{name}: must be a 2-D array of shape (n, d), got shape {arr.shape}"
        )
    n, d = arr.shape
    if d == 0:
        raise DemonstrationError(f"{name}: has no columns (shape {arr.shape}); need d >= 1")
    if n < MIN_POINTS:
        hint = "; is it transposed? try array.T" if d >= MIN_POINTS else ""
        raise DemonstrationError(
            f"{name}: has {n} points, needs at least {MIN_POINTS} (shape {arr.shape}){hint}"
        )

    arr = np.array(arr, dtype=np.float64, order="C", copy=True)
    bad = ~np.isfinite(arr)
    if bad.any():
        bad_rows = np.flatnonzero(bad.any(axis=1))
        row = int(bad_rows[0])
        col = int(np.flatnonzero(bad[row])[0])
        value = arr[row, col]
        what = "NaN" if np.isnan(value) else ("inf" if value > 0 else "-inf")
        raise DemonstrationError(
            f"{name}: contains {what} at row {row}, column {col} (first of {bad_rows.size} "
            f"non-finite rows out of {n}); remove or interpolate the non-finite rows"
        )
    if not np.ptp(arr, axis=0).any():
        raise DemonstrationError(
            f"{name}: all {n} points are identical ({arr[0].tolist()}); a demonstration must move"
        )
    biggest = float(np.abs(arr).max())
    if biggest > MAX_MAGNITUDE:
        row, col = (int(i) for i in np.unravel_index(np.abs(arr).argmax(), arr.shape))
        raise DemonstrationError(
            f"{name}: holds {arr[row, col]:.3g} at row {row}, column {col}; values beyond "
            f"+-{MAX_MAGNITUDE:g} overflow the squared objectives (SSE, jerk) to inf, so "
            "rescale the demonstration (e.g. to metres) first"
        )
    extent = float(np.ptp(arr, axis=0).max())
    if extent < MIN_EXTENT:
        raise DemonstrationError(
            f"{name}: spans only {extent:.3g} (largest max - min over the columns); below "
            f"{MIN_EXTENT:g} the squared objectives underflow to 0, so rescale the "
            "demonstration (e.g. to metres) first"
        )
    return arr


def _check_n(n: Any) -> int:
    """Return ``n`` as an int after checking it is an integer >= MIN_POINTS."""
    if isinstance(n, (bool, np.bool_)) or not isinstance(n, (int, np.integer)):
        raise TypeError(f"n must be an integer >= {MIN_POINTS}, got {n!r} ({type(n).__name__})")
    if n < MIN_POINTS:
        raise ValueError(f"n must be an integer >= {MIN_POINTS}, got {n}")
    return int(n)


def resample(demo: Any, n: int) -> np.ndarray:
    """Resample a demonstration to ``n`` points equally spaced in arc length.

    The polyline through the waypoints is parametrized by cumulative Euclidean arc length and
    linearly interpolated at ``n`` equally spaced arc-length positions, so consecutive output
    points are equally far apart *along the polyline* (their straight-line distance is shorter
    where a corner is cut). Repeated consecutive points (zero-length segments, e.g. a robot at
    rest) are skipped. The first and last points are kept exactly.

    Args:
        demo: waypoints, array-like of shape ``(T, d)``, ``T >= 5``, any unit (metres for
            positions); checked with :func:`validate_demonstration`.
        n: number of output points, an integer ``>= 5``.

    Returns:
        float64 array of shape ``(n, d)`` in the unit of ``demo``.

    Raises:
        TypeError: if ``n`` is not an integer.
        ValueError: if ``n < 5``.
        DemonstrationError: if ``demo`` is not a valid demonstration.
    """
    n = _check_n(n)
    pts = validate_demonstration(demo)
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)  # (T-1,)
    # Keep a point only if it differs from its predecessor: the kept arc-length positions are
    # then strictly increasing, which np.interp needs.
    keep = np.concatenate(([True], seg > 0.0))
    arc = np.concatenate(([0.0], np.cumsum(seg)))[keep]
    pts_kept = pts[keep]
    total = arc[-1]
    targets = np.linspace(0.0, total, n)
    out = np.empty((n, pts.shape[1]), dtype=np.float64)
    for j in range(pts.shape[1]):
        out[:, j] = np.interp(targets, arc, pts_kept[:, j])
    out[0] = pts[0]
    out[-1] = pts[-1]
    return out


# --------------------------------------------------------------------------------------------
# File readers: each returns how many demonstrations the file holds and a getter for one
# --------------------------------------------------------------------------------------------


class _Collection:
    """The demonstrations a file holds: ``count`` of them, fetched one by one with ``get``."""

    def __init__(
        self,
        count: int,
        get: Callable[[int], Any],
        names: list[str] | None = None,
        what: str = "",
    ) -> None:
        self.count = count
        self.get = get
        self.names = names  # column names from a CSV header row, if any
        self.what = what  # e.g. "key 'pos'", added to error messages


def _single(array: Any, names: list[str] | None = None, what: str = "") -> _Collection:
    return _Collection(1, lambda _i: array, names=names, what=what)


def _stack_or_single(array: Any, what: str = "") -> _Collection:
    """Treat a 3-D array (or 1-D object array) as k demonstrations, anything else as one."""
    if isinstance(array, np.ndarray) and array.dtype.kind == "O" and array.dtype.names is None:
        flat = array.ravel()
        return _Collection(flat.size, lambda i: flat[i], what=what)
    if getattr(array, "ndim", None) == 3:
        return _Collection(array.shape[0], lambda i: array[i], what=what)
    return _single(array, what=what)


def _unreadable(source: str, kind: str, exc: BaseException) -> DemonstrationError:
    return DemonstrationError(f"{source}: cannot read as {kind}: {type(exc).__name__}: {exc}")


def _np_load_checked(source: str, kind: str, loader: Callable[[bool], Any]) -> Any:
    """Run ``loader(allow_pickle=False)``; a pickled object array is refused, never unpickled.

    Unpickling a file can run arbitrary code, and a demonstration never needs it: ragged
    demonstrations go into an .npz (one key each) or an HDF5 file.
    """
    try:
        return loader(False)
    except DemonstrationError:
        raise
    except ValueError as exc:
        if "allow_pickle" in str(exc):
            raise DemonstrationError(
                f"{source}: holds a pickled object array, which prefenvs does not unpickle "
                "(unpickling can run code); save each demonstration as a numeric array, e.g. "
                "np.savez(path, demo0=a, demo1=b) and load with key='demo0'"
            ) from None
        raise _unreadable(source, kind, exc) from exc
    except Exception as exc:  # numpy raises many kinds for corrupt files
        raise _unreadable(source, kind, exc) from exc


def _read_npy(path: Path, key: str | None, source: str) -> _Collection:
    if key is not None:
        raise DemonstrationError(f"{source}: key={key!r} has no meaning for a .npy file")
    with open(path, "rb") as f:
        magic = f.read(6)
    if magic != b"\x93NUMPY":
        raise DemonstrationError(
            f"{source}: not a NumPy .npy file (it does not start with the .npy magic bytes)"
        )
    array = _np_load_checked(source, ".npy", lambda p: np.load(path, allow_pickle=p))
    return _stack_or_single(array)


def _read_npz(path: Path, key: str | None, source: str) -> _Collection:
    if not zipfile.is_zipfile(path):
        raise DemonstrationError(f"{source}: not a NumPy .npz file (not a zip archive)")
    try:
        with np.load(path, allow_pickle=False) as archive:
            names = list(archive.files)
    except Exception as exc:
        raise _unreadable(source, ".npz", exc) from exc
    if not names:
        raise DemonstrationError(f"{source}: the .npz archive holds no arrays")
    if key is None:
        key = names[0]
    elif key not in names:
        raise DemonstrationError(
            f"{source}: no array named {key!r}; the archive holds {_listing(names)}"
        )

    def load(allow_pickle: bool) -> Any:
        with np.load(path, allow_pickle=allow_pickle) as archive:
            return archive[key]

    array = _np_load_checked(source, ".npz", load)
    return _stack_or_single(array, what=f"key {key!r}")


def _parse_float(cell: str) -> float | None:
    try:
        return float(cell)
    except ValueError:
        return None


def _read_text(path: Path, key: str | None, source: str) -> _Collection:
    if key is not None:
        raise DemonstrationError(
            f"{source}: key={key!r} has no meaning for a text file; use columns= to select columns"
        )
    try:
        text = path.read_text(encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError) as exc:
        raise _unreadable(source, "text", exc) from exc

    lines = [
        (lineno, line.strip())
        for lineno, line in enumerate(text.splitlines(), start=1)
        if line.strip() and not line.lstrip().startswith("#")
    ]
    if not lines:
        raise DemonstrationError(f"{source}: the file holds no data rows")
    delimiter = "," if "," in lines[0][1] else None  # None: any whitespace

    def split(line: str) -> list[str]:
        if delimiter is not None and line.endswith(delimiter):
            line = line[: -len(delimiter)]
        return [c.strip().strip("\"'") for c in line.split(delimiter)]

    names: list[str] | None = None
    first_cells = split(lines[0][1])
    if any(_parse_float(c) is None for c in first_cells):
        names = first_cells  # a header row
        lines = lines[1:]
    if not lines:
        raise DemonstrationError(f"{source}: the file holds a header row but no data rows")

    width = len(names) if names is not None else len(split(lines[0][1]))
    rows = np.empty((len(lines), width), dtype=np.float64)
    for r, (lineno, line) in enumerate(lines):
        cells = split(line)
        if len(cells) != width:
            raise DemonstrationError(
                f"{source}: malformed table: line {lineno} has {len(cells)} columns, "
                f"expected {width}"
            )
        for c, cell in enumerate(cells):
            value = _parse_float(cell)
            if value is None:
                raise DemonstrationError(
                    f"{source}: non-numeric value {cell!r} at line {lineno}, column {c}"
                )
            rows[r, c] = value
    return _single(rows, names=names)


def _h5_datasets(group: Any) -> list[tuple[str, Any]]:
    import h5py

    found: list[tuple[str, Any]] = []

    def visit(name: str, obj: Any) -> None:
        if isinstance(obj, h5py.Dataset):
            found.append((name, obj))

    group.visititems(visit)
    return found


def _h5_listing(datasets: list[tuple[str, Any]]) -> str:
    if not datasets:
        return "no datasets"
    return _listing([f"{name} {tuple(ds.shape)} {ds.dtype}" for name, ds in datasets])


def _read_hdf5(path: Path, key: str | None, source: str) -> _Collection:
    try:
        import h5py
    except ImportError as exc:  # pragma: no cover - h5py is a dependency
        raise DemonstrationError(f"{source}: reading HDF5 files needs h5py ({exc})") from exc
    try:
        f = h5py.File(path, "r")
    except Exception as exc:
        raise _unreadable(source, "HDF5", exc) from exc
    try:
        if key is None:
            datasets = _h5_datasets(f)
            two_d = [(n, ds) for n, ds in datasets if ds.ndim == 2]
            three_d = [(n, ds) for n, ds in datasets if ds.ndim == 3]
            if len(two_d) == 1:
                name, ds = two_d[0]
            elif not two_d and len(three_d) == 1:
                name, ds = three_d[0]
            else:
                raise DemonstrationError(
                    f"{source}: pass key= (the path of a dataset in the file); found "
                    f"{_h5_listing(datasets)}"
                )
        else:
            name = key.strip("/")
            if name not in f:
                found = _h5_listing(_h5_datasets(f))
                raise DemonstrationError(f"{source}: no dataset {key!r} in the file; found {found}")
            ds = f[name]
            if not isinstance(ds, h5py.Dataset):
                raise DemonstrationError(
                    f"{source}: {key!r} is a group, not a dataset; it holds "
                    f"{_h5_listing(_h5_datasets(ds))}"
                )
        what = f"key {name!r}"
        try:
            if ds.ndim == 3:
                count = int(ds.shape[0])
                # read lazily: only the selected demonstration is loaded
                return _Collection(count, lambda i: _h5_read(path, name, i, source), what=what)
            return _single(ds[()], what=what)
        except DemonstrationError:
            raise
        except Exception as exc:
            raise _unreadable(source, f"HDF5 dataset {name!r}", exc) from exc
    finally:
        f.close()


def _h5_read(path: Path, name: str, index: int, source: str) -> np.ndarray:
    import h5py

    try:
        with h5py.File(path, "r") as f:
            return f[name][index]
    except Exception as exc:
        raise _unreadable(source, f"HDF5 dataset {name!r}", exc) from exc


def _mat_describe(name: str, value: Any) -> str:
    shape = "x".join(str(s) for s in getattr(value, "shape", ()))
    if isinstance(value, np.ndarray) and value.dtype.names is not None:
        return f"{name} ({shape} struct: {', '.join(value.dtype.names)})"
    if isinstance(value, np.ndarray) and value.dtype.kind == "O":
        return f"{name} ({shape} cell)"
    return f"{name} ({shape} {getattr(value, 'dtype', type(value).__name__)})"


def _read_mat(path: Path, key: str | None, source: str) -> _Collection:
    import scipy.io

    try:
        contents = scipy.io.loadmat(path)
    except NotImplementedError as exc:  # MATLAB v7.3 files are HDF5
        raise DemonstrationError(
            f"{source}: MATLAB v7.3 files are not supported by scipy.io.loadmat ({exc}); "
            "save it with save(..., '-v7') or export the array to .h5/.npy"
        ) from exc
    except Exception as exc:
        raise _unreadable(source, "MATLAB .mat", exc) from exc

    variables = {k: v for k, v in contents.items() if not k.startswith("__")}
    listing = _listing([_mat_describe(k, v) for k, v in variables.items()])
    if not variables:
        raise DemonstrationError(f"{source}: the .mat file holds no variables")

    def is_struct(v: Any) -> bool:
        return isinstance(v, np.ndarray) and v.dtype.names is not None

    structs = [k for k, v in variables.items() if is_struct(v)]
    if _MAT_DEFAULT_VARIABLE in structs:
        default_struct: str | None = _MAT_DEFAULT_VARIABLE
    elif len(structs) == 1:
        default_struct = structs[0]
    else:
        default_struct = None

    field: str | None = None
    if key is None:
        if default_struct is not None:
            var = default_struct
        else:
            candidates = [
                k
                for k, v in variables.items()
                if (is_struct(v) and _MAT_DEFAULT_FIELD in v.dtype.names)
                or (isinstance(v, np.ndarray) and v.dtype.kind == "O")
                or (getattr(v, "ndim", 0) in (2, 3) and min(v.shape) > 0)
            ]
            if len(candidates) != 1:
                raise DemonstrationError(
                    f"{source}: pass key= (a variable name, a struct field, or "
                    f"'variable/field'); the file holds {listing}"
                )
            var = candidates[0]
    elif "/" in key:
        var, field = key.split("/", 1)
        if var not in variables:
            raise DemonstrationError(
                f"{source}: no variable {var!r} (from key {key!r}); the file holds {listing}"
            )
    elif key in variables:
        var = key
    elif default_struct is not None and key in variables[default_struct].dtype.names:
        var, field = default_struct, key
    else:
        fields = (
            f"; fields of struct {default_struct!r}: "
            f"{', '.join(variables[default_struct].dtype.names)}"
            if default_struct is not None
            else ""
        )
        raise DemonstrationError(
            f"{source}: no variable or struct field {key!r}; the file holds {listing}{fields}"
        )

    value = variables[var]
    if hasattr(value, "toarray"):  # a MATLAB sparse matrix
        value = value.toarray()
    if is_struct(value):
        field = field or _MAT_DEFAULT_FIELD
        if field not in value.dtype.names:
            raise DemonstrationError(
                f"{source}: struct {var!r} has no field {field!r}; its fields are "
                f"{', '.join(value.dtype.names)} (pass key='{var}/<field>' or key='<field>')"
            )
        elements = value.ravel(order="F")  # MATLAB linear indexing
        return _Collection(elements.size, lambda i: elements[i][field], what=f"key '{var}/{field}'")
    if field is not None:
        raise DemonstrationError(
            f"{source}: variable {var!r} is not a struct, so it has no field {field!r}"
        )
    if isinstance(value, np.ndarray) and value.dtype.kind == "O":  # a cell array
        cells = value.ravel(order="F")
        return _Collection(cells.size, lambda i: cells[i], what=f"key {var!r}")
    return _stack_or_single(value, what=f"key {var!r}")


_READERS: dict[str, Callable[[Path, str | None, str], _Collection]] = {
    ".npy": _read_npy,
    ".npz": _read_npz,
    ".csv": _read_text,
    ".txt": _read_text,
    ".h5": _read_hdf5,
    ".hdf5": _read_hdf5,
    ".mat": _read_mat,
}


def _listing(items: Sequence[str]) -> str:
    shown = ", ".join(items[:_MAX_LISTED])
    more = f", ... and {len(items) - _MAX_LISTED} more" if len(items) > _MAX_LISTED else ""
    return f"{len(items)}: {shown}{more}" if len(items) > 1 else shown


def _open(path: str | os.PathLike[str], key: str | None) -> tuple[Path, str, _Collection]:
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


# --------------------------------------------------------------------------------------------
# Public loaders
# --------------------------------------------------------------------------------------------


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


def resample_signal(demo: Any, signal: Any, n: int) -> np.ndarray:
    """Carry a per-point signal (a gripper channel) through :func:`resample`.

    Each of the ``n`` arc-length positions :func:`resample` places takes the value of the last
    original waypoint at or before it (zero-order hold), so a binary open/closed signal stays
    binary and a switch that happens while the arm is at rest (repeated positions) lands on
    the first resampled point after that place on the path.

    Args:
        demo: waypoints, shape ``(T, d)``, as given to :func:`resample`.
        signal: one value per waypoint, shape ``(T,)``.
        n: number of output points, an integer ``>= 5``.

    Returns:
        float64 array of shape ``(n,)``, aligned with ``resample(demo, n)``.
    """
    n = _check_n(n)
    pts = validate_demonstration(demo)
    values = np.asarray(signal, dtype=np.float64)
    if values.shape != (pts.shape[0],):
        raise ValueError(
            f"signal must have one value per waypoint, shape ({pts.shape[0]},), got {values.shape}"
        )
    arc = np.concatenate(([0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))))
    at = np.linspace(0.0, arc[-1], n)
    source = np.searchsorted(arc, at, side="right") - 1
    out = values[np.clip(source, 0, values.size - 1)]
    out[-1] = values[-1]
    return out
