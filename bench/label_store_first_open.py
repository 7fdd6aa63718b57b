#!/usr/bin/env python
"""Several processes opening one new label store at once: how many opens fail.

    python bench/label_store_first_open.py [--processes 4] [--stores 40]

A run's workers start together and the first of them open the run's new ``labels.sqlite`` at
the same moment. Each trial makes a new store path and starts ``--processes`` spawned
processes that wait for a common start time and then open it (``LabelStore(path)``); the
bench prints how many of all opens raised, and the error. Before the journal-mode switch was
retried (``oracles.labels.store.tables._journal_mode_wal``), 8 of 160 opens (4 processes, 40
stores, a 2-core machine under load) failed with "database is locked" and the run's job died;
with it, none.
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import os
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def _open(path: str, start: float, results: mp.Queue) -> None:
    from oracles.labels.store.label_store import LabelStore

    while time.time() < start:
        pass
    try:
        LabelStore(path).close()
        results.put("ok")
    except Exception as exc:  # the bench counts every failure, whatever it is
        results.put(f"{type(exc).__name__}: {exc}".replace(path, "PATH"))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--processes", type=int, default=4)
    parser.add_argument("--stores", type=int, default=40)
    args = parser.parse_args()
    ctx = mp.get_context("spawn")
    outcomes: Counter[str] = Counter()
    for _ in range(args.stores):
        path = os.path.join(tempfile.mkdtemp(), "labels.sqlite")
        results = ctx.Queue()
        start = time.time() + 2.0  # after every process has imported the store
        procs = [ctx.Process(target=_open, args=(path, start, results))
                 for _ in range(args.processes)]
        for p in procs:
            p.start()
        for p in procs:
            p.join()
        outcomes.update(results.get() for _ in procs)
    failed = sum(n for k, n in outcomes.items() if k != "ok")
    print(f"{failed} of {sum(outcomes.values())} opens failed "
          f"({args.processes} processes x {args.stores} new stores)")
    for outcome, n in outcomes.most_common():
        if outcome != "ok":
            print(f"  {n} x {outcome}")


if __name__ == "__main__":
    main()
