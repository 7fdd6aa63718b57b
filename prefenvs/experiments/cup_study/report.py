"""The cup-and-ball study's summary: per-condition table, figures and paired comparison tests."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from prefenvs.experiments.cup_study.config import (
    LOWER_IS_BETTER,
    METRICS,
    ComparisonConfig,
)
from prefenvs.experiments.plotting import integer_ticks
from prefenvs.experiments.runs import (
    pyplot,
    save_figure,
)
from prefenvs.experiments.stats import (
    MIN_N,
    holm_verdicts,
    paired_difference,
    rank_sum_test,
    too_small,
)


def _values(rows: list[dict[str, Any]], key: str, budget: int) -> np.ndarray:
    if key == "first_hit":
        return np.array([budget if r["first_hit"] is None else r["first_hit"] for r in rows],
                        dtype=float)
    return np.array([r[key] for r in rows], dtype=float)


def summarize_study(rows: list[dict[str, Any]], names: list[str], budget: int
                    ) -> dict[str, Any]:
    """Mean, SD (ddof 1) per condition and metric, and the Wilcoxon rank-sum test between them.

    W is the rank sum of the first condition (:func:`prefenvs.experiments.stats.rank_sum_test`:
    U + n1 (n1 + 1) / 2 from ``scipy.stats.mannwhitneyu``, two-sided p).
    """
    by = {n: [r for r in rows if r["condition"] == n] for n in names}
    out: dict[str, Any] = {"conditions": {}, "tests": {}}
    for n in names:
        stats = {}
        for key, _ in METRICS:
            v = _values(by[n], key, budget)
            stats[key] = (float(v.mean()), float(v.std(ddof=1)) if v.size > 1 else 0.0)
        stats["no_hit"] = sum(r["first_hit"] is None for r in by[n])
        stats["failed"] = sum(not r["success"] for r in by[n])
        stats["runs"] = len(by[n])
        out["conditions"][n] = stats
    a, b = names
    for key, _ in METRICS:
        out["tests"][key] = rank_sum_test(_values(by[a], key, budget),
                                          _values(by[b], key, budget))
    return out


def _table(summary: dict[str, Any], names: list[str]) -> str:
    a, b = names
    lines = [f"| metric | {a} mean (SD) | {b} mean (SD) | W | U | p |", "|---|---|---|---|---|---|"]
    for key, label in METRICS:
        ca, cb = summary["conditions"][a][key], summary["conditions"][b][key]
        w, u, p = summary["tests"][key]
        n = min(summary["conditions"][a]["runs"], summary["conditions"][b]["runs"])
        if n < MIN_N:  # no test on so few runs: say so
            tested = f"{too_small(n, 'runs')} | | "
        else:
            tested = (f"{w:.1f} | {u:.1f} | " if np.isfinite(w) else "- | - | ") \
                + ("-" if not np.isfinite(p) else f"{p:.3g}")
        lines.append(f"| {label} | {ca[0]:.3g} ({ca[1]:.3g}) | {cb[0]:.3g} ({cb[1]:.3g}) | "
                     f"{tested} |")
    return "\n".join(lines)


def _figures(rows: list[dict[str, Any]], names: list[str], budget: int, out: Path) -> list[Path]:
    plt = pyplot()
    by = {n: [r for r in rows if r["condition"] == n] for n in names}
    fig, axes = plt.subplots(1, 3, figsize=(11, 3.6))
    for ax, (key, label) in zip(axes, (METRICS[0], METRICS[1], METRICS[3]), strict=True):
        ax.boxplot([_values(by[n], key, budget) for n in names], tick_labels=names)
        ax.set_title(label)
        ax.set_xlabel("condition")
        ax.set_ylabel(label)
    box = save_figure(fig, out / "boxplots.png")
    fig, ax = plt.subplots(figsize=(6, 3.6))
    for n in names:
        curves = np.full((len(by[n]), budget), np.nan)
        for i, r in enumerate(by[n]):
            c = np.asarray(r["costs"], dtype=float)
            curves[i, : c.size] = c
            if c.size < budget and r["success"]:
                curves[i, c.size:] = c[-1]  # a finished run keeps its last cost
        med = np.nanmedian(curves, axis=0)
        ax.plot(np.arange(1, budget + 1), med, label=n)
        ax.fill_between(np.arange(1, budget + 1), *np.nanpercentile(curves, [25, 75], axis=0),
                        alpha=0.2)
    ax.set_xlabel("roll-out")
    ax.set_ylabel("camera cost [m]")
    integer_ticks(ax)
    ax.legend(title=f"median of {min(len(by[n]) for n in names)}-"
              f"{max(len(by[n]) for n in names)} runs; band = 25-75 %", title_fontsize=8)
    curve = save_figure(fig, out / "learning_curves.png")
    return [box, curve]


TEST_COLUMNS = ("comparison", "metric", "a", "b", "n", "mean_a", "mean_b", "mean_diff",
                "ci_low", "ci_high", "p", "p_holm", "p_tost", "tost_margin", "bound", "verdict",
                "rank_sum_p")
"""Columns of ``tests.csv``: one row per comparison and declared metric (a minus b)."""


def _by_seed(rows: list[dict[str, Any]], condition: str, key: str, budget: int
             ) -> dict[int, float]:
    mine = [r for r in rows if r["condition"] == condition]
    return dict(zip((int(r["seed"]) for r in mine), _values(mine, key, budget), strict=True))


def comparison_tests(rows: list[dict[str, Any]], comparisons: list[ComparisonConfig],
                     effects: dict[str, float], budget: int, alpha: float = 0.05
                     ) -> list[dict[str, Any]]:
    """Each comparison's paired difference a - b per metric of ``effects``, with its verdict.

    The units are (position i, seed): condition ``a[i]``'s run of a seed against ``b[i]``'s
    run of the same seed (first hit of a run without a hit: ``budget``). Per (comparison,
    metric): :func:`~prefenvs.experiments.stats.paired_difference` against +-the metric's
    smallest difference of interest (``bound``), Holm over all the returned tests (one family
    per run), the verdict (:func:`~prefenvs.experiments.stats.verdict`; a lower first hit,
    roll-out count or time is the better), the means of both sides over the paired units and,
    for reference, the unpaired rank-sum p of the two sides' pooled runs.

    Args:
        rows: metrics rows (``condition``, ``seed`` and the metrics).
        comparisons: what is tested against what.
        effects: metric -> smallest difference that matters (> 0).
        budget: the roll-out budget (a censored first hit).
        alpha: level of the tests.

    Returns:
        One dict per (comparison, metric), keys :data:`TEST_COLUMNS`.
    """
    out = []
    for comp in comparisons:
        la, lb = comp.side_labels
        for metric, bound in effects.items():
            va, vb = [], []
            for ca, cb in zip(comp.a, comp.b, strict=True):
                sa, sb = (_by_seed(rows, c, metric, budget) for c in (ca, cb))
                for seed in sorted(set(sa) & set(sb)):
                    va.append(sa[seed])
                    vb.append(sb[seed])
            a, b = np.asarray(va, dtype=float), np.asarray(vb, dtype=float)
            row = {"comparison": comp.name, "metric": metric, "a": la, "b": lb,
                   **paired_difference(a - b, bound, alpha),
                   "mean_a": float(a.mean()) if a.size else float("nan"),
                   "mean_b": float(b.mean()) if b.size else float("nan"),
                   "p_holm": float("nan"), "bound": bound, "verdict": "",
                   "rank_sum_p": rank_sum_test(a, b)[2]}
            out.append(row)
    holm_verdicts(out, alpha, higher_is_better=lambda r: r["metric"] not in LOWER_IS_BETTER)
    return [{k: r[k] for k in TEST_COLUMNS} for r in out]


def _tests_table(tests: list[dict[str, Any]]) -> str:
    lines = ["| comparison | metric | a | b | n | mean a | mean b | a - b [95 % CI] | p | Holm p | "
             "TOST p (bound) | verdict |", "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for t in tests:
        lines.append(
            f"| {t['comparison']} | {t['metric']} | {t['a']} | {t['b']} | {t['n']} | "
            f"{t['mean_a']:.3g} | {t['mean_b']:.3g} | {t['mean_diff']:+.3g} "
            f"[{t['ci_low']:+.3g}, {t['ci_high']:+.3g}] | {t['p']:.2g} | {t['p_holm']:.2g} | "
            f"{t['p_tost']:.2g} (+-{t['bound']:g}) | {t['verdict']} |")
    return "\n".join(lines)


def _side_rows(rows: list[dict[str, Any]], comp: ComparisonConfig) -> list[dict[str, Any]]:
    """The rows of a comparison's two sides, their condition renamed to the side's label."""
    la, lb = comp.side_labels
    side = {**dict.fromkeys(comp.a, la), **dict.fromkeys(comp.b, lb)}
    return [dict(r, condition=side[r["condition"]]) for r in rows if r["condition"] in side]


def _pair_lines(rows: list[dict[str, Any]], comp: ComparisonConfig, budget: int) -> list[str]:
    """The mean (SD) and rank-sum table of one comparison and its no-hit and failed counts."""
    names = list(comp.side_labels)
    summary = summarize_study(_side_rows(rows, comp), names, budget)
    cs = summary["conditions"]
    return [
        _table(summary, names), "",
        "First hit of a run without any hit counts as the budget. Runs without a hit: "
        + ", ".join(f"{n} {cs[n]['no_hit']}" for n in names)
        + "; runs that did not reach the stop rule (failed): "
        + ", ".join(f"{n} {cs[n]['failed']}" for n in names) + ".",
    ]
