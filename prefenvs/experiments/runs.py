"""The scaffolding every experiment runner shares: the run folder and what goes into it.

A run folder holds the resolved ``config.yaml`` (runnable again as it is), CSV tables,
figures (PNG, Matplotlib's Agg back end) and ``summary.md``. Independent runs go to a process
pool, or run in this process when one worker is asked for.

**Writes never follow a link.** Every file a run writes goes through :func:`open_output`
(whole files: a temporary name in the same folder, then :func:`os.replace`, which replaces a
link at the destination instead of following it), :func:`open_stream` (files written as the
run goes: the old name removed, then created with ``O_EXCL | O_NOFOLLOW``) or
:func:`append_text`; folders are made by :func:`make_folder`. Each opens the folders from the
run folder down one at a time relative to the folder above (``dir_fd``) with ``O_NOFOLLOW``,
so a link planted while the run goes (``checkpoints -> elsewhere``, ``summary.md ->
~/notes``) is refused (:class:`~oracles.errors.RunFolderError`) or replaced, and nothing
outside the folder is written. The run folder is the one :func:`start_run_folder` or
:func:`lock_run_folder` was given in this process (pool workers inherit it); a path outside
every run folder has only its last component guarded.
"""

from __future__ import annotations

import contextlib
import csv
import errno
import math
import os
import secrets
import stat
from collections.abc import Callable, Iterable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import IO, Any, TypeVar

from pydantic import BaseModel

from prefenvs.experiments.config import config_yaml

__all__ = [
    "append_text",
    "check_out_dir",
    "check_store_path",
    "claim_run_folder",
    "lock_run_folder",
    "make_folder",
    "open_output",
    "open_stream",
    "refuse_links",
    "remove_tree",
    "die_with_parent",
    "move_aside",
    "new_run_folder",
    "rename_within",
    "map_runs",
    "pyplot",
    "read_csv_typed",
    "save_figure",
    "save_model",
    "start_run_folder",
    "worker_count",
    "write_csv",
    "write_summary",
    "write_text",
    "written_aside",
]

T = TypeVar("T")

_RUN_FOLDERS: set[Path] = set()
"""The run folders of this process (absolute), below which writes follow no link."""

_DIR_FLAGS = os.O_RDONLY | getattr(os, "O_DIRECTORY", 0) | getattr(os, "O_CLOEXEC", 0)
_NOFOLLOW = getattr(os, "O_NOFOLLOW", 0)


def _register(folder: str | os.PathLike) -> Path:
    """Make ``folder`` a run folder of this process (see the module docstring)."""
    path = Path(os.path.abspath(folder))
    _RUN_FOLDERS.add(path)
    return path


def _run_folder_of(path: Path) -> Path | None:
    """The outermost registered run folder that is ``path`` or holds it, or None."""
    roots = [r for r in _RUN_FOLDERS if r == path or r in path.parents]
    return min(roots, key=lambda r: len(r.parts)) if roots else None


def _link_error(path: Path) -> Exception:
    from oracles.errors import RunFolderError

    try:
        what = f"a symbolic link (to {os.readlink(path)})"
    except OSError:
        what = "not a folder"
    return RunFolderError(f"{path} is {what}; a run writes only inside its run folder and "
                          "follows no link there: remove it, or choose another --out")


def _open_folder(folder: str | os.PathLike, create: bool) -> int:
    """A descriptor of ``folder``, made if ``create``.

    Each component below its run folder is opened relative to the one above with
    ``O_NOFOLLOW``, so none can be a link.

    Raises:
        RunFolderError: a component below the run folder is a link or a file.
        FileNotFoundError: a component is missing (and not ``create``).
    """
    folder = Path(os.path.abspath(folder))
    root = _run_folder_of(folder)
    if root is None:  # outside every run folder: only the last component is guarded
        base, parts = folder, ()
        if create:
            base.mkdir(parents=True, exist_ok=True)
    else:
        base, parts = root.parent, folder.relative_to(root.parent).parts
    fd = os.open(base, _DIR_FLAGS)
    here = base
    try:
        for part in parts:
            here = here / part
            if create:
                with contextlib.suppress(FileExistsError):
                    os.mkdir(part, 0o777, dir_fd=fd)
            try:
                child = os.open(part, _DIR_FLAGS | _NOFOLLOW, dir_fd=fd)
            except OSError as err:
                if err.errno in (errno.ELOOP, errno.ENOTDIR):
                    raise _link_error(here) from None
                raise
            os.close(fd)
            fd = child
        return fd
    except BaseException:
        os.close(fd)
        raise


def make_folder(folder: str | os.PathLike) -> Path:
    """Make ``folder`` (and the ones above it) following no link below its run folder.

    Raises:
        RunFolderError: a link or a file in the way, or it cannot be created.
    """
    from oracles.errors import RunFolderError

    try:
        os.close(_open_folder(folder, create=True))
    except RunFolderError:
        raise
    except OSError as err:
        raise RunFolderError(f"cannot create the folder {folder}: {err.strerror or err}"
                             ) from None
    return Path(folder)


def _new_file(name: str, dir_fd: int) -> int:
    return os.open(name, os.O_RDWR | os.O_CREAT | os.O_EXCL | _NOFOLLOW
                   | getattr(os, "O_CLOEXEC", 0), 0o666, dir_fd=dir_fd)


@contextlib.contextmanager
def open_output(path: str | os.PathLike, mode: str = "w", **open_kwargs: Any
                ) -> Iterator[IO[Any]]:
    """Open a file of a run folder to write whole, as a ``with`` block.

    The content goes to a new temporary name in the same folder, which replaces ``path``
    (:func:`os.replace`) when the block ends without an error; so a reader never sees half a
    file, a link at ``path`` is replaced, not followed, and no folder on the way is a link
    (:func:`make_folder`). Text is UTF-8 unless ``encoding`` says otherwise.

    Raises:
        RunFolderError: a link on the way, or ``path`` is a folder.
    """
    from oracles.errors import RunFolderError

    path = Path(path)
    dir_fd = _open_folder(path.parent, create=True)
    try:
        tmp = f".{path.name[:64]}.{secrets.token_hex(4)}.tmp"
        fd = _new_file(tmp, dir_fd)
        try:
            if "b" not in mode:
                open_kwargs.setdefault("encoding", "utf-8")
            with os.fdopen(fd, mode, **open_kwargs) as fh:
                yield fh
            try:
                os.replace(tmp, path.name, src_dir_fd=dir_fd, dst_dir_fd=dir_fd)
            except OSError as err:
                if err.errno not in (errno.EISDIR, errno.ENOTEMPTY, errno.EEXIST):
                    raise
                raise RunFolderError(f"cannot write {path}: it is a folder") from None
        except BaseException:
            with contextlib.suppress(OSError):
                os.unlink(tmp, dir_fd=dir_fd)
            raise
    finally:
        os.close(dir_fd)


@contextlib.contextmanager
def written_aside(folder: str | os.PathLike) -> Iterator[Path]:
    """A new private folder for code that writes by path (``np.savez``, a library's figures).

    Yields a fresh folder made inside ``folder`` under a random name (nothing can be planted
    in it beforehand); when the block ends, each file written there replaces its namesake in
    ``folder`` (:func:`os.replace`: a link there is replaced, not followed) and the private
    folder is removed.
    """
    folder = make_folder(folder)
    aside = Path(folder) / f".aside-{secrets.token_hex(6)}"
    dir_fd = _open_folder(folder, create=False)
    try:
        os.mkdir(aside.name, 0o700, dir_fd=dir_fd)
        try:
            yield aside
            aside_fd = os.open(aside.name, _DIR_FLAGS | _NOFOLLOW, dir_fd=dir_fd)
            try:
                for name in sorted(os.listdir(aside_fd)):
                    if stat.S_ISREG(os.stat(name, dir_fd=aside_fd,
                                            follow_symlinks=False).st_mode):
                        os.replace(name, name, src_dir_fd=aside_fd, dst_dir_fd=dir_fd)
            finally:
                os.close(aside_fd)
        finally:
            remove_tree(aside)
    finally:
        os.close(dir_fd)


def save_model(model: Any, path: str | os.PathLike) -> Path:
    """``model.save`` (an SB3 model) into ``path`` of a run folder, as :func:`open_output`."""
    with open_output(path, "wb") as fh:
        model.save(fh)
    return Path(path)


def write_text(path: str | os.PathLike, text: str) -> Path:
    """Write ``text`` (UTF-8) into ``path`` of a run folder, as :func:`open_output` does."""
    with open_output(path) as fh:
        fh.write(text)
    return Path(path)


def open_stream(path: str | os.PathLike, mode: str = "w", **open_kwargs: Any) -> IO[Any]:
    """A new file of a run folder written as the run goes (a log); the caller closes it.

    An old file of that name is removed first (a link is removed, not followed; so is a hard
    link's name), then the file is created with ``O_EXCL | O_NOFOLLOW``.

    Raises:
        RunFolderError: a link on the way, or ``path`` is a folder.
    """
    from oracles.errors import RunFolderError

    path = Path(path)
    dir_fd = _open_folder(path.parent, create=True)
    try:
        with contextlib.suppress(FileNotFoundError):
            if stat.S_ISDIR(os.stat(path.name, dir_fd=dir_fd, follow_symlinks=False).st_mode):
                raise RunFolderError(f"cannot write {path}: it is a folder")
            os.unlink(path.name, dir_fd=dir_fd)
        fd = _new_file(path.name, dir_fd)
    finally:
        os.close(dir_fd)
    if "b" not in mode:
        open_kwargs.setdefault("encoding", "utf-8")
    return os.fdopen(fd, mode, **open_kwargs)


def append_text(path: str | os.PathLike, text: str, durable: bool = False) -> Path:
    """Append ``text`` (UTF-8) to ``path`` of a run folder, creating it; follows no link.

    ``durable``: flushed and ``fsync``-ed before it returns.

    Raises:
        RunFolderError: ``path`` or a folder on the way is a link, or ``path`` is not a plain
            file of its own (a hard link).
    """
    path = Path(path)
    dir_fd = _open_folder(path.parent, create=True)
    try:
        try:
            fd = os.open(path.name, os.O_WRONLY | os.O_APPEND | os.O_CREAT | _NOFOLLOW
                         | getattr(os, "O_CLOEXEC", 0), 0o666, dir_fd=dir_fd)
        except OSError as err:
            if err.errno == errno.ELOOP:
                raise _link_error(path) from None
            raise
    finally:
        os.close(dir_fd)
    with os.fdopen(fd, "a", encoding="utf-8") as fh:
        _check_plain(os.fstat(fd), path)
        fh.write(text)
        if durable:
            fh.flush()
            os.fsync(fd)
    return path


def _check_plain(st: os.stat_result, path: Path) -> None:
    from oracles.errors import RunFolderError

    if not stat.S_ISREG(st.st_mode) or st.st_nlink != 1:
        raise RunFolderError(f"{path} is not a plain file of its own (a hard link, a device or "
                             "a pipe); a run writes only its own files: remove it")


def remove_tree(path: str | os.PathLike) -> None:
    """Remove ``path`` of a run folder: a folder with all inside it, or a file.

    A link is removed, never followed; a missing ``path`` is fine.
    """
    import shutil

    path = Path(path)
    try:
        dir_fd = _open_folder(path.parent, create=False)
    except FileNotFoundError:
        return
    try:
        try:
            st = os.stat(path.name, dir_fd=dir_fd, follow_symlinks=False)
        except FileNotFoundError:
            return
        if stat.S_ISDIR(st.st_mode):
            shutil.rmtree(path.name, dir_fd=dir_fd)
        else:
            os.unlink(path.name, dir_fd=dir_fd)
    finally:
        os.close(dir_fd)


def rename_within(path: str | os.PathLike, new_name: str) -> Path:
    """Rename ``path`` to ``new_name`` in its folder of a run folder; returns the new path.

    What was at ``new_name`` is removed first (:func:`remove_tree`); no link is followed.
    """
    path = Path(path)
    remove_tree(path.with_name(new_name))
    dir_fd = _open_folder(path.parent, create=False)
    try:
        os.rename(path.name, new_name, src_dir_fd=dir_fd, dst_dir_fd=dir_fd)
    finally:
        os.close(dir_fd)
    return path.with_name(new_name)


def check_store_path(path: str | os.PathLike) -> Path:
    """``path``, a label store of a run folder, once it and its SQLite side files are no links.

    SQLite opens its files by name, so this checks just before the store is opened: the
    folders on the way (made if missing) and ``path``, ``-wal``, ``-shm`` and ``-journal``.

    Raises:
        RunFolderError: one of them is a link.
    """
    path = Path(path)
    dir_fd = _open_folder(path.parent, create=True)
    try:
        for suffix in ("", "-wal", "-shm", "-journal"):
            with contextlib.suppress(FileNotFoundError):
                st = os.stat(path.name + suffix, dir_fd=dir_fd, follow_symlinks=False)
                if stat.S_ISLNK(st.st_mode):
                    raise _link_error(path.with_name(path.name + suffix))
    finally:
        os.close(dir_fd)
    return path



def check_out_dir(out_dir: str | os.PathLike, create: bool = False) -> Path:
    """``out_dir`` as an absolute path, resolved once against the working folder.

    Raises :class:`~oracles.errors.RunFolderError` saying why it cannot be a run folder.
    Refused: an empty path (it would be the working folder itself), a name that is not UTF-8
    (its files' paths go into UTF-8 tables and the label store), the filesystem root, a name
    longer than the filesystem takes with the lock's ``.lock`` appended
    (``os.pathconf(parent, "PC_NAME_MAX")``, 255 bytes on most), a path that exists and is not
    a folder, one below a file, and (``create``) one that cannot be created (``/proc/x``, no
    permission). Nothing is created unless ``create``.
    """
    from oracles.errors import RunFolderError

    text = os.fspath(out_dir)
    if isinstance(text, bytes):
        text = os.fsdecode(text)
    if not text.strip():
        raise RunFolderError("the run folder (--out) is empty; name a folder, e.g. runs/pebble")
    try:
        text.encode("utf-8")
    except UnicodeEncodeError:
        shown = text.encode("utf-8", "surrogateescape").decode("utf-8", "replace")
        raise RunFolderError(f"the run folder {shown!r} is not a UTF-8 name; give one in "
                             "UTF-8") from None
    out = Path(os.path.abspath(os.path.expanduser(text)))
    if out.parent == out:
        raise RunFolderError(f"the run folder cannot be the filesystem root {out}")
    _check_name_lengths(out)
    if out.exists() and not out.is_dir():
        raise RunFolderError(f"the run folder {out} exists and is not a folder")
    for above in out.parents:
        if above.exists():
            if not above.is_dir():
                raise RunFolderError(f"the run folder {out} lies below {above}, which is a "
                                     "file, not a folder")
            break
    if create:
        try:
            out.mkdir(parents=True, exist_ok=True)
        except OSError as err:
            raise RunFolderError(f"cannot create the run folder {out}: "
                                 f"{err.strerror or err}") from None
    return out


PATH_ROOM = 128
"""Bytes a run folder's path leaves for the files inside it
(``checkpoints/seed0/ckpt-000001000.partial/model.zip`` and its temporary name)."""


def _check_name_lengths(out: Path) -> None:
    """Refuse a run folder whose name (with ``.lock``) or path the filesystem cannot hold."""
    from oracles.errors import RunFolderError

    existing = next((p for p in out.parents if p.is_dir()), Path(out.anchor))
    try:
        name_max = os.pathconf(existing, "PC_NAME_MAX")
        path_max = os.pathconf(existing, "PC_PATH_MAX")
    except (OSError, ValueError):
        name_max, path_max = 255, 4096
    below = out.relative_to(existing).parts
    for part in below[:-1]:
        if len(os.fsencode(part)) > name_max:
            raise RunFolderError(f"the folder name {part[:40]}... in --out is "
                                 f"{len(os.fsencode(part))} bytes, more than the {name_max} a "
                                 "name may have on this filesystem; choose a shorter --out")
    size = len(os.fsencode(out.name + ".lock"))
    if size > name_max:
        raise RunFolderError(f"the run folder's name {out.name[:40]}... is {size} bytes with "
                             f"the lock's suffix .lock, more than the {name_max} a name may "
                             f"have on this filesystem; choose a name of at most "
                             f"{name_max - 5} bytes")
    size = len(os.fsencode(str(out)))
    if size + PATH_ROOM > path_max:
        raise RunFolderError(f"the run folder's path is {size} bytes; with the {PATH_ROOM} its "
                             f"files add it passes the {path_max} a path may have here; "
                             "choose a shorter --out")


@contextlib.contextmanager
def new_run_folder(out_dir: str | os.PathLike) -> Iterator[Path]:
    """Check ``out_dir`` (:func:`check_out_dir`, :func:`refuse_links`), then create it.

    Call it once the config is valid: nothing is created for a refused ``--out``. If the
    block fails and the folder it created is still empty, the folder is removed again, so a
    refused run leaves nothing behind.
    """
    out = check_out_dir(out_dir)
    refuse_links(out)
    created = not out.exists()
    check_out_dir(out, create=True)
    try:
        yield out
    except BaseException:
        if created:
            with contextlib.suppress(OSError):
                out.rmdir()  # only while it is empty
        raise


def refuse_links(folder: Path) -> None:
    """Raise :class:`~oracles.errors.RunFolderError` if ``folder`` or anything in it is a link.

    A run writes, resumes from and deletes inside its folder; a planted link
    (``summary.md -> ~/notes``, ``checkpoints/seed0 -> elsewhere``, ``labels.sqlite ->``
    another study's store) would send those writes, deletions and answers outside it.
    """
    from oracles.errors import RunFolderError

    if folder.is_symlink():
        raise RunFolderError(f"the run folder {folder} is a symbolic link (to "
                             f"{os.readlink(folder)}); give the real folder")
    if not folder.is_dir():
        return
    for root, dirs, files in os.walk(folder):  # does not follow links
        for name in dirs + files:
            path = Path(root) / name
            if path.is_symlink():
                raise RunFolderError(
                    f"the run folder {folder} holds a symbolic link {path} -> "
                    f"{os.readlink(path)}; a run writes and deletes only inside its folder, so "
                    "it refuses one that holds links: remove the link or choose another --out")


@contextlib.contextmanager
def lock_run_folder(out_dir: Path) -> Iterator[Path]:
    """Hold an exclusive lock on ``<out_dir>.lock`` (beside the folder) while a run uses it.

    The OS releases the lock when the process dies, so a crashed run never blocks its
    resume; a run that ends removes the lock file. Sweeps' workers and ``prefenvs run`` take
    the same lock. The lock is opened without following a link and must be a plain file of
    its own: a planted ``DIR.lock -> victim`` (or a hard link) is refused, the victim
    untouched. ``out_dir`` becomes a run folder of this process (writes below it follow no
    link).

    Raises:
        RunFolderBusy: another live process holds the lock (its pid is named); nothing in the
            folder was touched.
        RunFolderError: the lock is a link or not a plain file, or cannot be created.
    """
    import fcntl

    from oracles.errors import RunFolderBusy, RunFolderError

    out = Path(os.path.abspath(out_dir))
    lock = out.with_name(out.name + ".lock")
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        parent_fd = os.open(out.parent, _DIR_FLAGS)
    except OSError as err:
        raise RunFolderError(f"cannot create the lock {lock}: {err.strerror or err}") from None
    try:
        while True:
            try:
                fd = os.open(lock.name, os.O_RDWR | os.O_CREAT | _NOFOLLOW
                             | getattr(os, "O_CLOEXEC", 0), 0o644, dir_fd=parent_fd)
            except OSError as err:
                if err.errno == errno.ELOOP:
                    raise RunFolderError(
                        f"the lock {lock} is a symbolic link (to {os.readlink(lock)}); a run's "
                        "lock is a plain file beside its folder: remove the link") from None
                raise RunFolderError(f"cannot create the lock {lock}: "
                                     f"{err.strerror or err}") from None
            try:
                st = os.fstat(fd)
                _check_plain(st, lock)
                try:
                    fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                except BlockingIOError:
                    holder = os.pread(fd, 64, 0).decode("ascii", "replace").strip() or "unknown"
                    raise RunFolderBusy(f"{out} is in use by process {holder}; it was left "
                                        "untouched (wait for that run to end, or choose "
                                        "another --out)") from None
                try:  # the holder before us may have removed the file we opened: retry
                    now = os.stat(lock.name, dir_fd=parent_fd, follow_symlinks=False)
                except FileNotFoundError:
                    now = None
            except BaseException:
                os.close(fd)
                raise
            if now is not None and (now.st_dev, now.st_ino) == (st.st_dev, st.st_ino):
                break
            os.close(fd)
        try:
            os.ftruncate(fd, 0)
            os.pwrite(fd, str(os.getpid()).encode(), 0)
            _register(out)
            yield out
        finally:
            with contextlib.suppress(OSError):
                os.unlink(lock.name, dir_fd=parent_fd)  # while it is still held
            os.close(fd)
    finally:
        os.close(parent_fd)


def start_run_folder(out_dir: str | Path, config: BaseModel) -> Path:
    """Create the run folder and write the resolved config into ``config.yaml``; returns it.

    The folder becomes a run folder of this process: what is written below it follows no
    link (see the module docstring).

    Raises:
        RunFolderError: the folder or something in it is a symbolic link
            (:func:`refuse_links`), or it cannot be created.
    """
    out = Path(out_dir)
    refuse_links(out)
    _register(out)
    make_folder(out)
    write_text(out / "config.yaml", config_yaml(config))
    return out


def move_aside(folder: Path) -> Path:
    """Rename ``folder`` to the first free ``<folder>.attempt-<n>``; returns the new path."""
    n = 1
    while (aside := folder.with_name(f"{folder.name}.attempt-{n}")).exists():
        n += 1
    folder.rename(aside)
    return aside


def claim_run_folder(out_dir: Path, config: BaseModel, resumable: bool, fresh: bool = False
                     ) -> tuple[str, Path | None]:
    """Decide what a run does with an existing run folder, before it starts.

    - No earlier run there: ``("new", None)``.
    - ``fresh``, or an earlier run of a kind that cannot resume and that holds labels: the
      old folder is renamed ``<out>.attempt-<n>`` (nothing anyone answered is deleted) and
      the run starts in an empty folder: ``("moved", old folder's new path)``.
    - An earlier run of the same resolved config, of a kind that resumes:
      ``("resume", None)``; the runner picks up its checkpoints and labels. So does a config
      that differs only by lists that grew, every earlier entry kept: more ``seeds`` (say
      after a power analysis), and for a config class that names more in its
      ``growable_lists`` (``feedback_kinds``: also ``budgets`` and ``kinds``, since each of its
      runs is one (task, kind, budget, seed) whatever the others are). The earlier runs are
      kept and the new ones run.
    - An earlier run of a kind that cannot resume and holds no labels: ``("new", None)``; its
      files are overwritten.

    Raises:
        ConfigError: a resumable kind's folder holds a run of another config (say ``--fresh``
            to start over, keeping the old one aside, or pick another ``--out``).
    """
    from oracles.errors import ConfigError
    from prefenvs.experiments.config import read_yaml

    out = Path(out_dir)
    saved = out / "config.yaml"
    if not saved.is_file():
        return "new", None
    has_labels = any(out.rglob("labels.sqlite"))
    if fresh or (not resumable and has_labels):
        return "moved", move_aside(out)
    if not resumable:
        return "new", None
    before, now = _as_now(read_yaml(saved), config), config.model_dump(mode="json")
    growable = getattr(type(config), "growable_lists", ("seeds",))
    if before != now and not _grown(before, now, growable):
        raise ConfigError(
            f"{out} holds a run of another config ({saved} differs from this one); run with "
            f"--fresh to start over (the old folder is kept as {out}.attempt-N) or choose "
            "another --out"
        )
    return "resume", None


def _as_now(saved: Any, config: BaseModel) -> Any:
    """The saved config as this version of its class reads it, defaults filled in.

    A folder written before a setting existed has no key for it; read through the class it
    gets the default, which is what that run used. A saved config the class no longer takes
    is compared as it is (and so differs).
    """
    try:
        return type(config).model_validate(saved).model_dump(mode="json")
    except ValueError:
        return saved


def _grown(before: Any, now: dict[str, Any], growable: tuple[str, ...]) -> bool:
    """Whether ``now`` is ``before`` with entries added to some ``growable`` lists.

    None removed from any of them, and nothing else changed.
    """
    if not isinstance(before, dict):
        return False
    rest = [k for k in set(before) | set(now) if k not in growable]
    if any(before.get(k) != now.get(k) for k in rest):
        return False
    for key in growable:
        old, new = before.get(key), now.get(key)
        if old == new:
            continue
        if not isinstance(old, list) or not isinstance(new, list) or \
                any(entry not in new for entry in old):
            return False
    return True


def worker_count(workers: int | None, n_tasks: int) -> int:
    """Processes for ``n_tasks`` independent runs: ``workers``, or min(n_tasks, #cores)."""
    if workers is not None:
        return max(1, int(workers))
    return max(1, min(n_tasks, os.cpu_count() or 1))


def die_with_parent(poll_s: float = 0.5) -> None:
    """Make this (worker) process end when the process that started it is gone.

    A pool's workers otherwise outlive a parent killed with SIGKILL and go on writing into run
    folders that a resumed run is using. A daemon thread polls the parent pid and kills this
    process (SIGKILL, as its parent got) once the parent has changed, i.e. died; on Linux,
    ``prctl(PR_SET_PDEATHSIG)`` does the same at once. Use as a pool ``initializer``.
    """
    import signal
    import threading
    import time

    parent = os.getppid()
    with contextlib.suppress(Exception):  # Linux only; the polling thread covers the rest
        import ctypes

        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
        if os.getppid() != parent:  # the parent died before prctl took effect
            os.kill(os.getpid(), signal.SIGKILL)

    def watch() -> None:
        while True:
            time.sleep(poll_s)
            if os.getppid() != parent:
                os.kill(os.getpid(), signal.SIGKILL)

    threading.Thread(target=watch, name="die-with-parent", daemon=True).start()


def _start_worker(run_folders: Sequence[str]) -> None:
    """A pool worker's start: this process's run folders (:func:`die_with_parent` too)."""
    for folder in run_folders:
        _register(folder)
    die_with_parent()


def map_runs(fn: Callable[..., T], tasks: Sequence[tuple], workers: int | None = None,
             progress: str | None = None) -> list[T]:
    """``[fn(*task) for task in tasks]``, in that order, on a process pool.

    Args:
        fn: a module-level function (it is pickled to the workers).
        tasks: the argument tuples, one per run.
        workers: processes (None: min(len(tasks), #cores)); 1 runs in this process, which keeps
            tracebacks and debuggers simple.
        progress: the label of a tqdm progress bar over the runs (None: no bar).

    On Ctrl-C (KeyboardInterrupt) the pool's workers are ended and no queued run starts; the
    KeyboardInterrupt goes on to the caller.
    """
    from tqdm.auto import tqdm

    n = worker_count(workers, len(tasks))
    bar = tqdm(total=len(tasks), desc=progress, disable=progress is None)
    try:
        if n == 1 or len(tasks) <= 1:
            results = []
            for task in tasks:
                results.append(fn(*task))
                bar.update()
            return results
        with ProcessPoolExecutor(max_workers=n, initializer=_start_worker,
                                 initargs=(sorted(map(str, _RUN_FOLDERS)),)) as pool:
            futures = [pool.submit(fn, *task) for task in tasks]
            results = []
            try:
                for future in futures:
                    results.append(future.result())
                    bar.update()
            except KeyboardInterrupt:  # Ctrl-C: no queued run may start after it
                workers = list((getattr(pool, "_processes", None) or {}).values())
                pool.shutdown(wait=False, cancel_futures=True)
                for process in workers:  # Python 3.14 has pool.terminate_workers()
                    process.terminate()  # a run stopped anywhere resumes
                raise
            return results
    finally:
        bar.close()


def write_csv(path: Path, rows: Iterable[dict[str, Any]], fields: Sequence[str] | None = None
              ) -> Path:
    """Write ``rows`` as a CSV table with a header; None is written as an empty cell.

    Args:
        path: the file.
        rows: one dict per row.
        fields: the columns, in order (None: the keys of the first row); a row's other keys
            are an error.
    """
    rows = list(rows)
    header = list(fields) if fields is not None else (list(rows[0]) if rows else [])
    with open_output(path, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=header)
        writer.writeheader()
        writer.writerows(rows)
    return Path(path)


def read_csv_typed(path: str | Path, ints: set[str], text: set[str]) -> list[dict[str, Any]]:
    """The rows of a CSV that :func:`write_csv` wrote, with their types.

    Columns in ``ints`` are ints, in ``text`` strings, all others floats (an empty cell is
    NaN).
    """
    with Path(path).open() as fh:
        return [{k: v if k in text else int(v) if k in ints else
                 (float(v) if v != "" else math.nan) for k, v in row.items()}
                for row in csv.DictReader(fh)]


def write_summary(path: Path, lines: Sequence[str]) -> Path:
    """Write the Markdown lines of ``summary.md`` (or any report), one per line."""
    return write_text(path, "\n".join(lines) + ("" if lines and lines[-1] == "" else "\n"))


def pyplot() -> Any:
    """``matplotlib.pyplot`` on the Agg back end (files only, no screen needed)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig: Any, path: Path, dpi: int = 110) -> Path:
    """Lay out, save (:func:`open_output`, format from the suffix) and close a figure.

    Returns:
        Its path.
    """
    import matplotlib.pyplot as plt

    path = Path(path)
    try:
        fig.tight_layout()
        with open_output(path, "wb") as fh:
            fig.savefig(fh, format=path.suffix.lstrip(".") or "png", dpi=dpi)
    finally:
        plt.close(fig)
    return path
