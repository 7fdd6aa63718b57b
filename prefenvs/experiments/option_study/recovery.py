"""The preference-recovery evaluation: many simulated users, every presenter.

``experiment: preference_recovery``: simulated users with random p* (:data:`USER_KINDS`),
every presenter, estimate error and regret per execution with 95% confidence intervals, and the
paper's validation that dominated options are picked less often than Pareto ones.
"""

from __future__ import annotations

from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import Field, field_validator
from scipy import stats

from oracles.simulated.preference_space import PreferenceSpaceUser
from prefenvs.envs.option_selection.env import OptionSelectionEnv
from prefenvs.experiments.common.demos import (
    DemoConfig,
    OptimizerConfig,
    front_kwargs,
    load_demo_source,
)
from prefenvs.experiments.config import Seed, StrictModel
from prefenvs.experiments.option_study.sessions import (
    USER_KINDS,
    PresenterName,
    SpaceConfig,
    UserKind,
    _front_optimizer,
    draw_preferences,
    run_session,
)
from prefenvs.experiments.runs import (
    map_runs,
    start_run_folder,
    worker_count,
    write_csv,
    write_text,
)
from prefenvs.experiments.stats import mean_ci, too_small, with_ci

__all__ = ["RecoveryConfig", "dominated_pick_rate", "executions_to_match", "goal_check",
           "preference_recovery", "read_recovery_table", "recovery_digest", "recovery_markdown",
           "recovery_table", "run_recovery"]


class RecoveryConfig(StrictModel):
    """Preference recovery over many simulated users of every kind."""

    experiment: Literal["preference_recovery"] = "preference_recovery"
    demo: DemoConfig = DemoConfig()
    front: OptimizerConfig = Field(default_factory=_front_optimizer)
    space: SpaceConfig = SpaceConfig()
    presenters: list[PresenterName] = ["paper", "infogain"]
    user_kinds: list[UserKind] = list(USER_KINDS)
    """``on_front``: p* a random point of the front; ``near_front``: that plus Gaussian noise
    (``near_front_noise``), clipped to the cube; ``uniform``: p* uniform in the cube;
    ``shifting``: on the front for a first task, then moved by ``shift`` for a second task
    (estimate carried over); its rows are the second task's executions."""
    n_users: int = Field(100, ge=2)
    temperatures: list[float] = [0.02, 0.05, 0.1]
    """Luce temperatures of the simulated users (unit-cube distance)."""
    near_front_noise: float = Field(0.05, ge=0)
    shift: float = Field(0.15, ge=0)
    executions: int = Field(5, ge=1, le=100)
    validation_screens: int = Field(3000, ge=0)
    """Screens of two Pareto options and one dominated option for the validation check."""
    workers: int | None = Field(None, ge=1)
    """Worker processes; ``None`` = all cores."""
    seed: Seed = 0

    @field_validator("temperatures")
    @classmethod
    def _positive(cls, v: list[float]) -> list[float]:
        if not v or any(not t > 0 for t in v):
            raise ValueError(f"temperatures must be a non-empty list of numbers > 0, got {v}")
        return v


def _recovery_chunk(args: tuple) -> dict[str, np.ndarray]:
    """Sessions for a block of users of one kind and temperature (runs in a worker)."""
    demo, env_kwargs, presenter, users, temperature, executions, kind, shift, seed = args
    env = OptionSelectionEnv(demo, presenter=presenter, executions=executions, **env_kwargs)
    env.reset(seed=seed)
    front_points = env.unwrapped.front.preference
    error, error_front, regret = [], [], []
    for u, p_star in users:
        user_seed = seed * 100003 + u
        user = PreferenceSpaceUser(p_star, temperature=temperature, seed=user_seed,
                                   shift=shift if kind == "shifting" else 0.0)
        records = run_session(env, user, seed=user_seed)
        if kind == "shifting":  # a second task: p* moves, the estimate carries over
            user.new_task()
            records = run_session(env, user, options={"task": "task-1", "forget": False})
        p = user.preference
        dist = np.linalg.norm(front_points - p, axis=1)
        nearest = front_points[int(np.argmin(dist))]
        est = np.stack([r.estimate for r in records])
        executed = np.stack([r.executed_point for r in records])
        error.append(np.linalg.norm(est - p, axis=1))
        error_front.append(np.linalg.norm(est - nearest, axis=1))
        regret.append(np.linalg.norm(executed - p, axis=1) - dist.min())
    return {"error": np.array(error), "error_front": np.array(error_front),
            "regret": np.array(regret)}


def preference_recovery(config: RecoveryConfig, verbose: int = 1) -> dict:
    """Run the evaluation.

    Returns:
        ``results[(kind, temperature)][presenter][metric]``: arrays (users, executions) of
        ``error`` (||estimate - p*||), ``error_front`` (to the front point nearest p*) and
        ``regret`` (||executed - p*|| minus the smallest over the front); ``validation``
        (:func:`dominated_pick_rate`); ``p_stars[kind]`` (users, 3).
    """
    demo = load_demo_source(config.demo)
    env_kwargs = {"front_kwargs": front_kwargs(config.front), **config.space.env_kwargs()}
    probe = OptionSelectionEnv(demo, **env_kwargs)
    probe.reset(seed=config.seed)
    front_points = probe.front.preference
    rng = np.random.default_rng(config.seed)
    p_stars = {kind: draw_preferences(kind, front_points, config.n_users,
                                      config.near_front_noise, rng)
               for kind in config.user_kinds}
    workers = worker_count(config.workers, config.n_users)
    blocks = np.array_split(np.arange(config.n_users), max(1, min(workers * 2, config.n_users)))
    jobs = [(kind, t, presenter, block) for kind in config.user_kinds
            for t in config.temperatures for presenter in config.presenters for block in blocks]
    chunks = map_runs(
        _recovery_chunk,
        [((demo, env_kwargs, presenter, [(int(u), p_stars[kind][u]) for u in block], t,
           config.executions, kind, config.shift, config.seed),)
         for kind, t, presenter, block in jobs],
        workers, progress="user blocks" if verbose >= 1 else None,
    )
    parts: dict[tuple, dict[str, list[dict]]] = {}
    for (kind, t, presenter, _), chunk in zip(jobs, chunks, strict=True):
        parts.setdefault((kind, t), {}).setdefault(presenter, []).append(chunk)
    results = {key: {p: {k: np.concatenate([c[k] for c in cs]) for k in cs[0]}
                     for p, cs in by_presenter.items()}
               for key, by_presenter in parts.items()}
    validation = dominated_pick_rate(demo, front_kwargs(config.front),
                                     config.validation_screens, config.temperatures[0],
                                     config.seed)
    return {"results": results, "validation": validation, "p_stars": p_stars,
            "front_size": len(front_points), "floor": probe.front.min_separation}


def dominated_pick_rate(demo: np.ndarray, front_kwargs: dict, screens: int, temperature: float,
                        seed: int) -> dict[str, float]:
    """The paper's validation in simulation: dominated options are chosen less often.

    Each screen shows two random Pareto options and one random dominated reproduction (from
    random weights, normalized with the front's bounds); users with uniform random p* choose by
    the Luce rule. Returns the dominated option's pick rate, each Pareto position's pick rate,
    and a one-sided binomial test of the dominated rate against 1/3.
    """
    from prefenvs.elmap.front import pareto_front
    from prefenvs.elmap.objectives import objectives

    if screens == 0:
        return {}
    front = pareto_front(demo, **front_kwargs)
    rng = np.random.default_rng(seed + 1)
    w = 10.0 ** rng.uniform(-6, 6, (400, 5))
    f = objectives(demo, front.elastic_map.reproduce_many(w))
    fo = front.objectives[:, None, :]  # (M, 1, 3) against (1, P, 3)
    dominated = np.any(np.all(fo <= f[None], axis=2) & np.any(fo < f[None], axis=2), axis=0)
    bad = front.normalize(f[dominated])
    if len(bad) == 0:
        return {}
    picks = np.zeros(3)
    for s in range(screens):
        pareto = front.preference[rng.choice(len(front), 2, replace=False)]
        option = np.vstack([pareto, bad[rng.integers(len(bad))]])
        user = PreferenceSpaceUser(rng.uniform(0, 1, 3), temperature=temperature,
                                   seed=seed + s)
        picks[user.pick(option)] += 1
    test = stats.binomtest(int(picks[2]), screens, 1 / 3, alternative="less")
    return {"screens": screens, "dominated_rate": picks[2] / screens,
            "pareto_rate_a": picks[0] / screens, "pareto_rate_b": picks[1] / screens,
            "p_value": float(test.pvalue), "n_dominated_pool": int(len(bad))}


def run_recovery(config: RecoveryConfig, out_dir: Path, verbose: int = 1) -> Path:
    """Run the evaluation into a run folder (recovery.csv, digest.csv, figure, summary.md)."""
    from prefenvs.experiments.option_study.figures import plot_recovery

    out = start_run_folder(out_dir, config)
    data = preference_recovery(config, verbose)
    table = recovery_table(data["results"])
    text = recovery_markdown(config, table, data["validation"], data["front_size"],
                             data["floor"])
    write_text(out / "summary.md", text)
    write_csv(out / "recovery.csv", table)
    write_csv(out / "digest.csv", recovery_digest(table))
    plot_recovery(data["results"], out / "recovery.png")
    if verbose:
        print(text)
    return out


def recovery_table(results: dict[tuple, dict[str, dict[str, np.ndarray]]]) -> list[dict]:
    """Rows (user kind, temperature, presenter, execution, metric mean and CI half-width)."""
    rows = []
    for (kind, temperature), by_presenter in results.items():
        for presenter, res in by_presenter.items():
            stats_ = {k: mean_ci(v) for k, v in res.items()}
            for i in range(res["error"].shape[1]):
                row = {"user_kind": kind, "temperature": temperature, "presenter": presenter,
                       "execution": i + 1, "n": int(res["error"].shape[0])}
                for k, (m, h) in stats_.items():
                    row[k] = float(m[i])
                    row[f"{k}_ci95"] = float(h[i])
                rows.append(row)
    return rows


def read_recovery_table(path: str | Path) -> list[dict]:
    """The rows of a run's ``recovery.csv`` (:func:`recovery_table`), with their types."""
    from prefenvs.experiments.runs import read_csv_typed

    return read_csv_typed(path, ints={"execution", "n"}, text={"user_kind", "presenter"})


DIGEST_COLUMNS: dict[str, tuple[int, ...]] = {"error": (1, 2, 5), "error_front": (5,)}
"""The digest's metrics and the executions each is shown at."""


def recovery_digest(table: list[dict], columns: dict[str, tuple[int, ...]] | None = None
                    ) -> list[dict]:
    """One row per user kind and temperature: each presenter's mean metrics at a few executions.

    ``table``: :func:`recovery_table`'s rows; ``columns``: metric -> executions (default
    :data:`DIGEST_COLUMNS`). Columns: ``user_kind``, ``temperature``, then per metric, presenter
    and execution ``"{presenter} {metric} {execution}"`` (the mean over users; the CI
    half-widths stay in ``recovery.csv``). An execution the run did not reach is left out.
    """
    ran = {r["execution"] for r in table}
    presenters = list(dict.fromkeys(r["presenter"] for r in table))
    by = {(r["user_kind"], r["temperature"], r["presenter"], r["execution"]): r for r in table}
    rows = []
    for kind, temperature in dict.fromkeys((r["user_kind"], r["temperature"]) for r in table):
        row: dict = {"user_kind": kind, "temperature": temperature}
        for metric, executions in (columns or DIGEST_COLUMNS).items():
            for presenter in presenters:
                for e in (e for e in executions if e in ran):
                    row[f"{presenter} {metric} {e}"] = by[kind, temperature, presenter, e][metric]
        rows.append(row)
    return rows


def executions_to_match(table: list[dict], ours: str, baseline: str = "paper",
                        metric: str = "error") -> int | None:
    """First execution at which ``ours`` has a mean ``metric`` <= the baseline's final one.

    ``table`` holds the rows of one user kind and temperature.
    """
    base = [r for r in table if r["presenter"] == baseline]
    target = base[-1][metric]
    for r in table:
        if r["presenter"] == ours and r[metric] <= target:
            return int(r["execution"])
    return None


def _yes_no(flag: bool | None, rows: list[dict]) -> str:
    """Yes / no, or why it is untested (None: too few users for a CI)."""
    if flag is None:
        return too_small(min(r["n"] for r in rows), "users")
    return "yes" if flag else "no"


def goal_check(table: list[dict], ours: str, baseline: str = "paper",
               metric: str = "error") -> dict:
    """Whether ``ours`` meets issue 14's goal against ``baseline`` in one cell of the table.

    The goal: no worse than the baseline at every execution count (mean ``metric`` <= the
    baseline's, or within the two CIs' half-widths: ``tied``), and the baseline's final mean
    reached within 2 executions. ``never_significantly_worse`` is None when a CI is missing
    (fewer than :data:`~prefenvs.experiments.stats.MIN_N` users).
    """
    base = {r["execution"]: r for r in table if r["presenter"] == baseline}
    mine = {r["execution"]: r for r in table if r["presenter"] == ours}
    worse = [e for e in base if mine[e][metric] > base[e][metric]]
    significant = [e for e in worse if mine[e][metric] - base[e][metric]
                   > mine[e][f"{metric}_ci95"] + base[e][f"{metric}_ci95"]]
    k = executions_to_match(table, ours, baseline, metric)
    tested = all(np.isfinite(r[f"{metric}_ci95"]) for r in (*base.values(), *mine.values()))
    return {"never_worse": not worse,
            "never_significantly_worse": (not significant) if tested else None,
            "match_at": k, "match_within_2": k is not None and k <= 2}


def recovery_markdown(config: RecoveryConfig, table: list[dict], validation: dict,
                      front_size: int | None = None, floor: float | None = None) -> str:
    """The evaluation's summary as markdown."""
    lines = ["# Preference recovery", "",
             f"{config.n_users} simulated users per kind and temperature, "
             f"{config.executions} executions; mean ± 95% CI half-width. "
             f"Space: key points {config.space.key_points}, min_separation "
             f"{config.space.min_separation}"
             + (f" (front of {front_size} points, floor {floor:.3g})" if front_size else "")
             + ".",
             "error = ||p_i - p*||; error_front = ||p_i - the front point nearest p*|| (how far "
             "the estimate is from the best option the front offers); regret = ||executed - "
             "p*|| - min over the front.", ""]
    presenters = list(dict.fromkeys(r["presenter"] for r in table))
    lines += ["| user kind | τ | execution | "
              + " | ".join(f"{p} error | {p} error_front | {p} regret" for p in presenters)
              + " |", "|---|---|---|" + "---|" * (3 * len(presenters))]
    cells = {}
    for r in table:
        cells.setdefault((r["user_kind"], r["temperature"]), []).append(r)
    for (kind, t), rows in cells.items():
        by = {(r["presenter"], r["execution"]): r for r in rows}
        for e in sorted({r["execution"] for r in rows}):
            parts = []
            for p in presenters:
                r = by[(p, e)]
                parts += [with_ci(r[m], r[f"{m}_ci95"], r["n"], ".3f")
                          for m in ("error", "error_front", "regret")]
            lines.append(f"| {kind} | {t:g} | {e} | " + " | ".join(parts) + " |")
    if "paper" in presenters:
        lines += ["", "## Goal: no worse than paper at every execution, paper's final error "
                  "within 2 executions", "",
                  "| presenter | user kind | τ | metric | never worse | never significantly "
                  "worse | reaches paper's final at |", "|---|---|---|---|---|---|---|"]
        for p in presenters:
            if p == "paper":
                continue
            for (kind, t), rows in cells.items():
                for metric in ("error", "error_front", "regret"):
                    g = goal_check(rows, p, "paper", metric)
                    lines.append(f"| {p} | {kind} | {t:g} | {metric} | "
                                 f"{'yes' if g['never_worse'] else 'no'} | "
                                 f"{_yes_no(g['never_significantly_worse'], rows)} | "
                                 f"{g['match_at'] if g['match_at'] else 'never'} |")
    if validation:
        lines += ["", "## Validation: dominated options", "",
                  f"Over {validation['screens']} screens (two Pareto options, one dominated), "
                  f"the dominated option was picked {validation['dominated_rate']:.3f} of the "
                  f"time vs {validation['pareto_rate_a']:.3f} and "
                  f"{validation['pareto_rate_b']:.3f} for the Pareto options (binomial test "
                  f"against 1/3, one-sided p = {validation['p_value']:.2g})."]
    return "\n".join(lines) + "\n"
