"""The multi-objective scripted teacher against its hidden weighting (fixed seeds)."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from scipy import stats

from agents.common.text import objective_weights, parse
from oracles import Comparison, ComparisonTeacher, Rating, ask
from oracles.simulated.multi_objective import MultiObjectiveTeacher, window_sums

FEATURES = ("task", "goal", "humans", "speed", "walls")
WEIGHTS = np.array([0.1, 0.3, 0.4, -0.3, 0.2])
T = 20


def _query(r: np.ndarray, features=FEATURES) -> Comparison:
    zeros = np.zeros((r.shape[1], 3))
    return Comparison(zeros, zeros + 1, features=features, context={"vector_rewards": r.tolist()})


@pytest.fixture(scope="module")
def pairs():
    rng = np.random.default_rng(0)
    return [rng.normal(size=(2, T, len(FEATURES))) for _ in range(200)]


def test_rational_labels_follow_hidden_weights(pairs):
    teacher = MultiObjectiveTeacher(WEIGHTS, FEATURES, seed=0, text=False)
    assert isinstance(teacher, ComparisonTeacher)
    for r in pairs:
        a = ask(teacher, _query(r))  # ask() also checks that the answer fits the query
        diff = r[1].sum(0) - r[0].sum(0)
        assert a.mu == (1.0 if WEIGHTS @ diff > 0 else 0.0)
        good = np.sign(WEIGHTS) * diff  # per objective, positive = second segment better
        assert a.per_objective == tuple(1.0 if d > 0 else 0.0 for d in good)


def test_equal_margin_gives_half():
    r = np.zeros((2, T, 5))
    r[1, :, 0] = 0.01  # U1 - U0 = 0.1 * 0.2 = 0.02
    teacher = MultiObjectiveTeacher(WEIGHTS, FEATURES, equal_margin=0.05, text=False)
    a = teacher.compare(_query(r))
    assert a.mu == 0.5 and a.per_objective == (1.0, 0.5, 0.5, 0.5, 0.5)
    zero = MultiObjectiveTeacher([0.0, 1, 1, 1, 1], FEATURES, text=False).compare(_query(r))
    assert zero.per_objective[0] is None  # no weight, no opinion


def test_stochastic_labels_match_bradley_terry():
    beta = 2.0
    teacher = MultiObjectiveTeacher(WEIGHTS, FEATURES, beta=beta, seed=1, text=False,
                                    highlight_fraction=0)
    rng = np.random.default_rng(1)
    du, mus = [], []
    for _ in range(1500):
        r = rng.normal(scale=0.1, size=(2, T, 5))
        du.append(float(WEIGHTS @ (r[1].sum(0) - r[0].sum(0))))
        mus.append(teacher.compare(_query(r)).mu)
    du, mus = np.array(du), np.array(mus)
    p = 1 / (1 + np.exp(-beta * du))
    edges = np.quantile(du, np.linspace(0, 1, 6))
    for lo, hi in zip(edges[:-1], edges[1:], strict=True):
        sel = (du >= lo) & (du <= hi)
        # number of "second preferred" in the bin is Poisson-binomial; normal approximation
        mean, var = p[sel].sum(), (p[sel] * (1 - p[sel])).sum()
        z = (mus[sel].sum() - mean) / math.sqrt(var)
        assert abs(z) < 4, (lo, hi, z)
    # and the labels are not rational ones: some go against the sign of du
    assert 0.1 < np.mean((mus == 1.0) != (du > 0)) < 0.45
    assert stats.pearsonr(du, mus).statistic > 0.3


def test_mistakes_flip_each_strict_label_independently_at_the_rate_asked(pairs):
    eps = 0.1
    teacher = MultiObjectiveTeacher(WEIGHTS, FEATURES, eps_mistake=eps, seed=3,
                                    highlight_fraction=0)
    rational = MultiObjectiveTeacher(WEIGHTS, FEATURES, text=False, highlight_fraction=0)
    flips, flipped_texts, said = [], 0, 0  # flips: per answer, overall label then objectives
    for r in pairs * 10:
        a, truth = teacher.compare(_query(r)), rational.compare(_query(r))
        labels = (a.mu, *a.per_objective)
        flips.append([x != y for x, y in zip(labels, (truth.mu, *truth.per_objective),
                                               strict=True)])
        assert all(x in (0.0, 1.0) for x in labels)  # a flip is the other strict label
        if a.mu != truth.mu:  # the text explains the label given, not the truth
            flipped_texts += 1
            said += parse(a.text, FEATURES).preference == a.mu
    assert flipped_texts > 100 and said / flipped_texts >= 0.95
    flips = np.array(flips)  # (2000, 6)
    for column in flips.T:  # each label's flip count is Binomial(2000, eps)
        assert stats.binomtest(int(column.sum()), len(column), eps).pvalue > 1e-3
    # independence: the overall flip does not predict a per-objective one
    both = flips[:, 0][:, None] & flips[:, 1:]
    assert abs(both.mean() - eps * eps) < 0.01


def test_no_mistakes_draw_nothing_and_a_tie_is_never_flipped():
    r = np.zeros((2, T, 5))
    always = MultiObjectiveTeacher(WEIGHTS, FEATURES, eps_mistake=1.0, text=False,
                                   highlight_fraction=0).compare(_query(r))
    assert always.mu == 0.5 and all(p == 0.5 for p in always.per_objective)
    r[1] += 1.0  # every objective higher in the second segment; U1 > U0
    a = MultiObjectiveTeacher(WEIGHTS, FEATURES, eps_mistake=1.0, text=False,
                              highlight_fraction=0).compare(_query(r))
    assert a.mu == 0.0 and a.per_objective == (0.0, 0.0, 0.0, 1.0, 0.0)
    # eps 0 draws nothing from the teacher's generator, so the answers of every teacher made
    # before the argument existed are unchanged
    zero = MultiObjectiveTeacher(WEIGHTS, FEATURES, seed=5, eps_mistake=0.0)
    state = zero.rng.bit_generator.state
    assert [zero._mistake(x) for x in (0.0, 0.5, 1.0)] == [0.0, 0.5, 1.0]
    assert zero.rng.bit_generator.state == state
    some = MultiObjectiveTeacher(WEIGHTS, FEATURES, seed=5, eps_mistake=0.5)
    some._mistake(1.0)
    assert some.rng.bit_generator.state != state  # a draw moves the stream
    for bad in (-0.1, 1.5, float("nan")):
        with pytest.raises(ValueError, match="eps_mistake must be in"):
            MultiObjectiveTeacher(WEIGHTS, FEATURES, eps_mistake=bad)


def test_highlights_are_the_best_and_worst_windows(pairs):
    L = 5
    teacher = MultiObjectiveTeacher(WEIGHTS, FEATURES, highlight_len=L, seed=3, text=False)
    for r in pairs[:50]:
        a = teacher.compare(_query(r))
        assert len(a.highlights) == 2 * math.ceil(0.25 * 5)  # a quarter of the objectives
        for h in a.highlights:
            i = FEATURES.index(h.objective)
            g = np.sign(WEIGHTS[i]) * r[:, :, i]
            better = int(g[1].sum() > g[0].sum())
            assert a.per_objective[i] == float(better)
            assert h.stop - h.start == L
            brute = [g[h.segment, s:s + L].sum() for s in range(T - L + 1)]
            got = g[h.segment, h.start:h.stop].sum()
            if h.segment == better:
                assert h.best and got == pytest.approx(max(brute))
            else:
                assert not h.best and got == pytest.approx(min(brute))


def test_window_sums_brute_force():
    v = np.random.default_rng(4).normal(size=17)
    np.testing.assert_allclose(window_sums(v, 4), [v[s:s + 4].sum() for s in range(14)])


def test_text_round_trip_through_the_offline_parser(pairs):
    teacher = MultiObjectiveTeacher(WEIGHTS, FEATURES, seed=5)
    texts, good, total, pref_ok, parsed = set(), 0, 0, 0, []
    for r in pairs[:80]:
        a = teacher.compare(_query(r))
        texts.add(a.text)
        p = parse(a.text, FEATURES)
        parsed.append(p)
        pref_ok += p.preference == a.mu
        for rec in p.records:
            i = FEATURES.index(rec.feature)
            more = int(r[1, :, i].sum() > r[0, :, i].sum())
            value = "high" if rec.alternative == more else "low"
            liked = 1 if (value == "high") == (WEIGHTS[i] > 0) else -1
            good += rec.value == value and rec.sentiment == liked
            total += 1
    assert len(texts) > 70  # varied templates, not one sentence
    assert pref_ok / 80 >= 0.95
    assert total >= 100 and good / total >= 0.95
    w = objective_weights(parsed, FEATURES)
    np.testing.assert_array_equal(np.sign(w), np.sign(WEIGHTS))
    cos = w @ WEIGHTS / np.linalg.norm(w) / np.linalg.norm(WEIGHTS)
    assert cos > 0.95


def test_bad_queries():
    teacher = MultiObjectiveTeacher(WEIGHTS, FEATURES)
    plain = Comparison(np.zeros((T, 3)), np.ones((T, 3)))
    with pytest.raises(ValueError, match=re.escape("query.context['vector_rewards']")):
        teacher.compare(plain)
    with pytest.raises(ValueError, match=re.escape("must have shape (2, 20, 5)")):
        teacher.compare(_query(np.zeros((2, T, 3)), features=None))
    with pytest.raises(ValueError, match="must equal the teacher's features"):
        teacher.compare(_query(np.zeros((2, T, 5)), features=("a", "b", "c", "d", "e")))
    with pytest.raises(TypeError):
        ask(teacher, Rating(np.zeros((T, 2))))
    with pytest.raises(ValueError, match=re.escape("weights must be finite of shape (5,)")):
        MultiObjectiveTeacher([1.0, 2.0], FEATURES)


def test_texts_on_an_env_without_phrases_name_its_objectives_and_recover_omega():
    """Objective names nobody wrote phrases or a lexicon for: the texts still explain the
    choice by those names, and the offline parser gets a non-uniform Ω_w in |w|'s order."""
    from agents.common.text import omega_from_feedback
    from oracles.simulated.multi_objective import PHRASES, name_phrases

    features = ("crop_yield", "waterUse", "soil-erosion")
    weights = np.array([0.6, -0.3, 0.1])
    assert not set(features) & set(PHRASES)
    assert name_phrases("waterUse")["low"][0] == "had less water use"
    teacher = MultiObjectiveTeacher(weights, features, seed=1)
    rng = np.random.default_rng(2)
    parsed, verdict_only = [], 0
    for _ in range(80):
        r = rng.normal(size=(2, T, 3))
        a = teacher.compare(_query(r, features))
        assert not a.text.endswith(":")
        verdict_only += a.mu != 0.5 and not re.search("crop yield|water use|soil erosion",
                                                      a.text)
        parsed.append(parse(a.text, features))
    assert verdict_only == 0
    omega = omega_from_feedback(parsed, features)
    assert omega[0] > omega[1] > omega[2] and omega.max() - omega.min() > 0.2
    np.testing.assert_array_equal(np.sign(objective_weights(parsed, features)), np.sign(weights))


def test_highlights_follow_the_labels_given_when_asked(pairs):
    """A person who got an objective wrong highlights the segment they say is better on it;
    by default the highlights stay with the true returns."""
    L = 5
    follows = MultiObjectiveTeacher(WEIGHTS, FEATURES, eps_mistake=0.3, highlight_len=L,
                                    highlight_fraction=1.0, highlights_follow="labels",
                                    text=False, seed=4)
    truthful = MultiObjectiveTeacher(WEIGHTS, FEATURES, eps_mistake=0.3, highlight_len=L,
                                     highlight_fraction=1.0, text=False, seed=4)
    against_truth = 0
    for r in pairs:
        a, b = follows.compare(_query(r)), truthful.compare(_query(r))
        assert (a.mu, a.per_objective) == (b.mu, b.per_objective)  # the same draws
        g = (np.sign(WEIGHTS) * r).transpose(0, 2, 1)  # goodness, (2, k, T)
        for h in a.highlights:
            i = FEATURES.index(h.objective)
            said = int(a.per_objective[i])  # the segment the label prefers
            assert h.segment == (said if h.best else 1 - said)
            pick = window_sums(g[h.segment, i], L)
            assert h.start == int(np.argmax(pick) if h.best else np.argmin(pick))
            true_better = int(g[1, i].sum() > g[0, i].sum())
            against_truth += h.best and h.segment != true_better
        for h in b.highlights:  # the default: from the true returns, whatever the label
            i = FEATURES.index(h.objective)
            true_better = int(g[1, i].sum() > g[0, i].sum())
            assert h.segment == (true_better if h.best else 1 - true_better)
    assert against_truth > 100  # about 0.3 of the 1,000 best windows point the wrong way
    with pytest.raises(ValueError, match="highlights_follow must be one of"):
        MultiObjectiveTeacher(WEIGHTS, FEATURES, highlights_follow="truth")
