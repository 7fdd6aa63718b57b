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
from prefenvs.experiments.common.contrasts import claims_table as shared_claims_table
from prefenvs.experiments.common.contrasts import (
    contrast_conclusions,
    contrast_tests,
    mean_cell,
    versus_lines,
)
from prefenvs.experiments.mosaic_rewards.config import CONTRASTS, METRICS
from prefenvs.experiments.runs import read_csv_typed, write_text

__all__ = ["COMPARISON_FIELDS", "FIELDS", "STOP_FIELDS", "TEST_FIELDS", "TEST_KEYS",
           "claims_table", "conclusions", "contributions_table", "mosaic_rewards_table",
           "paired_tests", "pool_contributions", "read_metrics", "read_tests", "stop_reasons",
           "SUMMARY_CONTRASTS", "SUMMARY_FIELDS", "verdict_comparison", "verdict_summary",
           "write_comparison", "write_report", "write_retest", "write_stop_reasons",
           "write_verdict_summary"]

FIELDS = ["task", "teacher", "ladder", "budget", "condition", "seed", "pool_seed", "answers",
          "person_seconds", *METRICS, "omega_angle", "omega", "objective_spearman",
          "fit_seconds", "ask_seconds", "fit_stopped", "fit_minibatches"]
"""Columns of ``metrics.csv``: one row per (task, teacher, rung, condition, seed).

``fit_stopped`` and ``fit_minibatches`` (:func:`~prefenvs.experiments.mosaic_rewards.cells.
fit_record`) say why each of the condition's ensembles stopped and after how many steps; the
runs committed before they were recorded lack both columns (every one of their fits ran
under a 60-minibatch cap)."""
TEST_KEYS = ("task", "teacher", "ladder", "budget", "metric", "condition", "baseline")
"""The columns that name one test of ``tests.csv``."""
TEST_FIELDS = [*TEST_KEYS, "n", "mean_diff", "ci_low", "ci_high", "p", "p_tost",
               "tost_margin", "p_holm", "verdict", "bound", "family"]


def read_metrics(path: str | Path) -> list[dict[str, Any]]:
    """The rows of a run's ``metrics.csv`` with their types (empty cells NaN)."""
    return read_csv_typed(path, ints={"seed", "pool_seed", "answers"},
                          text={"task", "teacher", "ladder", "condition", "omega",
                                "objective_spearman", "fit_stopped", "fit_minibatches"})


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
    return contrast_tests(_by_cell(rows), ("task", "teacher", "ladder", "budget"), CONTRASTS,
                          METRICS, effects, alpha, family, lambda t: t["metric"] != "epic")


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
            vals = [mean_cell([r[metric] for r in cells.get((task, teacher, w, b, c), {}).values()])
                    for w, b in rungs]
            out.append(f"| {c} | " + " | ".join(vals) + " |")
        out += ["", "Angle between Ω_w and |w| [degrees]:", "",
                "| condition | " + " | ".join(heads) + " |", "|---" * (len(heads) + 1) + "|"]
        for c in conds:
            if c == "preference":
                continue
            vals = [mean_cell([r["omega_angle"] for r in
                           cells.get((task, teacher, w, b, c), {}).values()], 1)
                    for w, b in rungs]
            out.append(f"| {c} | " + " | ".join(vals) + " |")
        per_obj = _objective_means(cells, task, teacher, rungs)
        if per_obj:
            out += ["", "Held-out Spearman of each objective's ensemble against its true goodness "
                    "sign(w_i) r_i (mean ± 95 % CI):", "",
                    "| condition, objective | " + " | ".join(heads) + " |",
                    "|---" * (len(heads) + 1) + "|", *per_obj]
        out += versus_lines([t for t in tests if t["task"] == task and t["teacher"] == teacher],
                            metric, CONTRASTS, heads, rungs,
                            lambda t: (t["ladder"], float(t["budget"])))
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
            vals = [mean_cell([float(r["objective_spearman"].split(";")[i]) for r in g.values()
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


def _rung(t: Mapping[str, Any]) -> str:
    """How a test's rung reads: ``"30 answers"`` (label ladder) or ``"10 min"`` (equal time)."""
    return f"{float(t['budget']):g} {'answers' if t['ladder'] == 'labels' else 'min'}"


def conclusions(tests: Sequence[Mapping[str, Any]], metric: str = "spearman") -> list[str]:
    """Bullets: per task, teacher and contrast, the verdicts on ``metric`` with n and CI."""
    return contrast_conclusions(tests, metric, ("task", "teacher"), _rung,
                                lambda t: (t["ladder"] != "labels", float(t["budget"])))


def claims_table(rows: Sequence[Mapping[str, Any]], metric: str = "spearman") -> str:
    """Markdown of a claims CSV's ``metric`` rows: each claim and whether it held."""
    return shared_claims_table(rows, metric, ("task", "teacher", "rung"),
                               lambda r: (r["task"], r["teacher"], _rung(r)))


CLAIMS_FIELDS = [*TEST_KEYS, *CLAIM_FIELDS]
"""Columns of ``replication_claims.csv``."""


COMPARISON_FIELDS = ["condition", "baseline", "answers", "capped", "converged",
                     "converged_held_out"]
"""Columns of ``capped_vs_converged.csv``."""
STOP_FIELDS = ["task", "teacher", "condition", "answers", "ensembles", "target", "max_epochs",
               "max_minibatches", "median_minibatches", "max_minibatches_taken"]
"""Columns of ``stop_reasons.csv``."""


def _verdict(t: Mapping[str, Any]) -> str:
    return (f"{t['verdict']} {float(t['mean_diff']):+.2f} [{float(t['ci_low']):+.2f}, "
            f"{float(t['ci_high']):+.2f}] (n = {int(t['n'])})")


def verdict_comparison(capped: Sequence[Mapping[str, Any]],
                       converged: Sequence[Mapping[str, Any]],
                       claims: Sequence[Mapping[str, Any]] = (),
                       metric: str = "spearman") -> list[dict[str, Any]]:
    """One row per contrast and label budget that both runs tested on ``metric``.

    ``capped`` and ``converged`` are two runs' test rows (``tests.csv``), ``claims`` the
    converged run's ``replication_claims.csv`` rows (its status on the held-out seeds; "no
    claim to check" for an ``undecided`` primary verdict, or where no replication ran). Each
    verdict is written as "verdict mean [95 % CI] (n = ...)".
    """
    def key(t: Mapping[str, Any]) -> tuple[Any, ...]:
        return (t["task"], t["teacher"], t["condition"], t["baseline"], float(t["budget"]))

    def pick(tests: Sequence[Mapping[str, Any]]) -> dict[tuple[Any, ...], Mapping[str, Any]]:
        return {key(t): t for t in tests if t["metric"] == metric and t["ladder"] == "labels"}

    old, new, held = pick(capped), pick(converged), pick(claims)
    order = {pair: i for i, pair in enumerate(CONTRASTS)}
    keys = sorted(set(old) & set(new), key=lambda k: (k[0], k[1], order[(k[2], k[3])], k[4]))
    return [{"condition": k[2], "baseline": k[3], "answers": f"{k[4]:g}",
             "capped": _verdict(old[k]), "converged": _verdict(new[k]),
             "converged_held_out": _held_status(held[k]) if k in held
                                   else "no claim to check"}
            for k in keys]


def _held_status(claim: Mapping[str, Any]) -> str:
    """A claim's held-out status as the tables write it: "held: equivalent -0.00 (n = 6)"."""
    return (f"{claim['status']}: {claim['other_verdict']} "
            f"{float(claim['other_mean_diff']):+.2f} (n = {int(claim['other_n'])})")


def _read_claims(folder: Path) -> list[dict[str, Any]] | None:
    """A run folder's ``replication_claims.csv`` rows, or None where no replication ran."""
    path = folder / "replication_claims.csv"
    return read_csv_typed(path, ints={"n", "other_n"}, text={
        "task", "teacher", "ladder", "metric", "condition", "baseline", "claim",
        "other_verdict", "status"}) if path.is_file() else None


SUMMARY_FIELDS = ["task", "teacher", "condition", "baseline", "rung", "primary", "held_out"]
"""Columns of ``verdicts.csv``."""
SUMMARY_CONTRASTS: tuple[tuple[str, str], ...] = (
    ("mosaic_no_highlights", "preference"), ("mosaic", "preference"),
    ("mosaic", "mosaic_no_highlights"), ("oracle_weights", "mosaic_no_highlights"),
    ("fitted_weights", "oracle_weights"))
"""The issue's questions: MOSAIC against Preference, the highlight term, the weight estimate
(oracle against text Ω_w) and the objectives' scales (fitted against oracle weights)."""


def verdict_summary(tests: Sequence[Mapping[str, Any]],
                    claims: Sequence[Mapping[str, Any]] | None = None,
                    metric: str = "spearman",
                    contrasts: Sequence[tuple[str, str]] = SUMMARY_CONTRASTS
                    ) -> list[dict[str, Any]]:
    """One row per task, teacher, contrast of ``contrasts`` and rung that the run tested.

    ``primary`` is the verdict written "verdict mean [95 % CI] (n = ...)"; ``held_out`` the
    claim's status on the held-out run: "no claim to check" for an ``undecided`` verdict,
    "no replication" where ``claims`` is None (no replication ran; an empty list means one ran
    and no claim was made).
    """
    def key(t: Mapping[str, Any]) -> tuple[Any, ...]:
        return (t["task"], t["teacher"], t["condition"], t["baseline"], t["ladder"],
                float(t["budget"]))

    held = {key(c): c for c in claims or () if c["metric"] == metric}
    order = {pair: i for i, pair in enumerate(contrasts)}
    first: dict[tuple[str, str], int] = {}
    picked = []
    for t in tests:
        if t["metric"] == metric and (t["condition"], t["baseline"]) in order:
            first.setdefault((t["task"], t["teacher"]), len(first))
            picked.append(t)
    picked.sort(key=lambda t: (first[(t["task"], t["teacher"])],
                               order[(t["condition"], t["baseline"])],
                               t["ladder"] != "labels", float(t["budget"])))
    out = []
    for t in picked:
        c = held.get(key(t))
        status = ("no replication" if claims is None else "no claim to check" if c is None
                  else _held_status(c))
        out.append({"task": t["task"], "teacher": t["teacher"], "condition": t["condition"],
                    "baseline": t["baseline"], "rung": _rung(t), "primary": _verdict(t),
                    "held_out": status})
    return out


def write_verdict_summary(folder: str | Path, metric: str = "spearman") -> None:
    """Write ``verdicts.csv`` (:func:`verdict_summary`) from a run folder's tests and claims."""
    from prefenvs.experiments.runs import write_csv

    folder = Path(folder)
    write_csv(folder / "verdicts.csv", verdict_summary(read_tests(folder / "tests.csv"),
                                                       _read_claims(folder), metric),
              SUMMARY_FIELDS)


def stop_reasons(rows: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """Per fitted condition and label budget: how each ensemble's fit stopped, and its steps.

    From ``metrics.csv``'s ``fit_stopped`` and ``fit_minibatches`` (one entry per ensemble;
    the conditions that reuse ``mosaic_no_highlights``' ensembles are left out, and so are
    ensembles that had no labels). "target" is a fit that reached its training-accuracy
    target; "max_epochs" and "max_minibatches" fits ended at a cap (not shown converged).
    """
    fitted = ("preference", "mosaic_no_highlights", "mosaic", "no_inheritance")
    groups: dict[tuple[str, str, str, float], list[tuple[str, int]]] = {}
    first_seen: dict[tuple[str, str], int] = {}
    for r in rows:
        if r["condition"] not in fitted or r["ladder"] != "labels":
            continue
        first_seen.setdefault((r["task"], r["teacher"]), len(first_seen))
        pairs = zip(str(r["fit_stopped"]).split(";"), str(r["fit_minibatches"]).split(";"),
                    strict=True)
        groups.setdefault((r["task"], r["teacher"], r["condition"], float(r["budget"])),
                          []).extend((s, int(k)) for s, k in pairs if s != "none")
    out = []
    for (task, teacher, cond, budget), fits in sorted(groups.items(), key=lambda g: (
            first_seen[g[0][:2]], fitted.index(g[0][2]), g[0][3])):
        steps = [k for _, k in fits]
        reasons = [s for s, _ in fits]
        out.append({"task": task, "teacher": teacher, "condition": cond,
                    "answers": f"{budget:g}", "ensembles": len(fits),
                    **{s: reasons.count(s) for s in ("target", "max_epochs", "max_minibatches")},
                    "median_minibatches": f"{float(np.median(steps)):g}",
                    "max_minibatches_taken": max(steps)})
    return out


def write_comparison(folder: str | Path, capped: str | Path, metric: str = "spearman") -> None:
    """Write ``capped_vs_converged.csv`` and ``stop_reasons.csv`` into a converged run folder.

    Args:
        folder: the converged run's folder (``metrics.csv``, ``tests.csv`` and, where its
            replication ran, ``replication_claims.csv``).
        capped: the capped run's folder (its ``tests.csv``).
        metric: the metric compared.
    """
    from prefenvs.experiments.runs import write_csv

    folder, capped = Path(folder), Path(capped)
    write_csv(folder / "capped_vs_converged.csv", verdict_comparison(
        read_tests(capped / "tests.csv"), read_tests(folder / "tests.csv"),
        _read_claims(folder) or [], metric), COMPARISON_FIELDS)
    write_stop_reasons(folder)


def write_stop_reasons(folder: str | Path) -> None:
    """Write ``stop_reasons.csv`` (:func:`stop_reasons`) from a run folder's ``metrics.csv``."""
    from prefenvs.experiments.runs import write_csv

    folder = Path(folder)
    write_csv(folder / "stop_reasons.csv", stop_reasons(read_metrics(folder / "metrics.csv")),
              STOP_FIELDS)


def write_retest(folder: str | Path, earlier: str | Path, metric: str = "spearman"
                 ) -> list[dict[str, Any]]:
    """Check an earlier run's claims on ``folder``'s primary run: ``retest_claims.csv``/``.md``.

    For a run that repeats an earlier config on seeds and pools the earlier one never used
    (e.g. at a larger n): every claim (not ``undecided``) of ``earlier``'s ``tests.csv`` on
    ``metric`` is checked against ``folder``'s ``tests.csv`` by
    :func:`prefenvs.experiments.claims.check_claims`, the rule of a held-out replication.

    Args:
        folder: the later run's folder (its ``tests.csv``); the files are written there.
        earlier: the earlier run's folder.
        metric: the metric whose claims are checked.

    Returns:
        The rows written (:data:`CLAIMS_FIELDS`).
    """
    from prefenvs.experiments.claims import check_claims
    from prefenvs.experiments.runs import write_csv

    folder, earlier = Path(folder), Path(earlier)
    rows = check_claims([t for t in read_tests(earlier / "tests.csv") if t["metric"] == metric],
                        read_tests(folder / "tests.csv"), TEST_KEYS)
    write_csv(folder / "retest_claims.csv", rows, CLAIMS_FIELDS)
    write_text(folder / "retest_claims.md", claims_table(rows, metric) + "\n")
    return rows
