"""The cup-and-ball study's configs: conditions, raters, comparisons, the sensitivity family."""

from __future__ import annotations

from typing import Any, Literal

import numpy as np
from pydantic import Field, model_validator

from agents.blackbox import PIBB, InteractionTimes, RandomOptimization
from oracles.protocols import METHODS
from oracles.simulated.cup_and_ball import TEACHERS
from prefenvs.experiments.claims import check_effects
from prefenvs.experiments.config import MAX_SEED, Seed, StrictModel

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
NEAR_MISS = "near_miss"
"""The start name of the recorded start (``prefenvs/assets/cup_and_ball_start.npz``)."""
METRICS = (("first_hit", "first hit [roll-out]"), ("hit_ratio", "hit ratio"),
           ("rollouts", "roll-outs"), ("interaction_time", "interaction time [s]"),
           ("replays_per_query", "replays per query (modelled)"))
"""Each metric of the summary and its axis label."""
LOWER_IS_BETTER = frozenset({"first_hit", "rollouts", "interaction_time"})
"""Metrics (:data:`METRICS`) for which a negative difference is the better one."""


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
    start: str = NEAR_MISS
    """Where both learners start: ``near_miss`` (the recorded start) or a name of the study's
    ``starts``."""

    @model_validator(mode="after")
    def _matching(self) -> StudyConditionConfig:
        need, has = LEARNERS[self.learner].query_kind, TEACHER_KINDS[self.teacher.name]
        if need != has:
            raise ValueError(
                f"learner {self.learner!r} asks {need} queries but teacher "
                f"{self.teacher.name!r} answers {has} queries"
            )
        return self


class ComparisonConfig(StrictModel):
    """Conditions ``a`` tested against conditions ``b``: a[i] pairs with b[i], run by run."""

    name: str = Field(min_length=1, pattern=r"^[A-Za-z0-9_.+-]+$")
    a: list[str] = Field(min_length=1)
    b: list[str] = Field(min_length=1)
    labels: list[str] | None = Field(None, min_length=2, max_length=2)
    """The two sides' names in tables (None: the condition's name for a one-condition side,
    else ``a`` and ``b``)."""

    @model_validator(mode="after")
    def _sides(self) -> ComparisonConfig:
        if len(self.a) != len(self.b):
            raise ValueError(f"comparison {self.name!r}: a and b pair position by position and "
                             f"must have as many conditions, got {len(self.a)} and {len(self.b)}")
        if set(self.a) & set(self.b):
            raise ValueError(f"comparison {self.name!r}: a condition on both sides: "
                             f"{sorted(set(self.a) & set(self.b))}")
        if self.labels is not None and self.labels[0] == self.labels[1]:
            raise ValueError(f"comparison {self.name!r}: the two labels must differ, got "
                             f"{self.labels}")
        return self

    @property
    def side_labels(self) -> tuple[str, str]:
        """The two sides' names in tables."""
        if self.labels is not None:
            return self.labels[0], self.labels[1]
        return (self.a[0] if len(self.a) == 1 else "a", self.b[0] if len(self.b) == 1 else "b")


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
    conditions: list[StudyConditionConfig] = Field(min_length=2)
    """The conditions; two unless ``comparisons`` says which are compared."""
    comparisons: list[ComparisonConfig] | None = None
    """What is tested against what (None: the first condition against the second, which needs
    exactly two conditions)."""
    starts: dict[str, list[float]] = {}
    """Named starts, 50 weights [rad] each (row-major 5 joints x 10 bases, as the env's
    action), for the conditions' ``start``."""
    effect_of_interest: dict[str, float] | None = None
    """The smallest difference that matters, per metric (keys of :data:`METRICS`, in its
    units: hit ratio, roll-outs, seconds), declared before the run: each comparison gets a
    verdict per metric given (``tests.csv``). None: the rank-sum tables only."""
    alpha: float = Field(0.05, gt=0, lt=1)
    """Level of the verdicts' tests."""

    @property
    def compared(self) -> list[ComparisonConfig]:
        """The comparisons (``comparisons``, else the first two conditions)."""
        if self.comparisons is not None:
            return list(self.comparisons)
        a, b = self.conditions[0].name, self.conditions[1].name
        return [ComparisonConfig(name=f"{a}-vs-{b}", a=[a], b=[b])]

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
        if self.comparisons is None and len(names) != 2:
            raise ValueError(f"{len(names)} conditions: name the comparisons (a list of "
                             "{name, a, b}); without them a study has exactly two conditions")
        for comp in self.comparisons or []:
            unknown = sorted(set(comp.a + comp.b) - set(names))
            if unknown:
                raise ValueError(f"comparison {comp.name!r} names unknown conditions {unknown}; "
                                 f"the conditions are {names}")
        if self.comparisons is not None:
            comps = [c.name for c in self.comparisons]
            if len(set(comps)) != len(comps) or not comps:
                raise ValueError(f"comparison names must be unique and at least one, got {comps}")
        for name, w in self.starts.items():
            if name == NEAR_MISS or not name or not all(ch.isalnum() or ch in "_-" for ch in name):
                raise ValueError(f"start names must be letters, digits, _ or - and not "
                                 f"{NEAR_MISS!r} (the recorded start), got {name!r}")
            v = np.asarray(w, dtype=float)
            if v.shape != (50,) or not np.all(np.isfinite(v)) or np.abs(v).max() > 3.0:
                raise ValueError(f"start {name!r} must be 50 finite weights in [-3, 3] rad, got "
                                 f"{v.size} values")
        for c in self.conditions:
            if c.start != NEAR_MISS and c.start not in self.starts:
                raise ValueError(f"condition {c.name!r} starts at {c.start!r}, which is neither "
                                 f"{NEAR_MISS!r} nor one of starts {sorted(self.starts)}")
        if self.effect_of_interest is not None:  # the metrics given are the ones tested
            self.effect_of_interest = check_effects(self.effect_of_interest,
                                                    [k for k, _ in METRICS], every=False)
        return self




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
