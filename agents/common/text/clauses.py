"""Reading one clause: the token-matching helpers and the reading steps of the offline parser.

:class:`~agents.common.text.offline.OfflineParser` cuts a text into :class:`Clause` objects and
runs, on each in text order, :func:`read_segment` (who, pipeline step 3),
:func:`read_sentiment` (step 6's words, negation and intensity), :func:`read_features` (steps 4
and 5) and :func:`drop_bare_mentions`; each step writes its findings into the clause.
"""

from __future__ import annotations

from typing import Any

from agents.common.text.lexicon import FeatureLexicon
from agents.common.text.words import (
    EXCESS,
    INTENSIFIERS,
    LESS,
    MORE,
    NEGATIVE,
    NEGATORS,
    NORMAL,
    POSITIVE,
    PREPS,
    WHEN_PHRASES,
)

__all__ = [
    "Clause",
    "drop_bare_mentions",
    "norm",
    "read_features",
    "read_segment",
    "read_sentiment",
]


def norm(token: Any) -> str:
    """A spaCy token's normal form: its :data:`NORMAL` entry, else its lower-case lemma."""
    text = token.text.lower()
    if text in NORMAL:
        return NORMAL[text]
    lemma = token.lemma_.lower()
    return NORMAL.get(lemma, lemma)


def _find(phrases: tuple[str, ...], lemmas: list[str], texts: list[str]) -> list[int]:
    """Start positions where a (multi-word) phrase matches the lemmas or the raw words."""
    hits: list[int] = []
    for phrase in phrases:
        words = phrase.split()
        n = len(words)
        for i in range(len(lemmas) - n + 1):
            if lemmas[i:i + n] == words or texts[i:i + n] == words:
                hits.append(i)
    return hits


def _alone(phrase: str, others: set[str], clause: Clause, weak: tuple[str, ...] = ()) -> bool:
    """Whether a value phrase names its feature by itself in ``clause``.

    It must belong to no other active feature, must not be one of the feature's ``weak`` words
    and must not end in a preposition ("get to the wall" is about the wall, not the goal).
    """
    return (
        phrase not in others
        and phrase not in weak
        and phrase.split()[-1] not in PREPS
        and bool(_find((phrase,), clause.lemmas, clause.texts))
    )


def _spans(phrases: tuple[str, ...], clause: Clause) -> list[tuple[int, int]]:
    """(start, stop) token positions of every match of ``phrases`` in ``clause``."""
    out = []
    for phrase in phrases:
        n = len(phrase.split())
        out.extend((i, i + n) for i in _find((phrase,), clause.lemmas, clause.texts))
    return out


def _phrase_positions(lex: dict[str, FeatureLexicon], clause: Clause) -> set[int]:
    """Token positions inside a multi-word value phrase of any feature."""
    pos: set[int] = set()
    for x in lex.values():
        for a, b in _spans(tuple(p for p in (*x.high, *x.low) if " " in p), clause):
            pos.update(range(a, b))
    return pos


def _keyword_hits(lex: dict[str, FeatureLexicon], clause: Clause) -> dict[str, list[int]]:
    """Keyword matches per feature, minus those inside a longer match of another feature.

    "power" in "power lines" is an obstacle, not energy.
    """
    spans = {f: _spans(x.keywords, clause) for f, x in lex.items()}
    out: dict[str, list[int]] = {}
    for f, mine in spans.items():
        keep = [a for a, b in mine if not any(
            a2 <= a and b <= b2 and (b2 - a2) > (b - a)
            for g, theirs in spans.items() if g != f for a2, b2 in theirs)]
        out[f] = keep
    return out


def _value_hits(x: FeatureLexicon, clause: Clause) -> tuple[list[int], list[int]]:
    """Start positions of the high and low words of ``x``, longest match first.

    A word inside a longer matched phrase does not count on its own ("reach" in "never reach").
    """
    spans = [(a, b, True) for a, b in _spans(x.high, clause)] + [
        (a, b, False) for a, b in _spans(x.low, clause)]
    keep = [(a, b, h) for a, b, h in spans if not any(
        a2 <= a and b <= b2 and (b2 - a2) > (b - a) for a2, b2, _ in spans)]
    return [a for a, _, h in keep if h], [a for a, _, h in keep if not h]


def drop_bare_mentions(clause: Clause, lex: dict[str, FeatureLexicon]) -> None:
    """Drop a built feature that a clause names without a value word when another one has one.

    "flew too low over the houses": height, not the distance to obstacles.
    """
    valued = {f for f, v in clause.features.items() if v is not None}
    if not valued:
        return
    for f in [f for f, v in clause.features.items() if v is None]:
        if lex[f].weak:
            del clause.features[f]


def _when(texts: list[str]) -> str | None:
    """The part of the segment a clause points at ("at the end, A hit the wall"), if any."""
    joined = " " + " ".join(texts) + " "
    for part, phrases in WHEN_PHRASES:
        if any(f" {p} " in joined for p in phrases):
            return part
    return None


class Clause:
    """One clause of a text and what the reading steps found in it.

    Args:
        tokens: the clause's spaCy tokens, in any order (kept sorted by position in the doc).
    """

    def __init__(self, tokens: list[Any]) -> None:
        self.tokens = sorted(tokens, key=lambda t: t.i)
        """The spaCy tokens, in text order."""
        self.lemmas = [norm(t) for t in self.tokens]
        """Each token's normal form (:func:`norm`)."""
        self.texts = [t.text.lower() for t in self.tokens]
        """Each token's lower-case text."""
        self.alt: int | None = None
        """The segment talked about: 0, 1, -1 (both) or None (unknown); :func:`read_segment`."""
        self.explicit = False
        """Whether the clause mentions a segment itself (else it carries the previous one)."""
        self.sentiment = 0.0
        """Summed sentiment: > 0 liked, < 0 disliked, 0 no cue; :func:`read_sentiment`."""
        self.value_negated = False
        """Whether a negation flips the features' values ("did not reach the star")."""
        self.intensity = 1.0
        """Emphasis in [1, 2], 0.5 more per intensifier."""
        self.features: dict[str, str | None] = {}
        """Feature name -> "high", "low" or None (named, value unknown); :func:`read_features`."""
        self.when = _when(self.texts)
        """The part of the segment pointed at: "start", "middle", "end" or None."""

    @property
    def text(self) -> str:
        """The clause's words joined by single spaces."""
        return " ".join(t.text for t in self.tokens)


# ---------------------------------------------------------------- the reading steps


def read_segment(clause: Clause, mentions: dict[int, int | str], last: int | None) -> int | None:
    """Set which segment ``clause`` talks about (``alt``) and whether it says so (``explicit``).

    Of the clause's mentions, a subject wins over a plain mention, and a plain mention over a
    comparison base ("than A", which means the other segment). "the other" is the segment not
    mentioned last, "it" the last one; a clause without a mention carries ``last``.

    Args:
        clause: the clause to read; its ``alt`` and ``explicit`` are set.
        mentions: token index -> 0/1 (a segment), "other", "carry" or "both", over the doc.
        last: the segment the previous clauses talked about last, or None.

    Returns:
        The segment later clauses carry: ``clause.alt`` when it is 0 or 1, else ``last``.
    """
    cands = _segment_candidates(clause, mentions, last)
    clause.explicit = bool(cands)
    if cands:
        rank, alt = min(cands, key=lambda x: x[0])
        clause.alt = 1 - alt if rank == 2 else alt
    else:
        clause.alt = last
    if clause.alt is not None and clause.alt >= 0:
        last = clause.alt
    return last


def _segment_candidates(
    clause: Clause, mentions: dict[int, int | str], last: int | None
) -> list[tuple[int, int]]:
    """(rank, segment) of each resolvable mention in ``clause``, in text order.

    Rank 0 a subject, 1 a plain mention, 2 after "than"/"unlike"/"compared"/"vs"; segment 0, 1
    or -1 (both).
    """
    found: list[tuple[int, int | str, Any]] = [
        (t.i, mentions[t.i], t) for t in clause.tokens if t.i in mentions
    ]
    in_clause = set(x.i for x in clause.tokens)
    cands: list[tuple[int, int]] = []  # (0 subject | 1 plain | 2 after "than", alt)
    for _, m, t in found:
        if isinstance(m, int):
            alt = m
        elif m == "other":
            alt = 1 - last if last is not None else None
        elif m == "carry":
            alt = last
        else:
            alt = -1  # both
        if alt is None:
            continue
        subj = t.dep_ in ("nsubj", "nsubjpass") or any(
            a.dep_ in ("nsubj", "nsubjpass") for a in t.ancestors if a.i in in_clause
        )
        base = alt >= 0 and (any(
            a.lower_ in ("than", "unlike", "compared", "versus", "vs")
            for a in t.ancestors
        ) or (t.i > 0 and t.doc[t.i - 1].lower_ in ("than", "vs", "versus")))
        cands.append((2 if base else 0 if subj else 1, alt))
    return cands


def read_sentiment(
    clause: Clause, lex: dict[str, FeatureLexicon], value_words: dict[str, set[str]]
) -> None:
    """Set the clause's ``sentiment``, ``intensity`` and ``value_negated``.

    Sentiment words count +1/-1, "too" -1.5 and excess ("than needed") -1; a negation of a
    sentiment word turns the sum round (to -1 when it is 0), any other negation flips the
    features' value instead.

    Args:
        clause: the clause to read.
        lex: the env's features by name.
        value_words: each feature's high and low words, by feature name.
    """
    score = _sentiment_words(clause)
    score, neg_sentiment = _negations(clause, lex, value_words, score)
    if neg_sentiment:
        score = -score if score else -1.0
    clause.sentiment = score


def _sentiment_words(clause: Clause) -> float:
    """The summed score of the clause's sentiment words; raises its ``intensity`` on the way."""
    c = clause
    score = 0.0
    for j, t in enumerate(c.tokens):
        lem = c.lemmas[j]
        if lem in POSITIVE or c.texts[j] in POSITIVE:
            score += 1
        elif lem in NEGATIVE or c.texts[j] in NEGATIVE:
            score -= 1
        if c.texts[j] == "too" and t.dep_ == "advmod":
            score -= 1.5
        if c.texts[j] in INTENSIFIERS and (
            t.head.pos_ in ("ADJ", "ADV") or (c.texts[j] not in ("so", "far") and
                                              t.head.pos_ == "VERB")
        ):
            c.intensity = min(2.0, c.intensity + 0.5)
    if EXCESS.search(" ".join(c.texts)):  # "way faster than needed"
        score -= 1
    return score


def _negations(
    clause: Clause, lex: dict[str, FeatureLexicon], value_words: dict[str, set[str]],
    score: float,
) -> tuple[float, bool]:
    """Read the clause's negations: flip ``value_negated`` for each that negates no sentiment.

    A negation inside a multi-word value phrase ("in no time") is part of that phrase. A
    value negation in a clause with "enough" also lowers ``score`` by 1.

    Returns:
        ``score`` after those changes, and whether a negation attaches to a sentiment word.
    """
    c = clause
    neg_sentiment = False
    in_phrase = _phrase_positions(lex, c)
    for j, t in enumerate(c.tokens):
        if not (t.dep_ == "neg" or c.texts[j] in NEGATORS or c.lemmas[j] == "not"):
            continue
        if j in in_phrase:  # "in no time", "no sudden stops": part of a value phrase
            continue
        head = t.head
        kids = {norm(k) for k in head.children}
        head_sent = norm(head) in POSITIVE | NEGATIVE or (
            head.lemma_ in ("be", "seem", "look", "feel", "sound")
            and bool(kids & (POSITIVE | NEGATIVE))
            and not kids & set().union(*value_words.values())
        )
        if head_sent:
            neg_sentiment = True
        else:
            c.value_negated = not c.value_negated
            if "enough" in c.texts:
                score -= 1
    return score, neg_sentiment


def read_features(
    clause: Clause, lex: dict[str, FeatureLexicon], value_words: dict[str, set[str]]
) -> None:
    """Add to ``clause.features`` each feature it names, with its value ("high"/"low"/None).

    A feature is named by a keyword, or by a value word that belongs to it alone (see
    :func:`_alone`). Reads ``clause.value_negated``, so :func:`read_sentiment` runs first.

    Args:
        clause: the clause to read.
        lex: the env's features by name.
        value_words: each feature's high and low words, by feature name.
    """
    kw_hits = _keyword_hits(lex, clause)
    for f, x in lex.items():
        hits = _feature_hits(f, x, clause, bool(kw_hits[f]), lex, value_words)
        if hits is None:
            continue
        clause.features[f] = _feature_value(x, clause, *hits)


def _feature_hits(
    f: str, x: FeatureLexicon, clause: Clause, named: bool, lex: dict[str, FeatureLexicon],
    value_words: dict[str, set[str]],
) -> tuple[list[int], list[int]] | None:
    """The high and low value hits of feature ``f`` in ``clause``; None if it is not there.

    For a feature named by a keyword: the start positions of its high and low words. Else one
    hit per value word of its own (:func:`_alone`), or None when there is none.
    """
    hi, lo = _value_hits(x, clause)
    if not named:
        others: set[str] = set().union(*(value_words[g] for g in lex if g != f))
        own_hi = [p for p in x.high if _alone(p, others, clause, x.weak)]
        own_lo = [p for p in x.low if _alone(p, others, clause, x.weak)]
        if not (own_hi or own_lo):
            return None
        hi = [1] * len(own_hi)
        lo = [1] * len(own_lo)
    return hi, lo


def _feature_value(x: FeatureLexicon, clause: Clause, hi: list[int], lo: list[int]) -> str | None:
    """A named feature's value from its hits: "high", "low" or None (no cue).

    More high than low hits (or the reverse) decide; equal counts go to the side whose last hit
    starts later (to "low" when both start at the same place); without hits,
    "more"/"less" words decide (reversed by an inverse keyword, "more effort"). A negated
    clause flips the result (None becomes "low").
    """
    c = clause
    value: str | None = None
    if len(hi) > len(lo):
        value = "high"
    elif len(lo) > len(hi):
        value = "low"
    elif hi and lo:
        value = "high" if max(hi) > max(lo) else "low"
    else:
        more = any(w in MORE for w in c.lemmas) or any(w in MORE for w in c.texts)
        less = any(w in LESS for w in c.lemmas) or any(w in LESS for w in c.texts)
        if more != less:
            inv = bool(_find(x.inverse, c.lemmas, c.texts))
            value = "high" if more != inv else "low"
    if c.value_negated:  # "did not get anywhere near the goal": low
        value = "high" if value == "low" else "low"
    return value
