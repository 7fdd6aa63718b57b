"""The closed-class words the offline parser reads, beside the features' own words.

Segment names, sentiment, negation, intensity, comparison and preference words, and the phrases
of time and excess. The word sets are lower case and matched against a token's normal form
(:func:`agents.common.text.clauses.norm`) or its raw lower-case text. The feature words
live in :mod:`agents.common.text.lexicon`.
"""

from __future__ import annotations

import re

__all__ = [
    "ALT_NOUNS",
    "ALT_NUMS",
    "ALT_WORDS",
    "BETTER",
    "BOTH",
    "CARRY",
    "CLAUSE_DEPS",
    "EQUAL",
    "EXCESS",
    "INTENSIFIERS",
    "LESS",
    "LOSE_VERBS",
    "MORE",
    "NEGATIVE",
    "NEGATORS",
    "NORMAL",
    "POSITIVE",
    "PREF_VERBS",
    "PREPS",
    "WHEN_PHRASES",
    "WIN_VERBS",
    "WORSE",
]


CLAUSE_DEPS = {"ROOT", "conj", "advcl", "ccomp", "parataxis", "relcl"}
"""spaCy dependency labels of a verb that starts a clause (pipeline step 2)."""

ALT_NOUNS = {"option", "robot", "trajectory", "video", "clip", "run", "path", "version",
              "number", "candidate", "segment", "choice", "demo", "attempt", "alternative",
              "bot", "one", "route", "trial", "sample", "movie", "take", "rollout", "agent"}
"""Nouns that name a segment before a number: "option 1", "robot two", "#2"."""

ALT_WORDS = {"first": 0, "former": 0, "1st": 0, "second": 1, "latter": 1, "2nd": 1}
"""Ordinal words naming a segment: 0 the first ("A"), 1 the second ("B")."""

ALT_NUMS = {"a": 0, "1": 0, "one": 0, "b": 1, "2": 1, "two": 1}
"""Numbers after an :data:`ALT_NOUNS` word: 0 the first segment, 1 the second."""

CARRY = {"it", "its", "itself", "this", "that", "this one", "that one"}
"""Words that refer to the segment of the previous clause."""

BOTH = {"both", "neither", "each"}
"""Words that refer to both segments."""

POSITIVE = {"like", "love", "enjoy", "appreciate", "prefer", "good", "great", "nice", "well",
        "fine", "safe", "excellent", "perfect", "happy", "glad", "pleasant", "comfortable",
        "smart", "sensible", "impressive", "polite", "respectful", "wise", "reasonable",
        "better", "best", "awesome", "lovely", "admire", "commend", "solid", "cool",
        "brilliant", "fantastic", "superb", "thankfully", "luckily", "positive", "plus",
        "pleased", "correct", "ideal", "okay", "ok", "satisfying", "neat", "kudos",
        "bonus", "reassuring", "win", "professional", "considerate", "courteous", "graceful",
        "sweet", "decent", "fair", "amazing", "wonderful", "liked", "loved", "enjoyed"}
"""Positive sentiment words (lemmas or raw words), +1 each."""

NEGATIVE = {"dislike", "hate", "bad", "worse", "worst", "poor", "terrible", "awful", "dangerous",
        "unsafe", "risky", "scary", "annoying", "annoy", "bother", "reckless", "rude",
        "problem", "mistake", "unfortunately", "sadly", "disappoint", "disappointing",
        "frustrating", "frustrate", "concern", "worry", "worrying", "uncomfortable", "wish",
        "sloppy", "pointless", "careless", "alarming", "nervous", "irritating", "irritate",
        "horrible", "downside", "unacceptable", "ridiculous", "negative", "minus", "wrong",
        "clumsy", "aggressive", "creepy", "painful", "issue", "hated", "disliked", "fault",
        "lame", "ugly", "shame", "regret", "scare", "terrify", "nervy", "unnerving", "awkward",
        "bump", "crash", "collide", "scrape", "smash", "slam"}
"""Negative sentiment words (lemmas or raw words), -1 each."""

INTENSIFIERS = {"very", "really", "much", "way", "so", "extremely", "far", "lot", "super",
           "incredibly", "totally", "completely", "absolutely", "seriously", "too", "hugely",
           "significantly", "massively", "insanely", "terribly", "awfully"}
"""Intensifiers: each raises a clause's intensity by 0.5, up to 2."""

NEGATORS = {"not", "n't", "never", "no", "without", "nor", "nothing"}
"""Negation words: they flip a sentiment word or, else, the clause's value."""

MORE = {"more", "higher", "greater", "bigger", "increase", "extra", "plenty", "lot", "larger",
         "much"}
"""Comparison words that make a named feature "high" (reversed for inverse keywords)."""

LESS = {"less", "lower", "fewer", "smaller", "reduce", "little", "minimal", "least"}
"""Comparison words that make a named feature "low" (reversed for inverse keywords)."""

BETTER = {"better", "best", "preferable", "superior", "winner", "favorite", "favourite",
           "pick", "choice", "good", "great", "nicer", "safer", "top", "ideal",
           "stronger", "smarter"}
"""Words after "X is/was" that prefer X."""

WORSE = {"worse", "worst", "inferior", "loser", "bad", "weaker", "poor", "poorer", "terrible",
          "awful"}
"""Words after "X is/was" that prefer the other segment."""

PREF_VERBS = {"prefer", "pick", "choose", "select", "favor", "favour", "vote", "take", "want",
               "recommend", "back", "trust", "go", "opt", "side", "stick", "keep", "rate",
               "rank"}
"""Verbs whose object is the preferred segment ("I prefer A", "go with B")."""

WIN_VERBS = {"win", "outperform", "beat", "edge", "trump", "dominate", "triumph"}
"""Verbs whose subject is the preferred segment ("B wins")."""

LOSE_VERBS = {"lose"}
"""Verbs whose subject is the segment not preferred ("A lost")."""

EQUAL = re.compile(
    r"\b(the same|equal(ly)?|tie[ds]?|no difference|no real difference|can'?t decide|"
    r"cannot decide|can'?t tell|cannot tell|hard to (say|tell|choose)|toss-?up|indifferent|"
    r"either (one|is|would)|about even|just as (good|bad)|neither (one|is|was)|"
    r"both (were|are|seem|seemed|look|looked)( \w+)? ?(fine|good|bad|similar|okay|ok|alike|"
    r"equal|the same)|no preference|couldn'?t (choose|decide|tell))\b",
    re.IGNORECASE,
)
"""Phrases that give the preference 0.5 ("the same", "can't decide")."""

NORMAL = {"farther": "far", "further": "far", "closer": "close", "nearer": "near",
           "faster": "fast", "slower": "slow", "quicker": "quick", "worse": "bad",
           "safer": "safe", "higher": "high", "lower": "low", "taller": "tall",
           "smoother": "smooth", "jerkier": "jerky", "calmer": "calm", "gentler": "gentle",
           "speedier": "speedy", "slowest": "slow", "fastest": "fast", "closest": "close",
           "farthest": "far", "safest": "safe", "n't": "not", "people": "people",
           "persons": "person", "humans": "human", "walls": "wall", "pedestrians": "pedestrian",
           "hastily": "hasty", "swiftly": "swift", "slowed": "slow", "sped": "speed",
           "centre": "center", "humans'": "human"}
"""Word forms read as another lemma (comparatives, plurals, spellings)."""

PREPS = ("to", "from", "of", "into", "with", "at", "on")
"""Prepositions a value phrase may not end in to name its feature alone ("get to")."""

EXCESS = re.compile(r"\bthan (was |is |it |they )?(needed|necessary|required|it needed to|"
                     r"it had to|needed to be|called for|wanted)\b")
"""Phrases of excess ("faster than needed") that count as negative sentiment."""

WHEN_PHRASES = (
    ("end", ("at the end", "in the end", "towards the end", "toward the end", "near the end",
             "by the end", "at the last moment", "at the last second", "at the very end",
             "in the final", "at the finish", "in the last", "finally", "at last")),
    ("start", ("at the start", "at the beginning", "in the beginning", "at first",
               "initially", "early on", "from the start", "right at the start",
               "at the very start", "in the first", "to begin with", "right away")),
    ("middle", ("halfway", "midway", "half way", "in the middle of the run",
                "in the middle of the clip", "in the middle of the video",
                "in the middle of the episode", "in the middle of the trip", "mid-way")),
)
"""Phrases that point at a part of the segment ("at the end"), by part."""
