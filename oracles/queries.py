"""Queries a learner asks a teacher, and the teacher's answers.

Three query kinds cover the three systems (DESIGN.md section 1):

=============  =====================  ===========================================================
query          answer                 used by
=============  =====================  ===========================================================
`Choice`       `ChoiceAnswer`         elastic-map option selection (pick an option or go back)
`Rating`       `RatingAnswer`         PIBB (stars on an absolute scale)
`Comparison`   `ComparisonAnswer`     random optimization, PEBBLE, MOSAIC (mu, text, highlights)
`Ranking`      `RankingAnswer`        the paper's validation study (order k options, ties stated)
=============  =====================  ===========================================================

All are frozen dataclasses. Arrays are copied on construction and made read-only; ``meta`` and
``context`` dicts are copied as plain JSON (treat them as read-only too). Every query has a
deterministic content id, :attr:`Choice.query_id` etc., hashed from its canonical payload, so the
same query built again (for example by a re-run with the same seed) has the same id. Every type
round-trips exactly through :meth:`to_payload` / :meth:`from_payload` (JSON-able dicts; arrays
bit-exact). :func:`check_answer` tells whether an answer fits its query.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any, ClassVar, Literal

import numpy as np

from oracles.serialization import (
    canonical_json,
    check_text,
    content_id,
    decode_array,
    encode_array,
    json_copy,
    short_repr,
)

__all__ = [
    "Option",
    "Choice",
    "ChoiceAnswer",
    "Rating",
    "RatingAnswer",
    "Comparison",
    "ComparisonAnswer",
    "Highlight",
    "Ranking",
    "RankingAnswer",
    "Query",
    "Answer",
    "QUERY_TYPES",
    "ANSWER_TYPES",
    "SCREENS",
    "MU_VALUES",
    "SEGMENT_KEY",
    "check_answer",
    "shows_segments",
    "query_from_payload",
    "answer_from_payload",
]

SCREENS: tuple[str, ...] = ("broad", "refined")
"""Screens a :class:`Choice` can be shown on."""

MU_VALUES: tuple[float, ...] = (0.0, 0.5, 1.0)
"""Allowed comparison labels: 0.0 first segment preferred, 1.0 second, 0.5 equally good."""

SEGMENT_KEY = "segment"
"""``Option.meta`` key that marks an option as a segment of behaviour (its index in the
learner's batch): such a choice or ranking is shown as one clip per option, not as
reproductions against a demonstration (:func:`shows_segments`)."""


# --------------------------------------------------------------------------- validation helpers
def _array(name: str, value: Any, *, ndim: int, shape_doc: str) -> np.ndarray:
    """Copy ``value`` into a finite, non-empty, read-only real array with ``ndim`` dimensions."""
    if isinstance(value, (str, bytes, Mapping)):
        raise ValueError(
            f"{name} must be an array of shape {shape_doc}, got {type(value).__name__}"
        )
    try:
        arr = np.array(value, copy=True)
    except (TypeError, ValueError) as exc:
        raise ValueError(
            f"{name} must be an array of shape {shape_doc}, got {type(value).__name__} that "
            f"numpy cannot convert ({exc})"
        ) from exc
    if arr.dtype.kind not in "iuf":
        raise ValueError(
            f"{name} must hold real numbers (int or float dtype), got dtype {arr.dtype}"
        )
    if arr.ndim != ndim:
        raise ValueError(f"{name} must have shape {shape_doc}, got shape {arr.shape}")
    if arr.size == 0:
        raise ValueError(f"{name} must not be empty, got shape {arr.shape}")
    if arr.dtype.kind == "f":
        bad = ~np.isfinite(arr)
        if bad.any():
            where = tuple(int(i) for i in np.argwhere(bad)[0])
            index = where if ndim > 1 else where[0]
            raise ValueError(
                f"{name} must be finite, got {arr[where]} at index {index} "
                f"({int(bad.sum())} non-finite entries)"
            )
    arr.flags.writeable = False
    return arr


def _optional_array(name: str, value: Any, *, ndim: int, shape_doc: str) -> np.ndarray | None:
    return None if value is None else _array(name, value, ndim=ndim, shape_doc=shape_doc)


def _int(name: str, value: Any) -> int:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
        raise ValueError(f"{name} must be an int, got {value!r} ({type(value).__name__})")
    return int(value)


def _bool(name: str, value: Any) -> bool:
    if not isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{name} must be a bool, got {value!r} ({type(value).__name__})")
    return bool(value)


def _label(name: str, value: Any) -> float | None:
    """Check a preference label: None (skipped) or one of :data:`MU_VALUES`."""
    if value is None:
        return None
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise ValueError(
            f"{name} must be 0.0, 0.5, 1.0 or None, got {value!r} ({type(value).__name__})"
        )
    try:
        mu = float(value)
    except OverflowError:  # an int beyond the float64 range
        mu = math.inf
    if mu not in MU_VALUES:
        raise ValueError(
            f"{name} must be 0.0 (first preferred), 0.5 (equal), 1.0 (second) or None "
            f"(skipped), got {short_repr(value)}"
        )
    return mu + 0.0  # -0.0 is 0.0: one answer, one payload (payloads are compared as text)


def _context(name: str, value: Any) -> dict[str, Any]:
    if not isinstance(value, Mapping):
        raise ValueError(f"{name} must be a dict, got {type(value).__name__}")
    return json_copy(value, field=name)


def _fields(payload: Any, cls: type, keys: Iterable[str], optional: Iterable[str] = ()
            ) -> Mapping[str, Any]:
    """Check that ``payload`` is ``cls``'s: ``kind`` and ``keys``, and any of ``optional``."""
    if not isinstance(payload, Mapping):
        raise ValueError(f"{cls.__name__} payload must be a dict, got {type(payload).__name__}")
    kind = payload.get("kind")
    if kind != cls.kind:
        raise ValueError(f"{cls.__name__} payload must have kind {cls.kind!r}, got {kind!r}")
    required = {"kind", *keys}
    expected = {*required, *optional}
    missing = required - set(payload)
    extra = set(payload) - expected
    if missing or extra:
        raise ValueError(
            f"{cls.__name__} payload must have keys {sorted(expected)}, missing {sorted(missing)}, "
            f"unexpected {sorted(map(str, extra))}"
        )
    return payload


def _shape(arr: np.ndarray) -> str:
    return f"{tuple(arr.shape)} {arr.dtype}"


class _Query:
    """Shared behaviour of the query dataclasses: payload, content id, equality by content."""

    kind: ClassVar[str]
    answer_type: ClassVar[type]

    def to_payload(self) -> dict[str, Any]:  # pragma: no cover - overridden
        """Return a JSON-able dict that :meth:`from_payload` turns back into an equal query."""
        raise NotImplementedError

    @property
    def query_id(self) -> str:
        """Deterministic content id: 16 hex digits of the SHA-256 of the canonical payload."""
        return content_id(self.to_payload())

    def check(self, answer: Answer) -> None:  # pragma: no cover - overridden
        """Raise ValueError unless ``answer`` is a valid answer to this query."""
        raise NotImplementedError

    def _check_answer_type(self, answer: object) -> None:
        """Raise ValueError unless ``answer`` is of this query's :attr:`answer_type`."""
        if type(answer) is not self.answer_type:
            raise ValueError(
                f"an answer to a {self.kind} query must be a {self.answer_type.__name__}, "
                f"got {type(answer).__name__}"
            )

    def __eq__(self, other: object) -> bool:
        if type(other) is not type(self):
            return NotImplemented
        return canonical_json(self.to_payload()) == canonical_json(other.to_payload())  # type: ignore[attr-defined]

    def __hash__(self) -> int:
        return hash(self.query_id)


# ------------------------------------------------------------------------------------ Choice
@dataclass(frozen=True, eq=False, repr=False)
class Option:
    """One option of a :class:`Choice`: a reproduced trajectory and where it lies on the front."""

    trajectory: np.ndarray
    """Reproduced trajectory, shape (n, d): n waypoints of d coordinates (the demonstration's
    units, e.g. metres)."""
    objectives: np.ndarray
    """Objective vector, shape (k,), lower is better, in each objective's own units
    (e.g. SSE [m^2], angular [dimensionless], jerk)."""
    preference: np.ndarray | None = None
    """Coordinates in the preference space, shape (k,), each in [0, 1] (objectives min-max
    normalized over the front); None when unknown."""
    weights: np.ndarray | None = None
    """Elastic-map weights that produced the trajectory, shape (m,), finite; None when unknown."""
    meta: dict[str, Any] = field(default_factory=dict)
    """Free JSON-able metadata (e.g. the option's index on the front)."""

    def __post_init__(self) -> None:
        traj = _array("Option.trajectory", self.trajectory, ndim=2, shape_doc="(n, d)")
        obj = _array("Option.objectives", self.objectives, ndim=1, shape_doc="(k,)")
        pref = _optional_array("Option.preference", self.preference, ndim=1, shape_doc="(k,)")
        if pref is not None:
            if pref.shape != obj.shape:
                raise ValueError(
                    f"Option.preference must have the objectives' shape {obj.shape}, "
                    f"got shape {pref.shape}"
                )
            if (pref < 0).any() or (pref > 1).any():
                raise ValueError(
                    f"Option.preference must lie in the unit cube [0, 1]^{obj.shape[0]}, "
                    f"got {pref.tolist()}"
                )
        weights = _optional_array("Option.weights", self.weights, ndim=1, shape_doc="(m,)")
        object.__setattr__(self, "trajectory", traj)
        object.__setattr__(self, "objectives", obj)
        object.__setattr__(self, "preference", pref)
        object.__setattr__(self, "weights", weights)
        object.__setattr__(self, "meta", _context("Option.meta", self.meta))

    def to_payload(self) -> dict[str, Any]:
        """Return a JSON-able dict (arrays encoded exactly)."""
        return {
            "trajectory": encode_array(self.trajectory),
            "objectives": encode_array(self.objectives),
            "preference": None if self.preference is None else encode_array(self.preference),
            "weights": None if self.weights is None else encode_array(self.weights),
            "meta": self.meta,
        }

    @classmethod
    def from_payload(cls, payload: Mapping[str, Any]) -> Option:
        """Rebuild an option from :meth:`to_payload`'s output.

        Raises:
            ValueError: if the payload is malformed.
        """
        keys = {"trajectory", "objectives", "preference", "weights", "meta"}
        if not isinstance(payload, Mapping) or set(payload) != keys:
            got = sorted(payload) if isinstance(payload, Mapping) else type(payload).__name__
            raise ValueError(f"Option payload must be a dict with keys {sorted(keys)}, got {got}")

        def opt(key: str) -> np.ndarray | None:
            value = payload[key]
            return None if value is None else decode_array(value, field=f"Option.{key}")

        return cls(
            trajectory=decode_array(payload["trajectory"], field="Option.trajectory"),
            objectives=decode_array(payload["objectives"], field="Option.objectives"),
            preference=opt("preference"),
            weights=opt("weights"),
            meta=payload["meta"],
        )

    def __eq__(self, other: object) -> bool:
        if type(other) is not type(self):
            return NotImplemented
        return canonical_json(self.to_payload()) == canonical_json(other.to_payload())  # type: ignore[attr-defined]

    def __hash__(self) -> int:
        return hash(canonical_json(self.to_payload()))

    def __repr__(self) -> str:
        return (
            f"Option(trajectory={_shape(self.trajectory)}, "
            f"objectives={self.objectives.tolist()}, "
            f"preference={None if self.preference is None else self.preference.tolist()})"
        )


@dataclass(frozen=True)
class ChoiceAnswer:
    """Answer to a :class:`Choice`: the chosen option's index, or "back" (exactly one)."""

    kind: ClassVar[str] = "choice"

    index: int | None
    """Index into :attr:`Choice.options` of the chosen option; None when going back."""
    back: bool = False
    """True to go back to the previous screen (only if the query's ``allow_back``)."""

    def __post_init__(self) -> None:
        back = _bool("ChoiceAnswer.back", self.back)
        index = None if self.index is None else _int("ChoiceAnswer.index", self.index)
        if back and index is not None:
            raise ValueError(
                f"ChoiceAnswer takes either an index or back=True, not both, got index={index}"
            )
        if not back and index is None:
            raise ValueError("ChoiceAnswer needs an index (int >= 0) or back=True, got neither")
        if index is not None and index < 0:
            raise ValueError(f"ChoiceAnswer.index must be >= 0, got {index}")
        object.__setattr__(self, "index", index)
        object.__setattr__(self, "back", back)

    def to_payload(self) -> dict[str, Any]:
        """Return a JSON-able dict."""
        return {"kind": self.kind, "index": self.index, "back": self.back}

    @classmethod
    def from_payload(cls, payload: Mapping[str, Any]) -> ChoiceAnswer:
        """Rebuild from :meth:`to_payload`'s output (raises ValueError if malformed)."""
        p = _fields(payload, cls, ("index", "back"))
        return cls(index=p["index"], back=p["back"])

    def validate_for(self, query: Choice) -> None:
        """Raise ValueError unless this answer fits ``query`` (see :func:`check_answer`)."""
        check_answer(query, self)


@dataclass(frozen=True, eq=False, repr=False)
class Choice(_Query):
    """Pick one of k options (elastic-map option selection), or go back."""

    kind: ClassVar[str] = "choice"
    answer_type: ClassVar[type] = ChoiceAnswer

    options: tuple[Option, ...]
    """The k >= 1 options shown; all have the same trajectory dimension d and objective count k."""
    screen: Literal["broad", "refined"] = "broad"
    """Which screen shows them: "broad" (spread over the front) or "refined" (near the estimate)."""
    allow_back: bool = False
    """Whether the teacher may answer "back" instead of choosing."""
    context: dict[str, Any] = field(default_factory=dict)
    """Free JSON-able context (task name, step, ...); part of the content id."""

    def __post_init__(self) -> None:
        if isinstance(self.options, (Option, str, bytes, Mapping)) or not isinstance(
            self.options, Iterable
        ):
            raise ValueError(
                f"Choice.options must be a sequence of Option, got {type(self.options).__name__}"
            )
        options = tuple(self.options)
        if not options:
            raise ValueError("Choice.options must hold at least one Option, got none")
        for i, opt in enumerate(options):
            if not isinstance(opt, Option):
                raise ValueError(f"Choice.options[{i}] must be an Option, got {type(opt).__name__}")
        d, k = options[0].trajectory.shape[1], options[0].objectives.shape[0]
        for i, opt in enumerate(options[1:], start=1):
            if opt.trajectory.shape[1] != d or opt.objectives.shape[0] != k:
                raise ValueError(
                    f"Choice.options[{i}] must have trajectory dimension d={d} and k={k} "
                    f"objectives like options[0], got d={opt.trajectory.shape[1]}, "
                    f"k={opt.objectives.shape[0]}"
                )
        if self.screen not in SCREENS:
            raise ValueError(f"Choice.screen must be one of {SCREENS}, got {self.screen!r}")
        object.__setattr__(self, "options", options)
        object.__setattr__(self, "allow_back", _bool("Choice.allow_back", self.allow_back))
        object.__setattr__(self, "context", _context("Choice.context", self.context))

    def to_payload(self) -> dict[str, Any]:
        """Return a JSON-able dict (arrays encoded exactly)."""
        return {
            "kind": self.kind,
            "options": [opt.to_payload() for opt in self.options],
            "screen": self.screen,
            "allow_back": self.allow_back,
            "context": self.context,
        }

    @classmethod
    def from_payload(cls, payload: Mapping[str, Any]) -> Choice:
        """Rebuild from :meth:`to_payload`'s output (raises ValueError if malformed)."""
        p = _fields(payload, cls, ("options", "screen", "allow_back", "context"))
        if not isinstance(p["options"], list):
            raise ValueError(f"Choice payload 'options' must be a list, got {type(p['options'])}")
        return cls(
            options=tuple(Option.from_payload(o) for o in p["options"]),
            screen=p["screen"],
            allow_back=p["allow_back"],
            context=p["context"],
        )

    def check(self, answer: Answer) -> None:
        """Raise ValueError unless ``answer`` is a :class:`ChoiceAnswer` that fits this query.

        Its index must be one of the options; "back" must be allowed (:attr:`allow_back`).
        """
        self._check_answer_type(answer)
        n = len(self.options)
        if answer.back and not self.allow_back:
            raise ValueError(
                f"ChoiceAnswer.back is True but query {self.query_id} does not allow going back"
            )
        if answer.index is not None and answer.index >= n:
            raise ValueError(
                f"ChoiceAnswer.index must be in [0, {n - 1}] for a choice among {n} options, "
                f"got {answer.index}"
            )

    def __repr__(self) -> str:
        return (
            f"Choice(query_id={self.query_id!r}, options={len(self.options)} x "
            f"{_shape(self.options[0].trajectory)}, screen={self.screen!r}, "
            f"allow_back={self.allow_back})"
        )


# ------------------------------------------------------------------------------------ Rating
@dataclass(frozen=True)
class RatingAnswer:
    """Answer to a :class:`Rating`: a number of stars on the query's scale."""

    kind: ClassVar[str] = "rating"

    stars: int
    """Stars given, an int in the query's ``scale`` (inclusive)."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "stars", _int("RatingAnswer.stars", self.stars))

    def to_payload(self) -> dict[str, Any]:
        """Return a JSON-able dict."""
        return {"kind": self.kind, "stars": self.stars}

    @classmethod
    def from_payload(cls, payload: Mapping[str, Any]) -> RatingAnswer:
        """Rebuild from :meth:`to_payload`'s output (raises ValueError if malformed)."""
        return cls(stars=_fields(payload, cls, ("stars",))["stars"])

    def validate_for(self, query: Rating) -> None:
        """Raise ValueError unless this answer fits ``query`` (see :func:`check_answer`)."""
        check_answer(query, self)


@dataclass(frozen=True, eq=False, repr=False)
class Rating(_Query):
    """Rate one roll-out on an absolute scale (PIBB)."""

    kind: ClassVar[str] = "rating"
    answer_type: ClassVar[type] = RatingAnswer

    rollout: np.ndarray
    """The roll-out, shape (T, d): T time steps of d coordinates (e.g. joint angles [rad] or
    positions [m])."""
    context: dict[str, Any] = field(default_factory=dict)
    """Free JSON-able context (e.g. a video path, the batch number); part of the content id."""
    scale: tuple[int, int] = (1, 5)
    """Lowest and highest number of stars, inclusive, lowest < highest."""

    def __post_init__(self) -> None:
        rollout = _array("Rating.rollout", self.rollout, ndim=2, shape_doc="(T, d)")
        scale = self.scale
        if isinstance(scale, (str, bytes)) or not isinstance(scale, Iterable):
            raise ValueError(f"Rating.scale must be a pair (lowest, highest), got {scale!r}")
        scale = tuple(scale)
        if len(scale) != 2:
            raise ValueError(f"Rating.scale must be a pair (lowest, highest), got {self.scale!r}")
        lo, hi = _int("Rating.scale[0]", scale[0]), _int("Rating.scale[1]", scale[1])
        if lo >= hi:
            raise ValueError(f"Rating.scale must have lowest < highest, got ({lo}, {hi})")
        object.__setattr__(self, "rollout", rollout)
        object.__setattr__(self, "context", _context("Rating.context", self.context))
        object.__setattr__(self, "scale", (lo, hi))

    def to_payload(self) -> dict[str, Any]:
        """Return a JSON-able dict (arrays encoded exactly)."""
        return {
            "kind": self.kind,
            "rollout": encode_array(self.rollout),
            "context": self.context,
            "scale": list(self.scale),
        }

    @classmethod
    def from_payload(cls, payload: Mapping[str, Any]) -> Rating:
        """Rebuild from :meth:`to_payload`'s output (raises ValueError if malformed)."""
        p = _fields(payload, cls, ("rollout", "context", "scale"))
        return cls(
            rollout=decode_array(p["rollout"], field="Rating.rollout"),
            context=p["context"],
            scale=p["scale"],
        )

    def check(self, answer: Answer) -> None:
        """Raise ValueError unless ``answer`` is a :class:`RatingAnswer` on this query's scale."""
        self._check_answer_type(answer)
        lo, hi = self.scale
        if not lo <= answer.stars <= hi:
            raise ValueError(f"RatingAnswer.stars must be in [{lo}, {hi}], got {answer.stars}")

    def __repr__(self) -> str:
        return (
            f"Rating(query_id={self.query_id!r}, rollout={_shape(self.rollout)}, "
            f"scale={self.scale})"
        )


# -------------------------------------------------------------------------------- Comparison
@dataclass(frozen=True)
class Highlight:
    """A stretch of a compared segment that the teacher marked for one objective."""

    objective: str | int
    """The objective: a name from :attr:`Comparison.features`, or its index (int >= 0)."""
    segment: int
    """Which segment: 0 (``seg0``) or 1 (``seg1``)."""
    start: int
    """First time step of the stretch (>= 0)."""
    stop: int
    """One past the last time step (half-open, > start, <= T)."""
    best: bool
    """True if the stretch is the best part for that objective, False if the worst."""

    def __post_init__(self) -> None:
        objective = self.objective
        if isinstance(objective, str):
            if not objective:
                raise ValueError("Highlight.objective must be a non-empty name or an int >= 0")
            check_text(objective, "Highlight.objective")
        else:
            objective = _int("Highlight.objective", objective)
            if objective < 0:
                raise ValueError(f"Highlight.objective must be >= 0 as an index, got {objective}")
        segment = _int("Highlight.segment", self.segment)
        if segment not in (0, 1):
            raise ValueError(f"Highlight.segment must be 0 or 1, got {segment}")
        start, stop = _int("Highlight.start", self.start), _int("Highlight.stop", self.stop)
        if start < 0 or stop <= start:
            raise ValueError(
                f"Highlight needs 0 <= start < stop (time steps, half-open), got start={start}, "
                f"stop={stop}"
            )
        object.__setattr__(self, "objective", objective)
        object.__setattr__(self, "segment", segment)
        object.__setattr__(self, "start", start)
        object.__setattr__(self, "stop", stop)
        object.__setattr__(self, "best", _bool("Highlight.best", self.best))

    def to_payload(self) -> dict[str, Any]:
        """Return a JSON-able dict."""
        return {
            "objective": self.objective,
            "segment": self.segment,
            "start": self.start,
            "stop": self.stop,
            "best": self.best,
        }

    @classmethod
    def from_payload(cls, payload: Mapping[str, Any]) -> Highlight:
        """Rebuild from :meth:`to_payload`'s output (raises ValueError if malformed)."""
        keys = {"objective", "segment", "start", "stop", "best"}
        if not isinstance(payload, Mapping) or set(payload) != keys:
            got = sorted(payload) if isinstance(payload, Mapping) else type(payload).__name__
            raise ValueError(
                f"Highlight payload must be a dict with keys {sorted(keys)}, got {got}"
            )
        return cls(**payload)


@dataclass(frozen=True)
class ComparisonAnswer:
    """Answer to a :class:`Comparison`: which segment is better, plus optional extras."""

    kind: ClassVar[str] = "comparison"

    mu: float | None
    """0.0 if the first segment is preferred, 1.0 the second, 0.5 equally good; None if skipped."""
    text: str | None = None
    """Free-text feedback ("drove too close to the wall"), or None."""
    per_objective: tuple[float | None, ...] | None = None
    """One label per objective (same values as ``mu``, None = no opinion), in the order of
    :attr:`Comparison.features`; None when not given."""
    highlights: tuple[Highlight, ...] = ()
    """Stretches of the segments the teacher marked as best or worst for an objective."""

    def __post_init__(self) -> None:
        mu = _label("ComparisonAnswer.mu", self.mu)
        if self.text is not None and not isinstance(self.text, str):
            raise ValueError(
                f"ComparisonAnswer.text must be a str or None, got {type(self.text).__name__}"
            )
        if self.text is not None:
            check_text(self.text, "ComparisonAnswer.text")
        per = self.per_objective
        if per is not None:
            if isinstance(per, (str, bytes)) or not isinstance(per, Iterable):
                raise ValueError(
                    f"ComparisonAnswer.per_objective must be a sequence of labels or None, "
                    f"got {type(per).__name__}"
                )
            per = tuple(
                _label(f"ComparisonAnswer.per_objective[{i}]", v) for i, v in enumerate(per)
            )
        hl = self.highlights
        if isinstance(hl, Highlight) or not isinstance(hl, Iterable):
            raise ValueError(
                f"ComparisonAnswer.highlights must be a sequence of Highlight, "
                f"got {type(hl).__name__}"
            )
        hl = tuple(hl)
        for i, h in enumerate(hl):
            if not isinstance(h, Highlight):
                raise ValueError(
                    f"ComparisonAnswer.highlights[{i}] must be a Highlight, got {type(h).__name__}"
                )
        object.__setattr__(self, "mu", mu)
        object.__setattr__(self, "per_objective", per)
        object.__setattr__(self, "highlights", hl)

    @property
    def skipped(self) -> bool:
        """True if the teacher skipped the overall comparison (``mu is None``)."""
        return self.mu is None

    def to_payload(self) -> dict[str, Any]:
        """Return a JSON-able dict."""
        return {
            "kind": self.kind,
            "mu": self.mu,
            "text": self.text,
            "per_objective": None if self.per_objective is None else list(self.per_objective),
            "highlights": [h.to_payload() for h in self.highlights],
        }

    @classmethod
    def from_payload(cls, payload: Mapping[str, Any]) -> ComparisonAnswer:
        """Rebuild from :meth:`to_payload`'s output (raises ValueError if malformed).

        Only ``kind`` and ``mu`` are required: a missing ``text`` or ``per_objective`` is None
        and missing ``highlights`` are none, as in a hand-written or another tool's file.
        """
        p = _fields(payload, cls, ("mu",), optional=("text", "per_objective", "highlights"))
        highlights = p.get("highlights", [])
        if not isinstance(highlights, list):
            raise ValueError("ComparisonAnswer payload 'highlights' must be a list")
        return cls(
            mu=p["mu"],
            text=p.get("text"),
            per_objective=p.get("per_objective"),
            highlights=tuple(Highlight.from_payload(h) for h in highlights),
        )

    def validate_for(self, query: Comparison) -> None:
        """Raise ValueError unless this answer fits ``query`` (see :func:`check_answer`)."""
        check_answer(query, self)


@dataclass(frozen=True, eq=False, repr=False)
class Comparison(_Query):
    """Compare two segments of equal shape (random optimization, PEBBLE, MOSAIC)."""

    kind: ClassVar[str] = "comparison"
    answer_type: ClassVar[type] = ComparisonAnswer

    seg0: np.ndarray
    """First segment, shape (T, d): T time steps of d features (e.g. observation and action)."""
    seg1: np.ndarray
    """Second segment, same shape (T, d) as ``seg0``."""
    features: tuple[str, ...] | None = None
    """Names of the objectives the teacher may label one by one (``per_objective``,
    highlights), unique and non-empty; None when there are none."""
    context: dict[str, Any] = field(default_factory=dict)
    """Free JSON-able context (e.g. env id, step, true returns); part of the content id."""

    def __post_init__(self) -> None:
        seg0 = _array("Comparison.seg0", self.seg0, ndim=2, shape_doc="(T, d)")
        seg1 = _array("Comparison.seg1", self.seg1, ndim=2, shape_doc="(T, d)")
        if seg0.shape != seg1.shape:
            raise ValueError(
                f"Comparison.seg0 and seg1 must have the same shape (T, d), got {seg0.shape} "
                f"and {seg1.shape}"
            )
        features = self.features
        if features is not None:
            if isinstance(features, (str, bytes)) or not isinstance(features, Iterable):
                raise ValueError(
                    f"Comparison.features must be a sequence of names or None, got {features!r}"
                )
            features = tuple(features)
            for i, name in enumerate(features):
                if not isinstance(name, str) or not name:
                    raise ValueError(
                        f"Comparison.features[{i}] must be a non-empty str, got {name!r}"
                    )
                check_text(name, f"Comparison.features[{i}]")
            if len(set(features)) != len(features):
                raise ValueError(f"Comparison.features must be unique, got {features}")
            if not features:
                raise ValueError("Comparison.features must be None or non-empty, got ()")
        object.__setattr__(self, "seg0", seg0)
        object.__setattr__(self, "seg1", seg1)
        object.__setattr__(self, "features", features)
        object.__setattr__(self, "context", _context("Comparison.context", self.context))

    def to_payload(self) -> dict[str, Any]:
        """Return a JSON-able dict (arrays encoded exactly)."""
        return {
            "kind": self.kind,
            "seg0": encode_array(self.seg0),
            "seg1": encode_array(self.seg1),
            "features": None if self.features is None else list(self.features),
            "context": self.context,
        }

    @classmethod
    def from_payload(cls, payload: Mapping[str, Any]) -> Comparison:
        """Rebuild from :meth:`to_payload`'s output (raises ValueError if malformed)."""
        p = _fields(payload, cls, ("seg0", "seg1", "features", "context"))
        return cls(
            seg0=decode_array(p["seg0"], field="Comparison.seg0"),
            seg1=decode_array(p["seg1"], field="Comparison.seg1"),
            features=p["features"],
            context=p["context"],
        )

    def check(self, answer: Answer) -> None:
        """Raise ValueError unless ``answer`` is a :class:`ComparisonAnswer` that fits.

        Per-objective labels must be one per feature (when the query names its features), and
        highlights must lie within the segments and name a feature or an objective index.
        """
        self._check_answer_type(answer)
        features = self.features
        n_obj = len(features) if features is not None else None
        if answer.per_objective is not None:
            if n_obj is not None and len(answer.per_objective) != n_obj:
                raise ValueError(
                    f"ComparisonAnswer.per_objective must have one label per feature "
                    f"({n_obj}: {list(features)}), got {len(answer.per_objective)}"
                )
            n_obj = len(answer.per_objective)
        T = self.seg0.shape[0]
        for i, h in enumerate(answer.highlights):
            if h.stop > T:
                raise ValueError(
                    f"ComparisonAnswer.highlights[{i}].stop must be <= T={T} (segment length), "
                    f"got {h.stop}"
                )
            if isinstance(h.objective, str):
                if features is None or h.objective not in features:
                    raise ValueError(
                        f"ComparisonAnswer.highlights[{i}].objective {h.objective!r} is not one "
                        f"of the query's features {features}"
                    )
            elif n_obj is not None and h.objective >= n_obj:
                raise ValueError(
                    f"ComparisonAnswer.highlights[{i}].objective must be an index in "
                    f"[0, {n_obj - 1}], got {h.objective}"
                )

    def __repr__(self) -> str:
        return (
            f"Comparison(query_id={self.query_id!r}, segments=2 x {_shape(self.seg0)}, "
            f"features={self.features})"
        )


# ----------------------------------------------------------------------------------- Ranking
def _tiers(name: str, value: Any) -> tuple[tuple[int, ...], ...]:
    if isinstance(value, (str, bytes, Mapping)) or not isinstance(value, Iterable):
        raise ValueError(f"{name} must be a sequence of tiers (sequences of option indices), "
                         f"got {type(value).__name__}")
    tiers = []
    for t, tier in enumerate(value):
        if isinstance(tier, (str, bytes, Mapping)) or not isinstance(tier, Iterable):
            raise ValueError(f"{name}[{t}] must be a sequence of option indices, "
                             f"got {type(tier).__name__}")
        items = tuple(_int(f"{name}[{t}][{i}]", x) for i, x in enumerate(tier))
        if not items:
            raise ValueError(f"{name}[{t}] must hold at least one option index, got none")
        tiers.append(items)
    if not tiers:
        raise ValueError(f"{name} must rank at least one option, got no tiers")
    flat = [i for tier in tiers for i in tier]
    if min(flat) < 0:
        raise ValueError(f"{name} indices must be >= 0, got {min(flat)}")
    if len(set(flat)) != len(flat):
        dup = next(i for i in flat if flat.count(i) > 1)
        raise ValueError(f"{name} ranks option {dup} more than once")
    return tuple(tiers)


@dataclass(frozen=True)
class RankingAnswer:
    """Answer to a :class:`Ranking`: the ranked options as tiers, most preferred first.

    ``tiers[0]`` holds the most preferred option(s), ``tiers[1]`` the next, and so on; options
    in one tier are tied (only where the query's ``ties`` allows). A partial ranking
    (``complete=False`` queries) ranks a prefix: options it leaves out count as tied below
    every ranked one.
    """

    kind: ClassVar[str] = "ranking"

    tiers: tuple[tuple[int, ...], ...]
    """Option indices by tier, best first; each index at most once."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "tiers", _tiers("RankingAnswer.tiers", self.tiers))

    @classmethod
    def from_order(cls, order: Iterable[int]) -> RankingAnswer:
        """A strict ranking from option indices, best first (one option per tier)."""
        return cls(tiers=tuple((int(i),) for i in order))

    @property
    def order(self) -> tuple[int, ...]:
        """The ranked indices, best first, ties in the order given."""
        return tuple(i for tier in self.tiers for i in tier)

    def ranks(self, k: int) -> np.ndarray:
        """Rank of each of ``k`` options, shape (k,), 1 = best.

        Tied options share the mean of the ranks they occupy (as ``scipy.stats.rankdata``'s
        "average"); options a partial ranking leaves out share the mean of the remaining ranks.
        """
        r = np.empty(k)
        position = 0
        seen: set[int] = set()
        for tier in self.tiers:
            r[list(tier)] = position + (len(tier) + 1) / 2
            position += len(tier)
            seen.update(tier)
        rest = [i for i in range(k) if i not in seen]
        if rest:
            r[rest] = position + (len(rest) + 1) / 2
        return r

    def to_payload(self) -> dict[str, Any]:
        """Return a JSON-able dict."""
        return {"kind": self.kind, "tiers": [list(t) for t in self.tiers]}

    @classmethod
    def from_payload(cls, payload: Mapping[str, Any]) -> RankingAnswer:
        """Rebuild from :meth:`to_payload`'s output (raises ValueError if malformed)."""
        return cls(tiers=_fields(payload, cls, ("tiers",))["tiers"])

    def validate_for(self, query: Ranking) -> None:
        """Raise ValueError unless this answer fits ``query`` (see :func:`check_answer`)."""
        check_answer(query, self)


@dataclass(frozen=True, eq=False, repr=False)
class Ranking(_Query):
    """Order k options from most to least preferred (the paper's Fig. 7 validation screen).

    The options are :class:`Option` s: for option selection, reproductions with their
    objectives and preference coordinates. A ranking of trajectory *segments* (as a
    :class:`Comparison` compares two) fits the same type: each segment is an Option whose
    ``trajectory`` is the segment (T, d) (observations, or observations and actions), whose
    ``objectives`` are its per-objective returns (or its return, shape (1,)), and whose
    ``meta`` says where it comes from (e.g. ``{"segment": 3, "start": 120}``); a learner of
    rewards from rankings reads ``RankingAnswer.tiers`` as the Plackett-Luce order of those
    segments.
    """

    kind: ClassVar[str] = "ranking"
    answer_type: ClassVar[type] = RankingAnswer

    options: tuple[Option, ...]
    """The k >= 2 options to order; all have the same trajectory dimension d and objective
    count."""
    complete: bool = True
    """True: every option must be ranked (a full order); False: a prefix of at least one
    tier (the rest count as tied last)."""
    ties: bool = False
    """Whether a tier may hold more than one option (options judged equally good)."""
    context: dict[str, Any] = field(default_factory=dict)
    """Free JSON-able context (task name, demonstration, study); part of the content id."""

    def __post_init__(self) -> None:
        if isinstance(self.options, (Option, str, bytes, Mapping)) or not isinstance(
            self.options, Iterable
        ):
            raise ValueError(
                f"Ranking.options must be a sequence of Option, got {type(self.options).__name__}"
            )
        options = tuple(self.options)
        if len(options) < 2:
            raise ValueError(f"Ranking.options must hold at least 2 options, got {len(options)}")
        for i, opt in enumerate(options):
            if not isinstance(opt, Option):
                raise ValueError(
                    f"Ranking.options[{i}] must be an Option, got {type(opt).__name__}")
        d, k = options[0].trajectory.shape[1], options[0].objectives.shape[0]
        for i, opt in enumerate(options[1:], start=1):
            if opt.trajectory.shape[1] != d or opt.objectives.shape[0] != k:
                raise ValueError(
                    f"Ranking.options[{i}] must have trajectory dimension d={d} and k={k} "
                    f"objectives like options[0], got d={opt.trajectory.shape[1]}, "
                    f"k={opt.objectives.shape[0]}"
                )
        object.__setattr__(self, "options", options)
        object.__setattr__(self, "complete", _bool("Ranking.complete", self.complete))
        object.__setattr__(self, "ties", _bool("Ranking.ties", self.ties))
        object.__setattr__(self, "context", _context("Ranking.context", self.context))

    def to_payload(self) -> dict[str, Any]:
        """Return a JSON-able dict (arrays encoded exactly)."""
        return {
            "kind": self.kind,
            "options": [opt.to_payload() for opt in self.options],
            "complete": self.complete,
            "ties": self.ties,
            "context": self.context,
        }

    @classmethod
    def from_payload(cls, payload: Mapping[str, Any]) -> Ranking:
        """Rebuild from :meth:`to_payload`'s output (raises ValueError if malformed)."""
        p = _fields(payload, cls, ("options", "complete", "ties", "context"))
        if not isinstance(p["options"], list):
            raise ValueError(f"Ranking payload 'options' must be a list, got {type(p['options'])}")
        return cls(
            options=tuple(Option.from_payload(o) for o in p["options"]),
            complete=p["complete"],
            ties=p["ties"],
            context=p["context"],
        )

    def check(self, answer: Answer) -> None:
        """Raise ValueError unless ``answer`` is a :class:`RankingAnswer` that fits this query.

        Its indices must be options; a :attr:`complete` ranking must rank every option, and
        one without :attr:`ties` must put one option in each tier.
        """
        self._check_answer_type(answer)
        k = len(self.options)
        flat = answer.order
        if max(flat) >= k:
            raise ValueError(
                f"RankingAnswer.tiers index {max(flat)} is out of range for {k} options "
                f"(0..{k - 1})")
        if self.complete and len(flat) != k:
            missing = sorted(set(range(k)) - set(flat))
            raise ValueError(f"RankingAnswer must rank every option of a complete ranking; "
                             f"options {missing} are missing")
        if not self.ties and any(len(t) > 1 for t in answer.tiers):
            tier = next(t for t in answer.tiers if len(t) > 1)
            raise ValueError(f"RankingAnswer ties options {list(tier)}, but the query allows "
                             f"no ties (Ranking.ties=False)")

    def __repr__(self) -> str:
        return (
            f"Ranking(query_id={self.query_id!r}, options={len(self.options)} x "
            f"{_shape(self.options[0].trajectory)}, complete={self.complete}, ties={self.ties})"
        )


# ------------------------------------------------------------------------------- registries
Query = Choice | Rating | Comparison | Ranking
"""Any query."""
Answer = ChoiceAnswer | RatingAnswer | ComparisonAnswer | RankingAnswer
"""Any answer."""

QUERY_TYPES: dict[str, type] = {"choice": Choice, "rating": Rating, "comparison": Comparison,
                                 "ranking": Ranking}
"""Query class by kind."""
ANSWER_TYPES: dict[str, type] = {
    "choice": ChoiceAnswer,
    "rating": RatingAnswer,
    "comparison": ComparisonAnswer,
    "ranking": RankingAnswer,
}
"""Answer class by kind (the kind of the query it answers)."""


def shows_segments(query: Query) -> bool:
    """Whether ``query`` is a choice or ranking of segments.

    True when every option has ``meta[SEGMENT_KEY]``: people watch such options as clips
    rather than read their objectives.
    """
    return isinstance(query, (Choice, Ranking)) and all(
        SEGMENT_KEY in opt.meta for opt in query.options)


def _lookup(registry: dict[str, type], payload: Any, what: str) -> type:
    if not isinstance(payload, Mapping):
        raise ValueError(f"{what} payload must be a dict, got {type(payload).__name__}")
    kind = payload.get("kind")
    if kind not in registry:
        raise ValueError(f"{what} payload has unknown kind {kind!r}; known: {sorted(registry)}")
    return registry[kind]


def query_from_payload(payload: Mapping[str, Any]) -> Query:
    """Rebuild any query from its payload, dispatching on ``payload["kind"]``.

    Raises:
        ValueError: if the kind is unknown or the payload is malformed.
    """
    return _lookup(QUERY_TYPES, payload, "query").from_payload(payload)


def answer_from_payload(payload: Mapping[str, Any]) -> Answer:
    """Rebuild any answer from its payload, dispatching on ``payload["kind"]``.

    Raises:
        ValueError: if the kind is unknown or the payload is malformed.
    """
    return _lookup(ANSWER_TYPES, payload, "answer").from_payload(payload)


def check_answer(query: Query, answer: Answer) -> None:
    """Raise ValueError unless ``answer`` is a valid answer to ``query``.

    Checks the answer's type, that a choice index is in range and "back" is allowed, that stars
    are on the scale, that a ranking fits its options, and that per-objective labels and
    highlights fit the compared segments: each kind's rules are its query's ``check`` method
    (:meth:`Choice.check`, :meth:`Rating.check`, :meth:`Comparison.check`,
    :meth:`Ranking.check`).

    Args:
        query: a :class:`Choice`, :class:`Rating`, :class:`Comparison` or :class:`Ranking`.
        answer: the answer to check.

    Raises:
        ValueError: naming what does not fit.
    """
    if not isinstance(query, _Query):
        raise ValueError(
            f"query must be a Choice, Rating, Comparison or Ranking, got {type(query).__name__}"
        )
    query.check(answer)
