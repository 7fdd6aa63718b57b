"""The modelled person-seconds of one answer, per config, task and kind: writes or checks a CSV.

The docs quote the time model's seconds (``prefenvs.experiments.common.person_time``:
``KindTimes`` and ``query_seconds``) for the clips of the configs that use it. This computes
them from the configs themselves (each task's clip length: ``seconds_per_step`` or the env's
``dt``, times the segment length; the config's ``feedback_k`` and ``times``) into
``docs/results/person_seconds.csv``, so the quoted numbers have a file behind them that a
change of the model or a config regenerates.

Usage::

    python tools/person_seconds.py            # write docs/results/person_seconds.csv
    python tools/person_seconds.py --check    # exit 1 if the file is not what the configs give
"""

from __future__ import annotations

import argparse
import csv
import io
import sys
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "docs" / "results" / "person_seconds.csv"
CONFIGS = ("reward_learning_ladder.yaml", "feedback_kinds_pendulum.yaml",
           "feedback_kinds_cartpole_100k.yaml")
"""The configs whose answer times the docs quote."""
FIELDS = ["config", "task", "watch_seconds", "kind", "k", "seconds", "per_comparison"]


def _watch(kind: str, config: Any) -> dict[str, float]:
    """Seconds to watch one segment once, per task id.

    ``seconds_per_step`` or the env's dt, times the segment length the kind's runner uses.
    """
    from prefenvs.experiments.common.segment_pools import watch_seconds

    length = config.pebble.segment_len if kind == "feedback_kinds" else config.pool.segment_len
    return {t.env_id: watch_seconds(t, length) for t in config.tasks}


def rows(configs: tuple[str, ...] = CONFIGS) -> list[dict[str, Any]]:
    """One row per (config, task, kind): the modelled seconds of one answer."""
    from prefenvs.experiments.common.person_time import query_seconds
    from prefenvs.experiments.registry import load_experiment_config

    out = []
    for name in configs:
        kind, config = load_experiment_config(ROOT / "configs" / name)
        for task, watch in _watch(kind.name, config).items():
            spec = next(t for t in config.tasks if t.env_id == task)
            kinds = getattr(spec, "kinds", None) or config.kinds
            click = query_seconds("comparison", 2, watch, config.times)
            for k in kinds:
                if k == "text" and not getattr(spec, "weights", None):
                    continue  # text is asked on multi-objective tasks only
                seconds = query_seconds(k, config.feedback_k, watch, config.times)
                out.append({"config": f"configs/{name}", "task": task,
                            "watch_seconds": round(watch, 6), "kind": k,
                            "k": config.feedback_k if k in ("choice", "ranking") else "",
                            "seconds": round(seconds, 6),
                            "per_comparison": round(seconds / click, 6)})
    return out


def render(table: list[dict[str, Any]]) -> str:
    """The CSV text of :func:`rows`."""
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=FIELDS, lineterminator="\n")
    writer.writeheader()
    writer.writerows(table)
    return buffer.getvalue()


def main(argv: list[str] | None = None) -> int:
    """Write the table, or with ``--check`` compare it; the exit status (1: it differs)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true",
                        help="exit 1 if the committed file differs from what the configs give")
    args = parser.parse_args(argv)
    text = render(rows())
    if args.check:
        if not OUT.is_file() or OUT.read_text() != text:
            print(f"{OUT} is not what the configs give: run "
                  "python tools/person_seconds.py", file=sys.stderr)
            return 1
        return 0
    OUT.write_text(text)
    print(f"wrote {OUT.relative_to(ROOT)} ({len(text.splitlines()) - 1} rows)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
