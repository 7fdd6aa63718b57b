"""Option-selection sessions with a teacher (the ``option_session`` kind).

- :func:`run_session` drives :class:`prefenvs.envs.option_selection.env.OptionSelectionEnv` with any
  :class:`oracles.ChoiceTeacher` (a simulated user, a person at the labelling page, a replay)
  and records the estimate after each execution.
- ``experiment: option_session`` (the main job, ``prefenvs demo``): one simulated user (p* near
  the front by default) or a person (``teacher: web|terminal``), both presenters, two tasks
  with the estimate carried over; labels go to the run's label store; the summary gives the
  error and the regret of the estimate.
- ``experiment: preference_recovery``: :mod:`prefenvs.experiments.option_study.recovery`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import Field, field_validator, model_validator

from oracles.labels.recording import RecordingTeacher
from oracles.labels.store import LabelStore
from oracles.protocols import ChoiceTeacher
from oracles.simulated.preference_space import PreferenceSpaceUser
from prefenvs.elmap.front import ParetoFront, check_front
from prefenvs.elmap.keypoints import KeyPointSet
from prefenvs.elmap.separation import DEFAULT_MIN_POINTS, DEFAULT_MIN_SEPARATION
from prefenvs.envs.option_selection.env import OptionSelectionEnv, action_for
from prefenvs.experiments.common.demos import (
    DemoConfig,
    OptimizerConfig,
    front_kwargs,
    load_demo_source,
)
from prefenvs.experiments.config import Seed, StrictModel
from prefenvs.experiments.runs import (
    check_store_path,
    start_run_folder,
    write_csv,
    write_summary,
)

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
    option: int | None = None
    """The executed option's number on the screen it was chosen from, 1..k as the person saw
    it (None where unknown)."""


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
                estimate=np.asarray(info["estimate"]), shown=shown, option=answer.index + 1))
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


class TaskConfig(DemoConfig):
    """One task of a session: a demonstration (as ``demo`` sections) and, optionally, its front."""

    source: str | None = "synthetic:reach"
    """As in :class:`~prefenvs.experiments.common.demos.DemoConfig`; ``None`` (the default
    when ``front`` is given) takes the front file's demonstration."""
    front: str | None = None
    """A precomputed front of this task's demonstration, used instead of computing one: the
    ``front.npz`` of a ``prefenvs front`` (or ``experiment: front``) run folder. Checked when
    the config is read: its format and objectives, no NaN, and that it was built for this
    task's demonstration (with a ``source``, the same points); it is thinned to
    ``space.min_separation`` as a computed front is."""

    @model_validator(mode="before")
    @classmethod
    def _front_brings_its_demonstration(cls, data):
        if isinstance(data, dict) and data.get("front") is not None and "source" not in data:
            data = {**data, "source": None}
        return data

    @model_validator(mode="after")
    def _front_matches(self) -> TaskConfig:
        if self.source is None and self.front is None:
            raise ValueError("source must name a demonstration when no front file is given")
        if self.front is not None:
            front = ParetoFront.load(self.front)  # format, objectives, NaN: naming the file
            if self.source is not None:
                try:
                    check_front(front, load_demo_source(self))
                except ValueError as err:
                    raise ValueError(f"front {self.front} does not belong to source "
                                     f"{self.source} (n={self.n}): {err}") from None
        return self

    def load(self) -> tuple[np.ndarray, ParetoFront | None]:
        """The task's demonstration (n, d) and its precomputed front (None: none given)."""
        front = None if self.front is None else ParetoFront.load(self.front)
        demo = front.demo if self.source is None else load_demo_source(self)
        return demo, front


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
    tasks: list[TaskConfig] = [TaskConfig(source="synthetic:reach"),
                               TaskConfig(source="synthetic:press")]
    """The tasks in order, the estimate carried over; each a demonstration and optionally
    its precomputed ``front`` file."""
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


# ---------------------------------------------------------- main job
def run_option_sessions(config: OptionSessionConfig, out_dir: Path, verbose: int = 1) -> Path:
    """Run the main job; writes summary.md, sessions.csv, figures and labels.sqlite."""
    from tqdm.auto import tqdm

    from prefenvs.experiments.common.people import person_teacher
    from prefenvs.experiments.option_study.figures import plot_session

    out = start_run_folder(out_dir, config)
    # each task's front (from its file, else computed) thinned once, for every presenter
    demos, fronts = [], []
    for task in config.tasks:
        demo, front = task.load()
        probe = OptionSelectionEnv(demo, front=front, front_kwargs=front_kwargs(config.front),
                                   **config.space.env_kwargs())
        demos.append(demo)
        fronts.append(probe.front_for(demo))
    rows, figures = [], []
    with LabelStore(check_store_path(out / "labels.sqlite")) as store:
        page = (person_teacher("web", store, labeller=config.labeller)
                if config.teacher == "web" else None)
        bar = tqdm(total=len(config.presenters) * len(demos), desc="sessions",
                   disable=verbose < 1 or config.teacher != "simulated")
        for presenter in config.presenters:
            env = OptionSelectionEnv(demos[0], presenter=presenter,
                                     executions=config.executions, front=fronts[0],
                                     front_kwargs=front_kwargs(config.front),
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
                    options={"demonstration": demo, "front": fronts[t],
                             "task": task.source or task.front, "forget": t == 0})
                front = env.unwrapped.front
                truth = None if user is None else user.preference
                for r in records:
                    rows.append({"presenter": presenter, "task": r.task,
                                 "execution": r.execution, "executed": r.executed,
                                 "option": r.option,
                                 **session_scores(front.preference, r.estimate, truth),
                                 **{f"estimate_{k}": float(v) for k, v in
                                    zip("xyz", r.estimate, strict=True)},
                                 **({} if truth is None else
                                    {f"truth_{k}": float(v) for k, v in
                                     zip("xyz", truth, strict=True)})})
                figures.append(plot_session(
                    front, records, truth, out / f"session_{presenter}_{t}.png",
                    title=f"{presenter} presenter, task {task.source or task.front}"))
                bar.update()
        bar.close()
        if page is not None:
            page.close()
        n_labels = len(store)
        n_labellers = len(store.teachers())
    write_csv(out / "sessions.csv", rows)
    _write_session_summary(config, rows, n_labels, n_labellers, figures, out / "summary.md")
    if verbose:
        print("sessions done")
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


def _executed(row: dict) -> str:
    """``"option 2 (front point 7)"``: what the person chose, as they saw it numbered."""
    if row.get("option") is None:
        return f"front point {row['executed']}"
    return f"option {row['option']} (front point {row['executed']})"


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
        lines += ["executed option: its number on the screen the person chose it from (1 = "
                  "the first shown), and its point on the front.", "",
                  "| presenter | task | execution | estimate | executed option |",
                  "|---|---|---|---|---|"]
    for r in rows:
        est = ", ".join(f"{r[f'estimate_{k}']:.3f}" for k in "xyz")
        head = f"| {r['presenter']} | {r['task']} | {r['execution']} | ({est}) | "
        if "error" in r:
            tru = ", ".join(f"{r[f'truth_{k}']:.3f}" for k in "xyz")
            lines.append(f"{head}({tru}) | {r['error']:.3f} | {r['regret']:.3f} |")
        else:
            lines.append(f"{head}{_executed(r)} |")
    lines += ["", "## Figures", ""] + [f"![{f.stem}]({f.name})" for f in figures] + [""]
    write_summary(path, lines)


# ------------------------------------------------- simulated users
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
