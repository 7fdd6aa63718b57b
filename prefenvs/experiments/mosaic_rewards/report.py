"""The tests, table and conclusions of a ``mosaic_rewards`` run, from its ``metrics.csv``.

Every function here reads rows (from a run or from a committed CSV) and returns text or test
rows, so the docs' tables are regenerated from the committed data.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from prefenvs.experiments.claims import CLAIM_FIELDS
from prefenvs.experiments.mosaic_rewards.config import CONTRASTS, METRICS
from prefenvs.experiments.runs import read_csv_typed, write_text
from prefenvs.experiments.stats import (
    holm_by_family,
    mean_ci,
    paired_difference,
    versus_cell,
    with_ci,
)

__all__ = ["FIELDS", "TEST_FIELDS", "TEST_KEYS", "claims_table", "conclusions",
           "contributions_table", "mosaic_rewards_table", "paired_tests", "pool_contributions",
           "read_metrics", "read_tests", "write_report"]

FIELDS = ["task", "teacher", "ladder", "budget", "condition", "seed", "pool_seed", "answers",
          "person_seconds", *METRICS, "omega_angle", "omega", "objective_spearman",
          "fit_seconds", "ask_seconds"]
"""Columns of ``metrics.csv``: one row per (task, teacher, rung, condition, seed)."""
TEST_KEYS = ("task", "teacher", "ladder", "budget", "metric", "condition", "baseline")
"""The columns that name one test of ``tests.csv``."""
TEST_FIELDS = [*TEST_KEYS, "n", "mean_diff", "ci_low", "ci_high", "p", "p_tost",
               "tost_margin", "p_holm", "verdict", "bound", "family"]


def read_metrics(path: str | Path) -> list[dict[str, Any]]:
    """The rows of a run's ``metrics.csv`` with their types (empty cells NaN)."""
    return read_csv_typed(path, ints={"seed", "pool_seed", "answers"},
                          text={"task", "teacher", "ladder", "condition", "omega",
                                "objective_spearman"})


def read_tests(path: str | Path) -> list[dict[str, Any]]:
    """The rows of a run's ``tests.csv`` with their types."""
    return read_csv_typed(path, ints={"n"}, text={"task", "teacher", "ladder", "metric",
                                                   "condition", "baseline", "verdict",
                                                   "family"})


def _by_cell(rows: Sequence[Mapping[str, Any]]) -> dict[tuple[Any, ...], dict[int, Any]]:
    cells: dict[tuple[Any, ...], dict[int, Any]] = {}
    for r in rows:
        cells.setdefault((r["task"], r["teacher"], r["ladder"], float(r["budget"]),
                          r["condition"]), {})[int(r["seed"])] = r
    return cells


def paired_tests(rows: Sequence[Mapping[str, Any]], alpha: float,
                 effects: Mapping[str, float], family: Sequence[str]) -> list[dict[str, Any]]:
    """Every :data:`CONTRASTS` pair, paired by seed, per (task, teacher, rung, metric).

    Mean difference (condition minus baseline) with its 95 % CI, paired t p, TOST p against
    the metric's smallest difference of interest, Holm over the ``family`` metrics' tests (one
    family, column ``family`` "primary"; every other metric Holm within itself, "secondary")
    and the verdict (:func:`prefenvs.experiments.stats.verdict`). A metric no row has (EPIC
    here) gives no test.
    """
    cells = _by_cell(rows)
    out: list[dict[str, Any]] = []
    for (task, teacher, which, budget, cond), mine in sorted(cells.items(), key=str):
        for c, base_name in CONTRASTS:
            if c != cond or (task, teacher, which, budget, base_name) not in cells:
                continue
            base = cells[task, teacher, which, budget, base_name]
            for metric in METRICS:
                seeds = [s for s in mine if s in base and math.isfinite(mine[s][metric])
                         and math.isfinite(base[s][metric])]
                if not seeds:
                    continue
                d = [mine[s][metric] - base[s][metric] for s in sorted(seeds)]
                out.append({"task": task, "teacher": teacher, "ladder": which,
                            "budget": budget, "metric": metric, "condition": cond,
                            "baseline": base_name,
                            **paired_difference(d, effects[metric], alpha),
                            "p_holm": math.nan, "verdict": "n < 3", "bound": effects[metric],
                            "family": "primary" if metric in family else "secondary"})
    return holm_by_family(out, METRICS, alpha, lambda t: t["metric"] != "epic")


def _mean(values: list[float], digits: int = 3) -> str:
    v = np.asarray([x for x in values if math.isfinite(x)], dtype=float)
    if len(v) == 0:
        return "-"
    half = float(mean_ci(v)[1]) if len(v) >= 3 else math.nan
    return with_ci(float(v.mean()), half, len(v), f".{digits}f")


def mosaic_rewards_table(rows: Sequence[Mapping[str, Any]], tests: Sequence[Mapping[str, Any]],
                         metric: str = "spearman") -> str:
    """Markdown: per task and teacher, each condition's held-out ``metric`` at every rung.

    Cells are mean ± 95 % CI over seeds (n beside each block), then the angle between Ω_w and
    |w| in degrees, then each contrast's verdict with its difference and CI.
    """
    cells = _by_cell(rows)
    conds = list(dict.fromkeys(r["condition"] for r in rows))
    rungs = sorted({(r["ladder"], float(r["budget"])) for r in rows},
                   key=lambda x: (x[0] != "labels", x[1]))
    heads = [f"{b:g} {'answers' if w == 'labels' else 'person-min'}" for w, b in rungs]
    out: list[str] = []
    for task, teacher in dict.fromkeys((r["task"], r["teacher"]) for r in rows):
        ns = {len(cells.get((task, teacher, w, b, c), {})) for w, b in rungs for c in conds}
        out += [f"### {task}, teacher {teacher} (n = {', '.join(map(str, sorted(ns)))} seeds)",
                "", f"Held-out {metric} (mean ± 95 % CI):", "",
                "| condition | " + " | ".join(heads) + " |",
                "|---" * (len(heads) + 1) + "|"]
        for c in conds:
            vals = [_mean([r[metric] for r in cells.get((task, teacher, w, b, c), {}).values()])
                    for w, b in rungs]
            out.append(f"| {c} | " + " | ".join(vals) + " |")
        out += ["", "Angle between Ω_w and |w| [degrees]:", "",
                "| condition | " + " | ".join(heads) + " |", "|---" * (len(heads) + 1) + "|"]
        for c in conds:
            if c == "preference":
                continue
            vals = [_mean([r["omega_angle"] for r in
                           cells.get((task, teacher, w, b, c), {}).values()], 1)
                    for w, b in rungs]
            out.append(f"| {c} | " + " | ".join(vals) + " |")
        per_obj = _objective_means(cells, task, teacher, rungs)
        if per_obj:
            out += ["", "Held-out Spearman of each objective's ensemble against its true goodness "
                    "sign(w_i) r_i (mean ± 95 % CI):", "",
                    "| condition, objective | " + " | ".join(heads) + " |",
                    "|---" * (len(heads) + 1) + "|", *per_obj]
        mine = [t for t in tests if t["task"] == task and t["teacher"] == teacher
                and t["metric"] == metric]
        out += ["", f"Paired tests on {metric} (condition - baseline; Holm p):", "",
                "| condition vs baseline | " + " | ".join(heads) + " |",
                "|---" * (len(heads) + 1) + "|"]
        for c, base in CONTRASTS:
            found = {(t["ladder"], float(t["budget"])): t for t in mine
                     if t["condition"] == c and t["baseline"] == base}
            if found:
                out.append(f"| {c} vs {base} | " + " | ".join(
                    versus_cell(found[k]) if k in found else "-" for k in rungs) + " |")
        out.append("")
    return "\n".join(out)


def pool_contributions(train: Mapping[str, np.ndarray], weights: Sequence[float], task: str,
                       pool_seed: int) -> list[dict[str, Any]]:
    """How much each objective moves w·R on a training pool: one row per objective.

    ``std_return``: spread (std over segments) of the objective's return R_i;
    ``std_weighted``: of w_i R_i; ``corr_total``: Pearson correlation of w_i R_i with w·R.
    An objective whose weighted spread is small hardly orders the pool's segments by w·R,
    whatever its weight.
    """
    from agents.common.text import features_for_env

    R = train["vector_rewards"].sum(axis=1)  # (N, k)
    w = np.asarray(weights, dtype=float)
    total = R @ w
    return [{"task": task, "pool_seed": pool_seed, "objective": name, "weight": w[i],
             "std_return": float(R[:, i].std()), "std_weighted": float((w[i] * R[:, i]).std()),
             "corr_total": float(np.corrcoef(w[i] * R[:, i], total)[0, 1])
             if np.ptp(R[:, i]) > 0 else math.nan}
            for i, name in enumerate(features_for_env(task))]


def _objective_means(cells: Mapping[tuple[Any, ...], Mapping[int, Any]], task: str,
                     teacher: str, rungs: list[tuple[str, float]]) -> list[str]:
    """Table lines: per MOSAIC fit and objective, the mean held-out objective Spearman."""
    from agents.common.text import features_for_env

    lines = []
    for cond in ("mosaic_no_highlights", "mosaic", "no_inheritance"):
        got = [cells.get((task, teacher, w, b, cond), {}) for w, b in rungs]
        if not any(got):
            continue
        features = features_for_env(task)
        for i, name in enumerate(features):
            vals = [_mean([float(r["objective_spearman"].split(";")[i]) for r in g.values()
                           if r["objective_spearman"]]) for g in got]
            lines.append(f"| {cond}, {name} | " + " | ".join(vals) + " |")
    return lines


def write_report(folder: str | Path, metric: str = "spearman") -> None:
    """(Re)write ``table.md`` and ``conclusions.md`` of a run folder from its CSVs.

    What the docs include is regenerated from the committed ``metrics.csv`` and ``tests.csv``
    (and ``replication_claims.csv`` where there is one) by this function.
    """
    folder = Path(folder)
    rows, tests = read_metrics(folder / "metrics.csv"), read_tests(folder / "tests.csv")
    write_text(folder / "table.md", mosaic_rewards_table(rows, tests, metric) + "\n")
    lines = conclusions(tests, metric)
    claims = folder / "replication_claims.csv"
    if claims.is_file():
        rep = read_csv_typed(claims, ints={"n", "other_n"}, text={
            "task", "teacher", "ladder", "metric", "condition", "baseline", "claim",
            "other_verdict", "status"})
        write_text(folder / "replication_claims.md", claims_table(rep, metric) + "\n")
    write_text(folder / "conclusions.md", "\n".join(lines) + "\n")
    spread = folder / "pool_contributions.csv"
    if spread.is_file():
        write_text(folder / "pool_contributions.md", contributions_table(read_csv_typed(
            spread, ints={"pool_seed"}, text={"task", "objective"})) + "\n")


def contributions_table(rows: Sequence[Mapping[str, Any]]) -> str:
    """Markdown of ``pool_contributions.csv``: per pool and objective, its share in w·R."""
    out = ["| task | pool | objective | w_i | std of R_i | std of w_i R_i | corr(w_i R_i, w·R) |",
           "|---|---|---|---|---|---|---|"]
    out += [f"| {r['task']} | {r['pool_seed']} | {r['objective']} | {r['weight']:g} | "
            f"{r['std_return']:.2f} | {r['std_weighted']:.2f} | {r['corr_total']:.2f} |"
            for r in rows]
    return "\n".join(out)


def conclusions(tests: Sequence[Mapping[str, Any]], metric: str = "spearman") -> list[str]:
    """Bullets: per task, teacher and contrast, the verdicts on ``metric`` with n and CI."""
    lines = []
    keyed: dict[tuple[Any, ...], list[Mapping[str, Any]]] = {}
    for t in tests:
        if t["metric"] == metric:
            keyed.setdefault((t["task"], t["teacher"], t["condition"], t["baseline"]),
                             []).append(t)
    for (task, teacher, cond, base), mine in keyed.items():
        mine = sorted(mine, key=lambda t: (t["ladder"] != "labels", float(t["budget"])))
        parts = [f"{float(t['budget']):g} {'answers' if t['ladder'] == 'labels' else 'min'} "
                 f"(n = {int(t['n'])}) {versus_cell(t)}" for t in mine]
        lines.append(f"- **{task}, {teacher}, {cond} vs {base}**: " + "; ".join(parts))
    return lines


def claims_table(rows: Sequence[Mapping[str, Any]], metric: str = "spearman") -> str:
    """Markdown of a claims CSV's ``metric`` rows: each claim and whether it held."""
    keep = [r for r in rows if r["metric"] == metric]
    if not keep:
        return f"No claims on {metric}."
    out = ["| task | teacher | rung | condition vs baseline | claim (n) | difference [CI] | "
           "held-out verdict (n) | held-out difference [CI] | status |",
           "|---|---|---|---|---|---|---|---|---|"]
    for r in keep:
        rung = f"{float(r['budget']):g} {'answers' if r['ladder'] == 'labels' else 'min'}"
        out.append(
            f"| {r['task']} | {r['teacher']} | {rung} | {r['condition']} vs {r['baseline']} "
            f"| {r['claim']} ({int(r['n'])}) | {float(r['mean_diff']):+.3f} "
            f"[{float(r['ci_low']):+.3f}, {float(r['ci_high']):+.3f}] | "
            f"{r['other_verdict']} ({int(r['other_n'])}) | "
            f"{float(r['other_mean_diff']):+.3f} [{float(r['other_ci_low']):+.3f}, "
            f"{float(r['other_ci_high']):+.3f}] | {r['status']} |")
    return "\n".join(out)


CLAIMS_FIELDS = [*TEST_KEYS, *CLAIM_FIELDS]
"""Columns of ``replication_claims.csv``."""
