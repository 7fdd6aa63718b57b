"""The ``feedback_kinds`` config: tasks, kinds, the answer and person-minute ladders, learner."""

from __future__ import annotations

import math
from typing import Annotated, Any, ClassVar, Literal

from pydantic import Field, model_validator

from agents.common.kinds import LABEL_KINDS, LabelKind
from prefenvs.experiments.claims import (
    ReplicationSettings,
    check_effects,
    migrate_equivalence_bound,
)
from prefenvs.experiments.common.person_time import (
    KindTimes,
)
from prefenvs.experiments.common.settings import (
    PebbleSettings,
    PpoSettings,
    SacSettings,
    ScriptedTeacherConfig,
)
from prefenvs.experiments.config import Seed, StrictModel, check_env_id
from prefenvs.experiments.guards import (
    NORMALIZER_MARGIN,
    RoundSchedule,
    warn_short_budget,
)

Kind = LabelKind
KINDS: tuple[str, ...] = LABEL_KINDS
"""Feedback kinds the experiment compares (``text`` on multi-objective tasks only)."""
METRICS = ("queries", "labels", "person_seconds", "eval_return", "normalized_return")


class FeedbackTaskConfig(StrictModel):
    """One task of the experiment."""

    env_id: str
    """A gymnasium id, or a multi-objective one (then ``weights`` are required)."""
    weights: list[float] | None = None
    """Hidden weights w of a multi-objective task: the reward is w·r (every kind's teacher)."""
    env_kwargs: dict[str, Any] = {}
    env_imports: list[str] = []
    rating_range: list[float] | None = Field(None, min_length=2, max_length=2)
    """(lowest, highest) reward per step, the ends of the rating scale; None: the teacher's
    adaptive scale (the returns seen so far)."""
    seconds_per_step: float | None = Field(None, gt=0)
    """Seconds a person watches per env step; None: the env's ``dt`` (else 0.05)."""
    max_return: float | None = None
    """The task's best return where it is known (CartPole-v1: 500). Set, returns are
    normalized against it, (R - R_random) / (max_return - R_random), and no true-reward
    baseline (``sac``) is trained: a ceiling does not vary from seed to seed as a baseline
    learner does. None: the mean true-reward baseline's return is the normalizer."""


class FeedbackKindsConfig(StrictModel):
    """Tasks x kinds x budgets x seeds, one SAC and env-step budget."""

    growable_lists: ClassVar[tuple[str, ...]] = ("seeds", "budgets", "minutes", "kinds")
    """Lists a resumed run may grow (:func:`prefenvs.experiments.runs.claim_run_folder`):
    each run is one (task, kind, budget, seed), so added ones run and the earlier ones stay."""

    experiment: Literal["feedback_kinds"] = "feedback_kinds"
    tasks: list[FeedbackTaskConfig] = Field(min_length=1)
    kinds: list[Kind] = list(KINDS)
    budgets: list[int] = Field([20, 60], min_length=1)
    """Queries per run (the ladder)."""
    minutes: list[Annotated[int, Field(ge=1)]] = Field([], max_length=100)
    """A second ladder, of modelled person-minutes (:class:`KindTimes`): at each rung every
    kind gets the answers that fill it (:func:`answers_for_minutes`), so the kinds are compared
    at equal person-time as well as at equal answers. Empty: none."""
    rounds: int = Field(4, ge=1)
    """Feedback rounds a budget is spread over (``reward_batch = ceil(budget / rounds)``, the
    last round asks the rest, so the whole budget is asked)."""
    seeds: list[Seed] = Field([0, 1, 2], min_length=1, max_length=1000)
    total_timesteps: int = Field(3000, ge=1)
    feedback_k: int = Field(4, ge=2, le=6)
    rating_classes: int = Field(5, ge=2)
    teacher: ScriptedTeacherConfig = ScriptedTeacherConfig()
    answered_by: Literal["scripted", "web", "terminal"] = "scripted"
    """Who answers: ``scripted``, the teacher above (and MOSAIC's multi-objective teacher for
    text); ``web``, people at the labelling page, which the run serves on its label store
    (the printed URL); ``terminal``, a person at this terminal (``labeller``). People answer
    every kind's segment queries as clips; their runs go one at a time (``workers`` 1)."""
    labeller: str = "terminal"
    """The terminal person's labeller id (recorded as ``human:<labeller>``); with ``web``, set
    it to print the page's URL with ``&labeller=`` (unset, the page asks for an id)."""
    pebble: PebbleSettings = PebbleSettings()
    """PEBBLE's settings; ``max_feedback`` and ``reward_batch`` come from each budget."""
    learner: Literal["pebble", "prefppo"] = "pebble"
    """Who learns from the segment kinds: :class:`agents.PEBBLE` (with ``sac``) or
    :class:`agents.PrefPPO` (with ``ppo``; the ``sac`` kind then runs PPO on the true reward)."""
    ppo: PpoSettings = PpoSettings()
    sac: SacSettings = SacSettings()
    times: KindTimes = KindTimes()
    eval_episodes: int = Field(5, ge=1)
    normalizer_margin: float = Field(NORMALIZER_MARGIN, ge=0)
    """How clearly the normalizer must beat random actions: R_ref - R_random at least this
    fraction of max(abs(R_ref), abs(R_random)) per task (R_ref the true-reward baseline's mean
    return, or ``max_return``). Below it the task's ``normalized_return`` is NaN and
    ``summary.md`` names the task and both returns, instead of a sign-flipped number (a
    baseline worse than random) or noise scaled up (one barely better). The default, 0.1,
    is about the standard error of a 5-episode mean of random Pendulum returns, relative to
    that mean (:data:`prefenvs.experiments.guards.NORMALIZER_MARGIN`). 0 only checks the sign."""
    workers: int | None = Field(None, ge=1)
    torch_threads: int = Field(1, ge=1)
    checkpoint_rounds: int = Field(1, ge=1)
    effect_of_interest: dict[str, float] = {"normalized_return": 0.1}
    """The smallest paired difference in normalized return that matters, declared before the
    run (TOST bound of ``tests.csv``, recorded in its ``bound`` column). 0.1 is a tenth of
    the way from random to the true-reward learner: less than the seed-to-seed spread of
    one learner at these budgets, and no reason to prefer one kind of answer. A difference
    the data show smaller is ``negligible`` or ``equivalent``, never ``better``. (The old key
    ``equivalence_bound`` gives the same value.)"""
    replication: ReplicationSettings | None = None
    """Held-out seeds declared before the run: they run into ``replication/`` after the
    primary run and every claim is checked there (``replication_claims.csv``)."""

    @model_validator(mode="before")
    @classmethod
    def _old_bound(cls, data: Any) -> Any:
        return migrate_equivalence_bound(data, ("normalized_return",))

    @property
    def bound(self) -> float:
        """The smallest difference of interest in normalized return."""
        return self.effect_of_interest["normalized_return"]

    @model_validator(mode="after")
    def _check(self) -> FeedbackKindsConfig:
        self.effect_of_interest = check_effects(self.effect_of_interest, ("normalized_return",))
        if self.replication is not None:
            if self.replication.pool_seeds is not None:
                raise ValueError("replication.pool_seeds: feedback_kinds draws no segment "
                                 "pools; give held-out seeds only")
            self.replication.check_disjoint(self.seeds)
        if self.answered_by == "terminal" or (self.answered_by == "web"
                                              and "labeller" in self.model_fields_set):
            from oracles.human.ids import check_labeller  # the page's rule for labeller ids

            check_labeller(self.labeller)
        if self.answered_by != "scripted" and self.workers not in (None, 1):
            raise ValueError(f"people answer one run at a time: answered_by "
                             f"{self.answered_by!r} needs workers 1, got {self.workers}")
        if self.learner == "prefppo" and "text" in self.kinds:
            raise ValueError("kind 'text' is MOSAIC's (SAC-based); learner 'prefppo' takes "
                             "comparison, rating, choice, ranking and sac")
        for task in self.tasks:
            if task.weights is None:
                check_env_id(task.env_id, task.env_imports)
        for b in self.budgets:
            if b < self.rounds:
                raise ValueError(f"every budget must be >= rounds ({self.rounds}), got {b}")
        kinds = [k for k in self.kinds if k != "text" or any(t.weights for t in self.tasks)]
        for b in self.budgets if kinds else []:  # the minutes ladder: run_feedback_kinds
            self.warn_short_budget(f"kinds {kinds}", b)
        return self

    def round_schedule(self) -> RoundSchedule:
        """When the learner (``learner``) holds feedback rounds, at the earliest."""
        return RoundSchedule.for_learner(self.learner, self.pebble, self.sac, self.ppo)

    def warn_short_budget(self, kinds: str, answers: int) -> bool:
        """Warn if the env steps hold too few rounds to ask ``answers`` queries of ``kinds``.

        Each budget is asked in ``rounds`` rounds of ceil(answers / rounds) queries
        (:func:`prefenvs.experiments.guards.warn_short_budget`); returns whether it warned.
        """
        batch = math.ceil(answers / self.rounds)
        return warn_short_budget(
            f"feedback_kinds: {kinds} at budget {answers} (rounds {self.rounds}, reward_batch "
            f"ceil({answers} / {self.rounds}) = {batch}, learner {self.learner})",
            answers, batch, self.total_timesteps, self.round_schedule())
