"""The cup-and-ball study: absolute feedback with PIBB against preferences with random optimization.

``prefenvs run configs/cup_and_ball_study2.yaml --out DIR`` (the camera: PIBB's cost is the
distance, the comparer prefers the lower one, as the paper's Study 2), ``..._study2_stars.yaml``
(the camera's distance turned into stars first, a separate condition) and ``..._study1.yaml``
(human-like teachers) run ``runs`` independent, seeded learning runs per condition on all
cores and write into the run folder:

- ``config.yaml`` (resolved), ``metrics.csv`` (one row per run), ``rollouts.csv`` (cost and hit
  of every roll-out), ``summary.md`` (the table: mean and SD per condition of first hit, hit
  ratio, roll-outs and interaction time, with the Wilcoxon rank-sum W and p of
  ``scipy.stats.mannwhitneyu``), ``boxplots.png`` (like the paper's Figures 5 and 7) and
  ``learning_curves.png``;
- ``runs/<condition>_<i>/labels.sqlite``: every rating or comparison of that run, written by
  :class:`oracles.RecordingTeacher` before the learner saw it;
- ``teacher_agreement.csv``: what the answers carried of the camera's ordering, per condition
  (:mod:`prefenvs.experiments.cup_teachers`, read from those stores).

A run that never hits counts its first hit as the budget (80) in the table (censored); the
number of such runs is given beside it.

``prefenvs run configs/cup_and_ball_study1_sensitivity.yaml`` (kind
``cup_and_ball_sensitivity``) runs Study 1 under a family of rater and comparer models
(:class:`SensitivityConfig`) and writes one table row per variant (``sensitivity.md``,
``sensitivity.csv``): a sensitivity analysis of the simulated teachers, not a replication.

Replays and interaction time: for simulated teachers both are modelled
(:class:`agents.blackbox.InteractionTimes`; ``replays_per_query`` and ``interaction_time`` in
``metrics.csv``). For people answering on the labelling page, :func:`answer_timing` measures
the time between a labeller's consecutive answers from the label store's answer times; the page
does not record replays (how often a clip was played), so those cannot be measured yet.
"""

from __future__ import annotations

import os
import time
import warnings
from pathlib import Path
from typing import Any, Literal

import numpy as np
from pydantic import Field, model_validator

from agents.blackbox import DEFAULT_DECAY_ON, PIBB, DecayOn, InteractionTimes, RandomOptimization
from oracles.labels.recording import RecordingTeacher
from oracles.labels.store import LabelStore
from oracles.protocols import METHODS
from oracles.simulated.cup_and_ball import TEACHERS, make_teacher
from prefenvs.experiments.config import MAX_SEED, Seed, StrictModel
from prefenvs.experiments.cup_teachers import COLUMNS as AGREEMENT_COLUMNS
from prefenvs.experiments.cup_teachers import teacher_agreement
from prefenvs.experiments.plotting import integer_ticks
from prefenvs.experiments.registry import register_experiment
from prefenvs.experiments.runs import (
    map_runs,
    pyplot,
    save_figure,
    start_run_folder,
    write_csv,
    write_summary,
)
from prefenvs.experiments.stats import MIN_N, rank_sum_test, too_small

__all__ = [
    "SensitivityConfig",
    "SensitivityVariant",
    "answer_timing",
    "run_sensitivity",
    "RaterConfig",
    "StudyConditionConfig",
    "TimesConfig",
    "CupStudyConfig",
    "run_cup_study",
    "run_condition",
    "summarize_study",
]

LEARNERS: dict[str, type] = {"pibb": PIBB, "random_optimization": RandomOptimization}
"""Learner by config name; each declares the query kind its teacher answers (``query_kind``)."""


def _answered_kind(teacher_class: type) -> str:
    """The one query kind a cup-and-ball teacher class answers (from its protocol methods)."""
    (kind,) = [k for k, (method, _) in METHODS.items() if callable(getattr(teacher_class, method,
                                                                           None))]
    return kind


TEACHER_KINDS: dict[str, str] = {name: _answered_kind(cls) for name, cls in TEACHERS.items()}
"""Teacher name (:data:`oracles.simulated.cup_and_ball.TEACHERS`) -> its query kind."""
STUDY_BUDGET = 80


class RaterConfig(StrictModel):
    """Which cup-and-ball teacher answers, with its keyword arguments (``rng`` is set per run)."""

    name: str
    """One of ``camera_cost``, ``objective_rater``, ``objective_comparer``,
    ``human_star_rater``, ``human_comparer``."""
    params: dict[str, Any] = {}
    """Keyword arguments of the teacher's class (see oracles.simulated.cup_and_ball)."""

    @model_validator(mode="after")
    def _known(self) -> RaterConfig:
        if self.name not in TEACHER_KINDS:
            raise ValueError(
                f"unknown teacher {self.name!r}; known teachers: {sorted(TEACHER_KINDS)}"
            )
        return self


_TIMES = InteractionTimes()


class TimesConfig(StrictModel):
    """Interaction-time and replay model [s] (agents.blackbox.InteractionTimes)."""

    rollout: float = Field(_TIMES.rollout, ge=0)
    rating: float = Field(_TIMES.rating, ge=0)
    comparison: float = Field(_TIMES.comparison, ge=0)
    replay: float = Field(_TIMES.replay, ge=0)
    replays_per_rating: float = Field(_TIMES.replays_per_rating, ge=0)
    replays_per_comparison: float = Field(_TIMES.replays_per_comparison, ge=0)


class StudyConditionConfig(StrictModel):
    """One condition of the study: a learner and its teacher."""

    name: str = Field(min_length=1, pattern=r"^[A-Za-z0-9_-]+$")
    learner: Literal[tuple(LEARNERS)]  # type: ignore[valid-type]
    teacher: RaterConfig
    times: TimesConfig | None = None
    """This condition's interaction-time model (None: the study's), e.g. no replays for a
    camera."""

    @model_validator(mode="after")
    def _matching(self) -> StudyConditionConfig:
        need, has = LEARNERS[self.learner].query_kind, TEACHER_KINDS[self.teacher.name]
        if need != has:
            raise ValueError(
                f"learner {self.learner!r} asks {need} queries but teacher "
                f"{self.teacher.name!r} answers {has} queries"
            )
        return self


class CupStudyConfig(StrictModel):
    """A cup-and-ball study: conditions x runs."""

    experiment: Literal["cup_and_ball_study"] = "cup_and_ball_study"
    title: str = "Cup-and-ball study"
    runs: int = Field(30, ge=1)
    """Independent runs per condition."""
    seed: Seed = 0
    """Run i of every condition uses seed ``seed + i``."""
    max_rollouts: int = Field(STUDY_BUDGET, ge=1)
    """Roll-out budget per run; above 80 only with ``allow_more_rollouts``."""
    allow_more_rollouts: bool = False
    stop_hits: int = Field(5, ge=1)
    """Consecutive hits that end a run."""
    sigma0: float | None = Field(None, gt=0)
    """Initial exploration SD [rad]; None uses the one recorded with the start (0.01: Table I's
    rate read as an SD, the default reading; 0.1 reads it as a variance)."""
    decay_on: Literal["variance", "sigma"] | None = None
    """What the decay multiplies; None: the recorded start's (``sigma`` with the default
    reading, see :mod:`agents.blackbox`)."""
    workers: int | None = Field(None, ge=1)
    """Processes; None uses every core."""
    times: TimesConfig = TimesConfig()
    conditions: list[StudyConditionConfig] = Field(min_length=2, max_length=2)
    """Exactly two conditions (the test compares them)."""

    @model_validator(mode="after")
    def _budget(self) -> CupStudyConfig:
        if self.max_rollouts > STUDY_BUDGET and not self.allow_more_rollouts:
            raise ValueError(
                f"max_rollouts must be <= {STUDY_BUDGET} (the study's budget), got "
                f"{self.max_rollouts}; set allow_more_rollouts: true to go beyond it"
            )
        if self.seed + self.runs - 1 > MAX_SEED:
            raise ValueError(f"seed + runs - 1 must be <= {MAX_SEED} (run i uses seed + i), got "
                             f"{self.seed} + {self.runs} - 1")
        names = [c.name for c in self.conditions]
        if len(set(names)) != len(names):
            raise ValueError(f"condition names must be unique, got {names}")
        return self


# ------------------------------------------------------------------------------------ runs
_ENV: Any = None


def _env() -> Any:
    global _ENV
    if _ENV is None:
        from prefenvs.envs.cup_and_ball import CupAndBallEnv

        _ENV = CupAndBallEnv()
    return _ENV


def _one_run(cond: dict, common: dict, seed: int, folder: str) -> dict[str, Any]:
    """One learning run in a worker process; returns its metrics row and roll-out series."""
    t0 = time.perf_counter()
    params = dict(cond["teacher"]["params"])
    if cond["teacher"]["name"].startswith("human"):
        params.setdefault("rng", np.random.default_rng([seed, 7]))
    inner = make_teacher(cond["teacher"]["name"], **params)
    Path(folder).mkdir(parents=True, exist_ok=True)
    learner_cls = LEARNERS[cond["learner"]]
    extra: dict[str, Any] = {}
    if learner_cls is PIBB:
        extra["scale"] = getattr(type(inner), "scale", (1, 5))
    times = cond.get("times") or common["times"]
    with RecordingTeacher(inner, Path(folder) / "labels.sqlite",
                          teacher_id=cond["teacher"]["name"],
                          session=f"{cond['name']}-{seed}") as teacher:
        agent = learner_cls(
            _env(), teacher, sigma0=common["sigma0"], decay_on=common["decay_on"],
            max_rollouts=common["max_rollouts"], stop_hits=common["stop_hits"],
            times=InteractionTimes(**times), seed=seed,
            allow_more_rollouts=common["allow_more_rollouts"], **extra,
        ).learn()
    r = agent.result
    return {
        "condition": cond["name"], "learner": cond["learner"],
        "teacher": cond["teacher"]["name"], "seed": seed,
        "first_hit": r.first_hit, "hit_ratio": r.hit_ratio, "hits": r.hits,
        "rollouts": r.rollouts, "queries": r.queries,
        "replays_per_query": r.replays_per_query,
        "interaction_time": r.interaction_time, "success": r.success,
        "wall_s": time.perf_counter() - t0, "costs": r.costs, "hit_series": r.hit_series,
    }


def _exploration(sigma0: float | None, decay_on: DecayOn | None) -> tuple[float, DecayOn]:
    """The initial SD and decay mode: the config's, else the recorded start's."""
    from prefenvs.envs.cup_and_ball import load_start

    rec = load_start() if sigma0 is None or decay_on is None else {}
    s = float(rec["sigma0"]) if sigma0 is None else float(sigma0)
    d = (str(rec["decay_on"]) if "decay_on" in rec else DEFAULT_DECAY_ON) if decay_on is None \
        else decay_on
    return s, d  # type: ignore[return-value]


def _common(config: CupStudyConfig | SensitivityConfig) -> dict[str, Any]:
    sigma0, decay_on = _exploration(config.sigma0, config.decay_on)
    return {
        "sigma0": sigma0, "decay_on": decay_on, "max_rollouts": config.max_rollouts,
        "stop_hits": config.stop_hits, "times": config.times.model_dump(),
        "allow_more_rollouts": config.allow_more_rollouts,
    }


def run_condition(config: CupStudyConfig, out_dir: Path, progress: bool = False
                  ) -> list[dict[str, Any]]:
    """Every run of every condition (in parallel); rows in (condition, seed) order."""
    common = _common(config)
    tasks = [
        (c.model_dump(), common, config.seed + i,
         str(out_dir / "runs" / f"{c.name}_{i:02d}"))
        for c in config.conditions for i in range(config.runs)
    ]
    return map_runs(_one_run, tasks, config.workers or os.cpu_count() or 1,
                    progress="runs" if progress else None)


# --------------------------------------------------------------------------------- summary
METRICS = (("first_hit", "first hit [roll-out]"), ("hit_ratio", "hit ratio"),
           ("rollouts", "roll-outs"), ("interaction_time", "interaction time [s]"),
           ("replays_per_query", "replays per query (modelled)"))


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


def run_cup_study(config: CupStudyConfig, out_dir: str | Path, verbose: int = 0) -> Path:
    """Run a study config into ``out_dir``; returns the run folder.

    Args:
        config: the study.
        out_dir: run folder (created).
        verbose: 0 silent, 1 say where the results are.
    """
    out = start_run_folder(out_dir, config)
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # nanmedian of empty columns
        rows = run_condition(config, out, progress=verbose >= 1)
    wall = time.perf_counter() - t0
    names = [c.name for c in config.conditions]
    keys = ["condition", "learner", "teacher", "seed", "first_hit", "hit_ratio", "hits",
            "rollouts", "queries", "replays_per_query", "interaction_time", "success", "wall_s"]
    write_csv(out / "metrics.csv", ({k: r[k] for k in keys} for r in rows), keys)
    write_csv(out / "rollouts.csv", (
        {"condition": r["condition"], "seed": r["seed"], "rollout": i + 1, "cost": f"{c:.6f}",
         "hit": int(h)}
        for r in rows for i, (c, h) in enumerate(zip(r["costs"], r["hit_series"], strict=True))
    ))
    write_csv(out / "teacher_agreement.csv", teacher_agreement(out), AGREEMENT_COLUMNS)
    summary = summarize_study(rows, names, config.max_rollouts)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        figs = _figures(rows, names, config.max_rollouts, out)
    cs = summary["conditions"]
    common = _common(config)
    text = [
        f"# {config.title}", "",
        f"{config.runs} runs per condition, budget {config.max_rollouts} roll-outs, stop at "
        f"{config.stop_hits} consecutive hits; exploration sigma0 {common['sigma0']:g} rad, "
        f"decay on the {common['decay_on']}; wall time {wall:.1f} s "
        f"on {config.workers or os.cpu_count()} processes.", "",
        _table(summary, names), "",
        "First hit of a run without any hit counts as the budget. Runs without a hit: "
        + ", ".join(f"{n} {cs[n]['no_hit']}" for n in names)
        + "; runs that did not reach the stop rule (failed): "
        + ", ".join(f"{n} {cs[n]['failed']}" for n in names) + ".", "",
        "W: Wilcoxon rank-sum of the first condition; U and two-sided p from "
        "scipy.stats.mannwhitneyu.", "",
        "Figures: " + ", ".join(p.name for p in figs) + ". Labels: runs/*/labels.sqlite.", "",
    ]
    write_summary(out / "summary.md", text)
    if verbose:
        print(f"{config.title}: {wall:.1f} s; results in {out}")
        print(_table(summary, names))
    return out


# ----------------------------------------------------------------------------- sensitivity
class SensitivityVariant(StrictModel):
    """One row of the sensitivity table: teacher parameters that differ from the base's."""

    name: str = Field(min_length=1, pattern=r"^[A-Za-z0-9_.+-]+$")
    description: str = ""
    """What the variant switches on or off (a table column)."""
    absolute: RaterConfig | None = None
    """The absolute condition's teacher (None: the base's)."""
    preference: RaterConfig | None = None
    """The preference condition's teacher (None: the base's)."""


class SensitivityConfig(StrictModel):
    """Study 1 under a family of teacher models: one (absolute, preference) pair per variant.

    Every distinct (learner, teacher, params) runs once (``runs`` seeded runs), so variants that
    change only the rater share the comparer's runs.
    """

    experiment: Literal["cup_and_ball_sensitivity"] = "cup_and_ball_sensitivity"
    title: str = "Cup-and-ball Study 1: sensitivity to the rater models"
    runs: int = Field(30, ge=1)
    seed: int = 1000
    max_rollouts: int = Field(STUDY_BUDGET, ge=1, le=STUDY_BUDGET)
    allow_more_rollouts: bool = False
    stop_hits: int = Field(5, ge=1)
    sigma0: float | None = Field(None, gt=0)
    decay_on: Literal["variance", "sigma"] | None = None
    workers: int | None = Field(None, ge=1)
    times: TimesConfig = TimesConfig()
    base: list[StudyConditionConfig] = Field(min_length=2, max_length=2)
    """The absolute and the preference condition (the Study 1 pair)."""
    variants: list[SensitivityVariant] = Field(min_length=1)

    @model_validator(mode="after")
    def _pairs(self) -> SensitivityConfig:
        names = [v.name for v in self.variants]
        if len(set(names)) != len(names):
            raise ValueError(f"variant names must be unique, got {names}")
        for v in self.variants:
            for side, cond in (("absolute", self.base[0]), ("preference", self.base[1])):
                teacher = getattr(v, side)
                if teacher is not None:
                    StudyConditionConfig(name=cond.name, learner=cond.learner, teacher=teacher)
        return self


def _key(cond: StudyConditionConfig) -> str:
    import json

    return json.dumps([cond.learner, cond.teacher.name, cond.teacher.params], sort_keys=True)


def run_sensitivity(config: SensitivityConfig, out_dir: str | Path, verbose: int = 0) -> Path:
    """Run every variant's pair into ``out_dir``; writes ``sensitivity.md`` and ``.csv``."""
    out = start_run_folder(out_dir, config)
    t0 = time.perf_counter()
    unique: dict[str, StudyConditionConfig] = {}
    pairs: list[tuple[SensitivityVariant, str, str]] = []
    for v in config.variants:
        keys = []
        for side, cond in (("absolute", config.base[0]), ("preference", config.base[1])):
            teacher = getattr(v, side) or cond.teacher
            c = StudyConditionConfig(name=f"c{len(unique):02d}", learner=cond.learner,
                                     teacher=teacher, times=cond.times)
            k = _key(c)
            unique.setdefault(k, c)
            keys.append(k)
        pairs.append((v, keys[0], keys[1]))
    common = _common(config)
    tasks = [(c.model_dump(), common, config.seed + i, str(out / "runs" / f"{c.name}_{i:02d}"))
             for c in unique.values() for i in range(config.runs)]
    rows = map_runs(_one_run, tasks, config.workers or os.cpu_count() or 1,
                    progress="runs" if verbose >= 1 else None)
    wall = time.perf_counter() - t0
    table, csv_rows = [
        "| variant | what | PIBB first hit M (SD) | RO first hit M (SD) | p | PIBB hit ratio | "
        "RO hit ratio | p | no hit PIBB/RO |",
        "|---|---|---|---|---|---|---|---|---|",
    ], []
    for v, ka, kb in pairs:
        a, b = unique[ka].name, unique[kb].name
        sel = [dict(r, condition="a" if r["condition"] == a else "b") for r in rows
               if r["condition"] in (a, b)]
        s = summarize_study(sel, ["a", "b"], config.max_rollouts)
        fa, fb = s["conditions"]["a"]["first_hit"], s["conditions"]["b"]["first_hit"]
        ha, hb = s["conditions"]["a"]["hit_ratio"], s["conditions"]["b"]["hit_ratio"]
        pf, ph = s["tests"]["first_hit"][2], s["tests"]["hit_ratio"][2]
        na, nb = s["conditions"]["a"]["no_hit"], s["conditions"]["b"]["no_hit"]
        table.append(f"| {v.name} | {v.description} | {fa[0]:.1f} ({fa[1]:.1f}) | "
                     f"{fb[0]:.1f} ({fb[1]:.1f}) | {pf:.2g} | {ha[0]:.2f} ({ha[1]:.2f}) | "
                     f"{hb[0]:.2f} ({hb[1]:.2f}) | {ph:.2g} | {na}/{nb} |")
        csv_rows.append({"variant": v.name, "description": v.description,
                         "pibb_first_hit": fa[0], "pibb_first_hit_sd": fa[1],
                         "ro_first_hit": fb[0], "ro_first_hit_sd": fb[1], "p_first_hit": pf,
                         "pibb_hit_ratio": ha[0], "ro_hit_ratio": hb[0], "p_hit_ratio": ph,
                         "pibb_no_hit": na, "ro_no_hit": nb})
    write_csv(out / "sensitivity.csv", csv_rows)
    text = [f"# {config.title}", "",
            "A sensitivity analysis of the simulated teachers, not an independent replication: "
            "each row runs the same learners with one teacher model changed.", "",
            f"{config.runs} runs per condition ({len(unique)} distinct conditions), budget "
            f"{config.max_rollouts}; sigma0 {common['sigma0']:g} rad, decay on the "
            f"{common['decay_on']}; wall time {wall:.1f} s.", "", *table, "",
            "First hit of a run without a hit counts as the budget; p: two-sided Wilcoxon "
            "rank-sum (scipy.stats.mannwhitneyu).", ""]
    write_summary(out / "sensitivity.md", text)
    if verbose:
        print("\n".join(text))
    return out


# ------------------------------------------------------------------- people: measured times
def answer_timing(store_path: str | Path, teacher_prefix: str = "human:") -> dict[str, Any]:
    """Measured answer times of people in a label store (the labelling page records each).

    The store keeps the time every answer was committed; the gap between one labeller's
    consecutive answers is the time that person spent per query (roll-out, watching, replays
    and deciding together). The page records no replay counts, so replays are not measured.

    Args:
        store_path: a label store (``labels.sqlite``).
        teacher_prefix: which teachers count as people (``human:<labeller>``).

    Returns:
        ``{"answers": n, "labellers": k, "span_s": last - first answer [s] summed over
        labellers, "median_gap_s": median seconds between consecutive answers (NaN below 2
        answers), "replays": None}``.
    """
    with LabelStore(store_path, create=False) as store:
        answers = [a for a in store.answers() if a.teacher.startswith(teacher_prefix)]
    by: dict[str, list[float]] = {}
    for a in answers:
        by.setdefault(a.teacher, []).append(a.created)
    gaps = np.concatenate([np.diff(np.sort(t)) for t in by.values()]) if by else np.zeros(0)
    return {
        "answers": len(answers), "labellers": len(by),
        "span_s": float(sum(max(t) - min(t) for t in by.values())),
        "median_gap_s": float(np.median(gaps)) if gaps.size else float("nan"),
        "replays": None,
    }


register_experiment(
    "cup_and_ball_study", CupStudyConfig, run_cup_study,
    "cup-and-ball: PIBB with star ratings vs random optimization with preferences",
)
register_experiment(
    "cup_and_ball_sensitivity", SensitivityConfig, run_sensitivity,
    "cup-and-ball Study 1 under a family of rater and comparer models (sensitivity table)",
)
