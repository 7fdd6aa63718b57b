"""``prefenvs report SWEEP_DIR``: aggregate a sweep into tables, tests and figures.

Per condition and metric: number of runs, mean, sample SD and a Student-t confidence interval
of the mean (95 % by default). The tests a sweep config names compare two levels of one factor
with everything else held equal (scipy.stats: Wilcoxon rank-sum, Mann-Whitney U, Student and
Welch t-tests). Writes ``report.md``, ``aggregate.csv``, ``tests.csv``, one box plot per metric
(``box_<metric>.png``) and, when run folders hold learning curves, one figure per curve with
a confidence band per condition (``curve_<name>.png``).
"""

from __future__ import annotations

import csv
import itertools
import json
import math
import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from oracles.errors import ConfigError
from prefenvs.experiments.config import read_yaml, validate_config
from prefenvs.experiments.plotting import band_note, integer_ticks
from prefenvs.experiments.runs import pyplot, save_figure, write_csv, write_text
from prefenvs.experiments.stats import (
    MIN_N,
    TEST_NAMES,
    compare_samples,
    mean_ci,
    summarize,
    too_small,
)
from prefenvs.experiments.sweep.config import (
    CurvesConfig,
    ReportConfig,
    SweepConfig,
    TestConfig,
    check_report,
)
from prefenvs.experiments.sweep.records import (
    GRID_FILE,
    RECORDS_FILE,
    SWEEP_FILE,
    X_COLUMNS,
    latest_records,
    parse_value,
    read_records,
)

CURVE_FILES = ("curve.csv", "progress.csv", "metrics.csv")
@dataclass(frozen=True)
class MetricSummary:
    """One metric of one condition over its finished runs."""

    condition: str
    metric: str
    n: int
    """Runs with a numeric value."""
    mean: float
    sd: float
    """Sample standard deviation (ddof 1); NaN for one run."""
    ci_low: float
    """Lower end of the confidence interval of the mean; NaN for one run."""
    ci_high: float


@dataclass(frozen=True)
class TestResult:
    """One two-sample comparison."""

    __test__ = False  # not a pytest test class

    metric: str
    test: str
    factor: str
    a: str
    b: str
    within: str
    """The other factors' levels held fixed (``-`` when there are none)."""
    n_a: int
    n_b: int
    statistic: float
    pvalue: float


@dataclass(frozen=True)
class Curve:
    """Mean learning curve of one condition with its confidence band, shapes (m,)."""

    condition: str
    name: str
    x: np.ndarray
    mean: np.ndarray
    low: np.ndarray
    high: np.ndarray
    n_runs: int


@dataclass
class SweepReport:
    """What :func:`write_report` computed and wrote."""

    markdown: Path
    summaries: list[MetricSummary]
    tests: list[TestResult]
    curves: list[Curve]
    figures: list[Path] = field(default_factory=list)


def _text(value: Any) -> str:
    return value if isinstance(value, str) else json.dumps(value, default=str)


def _numeric(record: dict[str, Any], metric: str) -> float | None:
    value = record.get("metrics", {}).get(metric)
    return float(value) if isinstance(value, int | float) and not isinstance(value, bool) \
        else None


def load_sweep(sweep_dir: str | Path) -> tuple[SweepConfig, list[dict], dict[str, dict]]:
    """The sweep config, the grid and the latest record per run of a sweep folder.

    Raises:
        ConfigError: the folder is not a sweep folder (no ``sweep.yaml`` or ``grid.json``).
    """
    sweep_dir = Path(sweep_dir)
    for name in (SWEEP_FILE, GRID_FILE):
        if not (sweep_dir / name).is_file():
            raise ConfigError(f"{sweep_dir}: not a sweep folder ({name} missing); "
                              "run `prefenvs sweep CONFIG --out DIR` first")
    sweep = validate_config(read_yaml(sweep_dir / SWEEP_FILE), SweepConfig,
                            str(sweep_dir / SWEEP_FILE))
    check_report(sweep, str(sweep_dir / SWEEP_FILE))
    grid = json.loads((sweep_dir / GRID_FILE).read_text())
    return sweep, grid, latest_records(read_records(sweep_dir / RECORDS_FILE), grid)


def _conditions(grid: list[dict]) -> list[str]:
    return list(dict.fromkeys(spec["condition"] for spec in grid))


def available_metrics(ok: list[dict]) -> list[str]:
    """The numeric metrics that at least one of the finished runs ``ok`` has, in run order."""
    names: dict[str, None] = {}
    for record in ok:
        names.update({m: None for m in record["metrics"] if _numeric(record, m) is not None})
    return list(names)


def _metric_names(cfg: ReportConfig, ok: list[dict], where: str = "report") -> list[str]:
    """The metrics to report: the config's, each checked against what the runs have.

    Raises:
        ConfigError: a metric of ``report.metrics`` or ``report.tests`` that no finished run
            has (with no finished run yet, nothing can be checked and nothing is raised).
    """
    have = available_metrics(ok)
    asked = [*cfg.metrics, *(t.metric for t in cfg.tests if t.metric not in cfg.metrics)]
    unknown = [m for m in dict.fromkeys(asked) if m not in have]
    if ok and unknown:
        raise ConfigError(
            f"{where}: metric(s) {unknown} of report.metrics/report.tests are in none of the "
            f"{len(ok)} finished runs' metrics.csv; the runs have: {have or 'no numeric metric'}"
            " (`prefenvs run --list-metrics KIND` lists what each experiment kind writes)"
        )
    return list(cfg.metrics) or have


def aggregate(grid: list[dict], ok: list[dict], metrics: list[str],
              confidence: float = 0.95) -> list[MetricSummary]:
    """Per condition (grid order) and metric: :func:`summarize` over the ``ok`` records."""
    out = []
    for condition in _conditions(grid):
        runs = [r for r in ok if r["condition"] == condition]
        for metric in metrics:
            values = [v for v in (_numeric(r, metric) for r in runs) if v is not None]
            out.append(MetricSummary(condition, metric, *summarize(values, confidence)))
    return out


def run_tests(ok: list[dict], tests: list[TestConfig]) -> list[TestResult]:
    """Each test between levels of its factor, once per combination of the other factors."""
    results = []
    for spec in tests:
        groups: dict[str, dict[str, list[float]]] = {}
        for record in ok:
            value = _numeric(record, spec.metric)
            if value is None:
                continue
            factors = record["factors"]
            within = ", ".join(f"{k}={_text(v)}" for k, v in factors.items()
                               if k != spec.factor) or "-"
            level = _text(factors.get(spec.factor))
            groups.setdefault(within, {}).setdefault(level, []).append(value)
        for within, levels in groups.items():
            pairs = ([(_text(spec.a), _text(spec.b))] if spec.a is not None
                     else list(itertools.combinations(levels, 2)))
            for a, b in pairs:
                xa, xb = levels.get(a, []), levels.get(b, [])
                stat, p = compare_samples(xa, xb, spec.test, spec.alternative)
                results.append(TestResult(spec.metric, spec.test, spec.factor, a, b, within,
                                          len(xa), len(xb), stat, p))
    return results


def _read_columns(path: Path) -> dict[str, list[str]]:
    with path.open(newline="") as fh:
        rows = list(csv.reader(fh))
    if not rows:
        return {}
    header, body = rows[0], rows[1:]
    return {name: [row[j] if j < len(row) else "" for row in body]
            for j, name in enumerate(header)}


def _floats(texts: list[str]) -> np.ndarray:
    values = [parse_value(t) if t != "" else math.nan for t in texts]
    return np.array([v if isinstance(v, float) else math.nan for v in values])


def _mean_per_x(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Average the y of rows that share an x (several seeds in one table), x sorted."""
    keep = np.isfinite(x) & np.isfinite(y)
    xs, inverse = np.unique(x[keep], return_inverse=True)
    sums = np.bincount(inverse, weights=y[keep], minlength=xs.size)
    return xs, sums / np.maximum(np.bincount(inverse, minlength=xs.size), 1)


def read_curves(run_dir: Path, cfg: CurvesConfig, metrics: Sequence[str] = ()
                ) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Learning curves of one run: name -> ``(x, y)``, both shape (k,), x increasing.

    Reads ``cfg.file`` or the first of ``curve.csv``, ``progress.csv`` and ``metrics.csv``
    found in ``run_dir`` that has a step column (long format ``step,metric,value``, or a table
    with a column of :data:`X_COLUMNS`); rows sharing a step (seeds) are averaged. Empty if
    none.
    """
    names = [cfg.file] if cfg.file else list(CURVE_FILES)
    for name in names:
        path = run_dir / name
        if not path.is_file():
            continue
        columns = _read_columns(path)
        if {"step", "metric", "value"} <= set(columns):
            x_all, values = _floats(columns["step"]), _floats(columns["value"])
            series = {}
            for metric in dict.fromkeys(columns["metric"]):
                mask = np.array([m == metric for m in columns["metric"]])
                series[metric] = (x_all[mask], values[mask])
        else:
            x_name = cfg.x or next((c for c in X_COLUMNS if c in columns), None)
            if x_name is None or x_name not in columns:
                continue
            x_all = _floats(columns[x_name])
            series = {c: _mean_per_x(x_all, _floats(v)) for c, v in columns.items()
                      if c not in (x_name, "seed")}
        wanted = cfg.y or [m for m in metrics if m in series] or list(series)
        out = {}
        for key in wanted:
            if key in series:
                x, y = series[key]
                keep = np.isfinite(x) & np.isfinite(y)
                if keep.any():
                    order = np.argsort(x[keep], kind="stable")
                    out[key] = (x[keep][order], y[keep][order])
        return out
    return {}


def learning_curves(sweep_dir: Path, grid: list[dict], ok: list[dict], cfg: ReportConfig,
                    metrics: Sequence[str] = (), n_points: int = 200) -> list[Curve]:
    """Per condition and curve name: the mean over runs with a Student-t band.

    Runs with identical x use it as is; otherwise every run is interpolated (np.interp) onto
    ``n_points`` evenly spaced x in the range all runs cover.
    """
    out = []
    for condition in _conditions(grid):
        per_run = [read_curves(sweep_dir / r["run_dir"], cfg.curves, metrics)
                   for r in ok if r["condition"] == condition]
        names = dict.fromkeys(k for curves in per_run for k in curves)
        for name in names:
            series = [c[name] for c in per_run if name in c]
            xs = [x for x, _ in series]
            if all(x.shape == xs[0].shape and np.array_equal(x, xs[0]) for x in xs):
                grid_x, ys = xs[0], np.stack([y for _, y in series])
            else:
                lo, hi = max(x[0] for x in xs), min(x[-1] for x in xs)
                if not lo < hi:
                    continue
                grid_x = np.linspace(lo, hi, n_points)
                ys = np.stack([np.interp(grid_x, x, y) for x, y in series])
            mean, half = mean_ci(ys, axis=0, level=cfg.confidence)
            out.append(Curve(condition, name, grid_x, mean, mean - half, mean + half,
                             len(series)))
    return out


def _slug(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9._-]+", "_", name).strip("_") or "metric"


def _fmt(value: float) -> str:
    return "-" if value is None or (isinstance(value, float) and math.isnan(value)) \
        else f"{value:.4g}"


def _figures(sweep_dir: Path, grid: list[dict], ok: list[dict], metrics: list[str],
             curves: list[Curve], confidence: float, x_label: str | None = None) -> list[Path]:
    plt = pyplot()
    conditions = _conditions(grid)
    paths = []
    for metric in metrics:
        data = [[v for r in ok if r["condition"] == c
                 if (v := _numeric(r, metric)) is not None] for c in conditions]
        if not any(data):
            continue
        fig, ax = plt.subplots(figsize=(max(5.0, 1.2 * len(conditions) + 2), 4))
        ax.boxplot(data, showmeans=True, showfliers=False)  # every run is drawn as a dot
        for i, values in enumerate(data, start=1):
            if not values:
                continue
            jitter = np.linspace(-0.08, 0.08, len(values)) if len(values) > 1 else [0.0]
            ax.scatter(i + np.asarray(jitter), values, s=12, alpha=0.6, zorder=3)
        ax.set_xticks(range(1, len(conditions) + 1), conditions, rotation=20, ha="right",
                      fontsize=8)
        ax.set_xlabel("condition")
        ax.set_ylabel(metric)
        ax.set_title(f"{metric}: runs per condition (triangle: mean)", fontsize=10)
        paths.append(save_figure(fig, sweep_dir / f"box_{_slug(metric)}.png"))
    for name in dict.fromkeys(c.name for c in curves):
        fig, ax = plt.subplots(figsize=(6, 4))
        mine = [c for c in curves if c.name == name]
        for curve in mine:
            (line,) = ax.plot(curve.x, curve.mean, label=f"{curve.condition} (n={curve.n_runs})")
            if curve.n_runs >= MIN_N:
                ax.fill_between(curve.x, curve.low, curve.high, color=line.get_color(),
                                alpha=0.2)
        ax.set_xlabel(x_label or "step")
        ax.set_ylabel(name)
        if all(np.allclose(c.x, np.round(c.x)) for c in mine):
            integer_ticks(ax)  # steps, queries, labels: counts
        ax.set_title(f"{name} over runs", fontsize=10)
        ax.legend(fontsize=7, title=band_note([c.n_runs for c in mine], confidence),
                  title_fontsize=7)
        paths.append(save_figure(fig, sweep_dir / f"curve_{_slug(name)}.png"))
    return paths


def write_report(sweep_dir: str | Path, verbose: int = 0) -> SweepReport:
    """Aggregate a sweep folder (finished or not) and write the report files into it.

    Args:
        sweep_dir: folder written by :func:`prefenvs.experiments.sweep.run_sweep`.
        verbose: 1 prints where the report is.

    Returns:
        The summaries, test results, curves and written paths.
    """
    sweep_dir = Path(sweep_dir)
    sweep, grid, latest = load_sweep(sweep_dir)
    cfg = sweep.report
    ok = [r for r in latest.values() if r.get("status") == "ok"]
    failed = [r for r in latest.values() if r.get("status") != "ok"]
    metrics = _metric_names(cfg, ok, str(sweep_dir / SWEEP_FILE))
    summaries = aggregate(grid, ok, metrics, cfg.confidence)
    tests = run_tests(ok, cfg.tests)
    curves = learning_curves(sweep_dir, grid, ok, cfg, metrics)
    figures = _figures(sweep_dir, grid, ok, metrics, curves, cfg.confidence, cfg.curves.x)
    write_csv(sweep_dir / "aggregate.csv",
               [{**s.__dict__} for s in summaries], list(MetricSummary.__dataclass_fields__))
    write_csv(sweep_dir / "tests.csv", [{**t.__dict__} for t in tests],
               list(TestResult.__dataclass_fields__))
    level = f"{cfg.confidence:.0%} CI"
    lines = [f"# Sweep {sweep.name}", "",
             f"- runs: {len(grid)} in the grid, {len(ok)} ok, {len(failed)} failed, "
             f"{len(grid) - len(latest)} not finished",
             f"- conditions: {len(_conditions(grid))}; seeds: {sweep.seeds.seed_list()} "
             f"into {', '.join(sweep.seeds.keys)}", ""]
    for metric in metrics:
        lines += [f"## {metric}", "", f"| condition | n | mean | SD | {level} |",
                  "|---|---|---|---|---|"]
        lines += [f"| {s.condition} | {s.n} | {_fmt(s.mean)} | {_fmt(s.sd)} | "
                  + (f"[{_fmt(s.ci_low)}, {_fmt(s.ci_high)}] |" if s.n >= MIN_N
                     else f"{too_small(s.n)} |")
                  for s in summaries if s.metric == metric]
        lines.append("")
    if tests:
        lines += ["## Tests", "", "| metric | test | factor | a | b | within | n_a | n_b | "
                  "statistic | p |", "|---" * 10 + "|"]
        lines += [f"| {t.metric} | {TEST_NAMES[t.test]} | {t.factor} | {t.a} | {t.b} | "
                  f"{t.within} | {t.n_a} | {t.n_b} | "
                  + (f"{_fmt(t.statistic)} | {_fmt(t.pvalue)} |" if min(t.n_a, t.n_b) >= MIN_N
                     else f"{too_small(min(t.n_a, t.n_b))} | |")
                  for t in tests]
        lines.append("")
    if failed:
        lines += ["## Failed runs", "", "Tracebacks are in `runs.jsonl` and each run's "
                  "`error.txt`; re-running the sweep retries them.", ""]
        lines += [f"- `{r['run_id']}`: {r.get('error')}" for r in failed]
        lines.append("")
    if figures:
        lines += ["## Figures", ""] + [f"![{p.stem}]({p.name})" for p in figures] + [""]
    markdown = sweep_dir / "report.md"
    write_text(markdown, "\n".join(lines))
    if verbose >= 1:
        print(f"report: {markdown}")
    return SweepReport(markdown, summaries, tests, curves, figures)
