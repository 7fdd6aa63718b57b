"""How well a cup-and-ball study's teachers agreed with the camera, read from its label stores.

A study run folder (:mod:`prefenvs.experiments.cup_study`) keeps every answer in
``runs/<condition>_<i>/labels.sqlite``, and every query carries the camera's measurement of its
roll-outs (``context``: ``cost`` [m], ``hit``). This module measures, per condition, how much of
the camera's ordering reached the learner:

- comparisons (random optimization): the share of pairs in which both roll-outs missed, one
  hit, or both hit; for a hit beside a miss, the share of answers preferring the hit; for two
  misses, the share answered "equal" and, of the others, the share preferring the lower camera
  cost, with the median cost gap of the two misses;
- ratings (PIBB): per batch, Kendall's tau between the ratings and minus the camera cost
  (``scipy.stats.kendalltau``, tau-b; batches whose ratings are all equal carry no order and are
  left out), the share of ratings tied with an earlier one of their batch (1 - distinct / n),
  and, of the batches with a hit, the share in which a hit got the batch's highest rating.

``python -m prefenvs.experiments.cup_teachers RUN_FOLDER [--out CSV]`` prints the rows and
writes them as CSV (default ``RUN_FOLDER/teacher_agreement.csv``).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

import numpy as np
from scipy import stats

from oracles.labels.store import LabelStore
from prefenvs.experiments.runs import write_csv

__all__ = ["COLUMNS", "comparison_agreement", "rating_agreement", "teacher_agreement"]

COLUMNS = ("condition", "kind", "runs", "queries", "miss_miss", "hit_miss", "hit_hit",
           "hit_preferred", "equal_of_misses", "lower_cost_preferred", "median_cost_gap_m",
           "batches", "median_kendall_tau", "tie_share", "hit_rated_top")
"""Columns of :func:`teacher_agreement`'s rows (NaN where a column does not apply)."""


def _answers(store: LabelStore) -> dict[str, Any]:
    return {a.query_id: a.answer for a in store.answers()}


def comparison_agreement(stores: list[Path]) -> dict[str, float]:
    """Agreement of comparison answers with the camera over the label stores ``stores``.

    Returns:
        ``queries``, the shares ``miss_miss``, ``hit_miss``, ``hit_hit`` of all pairs,
        ``hit_preferred`` (of hit-miss pairs), ``equal_of_misses`` (of miss-miss pairs),
        ``lower_cost_preferred`` (of miss-miss pairs not answered "equal", costs unequal) and
        ``median_cost_gap_m`` (|cost difference| of miss-miss pairs [m]); NaN for an empty group.
    """
    kinds: list[str] = []
    hit_pref, equal, lower, gaps = [], [], [], []
    for path in stores:
        with LabelStore(path, create=False) as store:
            answers = _answers(store)
            for q in store.queries("comparison"):
                if q.query_id not in answers:
                    continue
                mu = answers[q.query_id].mu
                if mu is None:  # skipped: no answer reached the learner
                    continue
                first, second = q.context["first"], q.context["second"]
                hits = bool(first["hit"]) + bool(second["hit"])
                kinds.append(("miss_miss", "hit_miss", "hit_hit")[hits])
                if hits == 1 and mu != 0.5:
                    hit_pref.append((mu == 0.0) == bool(first["hit"]))
                elif hits == 0:
                    gap = float(second["cost"]) - float(first["cost"])
                    gaps.append(abs(gap))
                    equal.append(mu == 0.5)
                    if mu != 0.5 and gap != 0:
                        lower.append((mu == 0.0) == (gap > 0))

    def share(values: list[bool]) -> float:
        return float(np.mean(values)) if values else float("nan")

    n = len(kinds)
    return {"queries": n, **{k: kinds.count(k) / n if n else float("nan")
                             for k in ("miss_miss", "hit_miss", "hit_hit")},
            "hit_preferred": share(hit_pref), "equal_of_misses": share(equal),
            "lower_cost_preferred": share(lower),
            "median_cost_gap_m": float(np.median(gaps)) if gaps else float("nan")}


def rating_agreement(stores: list[Path]) -> dict[str, float]:
    """Agreement of PIBB's ratings with the camera, batch by batch, over ``stores``.

    A batch is the queries of one store with the same ``context["batch"]``.

    Returns:
        ``queries``, ``batches``, ``median_kendall_tau`` (ratings vs minus the cost, batches
        of >= 3 ratings that are not all equal), ``tie_share`` (mean over batches of 1 -
        distinct ratings / ratings) and ``hit_rated_top`` (of batches with a hit, the share in
        which a hit has the batch's highest rating).
    """
    taus, ties, top = [], [], []
    queries = batches = 0
    for path in stores:
        with LabelStore(path, create=False) as store:
            answers = _answers(store)
            by: dict[int, list[tuple[float, bool, int]]] = {}
            for q in store.queries("rating"):
                if q.query_id in answers:
                    by.setdefault(int(q.context["batch"]), []).append(
                        (float(q.context["cost"]), bool(q.context["hit"]),
                         int(answers[q.query_id].stars)))
        for batch in by.values():
            queries += len(batch)
            batches += 1
            cost, hit, rating = (np.array(v) for v in zip(*batch, strict=True))
            ties.append(1.0 - np.unique(rating).size / rating.size)
            if rating.size >= 3 and np.ptp(rating) > 0:
                taus.append(stats.kendalltau(rating, -cost).statistic)
            if hit.any():
                top.append(bool(rating[hit].max() == rating.max()))
    return {"queries": queries, "batches": batches,
            "median_kendall_tau": float(np.nanmedian(taus)) if taus else float("nan"),
            "tie_share": float(np.mean(ties)) if ties else float("nan"),
            "hit_rated_top": float(np.mean(top)) if top else float("nan")}


def teacher_agreement(run_folder: str | Path) -> list[dict[str, Any]]:
    """One row per condition of a study run folder (:data:`COLUMNS`).

    The condition of ``runs/<condition>_<i>/`` is the folder name without its run index; its
    kind (comparison or rating) is read from the stores.

    Raises:
        FileNotFoundError: ``run_folder`` holds no ``runs/*/labels.sqlite``.
    """
    folder = Path(run_folder)
    stores = sorted(folder.glob("runs/*/labels.sqlite"))
    if not stores:
        raise FileNotFoundError(f"{folder} holds no runs/*/labels.sqlite: is it a study run "
                                "folder of prefenvs.experiments.cup_study?")
    by: dict[str, list[Path]] = {}
    for path in stores:
        by.setdefault(path.parent.name.rsplit("_", 1)[0], []).append(path)
    rows = []
    for condition, paths in by.items():
        with LabelStore(paths[0], create=False) as store:
            comparisons = bool(store.queries("comparison"))
        measured = comparison_agreement(paths) if comparisons else rating_agreement(paths)
        row = {c: float("nan") for c in COLUMNS}
        row.update(measured, condition=condition, runs=len(paths),
                   kind="comparison" if comparisons else "rating")
        rows.append(row)
    return rows


def main(argv: list[str] | None = None) -> int:
    """Command line: print and write the agreement rows of a study run folder."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run_folder", type=Path)
    parser.add_argument("--out", type=Path, help="CSV (default RUN_FOLDER/teacher_agreement.csv)")
    args = parser.parse_args(argv)
    rows = teacher_agreement(args.run_folder)
    out = args.out or args.run_folder / "teacher_agreement.csv"
    write_csv(out, rows, COLUMNS)
    for row in rows:
        print(", ".join(f"{c}={row[c]:.3g}" if isinstance(row[c], float) else f"{c}={row[c]}"
                        for c in COLUMNS if not (isinstance(row[c], float) and np.isnan(row[c]))))
    print(f"written: {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
