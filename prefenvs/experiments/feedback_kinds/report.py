"""The ``feedback_kinds`` experiment's report: paired tests, the Markdown table and the figure.

Every function reads the rows of a run's ``metrics.csv`` (:func:`read_feedback_metrics`), so a
committed ``metrics.csv`` regenerates its ``tests.csv``, ``table.md`` and figure. A row is one
run: ``task``, ``kind``, ``ladder`` (``labels``: the rung ``budget`` is a count of answers;
``minutes``: it is modelled person-minutes, and each kind got the answers that fill them),
``seed``, ``queries`` (answers asked), ``person_seconds`` and ``normalized_return``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from prefenvs.experiments.plotting import band_note, integer_ticks
from prefenvs.experiments.runs import pyplot, read_csv_typed, save_figure
from prefenvs.experiments.stats import (
    MIN_N,
    holm_verdicts,
    mean_ci,
    paired_difference,
    too_small,
    versus_cell,
)

__all__ = ["LOOK_FAMILY", "METRIC_FIELDS", "TEST_FIELDS", "ReportConfig", "feedback_table",
           "kind_figure", "kind_tests", "ladder_of", "read_feedback_metrics", "rung_label",
           "sequential_kind_tests", "versus_cell"]


class _Task(Protocol):
    env_id: str


class ReportConfig(Protocol):
    """What the report reads of the experiment's config.

    :class:`prefenvs.experiments.feedback_kinds.FeedbackKindsConfig` is one; a protocol, so
    this module does not import the runner that imports it.
    """

    tasks: Sequence[_Task]
    kinds: Sequence[str]
    budgets: Sequence[int]
    minutes: Sequence[int]
    seeds: Sequence[int]

    @property
    def bound(self) -> float:
        """The smallest difference of interest in normalized return."""
        ...


METRIC_FIELDS = ["task", "kind", "ladder", "budget", "seed", "queries", "labels",
                 "person_seconds", "eval_return", "normalized_return", "sac_return",
                 "random_return", "seconds"]
"""Columns of ``metrics.csv``."""
TEST_FIELDS = ["task", "ladder", "budget", "kind", "n", "mean_diff", "ci_low", "ci_high", "p",
               "p_holm", "verdict", "p_tost", "bound", "tost_margin", "looks", "p_sequential"]
"""Columns of ``tests.csv``."""


def ladder_of(row: dict[str, Any]) -> str:
    """A row's ladder; rows from before the minutes ladder have none and are ``labels``."""
    return row.get("ladder") or "labels"


def rung_label(ladder: str, budget: int) -> str:
    """``"20"`` (answers) or ``"6 min"`` (modelled person-minutes)."""
    return f"{budget} min" if ladder == "minutes" else f"{budget}"


def kind_tests(rows: list[dict[str, Any]], bound: float, alpha: float = 0.05
               ) -> list[dict[str, Any]]:
    """Each kind against comparisons at the same task, ladder and rung, paired by seed.

    The seed fixes the env, the teacher's noise and the initial networks of both runs, so the
    per-seed difference in normalized return is the unit: its mean and 95 % CI, the paired t
    p, Holm's p over all of the run's tests, TOST against +-``bound``, the smallest bound it
    is equivalent within (``tost_margin``) and the verdict
    (:func:`prefenvs.experiments.stats.paired_difference`, :func:`~.stats.verdict`). On the
    ``minutes`` ladder the two kinds had equal modelled person-time, not equal answers.
    """
    cells: dict[tuple[str, str, int, str], dict[int, float]] = {}
    for r in rows:
        cells.setdefault((r["task"], ladder_of(r), r["budget"], r["kind"]), {})[r["seed"]] = \
            float(r["normalized_return"])
    out = []
    for (task, ladder, budget, kind), mine in cells.items():
        base = cells.get((task, ladder, budget, "comparison"))
        if kind == "comparison" or base is None:
            continue
        seeds = sorted(s for s in mine if s in base and np.isfinite(mine[s])
                       and np.isfinite(base[s]))
        out.append({"task": task, "ladder": ladder, "budget": budget, "kind": kind,
                    **paired_difference([mine[s] - base[s] for s in seeds], bound, alpha),
                    "p_holm": math.nan, "verdict": "", "bound": bound})
    return holm_verdicts(out, alpha)


LOOK_FAMILY = "feedback_kinds:normalized_return"
"""The test family a feedback_kinds run counts its looks of (``looks.csv``)."""


def sequential_kind_tests(rows: list[dict[str, Any]], bound: float, seeds: Sequence[int],
                          looks: Sequence[int], alpha: float = 0.05,
                          spending: str = "obrien-fleming") -> list[dict[str, Any]]:
    """:func:`kind_tests` of a run looked at after ``looks`` seeds each, corrected for it.

    A folder that grew after its report was written (seeds added) was tested at every look.
    Look k's tests are :func:`kind_tests` on the first ``looks[k]`` of ``seeds`` (the config's
    order); each test's Holm p of every look enters a Lan-DeMets group-sequential test
    (:func:`prefenvs.experiments.sequential.sequential_test`, ``spending``), whose adjusted p
    (``p_sequential``) replaces Holm's in the verdict. With one look this is
    :func:`kind_tests`, ``p_sequential`` equal to ``p_holm``.
    """
    from prefenvs.experiments.sequential import sequential_tests

    def tests_of(keep: set[int] | None) -> list[dict[str, Any]]:
        return kind_tests([r for r in rows if keep is None or r["seed"] in keep], bound, alpha)

    return sequential_tests(tests_of, seeds, looks, ("task", "ladder", "budget", "kind"),
                            alpha, spending)


def _rungs(config: ReportConfig) -> list[tuple[str, int]]:
    return [("labels", b) for b in config.budgets] + [("minutes", m) for m in config.minutes]


def feedback_table(rows: list[dict[str, Any]], config: ReportConfig,
                   tests: list[dict[str, Any]] | None = None) -> str:
    """Markdown: per task, kind and rung, n, mean return [95 % CI], person-s, paired test.

    The paired test is each kind's against comparisons (:func:`kind_tests`). ``budget``: the
    answers, or ``N min`` on the person-minutes ladder.

    ``vs comparison``: the verdict, the mean per-seed difference [95 % CI] beside the bound
    (``effect_of_interest``, TOST) and Holm's p; an undecided one also gives the bound it is
    equivalent within, ``tost_margin``. Per person-second, ``norm/h`` is the mean normalized
    return per hour of modelled labelling.
    """
    tests = kind_tests(rows, config.bound) if tests is None else tests
    found = {(t["task"], ladder_of(t), t["budget"], t["kind"]): t for t in tests}
    lines = ["| task | kind | budget | n | normalized return [95 % CI] | person-s | "
             "norm/h | vs comparison: difference [95 % CI] against the bound, Holm p |",
             "|---|---|---|---|---|---|---|---|"]
    for task in config.tasks:
        for kind in config.kinds:
            for ladder, budget in _rungs(config):
                mine = [r for r in rows if r["task"] == task.env_id and r["kind"] == kind
                        and ladder_of(r) == ladder and r["budget"] == budget]
                if not mine:
                    continue
                v = np.array([r["normalized_return"] for r in mine], dtype=float)
                mean, half = (float(x) for x in mean_ci(v))
                secs = float(np.mean([r["person_seconds"] for r in mine]))
                t = found.get((task.env_id, ladder, budget, kind))
                if t is None:
                    versus = ""
                elif t["n"] < MIN_N:
                    versus = too_small(t["n"])
                else:
                    versus = versus_cell(t)
                ci = f"[{mean - half:.2f}, {mean + half:.2f}]" if np.isfinite(half) \
                    else f"({too_small(len(v))})"
                lines.append(f"| {task.env_id} | {kind} | {rung_label(ladder, budget)} | "
                             f"{len(v)} | {mean:.2f} {ci} | {secs:.0f} | "
                             f"{3600 * mean / secs if secs else 0:.2f} | {versus} |")
    return "\n".join(lines) + "\n"


def read_feedback_metrics(path: str | Path) -> list[dict[str, Any]]:
    """The rows of a run's ``metrics.csv`` with their types, as :func:`feedback_table` takes.

    So a committed ``metrics.csv`` regenerates its ``table.md`` and ``tests.csv``
    (``tests/experiments/feedback_kinds/test_feedback_kinds_results.py``). Files from before the
    person-minutes ladder have no ``ladder`` column: their rows are all ``labels``.
    """
    rows = read_csv_typed(path, ints={"budget", "seed", "queries", "labels"},
                          text={"task", "kind", "ladder"})
    for r in rows:
        r["ladder"] = ladder_of(r)
    return rows


def _points(rows: list[dict[str, Any]], task: str, kind: str, ladder: str,
            rungs: list[int]) -> list[tuple[float, float, float, float]]:
    """(rung, mean person-seconds, mean normalized return, CI half-width) per rung run."""
    pts = []
    for budget in rungs:
        mine = [r for r in rows if r["task"] == task and r["kind"] == kind
                and ladder_of(r) == ladder and r["budget"] == budget]
        if mine:
            m, h = mean_ci(np.array([r["normalized_return"] for r in mine], dtype=float))
            pts.append((budget, float(np.mean([r["person_seconds"] for r in mine])),
                        float(m), float(np.nan_to_num(h))))
    return pts


def kind_figure(rows: list[dict[str, Any]], config: ReportConfig, path: Path) -> None:
    """Normalized return against answers (left) and modelled person-minutes (right).

    One row of panels per task; the person-minutes ladder's runs, when there are any, are
    the squares on the right, in their kind's colour.
    """
    tasks = [t.env_id for t in config.tasks]
    fig, axes = pyplot().subplots(len(tasks), 2, figsize=(11, 3.6 * len(tasks)), squeeze=False)
    for i, task in enumerate(tasks):
        for kind in config.kinds:
            pts = _points(rows, task, kind, "labels", config.budgets)
            timed = _points(rows, task, kind, "minutes", config.minutes)
            color = None
            if pts:
                b, s, m, h = (np.array(x) for x in zip(*pts, strict=True))
                bars = axes[i, 0].errorbar(b, m, yerr=h, marker="o", capsize=3, label=kind)
                color = bars[0].get_color()
                axes[i, 1].errorbar(s / 60, m, yerr=h, marker="o", capsize=3, color=color,
                                    label=kind)
            if timed:
                _, s, m, h = (np.array(x) for x in zip(*timed, strict=True))
                axes[i, 1].errorbar(s / 60, m, yerr=h, marker="s", ls="none", capsize=3,
                                    color=color, label=f"{kind}, equal minutes")
        axes[i, 0].set_xlabel("queries")
        integer_ticks(axes[i, 0])
        axes[i, 1].set_xlabel("modelled person-minutes [min]")
        for ax in axes[i]:
            ax.set_ylabel(f"normalized return\n{task}")
            ax.axhline(1.0, color="grey", lw=0.8, ls="--")
            ax.grid(alpha=0.3)
        axes[i, 0].legend(fontsize=8, title=band_note(len(config.seeds), what="bars"),
                          title_fontsize=8)
        if config.minutes:
            axes[i, 1].legend(fontsize=7)
    save_figure(fig, path, dpi=100)
