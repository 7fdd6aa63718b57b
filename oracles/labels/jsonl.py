"""Export and import recorded answers as JSON Lines, and replay from an exported file.

One answer per line, in ``seq`` order, each a JSON object with exactly these keys::

    {"format": "prefenvs-labels", "version": 1, "seq": 7, "query_id": "1a2b3c4d5e6f7a8b",
     "teacher": "human:alice", "created": 1765674000.25,
     "query": {...Query.to_payload()...}, "answer": {...Answer.to_payload()...}}

``query`` and ``answer`` are the payloads of :mod:`oracles.queries` (arrays as
``{"dtype", "shape", "data"}`` with base64 little-endian bytes, so they come back bit for bit);
``query_id`` must equal the content id of ``query``; ``created`` is Unix time [s]; ``seq`` is the
answer's position in the exporting store (informational: an import appends in file order).
A file is self-contained, so importing it into an empty store gives a store that replays the
same session.

Every line must match the JSON Schema shipped with the package (``labels.schema.json``, see
:mod:`oracles.labels.schema`), which documents the ``query`` and ``answer`` payload of every
kind.

An import is all-or-nothing and idempotent: every field of every line is checked first
(strict JSON, see :func:`oracles.serialization.strict_loads`: UTF-8 only, no lone surrogates,
no duplicate keys, no NaN/Infinity, no number that overflows or underflows a float64; the
schema; a printable teacher id, :func:`oracles.labels.store.check_teacher`; ``created`` a Unix
time in [0, :data:`MAX_CREATED`]; a reason of at most :data:`MAX_TEXT_CHARS` characters; at
most :data:`MAX_IMPORT_BYTES` in all), then all answers are written in one transaction, and the
store's UNIQUE index keeps an answer already there (same query, teacher, time and payload) from
being stored twice, even by two imports at once. Two DIFFERENT answers of one teacher to one
query at one ``created`` contradict each other: the import is refused naming both (the line,
and the earlier line or stored answer), and the answer stored first is the one kept. A failed
import into a store that did not exist leaves no file behind.
"""

from __future__ import annotations

import math
import os
import shlex
import shutil
import signal
import sys
import tempfile
import threading
import warnings
import weakref
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from glob import escape as glob_escape
from pathlib import Path
from typing import IO, Any, Literal

from oracles.errors import LabelStoreError
from oracles.labels.replay import ReplayTeacher
from oracles.labels.schema import check_line
from oracles.labels.store import (
    ConflictingAnswerError,
    EncodedAnswer,
    LabelStore,
    check_store_parent,
    check_teacher,
)
from oracles.queries import Answer, Query, answer_from_payload, check_answer, query_from_payload
from oracles.serialization import canonical_id, canonical_json, short_repr, strict_loads

__all__ = [
    "FORMAT",
    "VERSION",
    "MAX_IMPORT_BYTES",
    "MAX_TEXT_CHARS",
    "MAX_TEACHER_CHARS",
    "MAX_CREATED",
    "LabelFileError",
    "LabelRecord",
    "export_labels",
    "import_labels",
    "read_labels",
    "replay_from_file",
    "report_stale_imports",
]

FORMAT = "prefenvs-labels"
"""Value of every line's ``format`` key."""
VERSION = 1
"""Version of the line layout this code writes and reads."""

MAX_IMPORT_BYTES = 60 * 1024 * 1024
"""Largest labels file an import reads, in bytes (60 MiB)."""
MAX_TEXT_CHARS = 4000
"""Longest reason text an import accepts, in characters (the labelling page's limit too)."""
MAX_TEACHER_CHARS = 256
"""Longest teacher id an import accepts, in characters."""
MAX_CREATED = 253_402_300_799
"""Latest ``created`` an import accepts: 9999-12-31 23:59:59 UTC, in Unix seconds."""
_MAX_SEQ = 2**63 - 1

_KEYS = frozenset({"format", "version", "seq", "query_id", "teacher", "created", "query", "answer"})


class LabelFileError(LabelStoreError, ValueError):
    """A labels file is malformed; the message names the file and the line."""


@dataclass(frozen=True)
class LabelRecord:
    """One line of a labels file."""

    seq: int
    """Position of the answer in the exporting store."""
    teacher: str
    """Teacher id."""
    created: float
    """When the answer was given, Unix time [s]."""
    query: Query
    """The query answered."""
    answer: Answer
    """The answer."""

    def to_line(self) -> str:
        """The record as one line of canonical JSON (no trailing newline)."""
        return canonical_json(
            {
                "format": FORMAT,
                "version": VERSION,
                "seq": self.seq,
                "query_id": self.query.query_id,
                "teacher": self.teacher,
                "created": self.created,
                "query": self.query.to_payload(),
                "answer": self.answer.to_payload(),
            }
        )


def _records(store: LabelStore, teacher: str | None) -> Iterator[LabelRecord]:
    cache: dict[str, Query] = {}
    for stored in store.answers(teacher=teacher):
        query = cache.get(stored.query_id)
        if query is None:
            query = cache[stored.query_id] = store.get_query(stored.query_id)
        yield LabelRecord(stored.seq, stored.teacher, stored.created, query, stored.answer)


def export_labels(
    store: LabelStore | str | os.PathLike[str],
    out: str | os.PathLike[str] | IO[str],
    *,
    teacher: str | None = None,
) -> int:
    """Write every answer of a store (optionally one teacher's) as JSON Lines.

    Args:
        store: the label store or its path (must exist).
        out: a file path (written atomically), ``"-"`` for stdout, or an open text stream.
        teacher: only this teacher id's answers; None for all.

    Returns:
        The number of lines written.
    """
    owns = not isinstance(store, LabelStore)
    db = LabelStore(store, create=False) if owns else store
    try:
        records = list(_records(db, teacher))
    finally:
        if owns:
            db.close()
    text = "".join(r.to_line() + "\n" for r in records)
    if out == "-":
        sys.stdout.write(text)
    elif hasattr(out, "write"):
        out.write(text)  # type: ignore[union-attr]
    else:
        _write_atomically(Path(out), text)  # type: ignore[arg-type]
    return len(records)


def _write_atomically(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file in its folder (removed on failure)."""
    if path.is_dir():
        raise LabelFileError(
            f"cannot export labels to {path}: it is a folder; give a file path such as "
            f"{path / 'labels.jsonl'}"
        )
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
    except OSError as exc:
        raise LabelFileError(f"cannot export labels to {path}: {exc}") from exc
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException as exc:
        Path(tmp).unlink(missing_ok=True)
        if isinstance(exc, OSError):
            raise LabelFileError(f"cannot export labels to {path}: {exc}") from exc
        raise


def _checked(line: str, where: str) -> tuple[int, Query, Answer, str, str, float]:
    """Check every field of one line; return seq, query, answer, teacher, query JSON, created.

    The query JSON is the canonical JSON of ``query.to_payload()``, computed once here (the
    content id is its hash, and it is what the store keeps).
    """
    try:
        obj = strict_loads(line)
    except ValueError as exc:  # JSONDecodeError, NaN, overflow, integers over 4300 digits
        raise LabelFileError(f"{where}: not JSON ({exc})") from exc
    if not isinstance(obj, dict) or set(obj) != _KEYS:
        got = sorted(obj) if isinstance(obj, dict) else type(obj).__name__
        raise LabelFileError(f"{where}: expected an object with keys {sorted(_KEYS)}, got {got}")
    version = obj["version"]
    if obj["format"] != FORMAT or type(version) is not int or version != VERSION:
        raise LabelFileError(
            f"{where}: format {short_repr(obj['format'])} version {short_repr(version)}, expected "
            f"{FORMAT!r} version {VERSION}"
        )
    seq, teacher, created = obj["seq"], obj["teacher"], obj["created"]
    if type(seq) is not int or not 0 <= seq <= _MAX_SEQ:
        raise LabelFileError(
            f"{where}: seq must be an int in [0, 2**63 - 1], got {short_repr(seq)}"
        )
    if type(teacher) is not str or not 1 <= len(teacher) <= MAX_TEACHER_CHARS:
        raise LabelFileError(
            f"{where}: teacher must be a str of 1 to {MAX_TEACHER_CHARS} characters, "
            f"got {short_repr(teacher)}"
        )
    try:
        check_teacher(teacher)
    except ValueError as exc:
        raise LabelFileError(f"{where}: {exc}") from exc
    if type(created) not in (int, float) or not (
        math.isfinite(created) and 0 <= created <= MAX_CREATED
    ):
        raise LabelFileError(
            f"{where}: created must be a Unix time in seconds in [0, {MAX_CREATED}] (1970 to "
            f"9999), got {short_repr(created)}"
        )
    if type(obj["query_id"]) is not str:
        raise LabelFileError(f"{where}: query_id must be a str, got {short_repr(obj['query_id'])}")
    try:
        check_line(obj)
    except ValueError as exc:
        raise LabelFileError(f"{where}: {exc}") from exc
    try:
        query = query_from_payload(obj["query"])
        answer = answer_from_payload(obj["answer"])
        check_answer(query, answer)
        query_json = canonical_json(query.to_payload())
    except (ValueError, TypeError, OverflowError, RecursionError) as exc:
        raise LabelFileError(f"{where}: {type(exc).__name__}: {exc}") from exc
    text = getattr(answer, "text", None)
    if text is not None and len(text) > MAX_TEXT_CHARS:
        raise LabelFileError(
            f"{where}: answer text must be at most {MAX_TEXT_CHARS} characters, got {len(text)}"
        )
    qid = canonical_id(query_json)
    if qid != obj["query_id"]:
        raise LabelFileError(
            f"{where}: query_id {short_repr(obj['query_id'])} is not the content id of its query "
            f"({qid})"
        )
    return seq, query, answer, teacher, query_json, float(created)


def _parse(line: str, where: str) -> LabelRecord:
    seq, query, answer, teacher, _, created = _checked(line, where)
    return LabelRecord(seq, teacher, created, query, answer)


def _encoded(line: str, where: str) -> EncodedAnswer:
    """One line as the store row it becomes (strings only: an import holds 100,000 of them)."""
    _, query, answer, teacher, query_json, created = _checked(line, where)
    return EncodedAnswer(canonical_id(query_json), query.kind, query_json, teacher, created,
                         canonical_json(answer.to_payload()))


def read_labels(source: str | os.PathLike[str] | IO[str] | Iterable[str]) -> list[LabelRecord]:
    """Read and validate every line of a labels file (blank lines are ignored).

    Args:
        source: a path, ``"-"`` for stdin, an open text stream, or an iterable of lines.

    Returns:
        The records, in file order.

    Raises:
        LabelFileError: naming the first malformed line.
    """
    name, lines, _ = _lines(source)
    return [_parse(line, f"{name} line {i}") for i, line, _ in lines if line.strip()]


def _too_big(name: str) -> LabelFileError:
    return LabelFileError(
        f"labels file {name} is larger than the import limit of {MAX_IMPORT_BYTES} bytes "
        f"({MAX_IMPORT_BYTES // 2**20} MiB); split it and import the parts"
    )


_Numbered = Iterator[tuple[int, str, int]]


def _lines(source: str | os.PathLike[str] | IO[str] | Iterable[str]
           ) -> tuple[str, _Numbered, int | None]:
    """The name of a labels source, its lines as read, and its size in bytes if known.

    The lines come one at a time as ``(number, text, size)`` (size in bytes for a file, in
    characters for a stream), so a 60 MiB file is never held whole; past
    :data:`MAX_IMPORT_BYTES` the iterator raises.
    """
    if isinstance(source, (str, os.PathLike)) and source != "-":
        name = os.fspath(source)
        if os.path.isdir(source):
            raise LabelFileError(f"cannot read labels file {name}: it is a folder")
        try:
            f = open(source, "rb")  # closed by _file_lines
            size = os.fstat(f.fileno()).st_size
        except OSError as exc:
            raise LabelFileError(f"cannot read labels file {name}: {exc}") from exc
        if size > MAX_IMPORT_BYTES:
            f.close()
            raise _too_big(name)
        return name, _file_lines(f, name), size
    if source == "-":
        name, lines = "<stdin>", sys.stdin
    else:
        name, lines = getattr(source, "name", "<stream>"), source
    return str(name), _stream_lines(lines, str(name)), None


def _file_lines(f: IO[bytes], name: str) -> _Numbered:
    read = 0
    try:
        for i, raw in enumerate(f, 1):  # split at b"\n" only: JSON strings may hold U+2028
            read += len(raw)
            if read > MAX_IMPORT_BYTES:  # it grew since it was opened
                raise _too_big(name)
            try:
                line = raw.decode("utf-8")
            except UnicodeDecodeError as exc:
                raise LabelFileError(
                    f"labels file {name} is not UTF-8 text: line {i}: {exc}"
                ) from exc
            yield i, line, len(raw)
    except OSError as exc:
        raise LabelFileError(f"cannot read labels file {name}: {exc}") from exc
    finally:
        f.close()


def _stream_lines(lines: Iterable[Any], name: str) -> _Numbered:
    size = 0
    try:
        for i, line in enumerate(lines, 1):
            if not isinstance(line, str):
                raise LabelFileError(f"{name}: lines must be str, got {type(line).__name__}")
            size += len(line)  # characters: a lower bound of the UTF-8 bytes
            if size > MAX_IMPORT_BYTES:
                raise _too_big(name)
            yield i, line, len(line)
    except UnicodeDecodeError as exc:
        raise LabelFileError(f"labels file {name} is not UTF-8 text: {exc}") from exc


def import_labels(
    source: str | os.PathLike[str] | IO[str] | Iterable[str],
    store: LabelStore | str | os.PathLike[str],
    *,
    on_duplicate: Literal["skip", "error"] = "skip",
    progress_bar: bool = False,
) -> tuple[int, int]:
    """Append the answers of a labels file to a store (created when missing).

    All or nothing: every field of every line is checked (see :func:`read_labels`) before
    anything is written, then every answer is written in ONE transaction (see
    :meth:`LabelStore.record_answers`), so a bad line, a full disk or a kill leaves the store as
    it was. An answer already in the store (same query, teacher, time and payload) is a
    duplicate, decided by the store's UNIQUE index inside that transaction: importing a file
    twice, or twice at once from two processes, stores each answer once.

    The file is read line by line and each line kept only as the strings of its store row, so
    memory stays near the file's size (at most :data:`MAX_IMPORT_BYTES`): 100,000 lines take
    about 20 s on one core (``bench/label_import.py``).

    A new store is built in a hidden file beside it (``.NAME.import-PID-XXXX``) and linked into
    place when complete; an exception, Ctrl-C, SIGTERM or SIGHUP removes it (the signal then
    ends the process as it would have). One left by a SIGKILL (its process gone) is reported
    by the next import into that path as a warning naming it.

    Args:
        source: see :func:`read_labels`.
        store: the target store or its path (created when missing).
        on_duplicate: "skip" (default) or "error" (raise on the first duplicate; nothing is
            written).
        progress_bar: show a tqdm bar of the lines checked (on stderr).

    Returns:
        ``(imported, skipped)`` counts.

    Raises:
        LabelFileError: if a line is malformed (naming the file and line), contradicts an
            earlier line or a stored answer, or the file is over :data:`MAX_IMPORT_BYTES`.
        LabelStoreError: if the store cannot be opened, or with ``on_duplicate="error"`` a
            duplicate is found (:class:`~oracles.labels.store.DuplicateAnswerError`).
    """
    if on_duplicate not in ("skip", "error"):
        raise ValueError(f"on_duplicate must be 'skip' or 'error', got {on_duplicate!r}")
    if not isinstance(store, LabelStore):
        report_stale_imports(Path(store))
    name, lines, size = _lines(source)
    rows: list[EncodedAnswer] = []
    line_of: list[int] = []  # the file line of each row
    from tqdm.auto import tqdm

    with tqdm(total=size, unit="B", unit_scale=True, desc=f"checking {Path(name).name}",
              disable=not progress_bar, file=sys.stderr) as bar:
        for i, line, n in lines:
            bar.update(n)
            if line.strip():
                rows.append(_encoded(line, f"{name} line {i}"))
                line_of.append(i)

    def write(db: LabelStore) -> tuple[int, int]:
        try:
            return db._append_encoded(rows, on_duplicate=on_duplicate)
        except ConflictingAnswerError as exc:
            earlier = (f"line {line_of[exc.earlier_index]}" if exc.earlier_index is not None
                       else f"answer seq {exc.seq} already in the store")
            r = rows[exc.index]
            raise LabelFileError(
                f"{name} line {line_of[exc.index]}: contradicts {earlier}: a different answer of "
                f"{r.teacher!r} to {r.kind} query {r.query_id} at the same created="
                f"{r.created!r}; nothing was imported (the earlier answer is the one kept; "
                "remove one of the two lines)"
            ) from exc

    if isinstance(store, LabelStore):
        return write(store)
    return _into_path(Path(store), write)


_TEMP_MARK = ".import-"
"""What the hidden temporary store of an import has in its name: ``.NAME.import-PID-XXXX``."""


def report_stale_imports(path: Path) -> list[Path]:
    """Warn about hidden temporary stores beside ``path`` that a killed import left behind.

    A temporary store whose process no longer runs on this machine (a SIGKILL, a power loss)
    is stale: nothing of it was imported. Each is named, with its size, in one
    :class:`UserWarning` that says how to delete them; they are not deleted here (the folder
    may be shared with another machine, where the pid means another process).

    Args:
        path: the store path an import is about to write.

    Returns:
        The stale temporary stores (without their ``-wal``/``-shm`` companions).
    """
    prefix = f".{path.name}{_TEMP_MARK}"
    try:
        found = sorted(p for p in path.parent.glob(f"{glob_escape(prefix)}*")
                       if not p.name.endswith(("-wal", "-shm", "-journal")))
    except OSError:
        return []
    stale = []
    for tmp in found:
        pid = tmp.name[len(prefix):].split("-", 1)[0]
        if pid.isdigit() and not _running(int(pid)):
            stale.append(tmp)
    if stale:
        files = [f for t in stale for f in (t, *(Path(f"{t}{s}") for s in ("-wal", "-shm",
                                                                             "-journal")))
                 if f.exists()]
        mb = sum(f.stat().st_size for f in files) / 1e6
        warnings.warn(
            f"{len(stale)} stale temporary store(s) beside {path}, {mb:.1f} MB, left by imports "
            f"that were killed (their processes no longer run): "
            f"{', '.join(t.name for t in stale)}; nothing of them was imported; delete them: "
            "rm " + " ".join(shlex.quote(str(f)) for f in files),
            UserWarning, stacklevel=3,
        )
    return stale


def _running(pid: int) -> bool:
    """Whether a process with this pid runs on this machine (one of another user counts)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OverflowError, OSError):
        return True
    return True


class _Terminated(BaseException):
    """SIGTERM or SIGHUP arrived while an import was building its temporary store."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum


def _raise_terminated(signum: int, frame: object) -> None:
    raise _Terminated(signum)


@contextmanager
def _signals_unwind() -> Iterator[None]:
    """Inside, SIGTERM and SIGHUP unwind the stack (running ``finally`` blocks) before ending.

    Only where they would end the process silently (their handler is the default) and in the
    main thread; after the block the signal is delivered again with its default action, so
    the process ends as it would have (exit status 128 + signal number).
    """
    installed: dict[int, Any] = {}
    if threading.current_thread() is threading.main_thread():
        for name in ("SIGTERM", "SIGHUP"):
            sig = getattr(signal, name, None)
            if sig is not None and signal.getsignal(sig) == signal.SIG_DFL:
                installed[sig] = signal.signal(sig, _raise_terminated)
    try:
        yield
    except _Terminated as exc:
        for sig, old in installed.items():
            signal.signal(sig, old)
        installed.clear()
        os.kill(os.getpid(), exc.signum)
        raise  # reached only where the signal is blocked
    finally:
        for sig, old in installed.items():
            signal.signal(sig, old)


def _into_path(path: Path, write: Any) -> tuple[int, int]:
    """Run ``write`` on the store at ``path``; a store that did not exist appears only on success.

    A new store is built in a hidden temporary file beside ``path`` and hard-linked into place
    once written (a link, not a rename, never replaces a store another process made meanwhile;
    then the answers are written into that one), so a failed import creates no empty store,
    and neither folders for it. The temporary file goes on every way out but SIGKILL.
    """
    if path.exists():
        with LabelStore(path) as db:
            return write(db)
    check_store_parent(path)
    made = [p for p in [path.parent, *path.parent.parents] if not p.exists()]
    tmp = path.with_name(f".{path.name}{_TEMP_MARK}{os.getpid()}-{os.urandom(4).hex()}")
    done = False
    with _signals_unwind():
        try:
            with LabelStore(tmp) as db:
                counts = write(db)
            try:
                os.link(tmp, path)
            except FileExistsError:  # another import created the store meanwhile: join it
                with LabelStore(path) as db:
                    counts = write(db)
            except OSError:  # no hard links on this file system
                if path.exists():
                    with LabelStore(path) as db:
                        counts = write(db)
                else:
                    os.replace(tmp, path)
            done = True
            return counts
        finally:
            for suffix in ("", "-wal", "-shm", "-journal"):
                try:
                    Path(f"{tmp}{suffix}").unlink(missing_ok=True)
                except OSError:  # e.g. the folder could not be made
                    pass
            if not done:
                for folder in made:  # innermost first; only the empty folders this import made
                    try:
                        folder.rmdir()
                    except OSError:
                        break


def replay_from_file(source: str | os.PathLike[str], **kwargs: Any) -> ReplayTeacher:
    """A :class:`~oracles.labels.replay.ReplayTeacher` answering from an exported labels file.

    The file is imported into a temporary store, removed when the teacher is closed or
    garbage-collected.

    Args:
        source: a labels file written by :func:`export_labels`.
        **kwargs: passed to :class:`~oracles.labels.replay.ReplayTeacher` (``teacher``,
            ``match``; its errors name the file as ``source``).
    """
    folder = Path(tempfile.mkdtemp(prefix="prefenvs-replay-"))
    try:
        import_labels(source, folder / "labels.sqlite")
        kwargs.setdefault("source", f"labels file {os.fspath(source)}")
        teacher = ReplayTeacher(folder / "labels.sqlite", **kwargs)
    except BaseException:
        shutil.rmtree(folder, ignore_errors=True)
        raise
    weakref.finalize(teacher, shutil.rmtree, folder, True)
    return teacher
