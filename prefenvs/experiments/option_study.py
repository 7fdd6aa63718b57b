"""Option-selection sessions with a teacher, and the preference-recovery evaluation.

- :func:`run_session` drives :class:`prefenvs.envs.option_selection.env.OptionSelectionEnv` with any
  :class:`oracles.ChoiceTeacher` (a simulated user, a person at the labelling page, a replay)
  and records the estimate after each execution.
- ``experiment: option_session`` (the main job, ``prefenvs demo``): one simulated user (p* near
  the front by default) or a person (``teacher: web|terminal``), both presenters, two tasks
  with the estimate carried over; labels go to the run's label store; the summary gives the
  error and the regret of the estimate.
- ``experiment: preference_recovery``: many simulated users with random p*, every presenter,
  estimate error and regret per execution with 95% confidence intervals, and the paper's
  validation that dominated options are picked less often than Pareto ones.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import Field, field_validator
from scipy import stats

from oracles.labels.recording import RecordingTeacher
from oracles.labels.store import LabelStore
from oracles.protocols import ChoiceTeacher
from oracles.simulated.preference_space import PreferenceSpaceUser
from prefenvs.elmap.keypoints import KeyPointSet
from prefenvs.elmap.separation import DEFAULT_MIN_POINTS, DEFAULT_MIN_SEPARATION
from prefenvs.envs.option_selection.env import OptionSelectionEnv, action_for
from prefenvs.experiments.config import DemoConfig, OptimizerConfig, Seed, StrictModel
from prefenvs.experiments.front import load_demo_source
from prefenvs.experiments.registry import register_experiment
from prefenvs.experiments.runs import (
    map_runs,
    start_run_folder,
    worker_count,
    write_csv,
    write_summary,
)
from prefenvs.experiments.stats import mean_ci, too_small, with_ci

PresenterName = Literal["paper", "infogain"]


# ------------------------------------------------------------------ sessions
@dataclass
class ExecutionRecord:
    """What happened at one execution of a session."""

    task: str
    """Task name."""
    execution: int
    """1-based execution count within the session."""
    executed: int
    """Front index of the executed option."""
    executed_point: np.ndarray
    """Its preference coordinates, shape (3,)."""
    estimate: np.ndarray
    """The estimate after this execution, shape (3,)."""
    shown: list[np.ndarray] = field(default_factory=list)
    """Front indices of every screen shown since the previous execution."""


def run_session(env: OptionSelectionEnv, teacher: ChoiceTeacher, *, seed: int | None = None,
                options: dict | None = None, max_steps: int = 1000) -> list[ExecutionRecord]:
    """Run one session (an episode) with a teacher answering every screen.

    Args:
        env: the option-selection environment (unwrapped or wrapped).
        teacher: answers each ``info["query"]`` (:class:`oracles.Choice`).
        seed: passed to ``reset`` (a seed forgets the estimate; see the env's reset).
        options: passed to ``reset`` (``demonstration``, ``task``, ``forget``).
        max_steps: guard against a teacher that only ever goes back.

    Returns:
        One :class:`ExecutionRecord` per execution.
    """
    obs, info = env.reset(seed=seed, options=options)
    records: list[ExecutionRecord] = []
    shown: list[np.ndarray] = [info["front_indices"]]
    for _ in range(max_steps):
        answer = teacher.choose(info["query"])
        obs, _, terminated, truncated, info = env.step(action_for(answer))
        if "executed" in info:
            front = env.unwrapped.front
            records.append(ExecutionRecord(
                task=info["task"], execution=len(records) + 1, executed=info["executed"],
                executed_point=front.preference[info["executed"]],
                estimate=np.asarray(info["estimate"]), shown=shown))
            shown = []
        shown.append(info["front_indices"])
        if terminated or truncated:
            return records
    raise RuntimeError(f"session did not end within {max_steps} steps")


# --------------------------------------------------------------- configs
class UserConfig(StrictModel):
    """A simulated preference-space user."""

    preference: list[float] | None = None
    """p* (3 values in [0, 1]); ``None`` draws it as ``kind`` says from ``seed``."""
    kind: Literal["near_front", "uniform"] = "near_front"
    """How an unset p* is drawn: ``near_front``, a random point of the first task's front plus
    Gaussian noise (``noise``), clipped to the cube (a user whom the options can satisfy);
    ``uniform``, uniform in the cube (often far from every option: the weak case)."""
    noise: float = Field(0.05, ge=0)
    """Std of ``near_front``'s noise (preference-space units)."""
    temperature: float = Field(0.05, gt=0)
    mode: Literal["luce", "nearest"] = "luce"
    shift: float = Field(0.0, ge=0)
    seed: Seed = 0

    @field_validator("preference")
    @classmethod
    def _in_cube(cls, v: list[float] | None) -> list[float] | None:
        if v is not None and (len(v) != 3 or any(not 0 <= x <= 1 for x in v)):
            raise ValueError(f"preference must be 3 values in [0, 1], got {v}")
        return v

    def make(self, front_points: np.ndarray) -> PreferenceSpaceUser:
        """The user this config describes; ``front_points`` (M, 3): the first task's front."""
        rng = np.random.default_rng(self.seed)
        p = (np.asarray(self.preference) if self.preference is not None
             else draw_preferences(self.kind, front_points, 1, self.noise, rng)[0])
        return PreferenceSpaceUser(p, temperature=self.temperature, mode=self.mode,
                                   shift=self.shift, seed=self.seed)


def _front_optimizer() -> OptimizerConfig:
    return OptimizerConfig(n_evals=1000, pop_size=100)


class SpaceConfig(StrictModel):
    """The preference space users choose in (see the option env's arguments)."""

    key_points: KeyPointSet = "paper"
    """``"paper"``: start, end and per-axis extrema (the paper's); ``"ends"``: start and end
    only (our departure)."""
    min_separation: float = Field(DEFAULT_MIN_SEPARATION, ge=0, le=1)
    """Floor of the visible difference between any two options (fraction of the extent);
    0 = the whole front, as the paper."""
    min_points: int = Field(DEFAULT_MIN_POINTS, ge=3, le=10_000)
    """Fewest front points the thinning keeps."""

    def env_kwargs(self) -> dict:
        """Keyword arguments of :class:`OptionSelectionEnv`."""
        return {"key_points": self.key_points, "min_separation": self.min_separation,
                "min_points": self.min_points}


class OptionSessionConfig(StrictModel):
    """The main job: a simulated user (or a person) teaches two tasks with each presenter."""

    experiment: Literal["option_session"] = "option_session"
    teacher: Literal["simulated", "web", "terminal"] = "simulated"
    """Who chooses the options: ``simulated``, the ``user`` below; ``web``, a person at the
    labelling page the run serves on its label store (the printed URL); ``terminal``, a person
    at this terminal. A person's p* is unknown, so the summary then has no error or regret."""
    labeller: str = ""
    """A person's labeller id: with ``web`` the printed URL carries it (``&labeller=``; ""
    lets the page ask), with ``terminal`` it is recorded (""  means ``terminal``)."""
    tasks: list[DemoConfig] = [DemoConfig(source="synthetic:reach"),
                               DemoConfig(source="synthetic:press")]
    presenters: list[PresenterName] = ["paper", "infogain"]
    executions: int = Field(5, ge=1, le=100)
    user: UserConfig = UserConfig()
    front: OptimizerConfig = Field(default_factory=_front_optimizer)
    space: SpaceConfig = SpaceConfig()
    seed: Seed = 0

    @field_validator("labeller")
    @classmethod
    def _labeller(cls, v: str) -> str:
        if v:
            from oracles.human.ids import check_labeller  # the page's rule for labeller ids

            check_labeller(v)
        return v


UserKind = Literal["on_front", "near_front", "uniform", "shifting"]
USER_KINDS: tuple[str, ...] = ("on_front", "near_front", "uniform", "shifting")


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


def _front_kwargs(opt: OptimizerConfig) -> dict:
    return {"n_evals": opt.n_evals, "pop_size": opt.pop_size, "algorithm": opt.algorithm,
            "seed": opt.seed, "log10_bounds": (opt.log10_low, opt.log10_high),
            "weight_scale": opt.weight_scale}


# ---------------------------------------------------------- main job
def run_option_sessions(config: OptionSessionConfig, out_dir: Path, verbose: int = 1) -> Path:
    """Run the main job; writes summary.md, sessions.csv, figures and labels.sqlite."""
    from tqdm.auto import tqdm

    from prefenvs.experiments.option_figures import plot_session
    from prefenvs.experiments.people import person_teacher

    out = start_run_folder(out_dir, config)
    demos = [load_demo_source(task) for task in config.tasks]
    rows, figures = [], []
    with LabelStore(out / "labels.sqlite") as store:
        page = (person_teacher("web", store, labeller=config.labeller)
                if config.teacher == "web" else None)
        bar = tqdm(total=len(config.presenters) * len(demos), desc="sessions",
                   disable=verbose < 1 or config.teacher != "simulated")
        for presenter in config.presenters:
            env = OptionSelectionEnv(demos[0], presenter=presenter,
                                     executions=config.executions,
                                     front_kwargs=_front_kwargs(config.front),
                                     **config.space.env_kwargs())
            user: PreferenceSpaceUser | None = None
            if config.teacher == "simulated":
                env.reset(seed=config.seed)  # the first task's front, for a user near it
                user = config.user.make(env.unwrapped.front.preference)
                teacher: ChoiceTeacher = RecordingTeacher(
                    user, store, teacher_id=f"simulated-user/{presenter}", session=presenter)
            elif page is not None:
                page.session = presenter
                teacher = page
            else:
                teacher = person_teacher("terminal", store, labeller=config.labeller,
                                         session=presenter)
            for t, (task, demo) in enumerate(zip(config.tasks, demos, strict=True)):
                if t > 0 and user is not None:
                    user.new_task()
                records = run_session(
                    env, teacher, seed=config.seed if t == 0 else None,
                    options={"demonstration": demo, "task": task.source, "forget": t == 0})
                front = env.unwrapped.front
                truth = None if user is None else user.preference
                for r in records:
                    rows.append({"presenter": presenter, "task": r.task,
                                 "execution": r.execution, "executed": r.executed,
                                 **session_scores(front.preference, r.estimate, truth),
                                 **{f"estimate_{k}": float(v) for k, v in
                                    zip("xyz", r.estimate, strict=True)},
                                 **({} if truth is None else
                                    {f"truth_{k}": float(v) for k, v in
                                     zip("xyz", truth, strict=True)})})
                figures.append(plot_session(front, records, truth,
                                            out / f"session_{presenter}_{t}.png",
                                            title=f"{presenter} presenter, task {task.source}"))
                bar.update()
        bar.close()
        if page is not None:
            page.close()
        n_labels = len(store)
        n_labellers = len(store.teachers())
    write_csv(out / "sessions.csv", rows)
    _write_session_summary(config, rows, n_labels, n_labellers, figures, out / "summary.md")
    if verbose:
        print(f"sessions done; results in {out}")
    return out


def session_scores(front_points: np.ndarray, estimate: np.ndarray,
                   truth: np.ndarray | None) -> dict[str, float]:
    """The summary's scores of one estimate (preference-space distances, unitless).

    Args:
        front_points: the task front's preference coordinates, (M, 3).
        estimate: the estimate, (3,).
        truth: the user's p*, (3,); None for a person (p* unknown: no scores).

    Returns:
        ``error`` = ||estimate - p*|| and ``regret`` = the distance from the front point the
        estimate selects (the one nearest it) to the user's best front point (the one nearest
        p*): 0 when the estimate already picks what the user would; ``selected`` and ``best``
        are those points' front indices. Empty for ``truth`` None.
    """
    if truth is None:
        return {}
    selected = int(np.argmin(np.linalg.norm(front_points - estimate, axis=1)))
    best = int(np.argmin(np.linalg.norm(front_points - truth, axis=1)))
    return {"error": float(np.linalg.norm(estimate - truth)),
            "regret": float(np.linalg.norm(front_points[selected] - front_points[best])),
            "selected": selected, "best": best}


def _write_session_summary(config: OptionSessionConfig, rows: list[dict], n_labels: int,
                           n_labellers: int, figures: list[Path], path: Path) -> None:
    if config.teacher == "simulated":
        who = (f"A simulated user (Luce temperature {config.user.temperature}, p* "
               + ("set in the config" if config.user.preference is not None else
                  f"drawn {config.user.kind.replace('_', ' ')}") + ")")
    else:
        place = "at the labelling page" if config.teacher == "web" else "at the terminal"
        who = (f"A person {place} ({n_labellers} labeller id"
               f"{'s' if n_labellers != 1 else ''})")
    lines = ["# Option-selection sessions", "",
             f"{who} teaches {len(config.tasks)} tasks in turn with each presenter; the "
             f"estimate carries over between tasks. {n_labels} answers are in "
             "`labels.sqlite`.", ""]
    if config.teacher == "simulated":
        lines += ["error = ||estimate - p*||; regret = distance from the front point the "
                  "estimate selects (nearest it) to the user's best front point (nearest p*); "
                  "preference-space units (the cube's diagonal is 1.73).", "",
                  "| presenter | task | execution | estimate | truth p* | error | regret |",
                  "|---|---|---|---|---|---|---|"]
    else:
        lines += ["| presenter | task | execution | estimate | executed option |",
                  "|---|---|---|---|---|"]
    for r in rows:
        est = ", ".join(f"{r[f'estimate_{k}']:.3f}" for k in "xyz")
        head = f"| {r['presenter']} | {r['task']} | {r['execution']} | ({est}) | "
        if "error" in r:
            tru = ", ".join(f"{r[f'truth_{k}']:.3f}" for k in "xyz")
            lines.append(f"{head}({tru}) | {r['error']:.3f} | {r['regret']:.3f} |")
        else:
            lines.append(f"{head}{r['executed']} |")
    lines += ["", "## Figures", ""] + [f"![{f.stem}]({f.name})" for f in figures] + [""]
    write_summary(path, lines)


# ------------------------------------------------- preference recovery
def draw_preferences(kind: str, front_points: np.ndarray, n_users: int, noise: float,
                     rng: np.random.Generator) -> np.ndarray:
    """p* of ``n_users`` users of one kind, shape (n_users, 3), in the unit cube.

    Args:
        kind: one of :data:`USER_KINDS` (``shifting`` starts on the front).
        front_points: the preference coordinates of the front the users choose in, (M, 3).
        n_users: how many.
        noise: std of the Gaussian added for ``near_front``.
        rng: the generator.
    """
    if kind == "uniform":
        return rng.uniform(0, 1, (n_users, 3))
    on = front_points[rng.integers(len(front_points), size=n_users)]
    if kind == "near_front":
        return np.clip(on + rng.normal(0, noise, on.shape), 0.0, 1.0)
    if kind in ("on_front", "shifting"):
        return on
    raise ValueError(f"user kind must be one of {USER_KINDS}, got {kind!r}")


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
    env_kwargs = {"front_kwargs": _front_kwargs(config.front), **config.space.env_kwargs()}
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
    validation = dominated_pick_rate(demo, _front_kwargs(config.front),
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
    """Run the evaluation into a run folder (recovery.csv, figure, summary.md)."""
    from prefenvs.experiments.option_figures import plot_recovery

    out = start_run_folder(out_dir, config)
    data = preference_recovery(config, verbose)
    table = recovery_table(data["results"])
    text = recovery_markdown(config, table, data["validation"], data["front_size"],
                             data["floor"])
    (out / "summary.md").write_text(text)
    write_csv(out / "recovery.csv", table)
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
             "error = ||p_i - p*||; error_front = distance to the front point nearest p* "
             "(the reachable floor); regret = ||executed - p*|| - min over the front.", ""]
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


register_experiment("option_session", OptionSessionConfig, run_option_sessions,
                    "a simulated user teaches option selection on two tasks (the main job)")
register_experiment("preference_recovery", RecoveryConfig, run_recovery,
                    "preference recovery of every presenter over many simulated users")
