"""Statistics, table, figure and conclusions of the ``reward_learning`` experiment.

Everything here is computed from the rows of a run's ``metrics.csv`` (:func:`read_metrics`),
so the committed CSV regenerates the committed table and conclusions
(``tests/experiments/test_reward_learning.py`` checks the docs against it).

Tests: per (task, teacher, ladder, budget, metric), the seeds pair a kind with comparisons
(same seed, same ensemble initialization); a paired t-test (:func:`scipy.stats.ttest_rel`) of
each kind against comparisons, Holm's correction over every test of the metric (all tasks,
teachers and budgets), and where the corrected test finds no difference TOST (two one-sided
paired t-tests, :func:`scipy.stats.ttest_1samp`, each at alpha, not corrected) against
+-``bound``. No test or CI is given for n < 3.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from prefenvs.experiments.runs import pyplot, read_csv_typed, save_figure
from prefenvs.experiments.stats import holm, mean_ci, paired_difference, verdict

__all__ = ["FIELDS", "KINDS", "METRICS", "TEST_FIELDS", "conclusions", "holm", "paired_tests",
           "read_metrics", "reward_figure", "reward_learning_table"]

KINDS: tuple[str, ...] = ("comparison", "rating", "choice", "ranking", "text")
"""Feedback kinds (``text`` on multi-objective tasks only)."""
METRICS: tuple[str, ...] = ("pair_accuracy", "spearman", "epic")
"""Reward-quality scores (EPIC is a distance: lower is better)."""
FIELDS = ["task", "teacher", "kind", "ladder", "budget", "seed", "answers", "labels",
          "person_seconds", "pair_accuracy", "spearman", "epic", "train_accuracy", "seconds"]
"""Columns of ``metrics.csv``."""
TEST_FIELDS = ["task", "teacher", "ladder", "budget", "metric", "kind", "n", "mean_diff",
               "ci_low", "ci_high", "p", "p_holm", "verdict", "p_tost", "tost_margin"]
"""Columns of ``tests.csv``."""


def paired_tests(rows: list[dict[str, Any]], alpha: float = 0.05, bound: float = 0.05
                 ) -> list[dict[str, Any]]:
    """Each kind against comparisons, paired by seed.

    Per (task, teacher, ladder, budget, metric): mean difference and its 95 % CI, paired t p,
    Holm's p over the metric's tests, the verdict (``better``/``worse``: told apart;
    ``equivalent``: TOST p < alpha within +-bound; ``undecided``; ``n < 3``) and the TOST p.
    """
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
                   "metric": metric, "kind": kind, **paired_difference(d, bound, alpha),
                   "p_holm": math.nan, "verdict": "n < 3"}
            out.append(row)
    for metric in METRICS:
        mine = [r for r in out if r["metric"] == metric]
        for r, ph in zip(mine, holm([r["p"] for r in mine]), strict=True):
            r["p_holm"] = ph
            r["verdict"] = verdict(r["mean_diff"], ph, r["p_tost"], r["n"],
                                   higher_is_better=metric != "epic", alpha=alpha)
    return out


def read_metrics(path: str | Path) -> list[dict[str, Any]]:
    """The rows of a run's ``metrics.csv`` with their types (floats, ints; empty cells NaN)."""
    return read_csv_typed(path, ints={"seed", "answers", "labels"},
                          text={"task", "teacher", "kind", "ladder"})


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
    of every metric, and the verdict against comparisons on ``test_metric``.
    """
    verdict = {(t["task"], t["teacher"], t["ladder"], t["budget"], t["kind"]): t
               for t in tests if t["metric"] == test_metric}
    lines = ["| task | teacher | ladder | budget | kind | n | answers | person-min | "
             "pair accuracy | Spearman rho | EPIC | vs comparison (rho, Holm) |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    cells = _cell_rows(rows)
    kinds = list(KINDS)
    for key in sorted(cells, key=lambda k: (k[0], k[1], k[2], float(k[3]), kinds.index(k[4]))):
        mine = cells[key]
        task, teacher, which, budget, kind = key
        t = verdict.get(key)
        v = "-" if t is None else (t["verdict"] if t["n"] < 3 or not np.isfinite(t["p_holm"])
                                   else f"{t['verdict']} (d {t['mean_diff']:+.3f}, "
                                        f"p {t['p_holm']:.2g})")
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


def conclusions(rows: list[dict[str, Any]], tests: list[dict[str, Any]],
                metric: str = "spearman", bound: float = 0.05) -> list[str]:
    """One sentence per question and task, from the tests on ``metric``.

    Which kind teaches most per label, which per person-minute, per teacher, and whether the
    teacher's noise changes the answer (the same best kind under every teacher or not). The
    undecided cells are still bounded: the widest bound any of them needs to be shown
    equivalent (``tost_margin``).
    """
    lines = []
    cells = _cell_rows(rows)
    for task in sorted({r["task"] for r in rows}):
        for which, question in (("labels", "per label"), ("minutes", "per person-minute")):
            per_teacher, winners = [], set()
            for teacher in sorted({r["teacher"] for r in rows if r["task"] == task}):
                means: dict[str, float] = {}
                for kind in KINDS:
                    v = [r[metric] for k, mine in cells.items()
                         if k[:3] == (task, teacher, which) and k[4] == kind for r in mine
                         if np.isfinite(r[metric])]
                    if v:
                        means[kind] = float(np.mean(v))
                if not means:
                    continue
                best = max(means, key=means.get)  # type: ignore[arg-type]
                winners.add(best)
                mine_t = [t for t in tests if t["task"] == task and t["teacher"] == teacher
                          and t["ladder"] == which and t["metric"] == metric]
                counts = {v: sum(t["verdict"] == v for t in mine_t)
                          for v in ("better", "worse", "equivalent", "undecided", "n < 3")}
                per_teacher.append(
                    f"{teacher}: {best} (mean {metric} over budgets {means[best]:.3f}; "
                    f"against comparisons, of {len(mine_t)} budget x kind cells: "
                    f"{counts['better']} better, {counts['worse']} worse, "
                    f"{counts['equivalent']} equivalent within +-{bound:g}, "
                    f"{counts['undecided']} undecided" + _widest_margin(mine_t)
                    + (f", {counts['n < 3']} with n < 3" if counts["n < 3"] else "") + ")")
            if per_teacher:
                same = ("" if len(per_teacher) < 2 else
                        f" The same kind under all {len(per_teacher)} teachers."
                        if len(winners) == 1 else
                        f" It changes with the teacher ({len(winners)} kinds).")
                lines.append(f"- **{task}, {question}**: the kind with the highest held-out "
                             f"{metric} is, per teacher, " + "; ".join(per_teacher) + "."
                             + same)
    return lines
