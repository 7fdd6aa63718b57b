"""The files of a sweep folder: one JSON line per finished run, and the runs' metrics.

Layout of a sweep folder::

    sweep.yaml        the sweep config, with the base config inline
    grid.json         one entry per run (RunSpec.to_dict)
    runs.jsonl        one line per finished run (status ok or failed), appended as runs end
    runs/<run_id>/    each run's own folder (config.yaml, metrics.csv, figures, run.log,
                      error.txt for a failed run)
    report.md, aggregate.csv, tests.csv, box_*.png, curve_*.png   (prefenvs report)
"""

from __future__ import annotations

import csv
import json
import os
import warnings
from pathlib import Path
from typing import Any

from prefenvs.experiments.runs import append_text, open_output

GRID_FILE = "grid.json"
RECORDS_FILE = "runs.jsonl"
SWEEP_FILE = "sweep.yaml"
RUNS_DIR = "runs"


def parse_value(text: str) -> float | str:
    """A metric value: a float when it parses as one, else the text."""
    try:
        return float(text)
    except ValueError:
        return text


X_COLUMNS = ("step", "timestep", "time/total_timesteps", "timesteps", "iteration", "episode")
"""Column names taken as the x axis (steps) of a table, first match wins."""


def read_metrics(path: str | Path) -> dict[str, float | str]:
    """Final metrics of a run from its ``metrics.csv``.

    Three layouts are read:

    - ``metric,value`` rows (``elmap/hypervolume,0.98``): each row is a metric;
    - ``step,metric,value`` rows: the value of each metric at its last row;
    - any other table (one row per seed or condition, or per step as a learning run writes):
      the mean of each numeric column over the rows, over the rows at the last step when a
      step column (:data:`X_COLUMNS`) exists; the step and ``seed`` columns are left out.

    Returns:
        Metric name -> value (float where it parses).
    """
    with Path(path).open(newline="") as fh:
        reader = csv.DictReader(fh)
        rows = list(reader)
        fields = list(reader.fieldnames or [])
    if not fields:
        raise ValueError(f"{path}: metrics.csv is empty (expected a header row)")
    if {"metric", "value"} <= set(fields):
        return {row["metric"]: parse_value(row["value"]) for row in rows}
    x = next((c for c in X_COLUMNS if c in fields), None)
    if x is not None:
        steps = [v for v in (parse_value(r[x] or "") for r in rows) if isinstance(v, float)]
        rows = [r for r in rows if steps and parse_value(r[x] or "") == max(steps)]
    out: dict[str, float | str] = {}
    for column in fields:
        values = [parse_value(r[column]) for r in rows if r.get(column) not in ("", None)]
        if column not in (x, "seed") and values and all(isinstance(v, float) for v in values):
            out[column] = sum(values) / len(values)
    return out


def append_record(path: Path, record: dict[str, Any]) -> None:
    """Append one JSON line and make it durable (flush + fsync) before returning."""
    append_text(path, json.dumps(record, default=str) + "\n", durable=True)  # follows no link


def _record_of(line: str) -> dict[str, Any] | None:
    try:
        record = json.loads(line)
    except json.JSONDecodeError:
        return None
    return record if isinstance(record, dict) and "run_id" in record else None


def repair_records(path: Path) -> int:
    """Drop unreadable lines (a write cut short by a crash) from ``runs.jsonl``.

    The file is rewritten atomically (temporary file, fsync, rename), only when needed, so
    that the next record starts on a line of its own.

    Returns:
        The number of lines dropped (a warning says so when it is not 0).
    """
    if not path.is_file():
        return 0
    text = path.read_text()
    lines = [line for line in text.splitlines() if line.strip()]
    good = [line for line in lines if _record_of(line) is not None]
    if len(good) == len(lines) and (not text or text.endswith("\n")):
        return 0
    with open_output(path) as fh:  # a new file replacing the old: follows no link
        fh.write("".join(line + "\n" for line in good))
        fh.flush()
        os.fsync(fh.fileno())
    dropped = len(lines) - len(good)
    if dropped:
        warnings.warn(f"{path}: dropped {dropped} unreadable line(s) (a write cut short?)",
                      stacklevel=2)
    return dropped


def read_records(path: str | Path) -> list[dict[str, Any]]:
    """All records of ``runs.jsonl`` in file order; a missing file is an empty list.

    A line that does not parse (the tail of a write cut short by a crash) is skipped with a
    warning, so a sweep can always resume.
    """
    path = Path(path)
    if not path.is_file():
        return []
    records = []
    for number, line in enumerate(path.read_text().splitlines(), start=1):
        record = _record_of(line)
        if record is not None:
            records.append(record)
        elif line.strip():
            warnings.warn(f"{path}:{number}: skipping an unreadable line (cut short?)",
                          stacklevel=2)
    return records


def latest_records(records: list[dict[str, Any]], specs: list[dict[str, Any]]
                   ) -> dict[str, dict[str, Any]]:
    """The last record of each run of the current grid, keyed by run id.

    A record counts only if its ``config_hash`` matches the run's current config, so results
    of an edited grid are never mixed with the new one. Records are taken in file order, and
    an ``ok`` record is never replaced by a later failure of the same run.
    """
    wanted = {s["run_id"]: s["config_hash"] for s in specs}
    latest: dict[str, dict[str, Any]] = {}
    for record in records:
        run_id = record["run_id"]
        if wanted.get(run_id) != record.get("config_hash"):
            continue
        if latest.get(run_id, {}).get("status") == "ok" and record.get("status") != "ok":
            continue
        latest[run_id] = record
    return latest
