"""The five file readers (``.npy``, ``.npz``, text, HDF5, MATLAB), chosen by suffix.

Each reader takes ``(path, key, source)`` and returns a :class:`_Collection`: how many
demonstrations the file holds and a getter for one (raw, not yet validated). ``source``
names the file in error messages; every problem raises
:class:`oracles.errors.DemonstrationError`.
"""

from __future__ import annotations

import zipfile
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from oracles.errors import DemonstrationError

__all__ = ["SUPPORTED_SUFFIXES"]

SUPPORTED_SUFFIXES: tuple[str, ...] = (".npy", ".npz", ".csv", ".txt", ".h5", ".hdf5", ".mat")
"""File suffixes :func:`load_demonstration` reads (compared case-insensitively)."""

_MAT_DEFAULT_VARIABLE = "dataset"  # the RAIL LfD dataset's struct array
_MAT_DEFAULT_FIELD = "pos"
_MAX_LISTED = 20  # datasets / variables named in an error message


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
