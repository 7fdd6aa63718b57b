import re

import numpy as np
import pytest

from agents.common import query_selection as qs


def test_scores_closed_form():
    probs = np.array([[0.5, 0.9, 0.1], [0.5, 0.1, 0.1]])
    np.testing.assert_allclose(qs.disagreement_scores(probs), [0.0, 0.4, 0.0])
    h = lambda p: -(p * np.log(p) + (1 - p) * np.log(1 - p))  # noqa: E731
    np.testing.assert_allclose(qs.entropy_scores(probs), [np.log(2), h(0.9), h(0.1)])


def test_disagreement_and_entropy_pick_top():
    probs = np.array([[0.5, 0.9, 0.2, 0.99], [0.5, 0.1, 0.25, 0.99]])
    assert qs.disagreement(probs, 2).tolist() == [1, 2]
    assert qs.entropy(probs, 1).tolist() == [0]
    chosen = qs.select_queries("entropy", 2, rng=np.random.default_rng(0), probs=probs)
    assert chosen.tolist() == [0, 2]  # h(0.5) > mean(h(0.2), h(0.25)) > h(0.9)


def test_k_center_farthest_first():
    x = np.array([[0.0], [1.0], [2.0], [10.0], [11.0], [5.0]])
    # centres {0}: farthest is 11, then 5 (min dist 5 vs 2 for 2.0), then 2.0 or 1.0...
    got = qs.k_center(x, 3, labelled=np.array([[0.0]]))
    assert got.tolist() == [4, 5, 2]
    # brute force: each pick maximizes the distance to all centres so far
    centres = [0.0]
    for i in got:
        d = np.abs(x[:, 0][:, None] - np.array(centres)[None]).min(1)
        assert d[i] == d.max()
        centres.append(x[i, 0])


def test_mixed_keeps_informative_half():
    x = np.array([[0.0], [1.0], [2.0], [100.0]])
    probs = np.array([[0.9, 0.8, 0.6, 0.5], [0.1, 0.2, 0.4, 0.5]])  # index 3 agrees fully
    assert qs.k_center(x, 1, labelled=np.array([[0.0]])).tolist() == [3]
    assert qs.disagreement_k_center(probs, x, 1, labelled=np.array([[0.0]])).tolist() == [1]
    ent = np.array([[0.5, 0.99, 0.6, 0.98], [0.5, 0.99, 0.6, 0.98]])
    assert qs.entropy_k_center(ent, x, 1, labelled=np.array([[0.0]])).tolist() == [2]


def test_uniform_distinct_and_bad_input(rng):
    idx = qs.uniform(10, 10, rng)
    assert sorted(idx.tolist()) == list(range(10))
    with pytest.raises(ValueError, match=re.escape("n_select must be in [1, 3]")):
        qs.uniform(3, 4, rng)
    with pytest.raises(ValueError, match=re.escape("method must be one of")):
        qs.select_queries("random", 1, rng=rng, n_pool=3)
    with pytest.raises(ValueError, match=re.escape("probs must have shape (n_members, n_pool)")):
        qs.disagreement(np.zeros(3), 1)
