"""Objective weights Ω_w from all of a teacher's feedback, and their explanation in words.

The offline rule (MOSAIC leaves it open; this is ours). Every record says whether the teacher
liked (sentiment s = ±1) a high or low value (v = +1 for "high", -1 for "low") of a feature, with
an intensity e in [1, 2]; it votes ``s * v * e`` for that feature's weight ("B drove slower, which
I liked" votes -1 for speed). With ``score_f`` the sum of votes and ``n_f`` the number of records
for feature f, and N all records:

    w_f = (score_f + prior_f * c) / Z,    Z = sum_g |score_g + prior_g * c|,

with the prior ``prior`` (default 0 for every feature) weighted by ``c = prior_strength``
pseudo-records. So Σ|w| = 1, the sign says whether more of the feature is wanted, and a feature
never mentioned keeps its prior share. With no usable feedback at all the prior is returned
(normalized), or uniform weights if the prior is all zero.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence

import numpy as np

from agents.common.text.lexicon import lexicon_for
from agents.common.text.records import FeedbackRecord, ParsedFeedback

__all__ = ["objective_weights", "explain_weights", "labels_from_records", "omega_from_feedback"]


def objective_weights(
    feedback: Iterable[ParsedFeedback | FeedbackRecord],
    features: Sequence[str],
    *,
    prior: Mapping[str, float] | Sequence[float] | None = None,
    prior_strength: float = 1.0,
) -> np.ndarray:
    """Objective weights from all feedback (see the module docstring for the rule).

    Args:
        feedback: parsed answers and/or single records; records naming other features are
            ignored.
        features: the objective names, length k.
        prior: prior weights per feature (mapping or length-k sequence); None means all 0.
        prior_strength: how many records the prior is worth (>= 0).

    Returns:
        Weights, shape (k,), float64, with Σ|w| = 1.

    Raises:
        ValueError: if ``prior`` does not match ``features`` or ``prior_strength < 0``.
    """
    features = list(features)
    k = len(features)
    if k == 0:
        raise ValueError("features must name at least one objective, got none")
    if prior_strength < 0:
        raise ValueError(f"prior_strength must be >= 0, got {prior_strength}")
    if prior is None:
        p = np.zeros(k)
    elif isinstance(prior, Mapping):
        unknown = set(prior) - set(features)
        if unknown:
            raise ValueError(f"prior names unknown features {sorted(unknown)}; known {features}")
        p = np.array([float(prior.get(f, 0.0)) for f in features])
    else:
        p = np.asarray(prior, dtype=float)
        if p.shape != (k,):
            raise ValueError(f"prior must have shape ({k},) like features, got {p.shape}")
    score = np.zeros(k)
    index = {f: i for i, f in enumerate(features)}
    for item in feedback:
        records = item.records if isinstance(item, ParsedFeedback) else (item,)
        for r in records:
            if r.feature in index:
                v = 1.0 if r.value == "high" else -1.0
                score[index[r.feature]] += r.sentiment * v * float(r.intensity)
    total = score + prior_strength * p
    z = np.abs(total).sum()
    if z > 0:
        return total / z
    zp = np.abs(p).sum()
    return p / zp if zp > 0 else np.full(k, 1.0 / k)


def omega_from_feedback(
    feedback: Iterable[ParsedFeedback | FeedbackRecord], features: Sequence[str]
) -> np.ndarray:
    """MOSAIC's Ω_w by the offline vote: importance magnitudes, >= 0, summing to 1.

    ``|objective_weights(feedback, features, prior=uniform, prior_strength=1)|`` normalized: the
    sign (whether more of an objective is wanted) is dropped because each of MOSAIC's reward
    models already measures goodness on its objective.

    How this departs from the paper's LLM_weights (P, Ω) -> Ω_w: the paper asks an LLM to weigh
    the objectives after reading all prompts; here every parsed statement votes
    sentiment x value x intensity for its feature, a uniform prior worth one statement keeps
    unmentioned objectives in, and the net vote's magnitude is the importance. So an objective
    that is talked about often, with emphasis and consistently, weighs more; an LLM could also
    weigh what a person says matters most ("safety first") without counting mentions.
    :meth:`agents.common.text.LLMParser.weights` is the paper's path.

    Returns:
        Shape (k,), float64, >= 0, sum 1.
    """
    k = len(features)
    w = np.abs(objective_weights(feedback, features, prior=[1.0 / k] * k, prior_strength=1.0))
    return w / w.sum()


def explain_weights(weights: Sequence[float], features: Sequence[str]) -> str:
    """Say in plain words what the weights ask for, most important first.

    Args:
        weights: shape (k,), e.g. from :func:`objective_weights`.
        features: the k objective names.

    Each objective is said by its lexicon's description of a high value ("keeping away from
    people"; "the opposite of ..." for a negative weight). Objectives whose descriptions
    coincide (two names built from one concept, "main engine fuel" and "side engine fuel")
    are said by their names with the weight's direction instead: "less main engine fuel"
    for a negative weight (little of it wanted), "more side engine fuel economy" for a
    positive one.

    Returns:
        One or two sentences, e.g. "You care most about keeping away from people (45%), then
        about driving slowly rather than fast (35%) ...".

    Raises:
        ValueError: if the lengths differ.
    """
    w = np.asarray(weights, dtype=float)
    features = list(features)
    if w.shape != (len(features),):
        raise ValueError(f"weights must have shape ({len(features)},), got {w.shape}")
    lex = lexicon_for(tuple(features))
    total = np.abs(w).sum()
    if total == 0:
        return "No preference between the objectives was learned yet."
    share = np.abs(w) / total
    order = [i for i in np.argsort(-share, kind="stable") if share[i] >= 0.005]
    descs = [lex[f].description or f for f in features]
    shared = {d for d in descs if descs.count(d) > 1}
    parts = []
    for i in order:
        if descs[i] in shared:
            what = f"{'more' if w[i] > 0 else 'less'} {features[i].replace('_', ' ')}"
        else:
            what = descs[i] if w[i] > 0 else f"the opposite of {descs[i]}"
        parts.append(f"{what} ({100 * share[i]:.0f}%)")
    ignored = [features[i] for i in range(len(features)) if share[i] < 0.005]
    text = "You care most about " + parts[0]
    if len(parts) > 1:
        text += ", then about " + ", ".join(parts[1:])
    text += "."
    if ignored:
        text += f" You did not seem to care about {', '.join(ignored)}."
    return text


def labels_from_records(
    records: Iterable[FeedbackRecord], features: Sequence[str]
) -> tuple[float | None, ...]:
    """Per-objective preference labels read from text records (for teachers who only talk).

    A record about segment a with sentiment +1 votes for a on its feature, with sentiment -1
    for the other segment. The label of a feature is 1.0 / 0.0 for a majority for the second /
    first segment, 0.5 for a tie, and None where no record names the feature.

    Args:
        records: parsed records of one answer.
        features: the k objective names.

    Returns:
        k labels in the order of ``features``, each 0.0, 0.5, 1.0 or None.
    """
    votes: dict[str, float] = {}
    for r in records:
        if r.feature in features:
            preferred = r.alternative if r.sentiment > 0 else 1 - r.alternative
            votes[r.feature] = votes.get(r.feature, 0.0) + (1.0 if preferred == 1 else -1.0)
    out: list[float | None] = []
    for f in features:
        if f not in votes:
            out.append(None)
        else:
            out.append(1.0 if votes[f] > 0 else 0.0 if votes[f] < 0 else 0.5)
    return tuple(out)
