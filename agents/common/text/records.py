"""What a text parser returns: per-feature records and the overall preference."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal, Protocol, runtime_checkable

__all__ = ["FeedbackRecord", "ParsedFeedback", "TextParser", "VALUES", "WHEN", "check_record"]

VALUES: tuple[str, ...] = ("high", "low")
"""Allowed values of :attr:`FeedbackRecord.value`."""
WHEN: tuple[str | None, ...] = (None, "start", "middle", "end")
"""Allowed values of :attr:`FeedbackRecord.when`."""


@dataclass(frozen=True)
class FeedbackRecord:
    """One statement about one feature of one of the two compared segments (MOSAIC's tuple)."""

    feature: str
    """Objective name, one of the ``features`` the parser was given."""
    alternative: int
    """Which segment the statement is about: 0 (first, "A") or 1 (second, "B")."""
    sentiment: int
    """+1 if the teacher liked what the segment did with the feature, -1 if not."""
    value: Literal["high", "low"]
    """Whether the feature's value was "high" or "low" in that segment (for the objective as
    the env defines it: ``speed`` high = fast, ``humans`` high = far from people)."""
    intensity: float = 1.0
    """Emphasis in [1, 2]: 1 plain, more with intensifiers ("much", "way too")."""
    clause: str = ""
    """The clause the record was read from (for logs and explanations)."""
    when: str | None = None
    """The part of the segment the statement points at: "start", "middle", "end" ("at the
    end, A hit the wall"), or None. The search functions g_i put the highlight there."""

    def __post_init__(self) -> None:
        check_record(self)

    def __str__(self) -> str:
        """The record in words: ``"speed: B, liked, low"`` (``", at the end"`` with ``when``).

        ``print(*parse_feedback(text, features), sep="; ")`` prints a whole answer so.
        """
        where = {None: "", "start": ", at the start", "middle": ", in the middle",
                 "end": ", at the end"}[self.when]
        return (f"{self.feature}: {'AB'[self.alternative]}, "
                f"{'liked' if self.sentiment > 0 else 'disliked'}, {self.value}{where}")


def check_record(record: FeedbackRecord) -> None:
    """Raise ValueError naming the field unless ``record``'s fields are in range."""
    if not isinstance(record.feature, str) or not record.feature:
        raise ValueError(f"FeedbackRecord.feature must be a non-empty str, got {record.feature!r}")
    if record.alternative not in (0, 1) or isinstance(record.alternative, bool):
        raise ValueError(f"FeedbackRecord.alternative must be 0 or 1, got {record.alternative!r}")
    if record.sentiment not in (-1, 1) or isinstance(record.sentiment, bool):
        raise ValueError(f"FeedbackRecord.sentiment must be -1 or +1, got {record.sentiment!r}")
    if record.value not in VALUES:
        raise ValueError(f"FeedbackRecord.value must be 'high' or 'low', got {record.value!r}")
    if record.when not in WHEN:
        raise ValueError(f"FeedbackRecord.when must be one of {WHEN}, got {record.when!r}")
    if not 1.0 <= float(record.intensity) <= 2.0:
        raise ValueError(f"FeedbackRecord.intensity must be in [1, 2], got {record.intensity!r}")


@dataclass(frozen=True)
class ParsedFeedback:
    """Everything a parser read from one answer's text."""

    preference: float | None
    """0.0 first segment preferred, 1.0 second, 0.5 equal, None if the text does not say."""
    records: tuple[FeedbackRecord, ...] = ()
    """Per-feature statements, in the order they appear."""
    backend: str = "offline"
    """Which parser produced this ("offline", "llm", or "offline (fallback)")."""
    warnings: tuple[str, ...] = field(default=())
    """Why parts of the text were not understood (unknown language, no known feature, ...)."""


@runtime_checkable
class TextParser(Protocol):
    """A pluggable parser: text + feature names -> :class:`ParsedFeedback`."""

    def parse(self, text: str, features: tuple[str, ...]) -> ParsedFeedback:
        """Read ``text`` (free-form comparison feedback) about the objectives ``features``."""
        ...
