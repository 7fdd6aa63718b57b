"""The :class:`LabelStore` itself: opening and closing its connection, over its reads and writes.

Also :class:`UsesLabelStore`, the base of teachers given a store or a path, and
:func:`check_store_parent`, the path check shared with :mod:`oracles.labels.jsonl`.
"""

from __future__ import annotations

import os
import sqlite3
import threading
from glob import escape as glob_escape
from pathlib import Path

from oracles.errors import LabelStoreError
from oracles.labels.store.tables import prepare
from oracles.labels.store.writes import StoreWrites

__all__ = ["LabelStore", "UsesLabelStore", "check_new_store", "check_store_parent"]


class LabelStore(StoreWrites):
    """Queries and answers in one SQLite file (WAL mode, each answer committed on return).

    One store object holds one connection, guarded by a lock, so it may be shared between the
    threads of one process (e.g. a labelling web server). Other processes may open the same file
    at the same time: WAL lets readers run beside one writer, and a writer waits up to
    ``timeout`` seconds for another writer's transaction before failing.

    The reads (:meth:`answers`, :meth:`pending`, ...) are those of
    :class:`~oracles.labels.store.reads.StoreReads`, the writes (:meth:`record_answer`, ...)
    those of :class:`~oracles.labels.store.writes.StoreWrites`.

    Args:
        path: the database file (conventionally ``RUN_DIR/labels.sqlite``).
        create: create the file and tables when missing (default). With False, a missing file
            or an empty database raises :class:`~oracles.errors.LabelStoreError`.
        timeout: busy timeout [s] when another connection holds the write lock; default 30.

    Raises:
        LabelStoreError: if the file is not an SQLite database, lacks the label tables, has a
            schema version other than :data:`SCHEMA_VERSION`, or is missing with
            ``create=False``.

    Example:
        >>> with LabelStore(tmp / "labels.sqlite") as store:  # doctest: +SKIP
        ...     seq = store.record_answer(query, RatingAnswer(4), teacher="rater")
    """

    def __init__(self, path: str | os.PathLike[str], *, create: bool = True, timeout: float = 30.0):
        self.path = Path(path)
        """The database file."""
        self._lock = threading.RLock()
        self._conn = None
        if timeout < 0:
            raise ValueError(f"timeout must be >= 0 seconds, got {timeout}")
        self._check_path(create=create)
        try:
            conn = sqlite3.connect(
                str(self.path), timeout=timeout, isolation_level=None, check_same_thread=False
            )
        except sqlite3.Error as exc:
            raise LabelStoreError(f"cannot open label store {self.path}: {exc}") from exc
        try:
            prepare(conn, self.path, create=create, timeout=timeout)
        except (sqlite3.DatabaseError, UnicodeDecodeError) as exc:
            # UnicodeDecodeError: a damaged page handed SQLite text that is not UTF-8.
            conn.close()
            if isinstance(exc, sqlite3.OperationalError) and "locked" in str(exc):
                raise LabelStoreError(
                    f"label store {self.path} stayed locked by another connection for "
                    f"longer than timeout={timeout} s: {exc}"
                ) from exc
            raise LabelStoreError(
                f"{self.path} is not a label store (damaged, or not a readable SQLite "
                f"database: {type(exc).__name__}: {exc})"
            ) from exc
        except OSError as exc:
            conn.close()
            raise LabelStoreError(f"cannot read label store {self.path}: {exc}") from exc
        except BaseException:
            conn.close()
            raise
        self._conn = conn

    def _check_path(self, *, create: bool) -> None:
        """Refuse a folder, a missing file (``create=False``) or a parent that is a file."""
        check_store_parent(self.path)
        if not create and not self.path.exists():
            raise LabelStoreError(f"no label store at {self.path} (the file does not exist)")
        if create:
            try:  # a run folder may not exist yet
                self.path.parent.mkdir(parents=True, exist_ok=True)
            except OSError as exc:
                raise LabelStoreError(
                    f"cannot create the folder {self.path.parent} of label store {self.path}: "
                    f"{exc}"
                ) from exc

    # ----------------------------------------------------------------------------- closing
    @property
    def closed(self) -> bool:
        """Whether :meth:`close` was called."""
        return self._conn is None

    def close(self) -> None:
        """Close the connection (idempotent). Every recorded answer is already committed."""
        with self._lock:
            if self._conn is not None:
                self._conn.close()
                self._conn = None

    def __enter__(self) -> LabelStore:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __repr__(self) -> str:
        state = "closed" if self._conn is None else "open"
        return f"LabelStore({str(self.path)!r}, {state})"


def check_store_parent(path: Path) -> None:
    """Raise LabelStoreError if ``path`` is a folder or its nearest existing parent is a file."""
    if path.is_dir():
        raise LabelStoreError(f"label store path {path} is a directory, not a file")
    for parent in path.parents:
        if parent.exists():
            if not parent.is_dir():
                raise LabelStoreError(
                    f"cannot use label store {path}: its parent {parent} is a file, not a folder"
                )
            break


def check_new_store(path: Path, *, serving: bool, limit: int = 20) -> None:
    """Refuse a store path that does not exist where a person typed it (``prefenvs label``).

    A missing store whose folder does not exist either is a mistyped path: refused (neither
    ``label`` nor ``labels import`` makes folders). A missing store to serve (``serving``)
    whose folder holds stores of the same name in its sub-folders is one level too high (a
    cup-and-ball study keeps one store per run, ``runs/<condition>_<i>/labels.sqlite``):
    refused, listing them (one and two levels down). Nothing is checked for a path that
    exists.

    Args:
        path: the store path given.
        serving: True for the labelling page (an empty new store would serve an empty page).
        limit: most stores listed.

    Raises:
        LabelStoreError: naming the path and what to give instead.
    """
    check_store_parent(path)  # a folder, or under a file
    if path.exists():
        return
    if not path.parent.is_dir():
        raise LabelStoreError(
            f"no label store at {path}, and its folder {path.parent} does not exist; check "
            "the path (a learner's run folder holds labels.sqlite) or create the folder"
        )
    if not serving:
        return
    name = glob_escape(path.name)  # one or two levels down: runs/<condition>_<i>/labels.sqlite
    below = sorted(p for pattern in (f"*/{name}", f"*/*/{name}")
                   for p in path.parent.glob(pattern) if p.is_file())
    if below:
        shown = "\n  ".join(str(p) for p in below[:limit])
        more = f"\n  ... and {len(below) - limit} more" if len(below) > limit else ""
        raise LabelStoreError(
            f"no label store at {path}, but {len(below)} store(s) below {path.parent} (one per "
            f"run); serve one of them with --store:\n  {shown}{more}"
        )


class UsesLabelStore:
    """Base of teachers that work through a label store given as an object or a path.

    A store passed as a :class:`LabelStore` stays the caller's to close; a path is opened
    here and closed by :meth:`close` (also on leaving a ``with`` block).
    """

    store: LabelStore
    _owns_store: bool

    def _open_store(self, store: LabelStore | str | os.PathLike[str], *, create: bool = True
                    ) -> None:
        self._owns_store = not isinstance(store, LabelStore)
        self.store = store if isinstance(store, LabelStore) else LabelStore(store, create=create)

    def close(self) -> None:
        """Close the store if this object opened it."""
        if self._owns_store:
            self.store.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
