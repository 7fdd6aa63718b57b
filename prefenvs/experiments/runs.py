"""The scaffolding every experiment runner shares: the run folder and what goes into it.

A run folder holds the resolved ``config.yaml`` (runnable again as it is), CSV tables,
figures (PNG, Matplotlib's Agg back end) and ``summary.md``. Independent runs go to a process
pool, or run in this process when one worker is asked for.
"""

from __future__ import annotations

import contextlib
import csv
import math
import os
from collections.abc import Callable, Iterable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any, TypeVar

from pydantic import BaseModel

from prefenvs.experiments.config import dump_config

__all__ = [
    "check_out_dir",
    "claim_run_folder",
    "lock_run_folder",
    "refuse_links",
    "die_with_parent",
    "move_aside",
    "map_runs",
    "pyplot",
    "read_csv_typed",
    "save_figure",
    "start_run_folder",
    "worker_count",
    "write_csv",
    "write_summary",
]

T = TypeVar("T")


def check_out_dir(out_dir: str | os.PathLike, create: bool = False) -> Path:
    """``out_dir`` as an absolute path, resolved once against the working folder.

    Raises :class:`~oracles.errors.RunFolderError` saying why it cannot be a run folder.
    Refused: an empty path (it would be the working folder itself), the filesystem root, a
    path that exists and is not a folder, one below a file, and (``create``) one that cannot
    be created (``/proc/x``, no permission).
    """
    from oracles.errors import RunFolderError

    if not str(out_dir).strip():
        raise RunFolderError("the run folder (--out) is empty; name a folder, e.g. runs/pebble")
    out = Path(os.path.abspath(os.path.expanduser(os.fspath(out_dir))))
    if out.parent == out:
        raise RunFolderError(f"the run folder cannot be the filesystem root {out}")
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
    resume. Sweeps' workers and ``prefenvs run`` take the same lock.

    Raises:
        RunFolderBusy: another live process holds the lock (its pid is named); nothing in the
            folder was touched.
    """
    import fcntl

    from oracles.errors import RunFolderBusy

    out = Path(out_dir)
    out.parent.mkdir(parents=True, exist_ok=True)
    lock = out.with_name(out.name + ".lock")
    with lock.open("a+") as fh:
        try:
            fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            fh.seek(0)
            holder = fh.read().strip() or "unknown"
            raise RunFolderBusy(f"{out} is in use by process {holder}; it was left untouched "
                                "(wait for that run to end, or choose another --out)") from None
        fh.seek(0)
        fh.truncate()
        fh.write(str(os.getpid()))
        fh.flush()
        try:
            yield out
        finally:
            fcntl.flock(fh, fcntl.LOCK_UN)


def start_run_folder(out_dir: str | Path, config: BaseModel) -> Path:
    """Create the run folder and write the resolved config into ``config.yaml``; returns it.

    Raises:
        RunFolderError: the folder or something in it is a symbolic link
            (:func:`refuse_links`).
    """
    out = Path(out_dir)
    refuse_links(out)
    out.mkdir(parents=True, exist_ok=True)
    dump_config(config, out / "config.yaml")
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
        with ProcessPoolExecutor(max_workers=n, initializer=die_with_parent) as pool:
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
    with Path(path).open("w", newline="") as fh:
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
    Path(path).write_text("\n".join(lines) + ("" if lines and lines[-1] == "" else "\n"))
    return Path(path)


def pyplot() -> Any:
    """``matplotlib.pyplot`` on the Agg back end (files only, no screen needed)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig: Any, path: Path, dpi: int = 110) -> Path:
    """Lay out, save and close a figure; returns its path."""
    import matplotlib.pyplot as plt

    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return Path(path)
