"""A run folder to resume that keeps an old run's finished results except those to run again.

A learning run's result is its checkpoint folder's ``done.json`` (``prefenvs.experiments.
checkpoints``); a resumed run returns it without training. This copies ``config.yaml`` and
those ``done.json`` files (no models, buffers, logs or label store) from SRC to a new DST,
leaving out every run whose checkpoint name matches a ``--rerun`` pattern, and does the same
for a ``replication/`` subfolder. ``prefenvs run CONFIG --out DST`` then trains only the left-
out runs, each with a new label store, and rewrites every table from all the results: how a
condition is run again after a defect that touched it alone, without training the rest again.

Usage::

    python tools/rerun_folder.py runs/mosaic_policies runs/mosaic_policies_decoupled \
        --rerun '*_weighted_mosaic_seed*' '*_preference_seed508' '*_mosaic_seed508'
"""

from __future__ import annotations

import argparse
import fnmatch
import shutil
import sys
from pathlib import Path


def copy_results(src: Path, dst: Path, rerun: list[str]) -> tuple[int, int]:
    """Copy ``config.yaml`` and the kept ``done.json`` files; (kept, left out) runs."""
    if not (src / "config.yaml").is_file():
        raise FileNotFoundError(f"{src} holds no config.yaml: not a run folder")
    if dst.exists():
        raise FileExistsError(f"{dst} exists: give a new folder")
    dst.mkdir(parents=True)
    shutil.copy2(src / "config.yaml", dst / "config.yaml")
    kept = dropped = 0
    for done in sorted((src / "checkpoints").glob("*/done.json")):
        name = done.parent.name
        if any(fnmatch.fnmatchcase(name, pattern) for pattern in rerun):
            dropped += 1
            continue
        (dst / "checkpoints" / name).mkdir(parents=True)
        shutil.copy2(done, dst / "checkpoints" / name / "done.json")
        kept += 1
    if (src / "replication" / "config.yaml").is_file():
        k, d = copy_results(src / "replication", dst / "replication", rerun)
        kept, dropped = kept + k, dropped + d
    return kept, dropped


def main(argv: list[str] | None = None) -> int:
    """Make DST from SRC; the exit status (2: SRC is no run folder or DST exists)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("src", type=Path)
    parser.add_argument("dst", type=Path)
    parser.add_argument("--rerun", nargs="+", required=True, metavar="PATTERN",
                        help="checkpoint names (shell patterns) of the runs to train again")
    args = parser.parse_args(argv)
    try:
        kept, dropped = copy_results(args.src, args.dst, args.rerun)
    except (FileNotFoundError, FileExistsError) as err:
        print(f"rerun_folder: {err}", file=sys.stderr)
        return 2
    print(f"{args.dst}: {kept} finished runs kept, {dropped} to run again")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
