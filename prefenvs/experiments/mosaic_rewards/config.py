"""The ``mosaic_rewards`` experiment's config and the analysis it declares before it runs.

Tasks (multi-objective ids with the hidden w), teachers, conditions, budgets, the fit, the
smallest differences of interest, the Holm family, the pools and the replication.
:mod:`prefenvs.experiments.mosaic_rewards` says what a run does.
"""

from __future__ import annotations

from typing import Any, Literal

from pydantic import Field, model_validator

from prefenvs.experiments.claims import ReplicationSettings, check_effects
from prefenvs.experiments.common.person_time import KindTimes
from prefenvs.experiments.common.pool_cells import PoolSeedsMixin
from prefenvs.experiments.common.reward_fit import RewardSettings
from prefenvs.experiments.common.segment_pools import BehaviourConfig, PoolSettings
from prefenvs.experiments.config import Seed, StrictModel

__all__ = ["CONDITIONS", "CONTRASTS", "Condition", "LADDER_FIT", "METRICS",
           "MosaicRewardsConfig", "MosaicTaskConfig", "TEACHERS", "TeacherName"]

Condition = Literal["preference", "mosaic_no_highlights", "mosaic", "oracle_weights",
                    "uniform_weights", "no_inheritance", "fitted_weights", "mu_weights"]
CONDITIONS: tuple[str, ...] = ("preference", "mosaic_no_highlights", "mosaic", "oracle_weights",
                               "uniform_weights", "no_inheritance", "fitted_weights",
                               "mu_weights")
"""The conditions, each a reward fitted to the same answers:

- ``preference``: one ensemble (PEBBLE's) on the answers' overall label μ (w·r);
- ``mosaic_no_highlights``: MOSAIC's per-objective ensembles (per-objective labels, μ
  inherited where an objective has none) combined with Ω_w from the text;
- ``mosaic``: the same with the highlight term;
- ``oracle_weights``: ``mosaic_no_highlights``'s ensembles combined with the true importances
  |w| / Σ|w| (the models measure goodness sign(w_i) r_i, so |w| is the true w in their
  coordinates);
- ``uniform_weights``: the same ensembles with Ω_w = 1/k;
- ``no_inheritance``: MOSAIC without μ inheritance (objectives without a label are left out of
  that pair), Ω_w from the text; fitted only under a teacher with ``mention="reasons"``
  (under "all" every objective of w_i != 0 has a label, nothing is inherited and the fit
  would repeat ``mosaic_no_highlights``'s exactly);
- ``fitted_weights`` (diagnostic bound): the same ensembles as ``mosaic_no_highlights``
  combined with the non-negative least-squares weights that best fit the *training* pool's
  true w·r returns: no estimate of Ω_w can do better with these per-objective models, so a
  gap left here is in the per-objective rewards, a gap closed here but not by
  ``oracle_weights`` is in their scales;
- ``mu_weights`` (a departure, not the paper's): the same ensembles combined with the
  non-negative weights that maximize the Bradley-Terry likelihood of the answers' own overall
  labels μ given the objectives' predicted return differences (uses only the answers: what a
  learner could do to put the objectives on one scale)."""

TeacherName = Literal["oracle", "noisy", "mistake", "mistake_highlights", "reasons"]
TEACHERS: dict[str, dict[str, Any]] = {
    "oracle": {"mention": "all"},
    "noisy": {"beta": 1.0, "mention": "all"},
    "mistake": {"eps_mistake": 0.1, "mention": "all"},
    "mistake_highlights": {"eps_mistake": 0.1, "highlights_follow": "labels", "mention": "all"},
    "reasons": {"mention": "reasons"},
}
"""Teacher name -> the :class:`oracles.MultiObjectiveTeacher` arguments it sets: the rational
one; B-Pref's stochastic one (beta 1); B-Pref's mistake one (every strict label, the overall
one and each per-objective one independently, flipped with probability 0.1, B-Pref's ε, its
highlights from the true returns); the same mistake teacher whose highlights follow its
labels as given (``highlights_follow="labels"``: a flipped objective's highlights point the
wrong way too, so no channel is free of mistakes); and the rational one labelling only the
objectives its reasons name (``mention="reasons"``, where μ inheritance acts; with "all" every
objective of w_i != 0 has a label and ``no_inheritance`` equals ``mosaic_no_highlights``)."""

METRICS: tuple[str, ...] = ("spearman", "pair_accuracy", "epic")
"""The scores of a combined reward on the held-out pool (EPIC needs the true reward as a
function of transitions; none of the multi-objective tasks has one, so it stays empty)."""

CONTRASTS: tuple[tuple[str, str], ...] = (
    ("mosaic_no_highlights", "preference"), ("mosaic", "preference"),
    ("oracle_weights", "preference"), ("uniform_weights", "preference"),
    ("no_inheritance", "preference"), ("fitted_weights", "preference"),
    ("mosaic", "mosaic_no_highlights"), ("oracle_weights", "mosaic_no_highlights"),
    ("no_inheritance", "mosaic_no_highlights"), ("fitted_weights", "oracle_weights"),
    ("mu_weights", "preference"), ("mu_weights", "mosaic_no_highlights"))
"""(condition, baseline) pairs tested, paired by seed: each against Preference (does it beat
one reward from preferences?), the highlight term, the weight estimate (oracle against text
Ω_w), μ inheritance, the scale question (fitted against oracle weights) and weights fitted
to the answers' μ."""


LADDER_FIT = RewardSettings(n_members=3, hidden=[32, 32], batch_size=64, max_epochs=50,
                            max_minibatches=60)
"""The default fit: the reward-learning ladder's (``configs/reward_learning_ladder.yaml``), not
MOSAIC's learner defaults, so that the two tier-1 experiments are comparable."""


class MosaicTaskConfig(StrictModel):
    """One multi-objective task: its env, the hidden w and the behaviours of its pool."""

    env_id: str
    weights: list[float] = Field(min_length=1)
    """Hidden weights w: the true reward is w·r (any sign; negative: less is better)."""
    env_kwargs: dict[str, Any] = {}
    env_imports: list[str] = []
    behaviours: list[BehaviourConfig] = Field(min_length=1)
    seconds_per_step: float | None = Field(None, gt=0)
    """Seconds a person watches per env step; None: the env's ``dt`` (else 0.05)."""


class MosaicSettings(StrictModel):
    """MOSAIC's highlight settings (:class:`agents.MOSAIC`'s arguments of the same names)."""

    highlight_lambda: float = Field(0.9, ge=0, le=1)
    highlight_len: int = Field(10, ge=1)
    highlight_weight: float = Field(1.0, ge=0)


class TeacherSettings(StrictModel):
    """:class:`oracles.MultiObjectiveTeacher`'s settings shared by every teacher name."""

    highlight_len: int = Field(10, ge=1)
    highlight_fraction: float = Field(0.25, ge=0, le=1)
    max_reasons: int = Field(2, ge=1)


class MosaicRewardsConfig(PoolSeedsMixin, StrictModel):
    """Tasks x teachers x seeds; every condition fitted at every budget of both ladders."""

    experiment: Literal["mosaic_rewards"] = "mosaic_rewards"
    tasks: list[MosaicTaskConfig] = Field(min_length=1)
    teachers: list[TeacherName] = Field(["oracle", "noisy", "reasons"], min_length=1)
    conditions: list[Condition] = Field(list(CONDITIONS), min_length=2)
    budgets: list[int] = Field([10, 30, 100], min_length=1)
    """Answers per fit (the label ladder: every condition gets the same answers)."""
    person_minutes: list[float] = [10.0]
    """Modelled labelling minutes (the equal-time ladder): Preference gets floor(60 m / s) of
    clicked comparisons, every MOSAIC condition floor(60 m / s) of explained ones (a
    comparison plus ``times.typing``), both prefixes of the same answers."""
    seeds: list[Seed] = Field(list(range(20)), min_length=1, max_length=1000)
    pool_seeds: list[Seed] = Field([0, 1], min_length=1)
    """Pools the seeds' cells are drawn over: seed i-th uses ``pool_seeds[i % len]``."""
    pool: PoolSettings = PoolSettings(segments_per_behaviour=100, heldout_per_behaviour=50)
    fit: RewardSettings = LADDER_FIT
    """Every ensemble's size and bounded fit (Preference's and each objective's, through
    MOSAIC's ``reward_*`` arguments; ``reward_update="bounded"``): no validation split."""
    mosaic: MosaicSettings = MosaicSettings()
    teacher: TeacherSettings = TeacherSettings()
    times: KindTimes = KindTimes()
    alpha: float = Field(0.05, gt=0, lt=1)
    effect_of_interest: dict[str, float] = dict.fromkeys(METRICS, 0.05)
    """The smallest paired difference that matters, per metric, declared before the run (the
    ladder's 0.05)."""
    family: list[Literal["spearman", "pair_accuracy", "epic"]] = Field(["spearman"],
                                                                       min_length=1)
    """Metrics whose tests form the one Holm family (every task, teacher, ladder, budget and
    contrast); the others are secondary, Holm within each metric."""
    replication: ReplicationSettings | None = None
    """Held-out seeds and pool seeds no claim is made on; run into ``replication/``."""
    cache_dir: str | None = None
    workers: int | None = Field(None, ge=1)
    torch_threads: int = Field(1, ge=1)

    @model_validator(mode="after")
    def _check(self) -> MosaicRewardsConfig:
        self.effect_of_interest = check_effects(self.effect_of_interest, METRICS)
        if "preference" not in self.conditions:
            raise ValueError("conditions must include 'preference' (the baseline of the tests)")
        needs = dict.fromkeys(("oracle_weights", "uniform_weights", "fitted_weights",
                               "mu_weights"), "mosaic_no_highlights")
        for cond, base in needs.items():
            if cond in self.conditions and base not in self.conditions:
                raise ValueError(f"condition {cond!r} reuses {base!r}'s ensembles: list both")
        if self.fit.max_minibatches is None or self.fit.validation_fraction > 0:
            raise ValueError("fit.max_minibatches must be set and fit.validation_fraction 0: "
                             f"MOSAIC's bounded fit has no split, got {self.fit.max_minibatches} "
                             f"and {self.fit.validation_fraction}")
        if len(set(self.seeds)) != len(self.seeds):
            raise ValueError(f"seeds must be distinct, got {self.seeds}")
        if any(b < 1 for b in self.budgets) or any(m <= 0 for m in self.person_minutes):
            raise ValueError("budgets must be >= 1 answers and person_minutes > 0")
        for task in self.tasks:
            if not all(abs(w) < float("inf") for w in task.weights) or not any(task.weights):
                raise ValueError(f"task {task.env_id}: weights must be finite, not all 0")
        self._seat_pool_seeds()
        return self
