"""A multi-objective scripted teacher that explains itself (MOSAIC's simulated teacher).

Labels, per-objective labels, highlights and templated text come from a hidden weighting of
the objectives.

The teacher needs the per-step vector rewards of both segments, which the learner passes in
``query.context["vector_rewards"]`` as a nested list of shape (2, T, k) (segment, step,
objective); a human teacher never gets them. With per-objective returns R0, R1 (shape (k,)) and
the hidden weights w (shape (k,)):

- **overall label**: utility U = w·R; mu = 1.0 if U1 > U0, 0.0 if U0 > U1, 0.5 if
  |U1 - U0| <= ``equal_margin`` (rational), or drawn with P(mu = 1) = σ(β (U1 - U0)) when
  ``beta`` is given (B-Pref's stochastic teacher); with ``eps_mistake`` > 0 a strict label is
  then flipped with that probability (B-Pref's mistake teacher, ε = 0.1 in its preset);
- **per-objective labels**: which segment the teacher prefers on objective i alone, i.e. the
  one with the larger return of the "goodness" g_i = sign(w_i) r_i (1.0 / 0.0; 0.5 within
  ``per_objective_margin``; None, no opinion, where w_i = 0). So for an objective the teacher
  wants less of (w_i < 0, e.g. speed for a cautious person) the slower segment is preferred.
  With ``eps_mistake`` > 0 each strict per-objective label is flipped with that probability,
  independently of the overall label and of each other: every label the person gives is wrong
  as often, so the per-objective labels are not a cleaner channel than the click. The
  highlights are not corrupted by default (``highlights_follow="returns"``): they come from
  the true returns even where the objective's label was flipped, so under this teacher a
  learner that reads highlights has one channel without mistakes (a highlight can contradict
  a flipped label). With ``highlights_follow="labels"`` they follow the per-objective label as
  given: a person who got an objective wrong highlights the segment they wrongly prefer on it
  (its best window there, the worst window of the other), so the highlight explains the
  mistake instead of correcting it;
  ``mention="all"`` (default) labels every objective with w_i != 0; ``mention="reasons"``
  labels only those the answer's reasons name (the ``max_reasons`` largest contributions to
  the preferred side, as the text says them) and leaves the others None, as a person who
  explains a choice by one or two things says nothing about the rest (the learner then lets
  them inherit μ, MOSAIC's Sec. IV-B, or drops them);
- **highlights**: for ``ceil(highlight_fraction * k)`` objectives (a quarter, as in the paper's
  simulated setup; drawn at random among those with w_i != 0), the length-L window of the
  preferred segment where g_i sums highest (``best=True``) and the window of the other segment
  where g_i sums lowest (``best=False``);
- **text**: a preference sentence and one to ``max_reasons`` reasons for the objectives that
  contributed most to |U1 - U0|, from varied templates and synonyms, e.g. "I'd go with B: A
  stayed much closer to the people, which I didn't like." The text path is therefore exercised
  end to end: :mod:`agents.common.text` reads the same information back. An objective with no
  hand-written phrases in :data:`PHRASES` gets phrases made from its name's words
  (:func:`name_phrases`: "had more crop yield", "scored lower on water use"), so the teacher
  explains itself on any env.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence

import numpy as np

from oracles.context import VECTOR_REWARDS_KEY
from oracles.queries import Comparison, ComparisonAnswer, Highlight

__all__ = ["HIGHLIGHT_SOURCES", "MENTIONS", "MultiObjectiveTeacher", "PHRASES", "name_phrases",
           "window_sums"]

MENTIONS: tuple[str, ...] = ("all", "reasons")
"""Which objectives an answer labels: every weighted one, or those its reasons name."""
HIGHLIGHT_SOURCES: tuple[str, ...] = ("returns", "labels")
"""Where the highlights come from: the true returns, or each objective's label as given."""

PHRASES: dict[str, dict[str, tuple[str, ...]]] = {
    "goal": {
        "high": ("got closer to the star", "made it to the goal", "reached the star",
                 "headed straight for the goal", "got nearer to the target"),
        "low": ("never reached the star", "stayed far from the goal", "missed the target",
                "wandered away from the star", "ended up far from the goal"),
    },
    "humans": {
        "high": ("kept its distance from the people", "stayed away from the pedestrians",
                 "gave the humans more room", "passed the people more safely",
                 "steered clear of the walkers"),
        "low": ("got too close to the people", "nearly bumped into a pedestrian",
                "passed right next to the humans", "came close to the walkers",
                "brushed past a person"),
    },
    "speed": {
        "high": ("drove faster", "moved more quickly", "went quicker", "was speedier",
                 "rushed ahead"),
        "low": ("drove slower", "moved more slowly", "took its time", "crawled along",
                "went at a slower pace"),
    },
    "walls": {
        "high": ("stayed in the middle of the corridor", "kept away from the walls",
                 "stayed clear of the walls", "kept off the walls"),
        "low": ("hugged the wall", "drove close to the wall", "scraped along the wall",
                "came near the walls"),
    },
    "task": {
        "high": ("completed the task", "got the job done", "finished the task",
                 "succeeded at the task"),
        "low": ("failed the task", "did not finish the task", "never completed the task"),
    },
    "closeness": {
        "high": ("stayed close to the object", "went straight to the object",
                 "kept near the object"),
        "low": ("drifted away from the object", "stayed far from the object",
                "wandered away from the object"),
    },
    "avoid_left": {
        "high": ("stayed out of the left side", "avoided the left", "kept to the right side"),
        "low": ("swung over to the left", "went into the left side", "veered to the left"),
    },
    "height": {
        "high": ("stayed more upright", "hopped higher", "kept its torso high"),
        "low": ("crouched lower", "stayed low", "kept its torso low"),
    },
    "control": {
        "high": ("moved more smoothly", "used less energy", "was more efficient"),
        "low": ("was jerkier", "used more effort", "flailed around"),
    },
}
"""Reason phrases per objective and value ("high": more of the objective)."""

_NAMES = (("A", "B"), ("the first one", "the second one"), ("robot A", "robot B"),
          ("option 1", "option 2"))
_PREFER = ("I prefer {x}.", "{X} is better.", "I'd go with {x}:", "{X} wins for me.",
           "I would pick {x}.", "My choice is {x}.")
_EQUAL = ("They are about the same.", "I can't decide between them.", "Both look equally good.")
_LIKE = ("{X} {p}, which I liked", "I liked that {x} {p}", "{X} {p}, and that was good",
         "it was nice that {x} {p}")
_DISLIKE = ("{X} {p}, which I didn't like", "I didn't like that {x} {p}",
            "{X} {p}, which was bad", "unfortunately {x} {p}")
_JOIN = (" and ", "; also ", ", and ", ". Also, ")


def window_sums(values: np.ndarray, length: int) -> np.ndarray:
    """Sums of every window of ``length`` consecutive entries.

    Args:
        values: shape (T,).
        length: window length L, 1 <= L <= T.

    Returns:
        Shape (T - L + 1,): entry s is ``values[s:s + L].sum()``.
    """
    c = np.concatenate([[0.0], np.cumsum(values, dtype=float)])
    return c[length:] - c[:-length]


def name_phrases(name: str) -> dict[str, tuple[str, ...]]:
    """Reason phrases for an objective nobody wrote phrases for, from its name's words.

    ``"crop_yield"``, ``"cropYield"`` and ``"crop-yield"`` all become "crop yield"; "high" says
    there was more of it ("had more crop yield"), "low" less. The phrases name the objective
    by its own words and a comparative, which is what
    :class:`agents.common.text.OfflineParser` reads for a name without a built-in lexicon.

    Raises:
        ValueError: if the name has no letters or digits.
    """
    spaced = re.sub(r"(?<=[a-z0-9])(?=[A-Z])", " ", name)
    words = " ".join(w.lower() for w in re.split(r"[^A-Za-z0-9]+", spaced) if w)
    if not words:
        raise ValueError(f"objective name {name!r} has no letters or digits to talk about")
    return {"high": (f"had more {words}", f"had a higher {words}", f"scored higher on {words}"),
            "low": (f"had less {words}", f"had a lower {words}", f"scored lower on {words}")}


def _cap(s: str) -> str:
    return s[:1].upper() + s[1:]


class MultiObjectiveTeacher:
    """Scripted teacher with a hidden weighting of the objectives.

    Implements :class:`oracles.ComparisonTeacher`; the module docstring says how it answers.

    Args:
        weights: hidden weights w, shape (k,), any sign (negative: less is better).
        features: the k objective names, in vector-reward order.
        beta: None for a rational teacher; else the rationality of a Bradley-Terry teacher.
        eps_mistake: probability of flipping each strict label, the overall one and each
            per-objective one independently (B-Pref's mistake teacher: 0.1). The text explains
            the overall label as given, flipped or not.
        highlights_follow: "returns" (default: the highlights come from the true returns,
            never wrong) or "labels" (they follow each objective's label as given, flipped
            or not; an objective with a tie or no label takes the true returns).
        equal_margin: utility difference at or below which the segments count as equal.
        per_objective_margin: return difference at or below which an objective is a tie.
        highlight_len: L, length of a highlighted window (time steps; clipped to T).
        highlight_fraction: share of the objectives that get highlights (0 disables).
        text: whether to write text feedback.
        max_reasons: most reasons named in the text (>= 1).
        mention: "all" (default: a per-objective label for every objective with w_i != 0) or
            "reasons" (only for the objectives the reasons name; see the module docstring).
        seed: seed of the teacher's own generator (stochastic labels, templates, highlights).

    Raises:
        ValueError: if the weights are not finite of shape (k,) or the settings are out of range.
    """

    uses_true_reward = True
    """A simulated teacher: learners put the true (vector) rewards into the query context."""

    def __init__(
        self,
        weights: Sequence[float],
        features: Sequence[str],
        *,
        beta: float | None = None,
        eps_mistake: float = 0.0,
        highlights_follow: str = "returns",
        equal_margin: float = 0.0,
        per_objective_margin: float = 1e-9,
        highlight_len: int = 10,
        highlight_fraction: float = 0.25,
        text: bool = True,
        max_reasons: int = 2,
        mention: str = "all",
        seed: int | None = None,
    ) -> None:
        w = np.asarray(weights, dtype=float)
        features = tuple(features)
        if w.ndim != 1 or w.shape[0] != len(features) or not np.isfinite(w).all():
            raise ValueError(
                f"weights must be finite of shape ({len(features)},) like features "
                f"{features}, got {w.tolist()}"
            )
        if beta is not None and not beta > 0:
            raise ValueError(f"beta must be > 0 or None (rational), got {beta}")
        if not 0.0 <= eps_mistake <= 1.0:
            raise ValueError(f"eps_mistake must be in [0, 1], got {eps_mistake}")
        if highlights_follow not in HIGHLIGHT_SOURCES:
            raise ValueError(f"highlights_follow must be one of {HIGHLIGHT_SOURCES}, got "
                             f"{highlights_follow!r}")
        if highlight_len < 1:
            raise ValueError(f"highlight_len must be >= 1, got {highlight_len}")
        if not 0.0 <= highlight_fraction <= 1.0:
            raise ValueError(f"highlight_fraction must be in [0, 1], got {highlight_fraction}")
        if max_reasons < 1:
            raise ValueError(f"max_reasons must be >= 1, got {max_reasons}")
        if mention not in MENTIONS:
            raise ValueError(f"mention must be one of {MENTIONS}, got {mention!r}")
        self.weights = w
        self.features = features
        self.beta = beta
        self.eps_mistake = float(eps_mistake)
        self.highlights_follow = highlights_follow
        self.equal_margin = float(equal_margin)
        self.per_objective_margin = float(per_objective_margin)
        self.highlight_len = int(highlight_len)
        self.highlight_fraction = float(highlight_fraction)
        self.text = bool(text)
        self.max_reasons = int(max_reasons)
        self.mention = mention
        self.rng = np.random.default_rng(seed)
        self.phrases = {f: PHRASES.get(f) or name_phrases(f) for f in features}
        """Reason phrases of each objective: :data:`PHRASES`, else :func:`name_phrases`."""

    # ------------------------------------------------------------------ helpers
    def vector_rewards(self, query: Comparison) -> np.ndarray:
        """The query's per-step vector rewards, shape (2, T, k).

        Raises:
            ValueError: if they are missing, malformed or do not match the segments/features.
        """
        if not isinstance(query, Comparison):
            raise TypeError(
                f"MultiObjectiveTeacher answers Comparison queries, got {type(query).__name__}"
            )
        raw = query.context.get(VECTOR_REWARDS_KEY)
        if raw is None:
            raise ValueError(
                "MultiObjectiveTeacher needs the per-step vector rewards in "
                f"query.context[{VECTOR_REWARDS_KEY!r}], shape (2, T, k); the query has none"
            )
        r = np.asarray(raw, dtype=float)
        T, k = query.seg0.shape[0], len(self.features)
        if r.shape != (2, T, k):
            raise ValueError(
                f"query.context[{VECTOR_REWARDS_KEY!r}] must have shape (2, {T}, {k}) (segments, "
                f"steps, objectives {self.features}), got {r.shape}"
            )
        if query.features is not None and tuple(query.features) != self.features:
            raise ValueError(
                f"query.features {query.features} must equal the teacher's features "
                f"{self.features}"
            )
        return r

    def _label(self, diff: float, margin: float) -> float:
        if abs(diff) <= margin:
            return 0.5
        return 1.0 if diff > 0 else 0.0

    def _mistake(self, label: float) -> float:
        """``label`` flipped with probability ``eps_mistake`` if strict (no draw when 0)."""
        if self.eps_mistake > 0 and label != 0.5 and self.rng.random() < self.eps_mistake:
            return 1.0 - label
        return label

    # ------------------------------------------------------------------ protocol
    def compare(self, query: Comparison) -> ComparisonAnswer:
        """Answer ``query`` (see the module docstring)."""
        r = self.vector_rewards(query)
        R = r.sum(axis=1)  # (2, k)
        dU = float(self.weights @ (R[1] - R[0]))
        if self.beta is None:
            mu = self._label(dU, self.equal_margin)
        else:
            p1 = 1.0 / (1.0 + math.exp(-float(np.clip(self.beta * dU, -60, 60))))
            mu = 1.0 if self.rng.random() < p1 else 0.0
        mu = self._mistake(mu)
        sign = np.sign(self.weights)
        margin = self.per_objective_margin
        per = tuple(
            None if s == 0 else self._mistake(self._label(float(s * d), margin))
            for s, d in zip(sign, R[1] - R[0], strict=True)
        )
        given = per  # every objective's label, before "reasons" drops the unnamed ones
        if self.mention == "reasons":
            named = set(self._reason_objectives(mu, R))
            per = tuple(p if i in named else None for i, p in enumerate(per))
        highlights = self._highlights(r, R, query.features is not None, given)
        text = self._text(mu, R) if self.text else None
        return ComparisonAnswer(mu=mu, text=text, per_objective=per, highlights=highlights)

    def _highlights(self, r: np.ndarray, R: np.ndarray, named: bool,
                    labels: Sequence[float | None]) -> tuple[Highlight, ...]:
        k, T = len(self.features), r.shape[1]
        n = math.ceil(self.highlight_fraction * k) if self.highlight_fraction > 0 else 0
        eligible = np.flatnonzero(self.weights != 0)
        if n == 0 or len(eligible) == 0:
            return ()
        chosen = self.rng.choice(eligible, size=min(n, len(eligible)), replace=False)
        L = min(self.highlight_len, T)
        out: list[Highlight] = []
        for i in sorted(int(c) for c in chosen):
            g = np.sign(self.weights[i]) * r[:, :, i]  # goodness, (2, T)
            better = int(g[1].sum() > g[0].sum())
            if self.highlights_follow == "labels" and labels[i] in (0.0, 1.0):
                better = int(labels[i])  # the segment the person says is better on it
            s_hi = int(np.argmax(window_sums(g[better], L)))
            s_lo = int(np.argmin(window_sums(g[1 - better], L)))
            obj: str | int = self.features[i] if named else i
            out.append(Highlight(obj, better, s_hi, s_hi + L, best=True))
            out.append(Highlight(obj, 1 - better, s_lo, s_lo + L, best=False))
        return tuple(out)

    def _reason_objectives(self, mu: float, R: np.ndarray) -> list[int]:
        """Objectives the reasons name (none for a tie).

        They are the ``max_reasons`` largest positive contributions to the preferred side's
        utility.
        """
        if mu == 0.5:
            return []
        contrib = self.weights * (R[1] - R[0]) * (1 if int(mu) == 1 else -1)
        order = [int(i) for i in np.argsort(-contrib, kind="stable") if contrib[i] > 0]
        return order[: self.max_reasons]  # every objective has phrases (self.phrases)

    def _text(self, mu: float, R: np.ndarray) -> str:
        rng = self.rng
        names = _NAMES[int(rng.integers(len(_NAMES)))]
        if mu == 0.5:
            return str(rng.choice(_EQUAL))
        win = int(mu)
        head = str(rng.choice(_PREFER)).format(x=names[win], X=_cap(names[win]))
        reasons = []
        for i in self._reason_objectives(mu, R):
            phrases = self.phrases[self.features[i]]
            about = int(rng.integers(2))  # talk about the winner or the loser
            more = int(R[1, i] > R[0, i])
            value = "high" if about == more else "low"
            liked = (value == "high") == (self.weights[i] > 0)
            p = str(rng.choice(phrases[value]))
            template = str(rng.choice(_LIKE if liked else _DISLIKE))
            reasons.append(template.format(x=names[about], X=names[about], p=p))
        if not reasons:  # nothing spoke for the winner (a noisy label): no dangling colon
            return head[:-1] + "." if head.endswith(":") else head
        body = reasons[0]
        for extra in reasons[1:]:
            join = str(rng.choice(_JOIN))
            body += join + (_cap(extra) if join.endswith(". ") else extra)
        sep = " " if head.endswith((".", ":")) else ". "
        return head + sep + _cap(body) + "."
