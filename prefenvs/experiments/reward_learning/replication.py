"""Replication check of a ``reward_learning`` run: the same ordering of kinds on other seeds.

A conclusion of :mod:`prefenvs.experiments.reward_learning` ("choices teach more per label
than comparisons") should hold on seeds the run never used. Run the same config with other
seeds (``configs/reward_learning_replication.yaml``), then :func:`replication` compares the
two runs' ``metrics.csv`` rows per task, teacher and question (``labels``: per answer;
``minutes``: per person-minute).

For every budget and every pair of kinds (a, b) present in both runs, each run's paired
difference a - b over its seeds (paired because one seed gives both kinds the same ensemble
initialization) has a mean and a 95 % t-interval (:func:`prefenvs.experiments.stats.mean_ci`,
not corrected for multiplicity: a looser ordering, so more chances to contradict). A run
*orders* the pair when its interval excludes 0. The pair is

- ``same``: both runs order it the same way;
- ``reversed``: both order it, in opposite directions;
- ``first only`` / ``second only``: one run orders it, the other's interval spans 0;
- ``neither``: neither run orders it;

and ``apart`` when the two intervals of the difference do not overlap (the size of the gap
differs beyond both runs' uncertainty, even with the same sign). A question is

- ``reversed`` when some pair is reversed;
- ``nothing ordered`` when the first run orders no pair: there is nothing to replicate, and
  a pair ordered in neither run is no evidence of replication;
- ``partly replicated`` when some pair the first run orders is not ordered on the second;
- ``size differs`` when every ordered pair is ordered the same way but some intervals lie
  apart;
- ``replicated`` when every pair the first run orders is ordered the same way on the second.

No verdict below 3 seeds in either run (``n < 3``). This is the descriptive check of
orderings; :func:`prefenvs.experiments.claims.check_claims` checks the run's tested claims
(verdicts against a smallest difference of interest) one by one, and ``--claims`` runs it.

``python -m prefenvs.experiments.reward_learning_replication FIRST SECOND --out DIR
[--metric spearman pair_accuracy epic]`` (run folders or their ``metrics.csv``) writes
``DIR/replication.csv`` (one row per metric and question) and the same rows as a Markdown
table, ``DIR/replication_table.md`` (:func:`replication_table`), and prints the sentences. A
``feedback_kinds`` run's policies are compared the same way with ``--metric
normalized_return``, and ``--first-seeds`` / ``--second-seeds`` compare two seed blocks of
one run (the same folder twice).
"""

from __future__ import annotations

import argparse
import itertools
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from prefenvs.experiments.claims import seed_span
from prefenvs.experiments.reward_learning.report import KINDS, read_metrics
from prefenvs.experiments.runs import make_folder, write_csv, write_text
from prefenvs.experiments.stats import MIN_N, mean_ci

__all__ = ["REPLICATION_FIELDS", "replication", "replication_lines", "replication_table"]

REPLICATION_FIELDS = ["task", "teacher", "ladder", "metric", "seeds_first", "seeds_second",
                      "n_first", "n_second", "pairs",
                      "same", "reversed", "first_only", "second_only", "neither", "apart",
                      "best_first", "best_second", "verdict"]
"""Columns of ``replication.csv``: one row per (task, teacher, ladder)."""


def _by_seed(rows: list[dict[str, Any]], metric: str
             ) -> dict[tuple[Any, ...], dict[int, float]]:
    """{(task, teacher, ladder, budget, kind): {seed: metric}} over finite values.

    Rows without a teacher or ladder (a ``feedback_kinds`` run's: one scripted teacher,
    budgets in answers) read as teacher ``"scripted"`` and ladder ``"labels"``.
    """
    out: dict[tuple[Any, ...], dict[int, float]] = {}
    for r in rows:
        if np.isfinite(r[metric]):
            out.setdefault((r["task"], r.get("teacher", "scripted"), r.get("ladder", "labels"),
                            float(r["budget"]), r["kind"]), {})[int(r["seed"])] = \
                float(r[metric])
    return out


def _order(a: dict[int, float], b: dict[int, float]) -> tuple[int, int, float, float]:
    """(n, sign told apart in {-1, 0, 1}, CI low, CI high) of the paired difference a - b."""
    seeds = sorted(set(a) & set(b))
    d = np.asarray([a[s] - b[s] for s in seeds])
    if len(d) < MIN_N:
        return len(d), 0, math.nan, math.nan
    mean, half = (float(x) for x in mean_ci(d))
    if half == 0:  # every seed gives the same difference
        return len(d), int(np.sign(mean)), mean, mean
    lo, hi = mean - half, mean + half
    return len(d), 1 if lo > 0 else -1 if hi < 0 else 0, lo, hi


def _best(cells: dict[tuple[Any, ...], dict[int, float]], question: tuple[Any, ...],
          lower_is_better: bool) -> str:
    """The kind with the best mean over the question's budgets and seeds ('-' if none)."""
    means = {}
    for kind in KINDS:
        v = [x for k, per in cells.items() if k[:3] == question and k[4] == kind
             for x in per.values()]
        if v:
            means[kind] = float(np.mean(v))
    if not means:
        return "-"
    pick = min if lower_is_better else max
    return pick(means, key=means.__getitem__)


def _verdict(counts: dict[str, int], n: int) -> str:
    """A question's verdict from its pair counts (see the module docstring)."""
    if n < MIN_N:
        return "n < 3"
    if counts["reversed"]:
        return "reversed"
    if counts["same"] + counts["first_only"] == 0:
        return "nothing ordered"
    if counts["first_only"]:
        return "partly replicated"
    return "size differs" if counts["apart"] else "replicated"


def replication(first: list[dict[str, Any]], second: list[dict[str, Any]],
                metric: str = "spearman") -> list[dict[str, Any]]:
    """Whether ``second`` (other seeds) orders the kinds as ``first`` does, within the CIs.

    Args:
        first: rows of the original run's ``metrics.csv`` (:func:`read_metrics`).
        second: rows of the replication (the same config, other seeds).
        metric: the score compared (``epic`` is a distance: lower is better, which only
            changes ``best_*``; orderings are of the values).

    Returns:
        One row (:data:`REPLICATION_FIELDS`) per (task, teacher, ladder) that both runs hold:
        the pair counts over budgets x pairs of kinds, each run's best kind, and the verdict.
    """
    a, b = _by_seed(first, metric), _by_seed(second, metric)
    shared = set(a) & set(b)
    out = []
    for question in sorted({k[:3] for k in shared}):
        counts = dict.fromkeys(("same", "reversed", "first_only", "second_only", "neither",
                                "apart"), 0)
        n_first, n_second, pairs = [], [], 0
        for budget in sorted({k[3] for k in shared if k[:3] == question}):
            kinds = [k for k in KINDS if (*question, budget, k) in shared]
            for x, y in itertools.combinations(kinds, 2):
                kx, ky = (*question, budget, x), (*question, budget, y)
                n1, s1, lo1, hi1 = _order(a[kx], a[ky])
                n2, s2, lo2, hi2 = _order(b[kx], b[ky])
                n_first.append(n1)
                n_second.append(n2)
                pairs += 1
                if s1 and s2:
                    counts["same" if s1 == s2 else "reversed"] += 1
                else:
                    counts["first_only" if s1 else "second_only" if s2 else "neither"] += 1
                if np.isfinite(lo1) and np.isfinite(lo2) and (hi1 < lo2 or hi2 < lo1):
                    counts["apart"] += 1
        n1, n2 = min(n_first, default=0), min(n_second, default=0)
        verdict = _verdict(counts, min(n1, n2))
        seeds = [{s for k, per in cells.items() if k[:3] == question for s in per}
                 for cells in (a, b)]
        out.append({"task": question[0], "teacher": question[1], "ladder": question[2],
                    "metric": metric, "seeds_first": seed_span(seeds[0]),
                    "seeds_second": seed_span(seeds[1]), "n_first": n1, "n_second": n2,
                    "pairs": pairs,
                    **counts, "best_first": _best(a, question, metric == "epic"),
                    "best_second": _best(b, question, metric == "epic"), "verdict": verdict})
    return out


QUESTIONS = {"labels": "per label", "minutes": "per person-minute"}
"""The question each ladder answers, as the sentences and the table name it."""


def _ordered_on_first(r: dict[str, Any]) -> int:
    """Pairs the first seed set orders (its interval of the difference excludes 0)."""
    return int(r["same"]) + int(r["reversed"]) + int(r["first_only"])


def replication_lines(rows: list[dict[str, Any]]) -> list[str]:
    """One sentence per (task, teacher, question) of :func:`replication`'s rows."""
    lines = []
    for r in rows:
        first_seeds, second_seeds = f"seeds {r['seeds_first']}", f"seeds {r['seeds_second']}"
        if r["verdict"] == "n < 3":
            lines.append(f"- **{r['task']}, {r['teacher']}, {QUESTIONS[r['ladder']]}**: "
                         f"n = {min(int(r['n_first']), int(r['n_second']))} < 3 seeds, "
                         "no verdict.")
            continue
        ordered = _ordered_on_first(r)
        lines.append(
            f"- **{r['task']}, {r['teacher']}, {QUESTIONS[r['ladder']]}** ({r['metric']}): "
            f"{r['verdict']}. Of {r['pairs']} budget x kind pairs, {ordered} are ordered on "
            f"{first_seeds} (95 % CI of the paired difference excludes 0): {r['same']} the "
            f"same way on {second_seeds}, {r['reversed']} reversed, {r['first_only']} not "
            f"told apart there; {r['second_only']} ordered only on {second_seeds}; "
            f"{r['apart']} with the two CIs of the difference apart. Best kind: "
            f"{r['best_first']} on {first_seeds}, {r['best_second']} on {second_seeds}.")
    return lines


def replication_table(rows: list[dict[str, Any]]) -> str:
    """:func:`replication`'s rows as one Markdown table (a compact form of the sentences).

    One line per (task, teacher, question, metric): the seed sets, the pairs ordered on the
    first seeds and how the second seeds treat them, the pairs ordered on the second seeds
    only, the pairs whose intervals lie apart, each seed set's best kind and the verdict.
    """
    lines = ["| task | teacher | question | metric | seeds | pairs | ordered on the first "
             "(same / reversed / not told apart on the second) | ordered on the second only "
             "| intervals apart | best kind (first, second) | verdict |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        head = (f"| {r['task']} | {r['teacher']} | {QUESTIONS[r['ladder']]} | {r['metric']} | "
                f"{r['seeds_first']} vs {r['seeds_second']} | {r['pairs']} |")
        if r["verdict"] == "n < 3":
            lines.append(f"{head} - | - | - | - | n < 3: no verdict |")
            continue
        lines.append(
            f"{head} {_ordered_on_first(r)} ({r['same']} / {r['reversed']} / "
            f"{r['first_only']}) | {r['second_only']} | {r['apart']} | {r['best_first']}, "
            f"{r['best_second']} | {r['verdict']} |")
    return "\n".join(lines) + "\n"


def _metrics(path: str) -> list[dict[str, Any]]:
    p = Path(path)
    return read_metrics(p / "metrics.csv" if p.is_dir() else p)


def main(argv: Sequence[str] | None = None) -> int:
    """Command line: compare two runs' metrics and write ``replication.csv``."""
    parser = argparse.ArgumentParser(
        prog="python -m prefenvs.experiments.reward_learning_replication",
        description="Does a reward_learning (or feedback_kinds) run on other seeds order the "
        "kinds the same way?")
    parser.add_argument("first", help="the original run folder (or its metrics.csv)")
    parser.add_argument("second", help="the replication's run folder (or its metrics.csv)")
    parser.add_argument("--out", required=True, help="folder for replication.csv")
    parser.add_argument("--metric", nargs="+", default=["spearman"],
                        choices=["pair_accuracy", "spearman", "epic", "normalized_return"],
                        help="the scores compared (default: spearman; a feedback_kinds run: "
                        "normalized_return)")
    parser.add_argument("--first-seeds", type=int, nargs="+", default=None,
                        help="only these seeds of the first run (e.g. one run's two halves)")
    parser.add_argument("--second-seeds", type=int, nargs="+", default=None,
                        help="only these seeds of the second run")
    args = parser.parse_args(argv)
    first, second = _metrics(args.first), _metrics(args.second)
    if args.first_seeds is not None:
        first = [r for r in first if r["seed"] in set(args.first_seeds)]
    if args.second_seeds is not None:
        second = [r for r in second if r["seed"] in set(args.second_seeds)]
    rows = [r for metric in args.metric for r in replication(first, second, metric)]
    if not rows:
        parser.error("the two runs share no (task, teacher, ladder, budget, kind) cell")
    out = Path(args.out)
    make_folder(out)
    write_csv(out / "replication.csv", rows, REPLICATION_FIELDS)
    write_text(out / "replication_table.md", replication_table(rows))
    print("\n".join(replication_lines(rows)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
