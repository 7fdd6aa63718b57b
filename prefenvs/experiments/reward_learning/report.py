"""Statistics, table, figure and conclusions of the ``reward_learning`` experiment.

Everything here is computed from the rows of a run's ``metrics.csv`` (:func:`read_metrics`),
so the committed CSV regenerates the committed table and conclusions
(``tests/experiments/reward_learning/test_reward_learning.py`` checks the docs against it).

Tests: per (task, teacher, ladder, budget, metric), the seeds pair a kind with comparisons
(same seed, same ensemble initialization); a paired t-test (:func:`scipy.stats.ttest_rel`) of
each kind against comparisons, Holm's correction over every test of the metric (all tasks,
teachers and budgets), and where the corrected test finds no difference TOST (two one-sided
paired t-tests, :func:`scipy.stats.ttest_1samp`, each at alpha, not corrected) against
+-``bound``. No test or CI is given for n < 3.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from agents.common.kinds import LABEL_KINDS
from prefenvs.experiments.runs import pyplot, read_csv_typed, save_figure
from prefenvs.experiments.stats import (
    holm,
    holm_by_family,
    mean_ci,
    paired_difference,
    versus_cell,
)

__all__ = ["FIELDS", "KINDS", "METRICS", "TEST_FIELDS", "conclusions", "holm", "paired_tests",
           "read_metrics", "reward_figure", "reward_learning_table", "versus_cell"]

KINDS: tuple[str, ...] = LABEL_KINDS
"""Feedback kinds (``text`` on multi-objective tasks only)."""
METRICS: tuple[str, ...] = ("pair_accuracy", "spearman", "epic")
"""Reward-quality scores (EPIC is a distance: lower is better)."""
FIELDS = ["task", "teacher", "kind", "ladder", "budget", "seed", "answers", "labels",
          "person_seconds", "pair_accuracy", "spearman", "epic", "train_accuracy", "seconds",
          "val_accuracy", "fit_stopped", "minibatches", "pool_seed"]
"""Columns of ``metrics.csv`` (files from before a column existed lack it)."""
TEST_FIELDS = ["task", "teacher", "ladder", "budget", "metric", "kind", "n", "mean_diff",
               "ci_low", "ci_high", "p", "p_holm", "verdict", "p_tost", "tost_margin", "bound",
               "family", "looks", "p_sequential"]
"""Columns of ``tests.csv``."""


def _effects(effects: Mapping[str, float] | float) -> dict[str, float]:
    return dict(effects) if isinstance(effects, Mapping) else dict.fromkeys(METRICS, effects)


def paired_tests(rows: list[dict[str, Any]], alpha: float = 0.05,
                 effects: Mapping[str, float] | float = 0.05,
                 family: Sequence[str] = ("spearman",)) -> list[dict[str, Any]]:
    """Each kind against comparisons, paired by seed.

    Per (task, teacher, ladder, budget, metric): mean difference and its 95 % CI, paired t p,
    TOST p against +-the metric's smallest difference of interest (``effects``, recorded in
    ``bound``), the Holm-corrected p and the verdict
    (:func:`prefenvs.experiments.stats.verdict`: ``better``, ``worse``, ``negligible``,
    ``equivalent``, ``undecided``, ``n < 3``). The tests of the ``family`` metrics form one
    Holm family (``family`` column ``primary``); every other metric's tests are
    ``secondary``, corrected within their metric.
    """
    bounds = _effects(effects)
    cells: dict[tuple[Any, ...], dict[int, dict[str, Any]]] = {}
    for r in rows:
        cells.setdefault((r["task"], r["teacher"], r["ladder"], r["budget"], r["kind"]),
                         {})[r["seed"]] = r
    out: list[dict[str, Any]] = []
    for (task, teacher, which, budget, kind), mine in sorted(cells.items(),
                                                             key=lambda kv: str(kv[0])):
        if kind == "comparison":
            continue
        base = cells.get((task, teacher, which, budget, "comparison"), {})
        for metric in METRICS:
            seeds = [s for s in mine if s in base and np.isfinite(mine[s][metric])
                     and np.isfinite(base[s][metric])]
            d = [mine[s][metric] - base[s][metric] for s in seeds]
            row = {"task": task, "teacher": teacher, "ladder": which, "budget": budget,
                   "metric": metric, "kind": kind,
                   **paired_difference(d, bounds[metric], alpha), "p_holm": math.nan,
                   "verdict": "n < 3", "bound": bounds[metric],
                   "family": "primary" if metric in family else "secondary"}
            out.append(row)
    return holm_by_family(out, METRICS, alpha, lambda t: t["metric"] != "epic")


def read_metrics(path: str | Path) -> list[dict[str, Any]]:
    """The rows of a run's ``metrics.csv`` with their types (floats, ints; empty cells NaN)."""
    return read_csv_typed(path, ints={"seed", "answers", "labels", "pool_seed"},
                          text={"task", "teacher", "kind", "ladder", "fit_stopped"})


def _cell_rows(rows: list[dict[str, Any]]) -> dict[tuple[Any, ...], list[dict[str, Any]]]:
    cells: dict[tuple[Any, ...], list[dict[str, Any]]] = {}
    for r in rows:
        cells.setdefault((r["task"], r["teacher"], r["ladder"], r["budget"], r["kind"]),
                         []).append(r)
    return cells


def _fmt(values: list[float], digits: int = 3) -> str:
    v = np.asarray([x for x in values if np.isfinite(x)], dtype=float)
    if len(v) == 0:
        return "-"
    if len(v) < 3:
        return f"{v.mean():.{digits}f} (n = {len(v)} < 3: no CI)"
    m, h = (float(x) for x in mean_ci(v))
    return f"{m:.{digits}f} [{m - h:.{digits}f}, {m + h:.{digits}f}]"


def reward_learning_table(rows: list[dict[str, Any]], tests: list[dict[str, Any]],
                          test_metric: str = "spearman") -> str:
    """The Markdown table of a run.

    Per task, teacher, ladder, budget and kind: n, answers, person-minutes, mean [95 % CI]
    of every metric, and the test against comparisons on ``test_metric``
    (:func:`versus_cell`: the verdict, the difference with its CI beside the bound, Holm's p).
    """
    verdict = {(t["task"], t["teacher"], t["ladder"], t["budget"], t["kind"]): t
               for t in tests if t["metric"] == test_metric}
    lines = ["| task | teacher | ladder | budget | kind | n | answers | person-min | "
             "pair accuracy | Spearman rho | EPIC | vs comparison: rho difference [95 % CI] "
             "against the bound, Holm p |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    cells = _cell_rows(rows)
    kinds = list(KINDS)
    for key in sorted(cells, key=lambda k: (k[0], k[1], k[2], float(k[3]), kinds.index(k[4]))):
        mine = cells[key]
        task, teacher, which, budget, kind = key
        t = verdict.get(key)
        v = "-" if t is None else versus_cell(t, digits=3)
        b = f"{int(budget)}" if which == "labels" else f"{budget:g} min"
        lines.append(
            f"| {task} | {teacher} | {which} | {b} | {kind} | {len(mine)} | "
            f"{int(np.mean([r['answers'] for r in mine]))} | "
            f"{np.mean([r['person_seconds'] for r in mine]) / 60:.1f} | "
            f"{_fmt([r['pair_accuracy'] for r in mine])} | {_fmt([r['spearman'] for r in mine])}"
            f" | {_fmt([r['epic'] for r in mine])} | {v} |")
    return "\n".join(lines) + "\n"


def reward_figure(rows: list[dict[str, Any]], path: Path, metric: str = "spearman",
                  teachers: Sequence[str] | None = None) -> None:
    """Plot ``metric`` against answers and against person-minutes.

    One row of panels per (task, teacher), for the ``teachers`` given (default: all), a line
    per kind with its 95 % CI band (none below 3 seeds).
    """
    cells = _cell_rows(rows)
    panels = sorted({(k[0], k[1]) for k in cells if teachers is None or k[1] in teachers})
    if not panels:
        raise ValueError(f"no rows for the teachers {list(teachers or [])}")
    fig, axes = pyplot().subplots(len(panels), 2, figsize=(11, 3.4 * len(panels)),
                                  squeeze=False)
    for i, (task, teacher) in enumerate(panels):
        for j, which in enumerate(("labels", "minutes")):
            ax = axes[i, j]
            for kind in KINDS:
                pts = []
                for key, mine in cells.items():
                    if key[:3] == (task, teacher, which) and key[4] == kind:
                        v = np.asarray([r[metric] for r in mine], dtype=float)
                        v = v[np.isfinite(v)]
                        if len(v) == 0:
                            continue
                        x = (np.mean([r["answers"] for r in mine]) if which == "labels"
                             else np.mean([r["person_seconds"] for r in mine]) / 60)
                        m, h = mean_ci(v) if len(v) >= 3 else (v.mean(), np.nan)
                        pts.append((x, float(m), float(h)))
                if not pts:
                    continue
                x, m, h = (np.asarray(a) for a in zip(*sorted(pts), strict=True))
                if len(x) == 1:  # one budget: the interval as an error bar
                    ax.errorbar(x, m, yerr=np.nan_to_num(h), marker="o", capsize=3, label=kind)
                    continue
                line, = ax.plot(x, m, marker="o", label=kind)
                ok = np.isfinite(h)
                ax.fill_between(x[ok], (m - h)[ok], (m + h)[ok], alpha=0.2,
                                color=line.get_color())
            xs = [x for line in ax.lines for x in line.get_xdata()]
            if xs and min(xs) > 0 and max(xs) / min(xs) > 3:  # a ladder: log budgets
                ax.set_xscale("log")
            ax.set_xlabel("answers" if which == "labels" else "modelled person-minutes")
            ax.set_ylabel(f"{metric} (held-out)\n{task}, {teacher}")
            ax.grid(alpha=0.3)
            ax.legend(fontsize=8, title="mean of n seeds; band = 95 % CI", title_fontsize=8)
    save_figure(fig, path, dpi=90)


def _widest_margin(tests: list[dict[str, Any]]) -> str:
    """The widest TOST margin of the undecided cells, as " (each equivalent within +-M)".

    M is the bound within which every one of them is still shown equivalent; "" without
    undecided cells.
    """
    margins = [t["tost_margin"] for t in tests
               if t["verdict"] == "undecided" and math.isfinite(t["tost_margin"])]
    return f" (each equivalent within +-{max(margins):.2f})" if margins else ""


def _rung(t: Mapping[str, Any]) -> str:
    return f"{int(t['budget'])}" if t["ladder"] == "labels" else f"{float(t['budget']):g} min"


def conclusions(tests: list[dict[str, Any]], metric: str = "spearman") -> list[str]:
    """One sentence per task and question (per label, per person-minute), from the tests.

    Per teacher: the kinds that are ``better`` or ``worse`` than comparisons on ``metric``
    and at which budgets (the only differences a reader may call one kind beating another),
    then how many cells are ``negligible`` (told apart, smaller than the bound),
    ``equivalent`` and ``undecided`` (with the widest bound the undecided are equivalent
    within).
    """
    lines = []
    for task in sorted({t["task"] for t in tests}):
        for which, question in (("labels", "per label"), ("minutes", "per person-minute")):
            per_teacher = []
            bound = math.nan
            for teacher in sorted({t["teacher"] for t in tests if t["task"] == task}):
                mine = [t for t in tests if t["task"] == task and t["teacher"] == teacher
                        and t["ladder"] == which and t["metric"] == metric]
                if not mine:
                    continue
                bound = float(mine[0]["bound"])
                told = []
                for v in ("better", "worse"):
                    for kind in KINDS:
                        at = [_rung(t) for t in sorted(mine, key=lambda t: float(t["budget"]))
                              if t["verdict"] == v and t["kind"] == kind]
                        if at:
                            told.append(f"{kind} {v} at {', '.join(at)}")
                counts = {v: sum(t["verdict"] == v for t in mine)
                          for v in ("negligible", "equivalent", "undecided", "n < 3")}
                per_teacher.append(
                    f"{teacher}: " + ("; ".join(told) if told else "no kind better or worse")
                    + f" (of {len(mine)} cells: {counts['negligible']} negligible, "
                    f"{counts['equivalent']} equivalent, {counts['undecided']} undecided"
                    + _widest_margin(mine)
                    + (f", {counts['n < 3']} with n < 3" if counts["n < 3"] else "") + ")")
            if per_teacher:
                lines.append(f"- **{task}, {question}** ({metric} against comparisons, "
                             f"smallest difference of interest +-{bound:g}): "
                             + "; ".join(per_teacher) + ".")
    return lines
