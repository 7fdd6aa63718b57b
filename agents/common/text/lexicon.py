"""Feature vocabularies of the offline text parser: keywords, synonyms and value words per feature.

Each objective ("feature" in MOSAIC's words) of an environment has a :class:`FeatureLexicon`:
words that name it (``keywords``, matched on lemmas, multi-word phrases allowed), words that say
its value was high or low (``high`` / ``low``: "faster" means high speed), and nouns whose
*amount* runs against the objective (``inverse``: "more effort" means a *lower* control score).
The direction always refers to the objective as its name says (higher = more of it), e.g.
``humans`` is the distance to the nearest person, so "too close to the people" is a low value,
and "goal distance" is high when the robot is far from the goal.

Any name works: :func:`lexicon_for` uses the hand-written :data:`LEXICONS` where a name is (or
names) one of them, and builds the rest from the name's own words with
:func:`agents.common.text.generic.build_lexicon` (distance/adherence shapes, a generic synonym
table). A user who knows more passes :meth:`FeatureLexicon.from_name` with a description and
value words instead of a bare string.

:data:`FEATURE_SETS` gives the objective names of each environment id in vector-reward order,
read from the envs' own ``OBJECTIVES`` declarations (MO-Gymnasium's envs, which name none, are
listed here); :func:`features_for_env` also reads ``env.unwrapped.objectives`` of any other id.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

__all__ = ["FeatureLexicon", "LEXICONS", "FEATURE_SETS", "lexicon_for", "features_for_env",
           "feature_names"]


@dataclass(frozen=True)
class FeatureLexicon:
    """How people talk about one objective."""

    name: str
    """The objective's name, as in the env's ``objectives``."""
    keywords: tuple[str, ...]
    """Lemmas or lemma phrases that name the objective ("wall", "pedestrian", "speed")."""
    high: tuple[str, ...] = ()
    """Lemmas/phrases meaning a high value ("fast", "reach", "far from")."""
    low: tuple[str, ...] = ()
    """Lemmas/phrases meaning a low value ("slow", "bump", "close to")."""
    inverse: tuple[str, ...] = ()
    """Keywords whose amount runs against the objective ("effort" for control)."""
    description: str = ""
    """Plain-words description of a high value, for explanations ("keeping away from people")."""
    desired: str | None = "high"
    """The value most people like ("high" for distance to people); None when it depends on
    the person (speed). The parser's fallback sentiment when the text gives no cue, and the
    value it assumes for a liked feature that the text gives no value word for."""
    weak: tuple[str, ...] = ()
    """Value words too common to name the feature by themselves ("keep", "close"): they set
    the value once a keyword names it, but never detect it alone."""

    @classmethod
    def from_name(
        cls,
        name: str,
        description: str = "",
        *,
        high: Sequence[str] = (),
        low: Sequence[str] = (),
        keywords: Sequence[str] = (),
        desired: str | None = "",
    ) -> FeatureLexicon:
        """A lexicon for any objective name, built from its words (no hand-written lexicon needed).

        Args:
            name: the objective's name as the parser's records will carry it, in plain words
                ("distance to wall", "fuel") or as an identifier ("lane_keeping").
            description: optional words about it ("fuel burnt per km"); its content words
                become keywords and it is what :func:`explain_weights` says.
            high: extra words or phrases meaning a high value of it ("guzzle").
            low: extra words or phrases meaning a low value ("sip").
            keywords: extra words naming it ("gas", "petrol").
            desired: the value most people like ("high", "low", None: it depends); "" keeps
                the builder's guess.

        Returns:
            The lexicon (see :mod:`agents.common.text.generic` for how it is built).

        Raises:
            ValueError: for an empty name or a ``desired`` other than "high", "low", None, "".
        """
        from agents.common.text.generic import build_lexicon

        if not isinstance(name, str) or not name.strip():
            raise ValueError(f"name must be a non-empty str, got {name!r}")
        if desired not in ("high", "low", None, ""):
            raise ValueError(f"desired must be 'high', 'low', None or '', got {desired!r}")
        lex = build_lexicon(name, description, tuple(high), tuple(low), desired,
                            builtin=LEXICONS, factory=cls)
        return replace(lex, keywords=tuple(dict.fromkeys((*keywords, *lex.keywords))))


_L = FeatureLexicon

LEXICONS: dict[str, FeatureLexicon] = {
    lex.name: lex
    for lex in (
        _L(
            "goal",
            ("goal", "star", "target", "destination", "finish line"),
            high=("reach", "get to", "make it", "arrive", "hit the star", "head straight",
                  "closer to the star", "closer to the goal", "direct", "straight", "efficient",
                  "find", "get there"),
            low=("miss", "never reach", "far from the goal", "far from the star", "lose",
                 "wander", "detour", "lost", "aimless", "off course", "short of"),
            description="getting to the goal",
        ),
        _L(
            "humans",
            ("human", "person", "people", "pedestrian", "walker", "man", "woman", "guy",
             "crowd", "someone", "somebody", "passerby", "bystander", "individual", "folk",
             "anyone", "anybody", "everyone", "everybody", "nobody", "child", "kid"),
            high=("far from", "away from", "avoid", "give space", "room", "berth", "distance",
                  "safe", "safely", "respectful", "polite", "around", "steer clear", "yield",
                  "wait"),
            low=("close to", "near", "closer", "bump", "hit", "brush", "crash", "collide",
                 "cut off", "run into", "graze", "squeeze", "almost hit", "nearly hit",
                 "clip", "tight", "invade", "tailgate", "next to", "right by", "in front of",
                 "cut in front"),
            inverse=(),
            description="keeping away from people",
        ),
        _L(
            "speed",
            ("speed", "pace", "velocity", "tempo"),
            high=("fast", "quick", "quickly", "rapid", "rapidly", "rush", "hurry", "zoom",
                  "speed", "speedy", "race", "brisk", "swift", "hasty", "reckless", "dash",
                  "bolt", "speed up", "floor it", "high speed", "accelerate"),
            low=("slow", "slowly", "crawl", "sluggish", "careful", "carefully", "cautious",
                 "cautiously", "gentle", "leisurely", "take its time", "take time",
                 "slow down", "low speed", "creep", "dawdle", "hesitant", "hesitate", "calm",
                 "gradual", "patient", "timid", "brake", "stop", "pause", "calmly",
                 "barely move", "hardly move", "stall", "freeze"),
            description="driving fast",
            desired=None,
        ),
        _L(
            "walls",
            ("wall", "side", "edge", "border", "boundary", "middle", "center", "centre",
             "corridor", "hallway", "barrier"),
            high=("away from", "far from", "middle", "center", "centre", "clear of", "avoid"),
            low=("close to", "near", "hug", "scrape", "rub", "bump", "hit", "crash", "touch",
                 "graze", "brush", "along the wall", "skim", "closer", "against", "into",
                 "next to"),
            description="keeping clear of the walls",
        ),
        _L(
            "task",
            ("task", "button", "drawer", "window", "job", "success"),
            high=("press", "push", "complete", "finish", "succeed", "success", "accomplish",
                  "close", "open", "nail", "do the job", "get it done", "manage"),
            low=("fail", "miss", "never", "incomplete", "give up", "unfinished"),
            description="completing the task",
        ),
        _L(
            "closeness",
            ("object", "handle", "thing", "item", "close to the object"),
            high=("close to", "near", "closer", "straight to", "directly", "hover", "stay on",
                  "next to", "approach"),
            low=("far from", "away from", "wander", "drift", "stray", "far away", "distant",
                 "lose track"),
            description="staying close to the object",
        ),
        _L(
            "avoid_left",
            ("left", "left side", "left-hand", "port side"),
            high=("avoid", "stay right", "stay out", "keep out", "keep right", "right side",
                  "away from the left", "steer clear", "clear of"),
            low=("go", "swing", "veer", "drift", "cross", "wander", "enter", "move", "head",
                 "pass", "stray", "swerve", "into the left", "to the left", "lean"),
            description="staying out of the left side",
        ),
        _L(
            "height",
            ("height", "torso", "posture"),
            high=("tall", "upright", "high", "higher", "jump high", "stand", "straight",
                  "elevated", "lift"),
            low=("low", "lower", "crouch", "fall", "fell", "collapse", "squat", "hunch",
                 "drop", "sink", "droop", "stumble"),
            description="staying up high",
        ),
        _L(
            "control",
            ("effort", "energy", "torque", "control", "power", "force", "actuation"),
            high=("smooth", "efficient", "gentle", "economical", "graceful", "relaxed",
                  "fluid", "calm", "frugal", "minimal", "save", "smoothly", "gently",
                  "efficiently"),
            low=("jerky", "wasteful", "flail", "twitchy", "violent", "erratic", "spastic",
                 "shaky", "frantic", "thrash", "wild", "waste", "spasm", "jerkily", "jerk",
                 "shakily", "wildly"),
            inverse=("effort", "energy", "torque", "power", "force"),
            description="moving economically (little control effort)",
        ),
    )
}
"""Built-in lexicon of every objective name prefenvs' environments use."""

LUNAR_LANDER = ("landing", "shaping", "main engine fuel economy", "side engine fuel economy")
"""mo-lunar-lander's objectives, in its reward order. Its fuel entries are costs (minus the
fuel burnt), so their names say economy: a person who wants little fuel burnt weighs them up."""


def _feature_sets() -> dict[str, tuple[str, ...]]:
    from prefenvs.envs.mo_metaworld import OBJECTIVES as METAWORLD
    from prefenvs.envs.social_nav import OBJECTIVES as SOCIAL_NAV
    from prefenvs.envs.social_nav import PAPER_OBJECTIVES as SOCIAL_NAV_PAPER

    return {
        "prefenvs/SocialNav-v0": SOCIAL_NAV,
        "prefenvs/SocialNavPaper-v0": SOCIAL_NAV_PAPER,
        "prefenvs/MO-ButtonPress-v0": METAWORLD,
        "prefenvs/MO-ButtonPressWall-v0": METAWORLD,
        "prefenvs/MO-DrawerClose-v0": METAWORLD,
        "prefenvs/MO-WindowOpen-v0": METAWORLD,
        # MO-Gymnasium's envs name no objectives; their reward vectors are documented as
        "mo-halfcheetah-v5": ("speed", "control"),
        "mo-hopper-v5": ("speed", "height", "control"),
        # ... and mo-lunar-lander's as: +-100 on landing or crash, the shaping reward, minus
        # the main engine's and minus the side engines' fuel (high: less fuel burnt)
        "mo-lunar-lander-v3": LUNAR_LANDER,
        "mo-lunar-lander-continuous-v3": LUNAR_LANDER,
    }


FEATURE_SETS: dict[str, tuple[str, ...]] = _feature_sets()
"""Objective names per environment id, in the order of its vector reward (the prefenvs envs'
own ``OBJECTIVES``)."""

#: In the social-navigation task, reaching the star *is* the task; "goal" carries that talk.
_SOCIAL_TASK = FeatureLexicon(
    "task", ("mission", "task", "job"), high=("complete", "finish", "succeed"),
    low=("fail",), description="completing the run",
)


def feature_names(features: Sequence[str | FeatureLexicon]) -> tuple[str, ...]:
    """The names of ``features`` (strings as they are, lexicons by ``.name``)."""
    return tuple(f.name if isinstance(f, FeatureLexicon) else str(f) for f in features)


def lexicon_for(features: Sequence[str | FeatureLexicon]) -> dict[str, FeatureLexicon]:
    """Lexicons of ``features``, built from the names where no lexicon is given.

    A :class:`FeatureLexicon` is used as it is; a name that is a built-in objective takes
    :data:`LEXICONS`; any other name gets :meth:`FeatureLexicon.from_name`. Keywords that two
    built lexicons of the set share are kept only by the one whose name contains them (so
    "wall" stays with "distance to wall" when "distance to obstacles" also lists it).

    Args:
        features: objective names or lexicons, e.g. ``("task", "goal", "humans", ...)`` or
            ``("distance to wall", "goal distance", FeatureLexicon.from_name("fuel", ...))``.

    Returns:
        name -> :class:`FeatureLexicon`, in the order of ``features``.
    """
    from agents.common.text.generic import name_words

    names = feature_names(features)
    out: dict[str, FeatureLexicon] = {}
    social = "goal" in names and "humans" in names
    built: list[str] = []
    for item, name in zip(features, names, strict=True):
        if isinstance(item, FeatureLexicon):
            out[name] = item
        elif name == "task" and social:
            out[name] = _SOCIAL_TASK
        elif name in LEXICONS:
            out[name] = LEXICONS[name]
        else:
            out[name] = _built(name)
            built.append(name)
    if len(built) > 1:
        owners: dict[str, list[str]] = {}
        for name in built:
            for kw in out[name].keywords:
                owners.setdefault(kw, []).append(name)
        for name in built:
            words = name_words(name)
            own = set(words)
            keep = tuple(kw for kw in out[name].keywords
                         if len(owners[kw]) == 1 or kw in own)
            if len(words) > 1 and any(len(owners.get(w, ())) > 1 for w in words):
                # "main engine fuel" and "side engine fuel" share words: the whole name, a
                # longer match, claims a clause that names it from the other's "fuel"
                keep = (" ".join(words), *keep)
            if keep:
                out[name] = replace(out[name], keywords=keep)
    return out


_BUILT: dict[str, FeatureLexicon] = {}


def _built(name: str) -> FeatureLexicon:
    if name not in _BUILT:
        from agents.common.text.generic import WEAK

        lex = FeatureLexicon.from_name(name)
        if not any(lex.keywords[:len(b.keywords)] == b.keywords for b in LEXICONS.values()):
            # generic tables only; a lexicon taken from a built-in one keeps its rules
            lex = replace(lex, weak=tuple(w for w in (*lex.high, *lex.low) if w in WEAK))
        _BUILT[name] = lex
    return _BUILT[name]


def features_for_env(env_id: str) -> tuple[str, ...]:
    """Objective names of ``env_id``: :data:`FEATURE_SETS`, else the env's ``objectives``.

    Raises:
        KeyError: naming the known ids if ``env_id`` has no feature set and its env (if it can
            be made) declares no ``objectives`` / ``objective_names``.
    """
    if env_id in FEATURE_SETS:
        return FEATURE_SETS[env_id]
    names = None
    try:
        import gymnasium as gym

        env = gym.make(env_id)
        base = env.unwrapped
        names = getattr(base, "objectives", None) or getattr(base, "objective_names", None)
        env.close()
    except Exception:  # noqa: BLE001 - an id that cannot be made has no names either
        names = None
    if not names:
        raise KeyError(
            f"env_id {env_id!r} has no built-in feature set and declares no objectives; "
            f"known: {sorted(FEATURE_SETS)}; pass your own names (any words work)"
        )
    return tuple(str(n) for n in names)
