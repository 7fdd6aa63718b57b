"""Black-box policy search from teacher feedback: PIBB and random optimization.

PIBB learns from absolute feedback (star ratings, or the camera's distance), random
optimization from pairwise preferences, as in the cup-and-ball study of Hindemith et al.

Both search the weights of an episodic environment whose one step is one roll-out (e.g.
``prefenvs/CupAndBall-v0``), start from the environment's start weights (its reset
observation), and stop at ``stop_hits`` consecutive hits (``info["hit"]``) or after
``max_rollouts`` roll-outs.

Exploration: Table I gives an exploration rate of 0.01 for both learners, and the text draws
samples "from a normal distribution with covariance (exploration rate in each entry updated with
the decay factor)". That has two readings, both selectable (weights in radians of joint angle,
since every basis peaks at 1):

- the rate is the standard deviation: sigma0 = 0.01 rad, the decay multiplies the SD
  (``sigma0=0.01, decay_on="sigma"``, :data:`DEFAULT_SIGMA0` / :data:`DEFAULT_DECAY_ON`, the
  default). Of the readings it is the one that learns on the bundled cup-and-ball (the variance
  reading learns nothing there) and the closest to the paper's Study 2 of the settings measured
  (the exploration table in the README's cup-and-ball section);
- the rate is the variance: variance0 = 0.01 rad^2 (sigma0 = 0.1 rad,
  :data:`VARIANCE_READING_SIGMA0`), the decay multiplies the variance,
  ``variance_k = 0.01 * decay^k`` (``sigma0=0.1, decay_on="variance"``).

- :class:`PIBB`: each batch draws ``batch_size`` (10) samples mean + sigma eps, asks a rating
  of each, turns ratings into costs c = -answer, weights them by
  w_k = exp(-h (c_k - min c) / (max c - min c)) (equal weights when all costs are equal) with
  h = 10, our choice (the paper gives no h; 10 is the value usual with PI2 and PIBB), takes the
  weighted average as the new mean and decays (``decay`` = 0.77378 per batch, lambda_1 of
  Table I). The rating's integer scale is ``scale``: stars (1, 5) from a
  person, or the camera's distance in tenths of a millimetre, negated (a teacher such as
  :class:`oracles.simulated.cup_and_ball.CameraCostRater` on its
  :data:`~oracles.simulated.cup_and_ball.CAMERA_SCALE`): the paper's Study 2 gave PIBB the
  camera distance as its cost, and PIBB's weights depend on the costs only up to an affine map.
- :class:`RandomOptimization`: each iteration draws eps, rolls out mean + sigma eps and
  mean - sigma eps, asks which is better; the preferred one becomes the mean ("equal" or a
  skipped answer keeps the mean); decay 0.95 per pair (lambda_2 of Table I).

Interaction time follows :class:`InteractionTimes`: seconds per roll-out (the robot moving and
the ball being reset), per replay, per rating and per comparison; replays per query are a
model (the paper's Study 1 measured 1.02 views per rated roll-out and 1.14 per compared one).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any, ClassVar, Literal

import numpy as np

from oracles.protocols import ask
from oracles.queries import Comparison, Rating

__all__ = [
    "DEFAULT_DECAY_ON",
    "DEFAULT_SIGMA0",
    "DecayOn",
    "VARIANCE_READING_SIGMA0",
    "PIBB",
    "RandomOptimization",
    "InteractionTimes",
    "LearningResult",
    "pibb_weights",
]

DecayOn = Literal["variance", "sigma"]
"""What the exploration decay multiplies: the variance or the SD (two readings of the paper)."""
DEFAULT_SIGMA0 = 0.01
"""Initial exploration SD [rad]: Table I's exploration rate 0.01 read as a standard deviation
(the default reading, see the module docstring)."""
DEFAULT_DECAY_ON: DecayOn = "sigma"
"""The default reading decays the SD (the rate it reads as the SD)."""
VARIANCE_READING_SIGMA0 = 0.1
"""Initial exploration SD [rad] of the other reading: the square root of the rate 0.01 read as a
variance (with ``decay_on="variance"``)."""


@dataclass(frozen=True)
class InteractionTimes:
    """Interaction-time and replay model [s] (assumptions, not measurements of the paper's study).

    A roll-out takes the 2.6 s movement plus putting the ball back to hang still, about 10 s,
    and so does a replay (the robot repeats the movement); a teacher needs about 4 s to pick a
    star rating after watching, and about 6 s to compare two roll-outs (recalling the first
    while watching the second). Replays per query: the paper's Study 1 measured 1.02 views per
    rated roll-out and 1.14 per compared roll-out, i.e. 0.02 replays per rating and
    2 x 0.14 = 0.28 per comparison (the defaults; a camera replays nothing: set them to 0).
    """

    rollout: float = 10.0
    """Seconds per roll-out (movement and reset)."""
    rating: float = 4.0
    """Seconds per star rating."""
    comparison: float = 6.0
    """Seconds per pairwise comparison."""
    replay: float = 10.0
    """Seconds per replay of a roll-out."""
    replays_per_rating: float = 0.02
    """Mean replays per rating (modelled)."""
    replays_per_comparison: float = 0.28
    """Mean replays per comparison (modelled; two roll-outs watched 1.14 times each)."""

    def __post_init__(self) -> None:
        for name, value in asdict(self).items():
            if not (np.isfinite(value) and value >= 0):
                raise ValueError(f"InteractionTimes.{name} must be >= 0 seconds, got {value}")


@dataclass
class LearningResult:
    """What one learning run did."""

    first_hit: int | None
    """1-based index of the first roll-out that hit; None if none did."""
    hits: int
    """Number of roll-outs that hit."""
    rollouts: int
    """Roll-outs performed (<= max_rollouts)."""
    queries: int
    """Ratings or comparisons asked."""
    interaction_time: float
    """Modelled interaction time [s] (:class:`InteractionTimes`), replays included."""
    success: bool
    """Whether the run reached ``stop_hits`` consecutive hits."""
    replays: float = 0.0
    """Modelled replays over the run (expected count, :class:`InteractionTimes`)."""
    costs: list[float] = field(default_factory=list)
    """Camera cost of every roll-out, in order [m]."""
    hit_series: list[bool] = field(default_factory=list)
    """Hit of every roll-out, in order."""
    sigmas: list[float] = field(default_factory=list)
    """Exploration SD before each batch or pair [weight units]."""

    @property
    def hit_ratio(self) -> float:
        """Hits per roll-out performed."""
        return self.hits / self.rollouts if self.rollouts else 0.0

    @property
    def replays_per_query(self) -> float:
        """Modelled replays per rating or comparison."""
        return self.replays / self.queries if self.queries else 0.0


def pibb_weights(costs: np.ndarray, h: float = 10.0) -> np.ndarray:
    """Normalized PIBB weights exp(-h (c - min c) / (max c - min c)); equal if all c are equal.

    Args:
        costs: shape (K,), any finite values (lower is better).
        h: eliteness (10, our choice: the paper gives none).
    """
    c = np.asarray(costs, dtype=float)
    if c.ndim != 1 or c.size == 0 or not np.all(np.isfinite(c)):
        raise ValueError(f"costs must be a non-empty finite vector, got {c!r}")
    span = c.max() - c.min()
    if span <= 0:
        return np.full(c.size, 1.0 / c.size)
    w = np.exp(-h * (c - c.min()) / span)
    return w / w.sum()


class _BlackBox:
    """Shared roll-out bookkeeping: stop rule, metrics, interaction time."""

    def __init__(self, env: Any, teacher: Any, *, sigma0: float, decay: float,
                 decay_on: DecayOn, max_rollouts: int, stop_hits: int,
                 times: InteractionTimes | None, seed: int | None, allow_more_rollouts: bool):
        if not (np.isfinite(sigma0) and sigma0 > 0):
            raise ValueError(f"sigma0 must be a positive number, got {sigma0}")
        if not 0 < decay <= 1:
            raise ValueError(f"decay must be in (0, 1], got {decay}")
        if decay_on not in ("variance", "sigma"):
            raise ValueError(f"decay_on must be 'variance' or 'sigma', got {decay_on!r}")
        if max_rollouts < 1:
            raise ValueError(f"max_rollouts must be >= 1, got {max_rollouts}")
        if max_rollouts > 80 and not allow_more_rollouts:
            raise ValueError(
                f"max_rollouts must be <= 80 (the study's budget), got {max_rollouts}; pass "
                "allow_more_rollouts=True to go beyond it"
            )
        if stop_hits < 1:
            raise ValueError(f"stop_hits must be >= 1, got {stop_hits}")
        self.env = env
        self.teacher = teacher
        self.sigma0 = float(sigma0)
        self.max_rollouts = int(max_rollouts)
        self.stop_hits = int(stop_hits)
        self.times = times or InteractionTimes()
        self.rng = np.random.default_rng(seed)
        obs, _ = env.reset(seed=seed)
        start = getattr(env.unwrapped, "w0", None)  # full precision when the env offers it
        self.mean = np.asarray(obs if start is None else start, dtype=float).reshape(-1).copy()
        """Current mean weights, shape (n,)."""
        self.sigma = self.sigma0
        """Current exploration SD [weight units]."""
        self.decay, self.decay_on = float(decay), decay_on
        self._sigma_factor = np.sqrt(self.decay) if decay_on == "variance" else self.decay
        self.result = LearningResult(None, 0, 0, 0, 0.0, False)
        self._streak = 0

    def _decay(self) -> None:
        """One decay step: variance x decay (``decay_on="variance"``) or SD x decay."""
        self.sigma *= self._sigma_factor

    def _asked(self, seconds: float, replays: float) -> None:
        """Count one query: its answer time and its modelled replays."""
        r = self.result
        r.queries += 1
        r.replays += replays
        r.interaction_time += seconds + replays * self.times.replay

    def _rollout_infos(self, actions: np.ndarray) -> list[dict[str, Any]]:
        batch = getattr(self.env.unwrapped, "rollout_batch", None)
        if callable(batch):
            return batch(actions)
        return [self.env.step(a)[4] for a in actions]

    def _record(self, info: dict[str, Any]) -> bool:
        """Count one roll-out; True when the run must stop."""
        r = self.result
        r.rollouts += 1
        r.interaction_time += self.times.rollout
        hit = bool(info["hit"])
        r.costs.append(float(info["cost"]))
        r.hit_series.append(hit)
        if hit:
            r.hits += 1
            self._streak += 1
            if r.first_hit is None:
                r.first_hit = r.rollouts
        else:
            self._streak = 0
        if self._streak >= self.stop_hits:
            r.success = True
        return r.success or r.rollouts >= self.max_rollouts

    @staticmethod
    def _context(info: dict[str, Any], index: int) -> dict[str, Any]:
        return {"rollout": index, "cost": float(info["cost"]), "hit": bool(info["hit"])}


class PIBB(_BlackBox):
    """Policy improvement with black-box optimization, taught by absolute ratings.

    Args:
        env: episodic env (one step = one roll-out); its reset observation is the start mean.
        teacher: a :class:`~oracles.protocols.RatingTeacher` (wrap it in a RecordingTeacher).
        sigma0: initial exploration SD [weight units, rad for cup-and-ball]; 0.01 (default) is
            Table I's exploration rate read as an SD, 0.1 the rate read as a variance.
        batch_size: samples per batch (10).
        h: eliteness of the weights (10, our choice: the paper gives no h).
        decay: exploration decay per batch (Table I: 0.77378, 0.77378^8 = 0.95^40).
        decay_on: ``"sigma"`` (default, with sigma0 0.01) or ``"variance"`` (with sigma0 0.1):
            the two readings of Table I, see the module docstring.
        scale: the integer scale of the ratings asked (stars (1, 5); a camera teacher answers
            on its own scale, e.g. minus tenths of a millimetre); the cost is -answer.
        max_rollouts: budget (80; more needs ``allow_more_rollouts``).
        stop_hits: consecutive hits that end the run (5).
        times: interaction-time model.
        seed: seed of the exploration noise.
    """

    query_kind: ClassVar[str] = "rating"
    """The query kind its teacher must answer (:class:`~oracles.Rating`)."""


    def __init__(self, env: Any, teacher: Any, *, sigma0: float = DEFAULT_SIGMA0,
                 batch_size: int = 10, h: float = 10.0, decay: float = 0.77378,
                 decay_on: DecayOn = DEFAULT_DECAY_ON, scale: tuple[int, int] = (1, 5),
                 max_rollouts: int = 80, stop_hits: int = 5,
                 times: InteractionTimes | None = None, seed: int | None = None,
                 allow_more_rollouts: bool = False):
        super().__init__(env, teacher, sigma0=sigma0, decay=decay, decay_on=decay_on,
                         max_rollouts=max_rollouts, stop_hits=stop_hits, times=times,
                         seed=seed, allow_more_rollouts=allow_more_rollouts)
        if batch_size < 2:
            raise ValueError(f"batch_size must be >= 2, got {batch_size}")
        lo, hi = (int(v) for v in scale)
        if not lo < hi:
            raise ValueError(f"scale must be (lowest, highest) with lowest < highest, got {scale}")
        self.batch_size, self.h, self.scale = int(batch_size), float(h), (lo, hi)

    def learn(self) -> PIBB:
        """Run until the stop rule; the metrics are in :attr:`result`."""
        done = False
        batch = 0
        while not done:
            self.result.sigmas.append(self.sigma)
            eps = self.rng.standard_normal((self.batch_size, self.mean.size))
            samples = self.mean + self.sigma * eps
            infos = self._rollout_infos(samples)
            stars = []
            for info in infos:
                index = self.result.rollouts
                done = self._record(info)
                ctx = self._context(info, index) | {"batch": batch}
                answer = ask(self.teacher, Rating(rollout=info["rollout"], context=ctx,
                                                  scale=self.scale))
                self._asked(self.times.rating, self.times.replays_per_rating)
                stars.append(answer.stars)
                if done:
                    break
            if done:
                break
            w = pibb_weights(-np.asarray(stars, dtype=float), self.h)
            self.mean = w @ samples[: len(stars)]
            self._decay()
            batch += 1
        return self


class RandomOptimization(_BlackBox):
    """Random optimization with mirrored pairs, taught by pairwise preferences.

    Args:
        env: episodic env (one step = one roll-out); its reset observation is the start mean.
        teacher: a :class:`~oracles.protocols.ComparisonTeacher`.
        sigma0: initial exploration SD [weight units] (the same as PIBB's).
        decay: exploration decay per pair (Table I: 0.95).
        decay_on: ``"sigma"`` (default) or ``"variance"``, as for :class:`PIBB`.
        max_rollouts, stop_hits, times, seed: as for :class:`PIBB`.
    """

    query_kind: ClassVar[str] = "comparison"
    """The query kind its teacher must answer (:class:`~oracles.Comparison`)."""


    def __init__(self, env: Any, teacher: Any, *, sigma0: float = DEFAULT_SIGMA0,
                 decay: float = 0.95, decay_on: DecayOn = DEFAULT_DECAY_ON, max_rollouts: int = 80,
                 stop_hits: int = 5, times: InteractionTimes | None = None,
                 seed: int | None = None, allow_more_rollouts: bool = False):
        super().__init__(env, teacher, sigma0=sigma0, decay=decay, decay_on=decay_on,
                         max_rollouts=max_rollouts, stop_hits=stop_hits, times=times,
                         seed=seed, allow_more_rollouts=allow_more_rollouts)

    def learn(self) -> RandomOptimization:
        """Run until the stop rule; the metrics are in :attr:`result`."""
        done = False
        pair = 0
        while not done:
            self.result.sigmas.append(self.sigma)
            eps = self.rng.standard_normal(self.mean.size)
            cands = np.stack([self.mean + self.sigma * eps, self.mean - self.sigma * eps])
            infos = self._rollout_infos(cands)
            i0 = self.result.rollouts
            done = self._record(infos[0])
            if done:
                break  # the stop rule ended the run before the second roll-out
            done = self._record(infos[1])
            if done:
                break  # nothing left to learn from this pair
            ctx = {"pair": pair, "first": self._context(infos[0], i0),
                   "second": self._context(infos[1], i0 + 1)}
            answer = ask(self.teacher, Comparison(infos[0]["rollout"], infos[1]["rollout"],
                                                  context=ctx))
            self._asked(self.times.comparison, self.times.replays_per_comparison)
            if answer.mu == 0.0:
                self.mean = cands[0]
            elif answer.mu == 1.0:
                self.mean = cands[1]
            self._decay()
            pair += 1
        return self
