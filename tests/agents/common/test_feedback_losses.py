"""The feedback likelihoods against closed forms and finite differences; learning from each kind."""

import itertools
import math

import numpy as np
import pytest
import torch
from scipy import stats

from agents.common.feedback_kinds import answer_probs
from agents.common.query_selection import disagreement_scores, entropy_scores
from agents.common.reward_models import (
    RewardEnsemble,
    SegmentFeedback,
    bradley_terry_loss,
    choice_loss,
    plackett_luce_loss,
    rating_boundaries,
    rating_loss,
    rating_probs,
)
from agents.mosaic.reward import MultiObjectiveReward
from oracles import Comparison, MultiObjectiveTeacher
from oracles.simulated.scripted import scripted_choice, scripted_ranking, scripted_rating


def test_choice_loss_closed_form_and_bradley_terry_at_k2():
    R = torch.tensor([[1.0, 0.0, -1.0], [0.5, 2.0, 0.0]])
    c = torch.tensor([0, 2])
    lse = [math.log(sum(math.exp(v) for v in row)) for row in R.tolist()]
    want = ((lse[0] - 1.0) + (lse[1] - 0.0)) / 2
    assert float(choice_loss(R, c)) == pytest.approx(want, rel=1e-6)
    r2 = torch.tensor([[0.3, -0.2], [1.0, 1.5]])
    mu = torch.tensor([1.0, 0.0])
    assert float(choice_loss(r2, mu.long())) == pytest.approx(
        float(bradley_terry_loss(r2[:, 0], r2[:, 1], mu)), rel=1e-6)
    # leading member axis: summed, as bradley_terry_loss
    assert float(choice_loss(torch.stack([R, R]), c)) == pytest.approx(2 * want, rel=1e-6)


def test_plackett_luce_closed_form_partial_and_k2():
    R = torch.tensor([[0.2, 1.0, -0.5]], dtype=torch.float64)
    order = torch.tensor([[1, 0, 2]])
    e = np.exp(R[0].numpy())
    p = e[1] / e.sum() * e[0] / (e[0] + e[2])
    assert float(plackett_luce_loss(R, order)) == pytest.approx(-math.log(p), rel=1e-9)
    top1 = plackett_luce_loss(R, order, torch.tensor([1]))
    assert float(top1) == pytest.approx(-math.log(e[1] / e.sum()), rel=1e-9)
    # the k! orders' probabilities sum to 1
    perms = torch.tensor(list(itertools.permutations(range(3))))
    total = sum(math.exp(-float(plackett_luce_loss(R, q[None]))) for q in perms)
    assert total == pytest.approx(1.0, rel=1e-9)
    # k = 2: Bradley-Terry
    r2 = torch.tensor([[0.3, -0.2]])
    assert float(plackett_luce_loss(r2, torch.tensor([[1, 0]]))) == pytest.approx(
        float(bradley_terry_loss(r2[:, 0], r2[:, 1], torch.tensor([1.0]))), rel=1e-6)


def test_losses_match_finite_differences():
    g = torch.Generator().manual_seed(0)
    R = torch.randn(5, 4, dtype=torch.float64, generator=g, requires_grad=True)
    order = torch.stack([torch.randperm(4, generator=g) for _ in range(5)])
    ranked = torch.tensor([3, 1, 2, 4, 3])
    assert torch.autograd.gradcheck(lambda x: plackett_luce_loss(x, order, ranked), (R,))
    assert torch.autograd.gradcheck(lambda x: choice_loss(x, order[:, 0]), (R,))
    r = torch.randn(7, dtype=torch.float64, generator=g, requires_grad=True)
    y = torch.tensor([0, 1, 2, 2, 1, 0, 2])
    b = torch.tensor([0.0, 0.3, 0.6, 1.0], dtype=torch.float64)
    assert torch.autograd.gradcheck(lambda x: rating_loss(x, y, 3, 20.0, boundaries=b), (r,))


def test_rating_boundaries_and_loss_closed_form():
    norm = torch.tensor([0.0, 0.1, 0.5, 0.7, 1.0])
    y = torch.tensor([0, 0, 1, 2, 2])  # 2 in class 0, 1 in class 1, 2 in class 2
    b = rating_boundaries(norm, y, 3)
    np.testing.assert_allclose(b.numpy(), [0.0, 0.3, 0.6, 1.0], atol=1e-7)
    # a class nobody used collapses its interval; none below class 0 -> 0
    b2 = rating_boundaries(norm, torch.tensor([1, 1, 1, 2, 2]), 3)
    np.testing.assert_allclose(b2.numpy(), [0.0, 0.0, 0.6, 1.0], atol=1e-7)
    returns = torch.tensor([-2.0, -1.6, 0.0, 0.8, 2.0])  # normalizes to norm above
    k = 50.0
    x = norm.numpy()[:, None].astype(np.float64)
    bb = b.numpy().astype(np.float64)
    logits = -k * (x - bb[None, :-1]) * (x - bb[None, 1:])
    logq = logits - np.log(np.exp(logits).sum(1, keepdims=True))
    want = -logq[np.arange(5), y.numpy()].mean()
    assert float(rating_loss(returns, y, 3, k)) == pytest.approx(want, rel=1e-5)
    # the class whose interval holds R~ is the likeliest
    q = rating_probs(returns.numpy()[None], returns.numpy()[None], y.numpy(), 3, k)[0]
    assert list(q.argmax(-1)) == [0, 0, 1, 2, 2]
    np.testing.assert_allclose(q.sum(-1), 1.0, rtol=1e-9)


def test_categorical_scores_reduce_to_binary():
    rng = np.random.default_rng(0)
    p = rng.uniform(size=(3, 8))
    two = np.stack([1 - p, p], axis=-1)
    np.testing.assert_allclose(disagreement_scores(two), disagreement_scores(p), rtol=1e-12)
    np.testing.assert_allclose(entropy_scores(two), entropy_scores(p), rtol=1e-12)


# ---------------------------------------------------------------------------- learning per kind
W = np.array([1.0, -0.5, 0.25])
T, D = 10, 3


def _segments(rng, *shape):
    return rng.normal(size=(*shape, T, D)).astype(np.float32)


def _returns(seg):
    return (seg @ W).sum(-1)


def _spearman(model, rng):
    held = _segments(rng, 300)
    return stats.spearmanr(model.segment_returns(held).mean(0), _returns(held)).statistic


def _labels(kind, seg, rng):
    rewards = seg @ W  # (N, S, T)
    if kind == "comparison":
        return np.array([float(_returns(s[1]) > _returns(s[0])) for s in seg])
    if kind == "rating":
        return np.array([scripted_rating(r[0], rng, n_classes=5, low=-12.0, high=12.0)
                         for r in rewards])
    if kind == "choice":
        return np.array([scripted_choice(r, rng) for r in rewards])
    return np.array([scripted_ranking(r, rng) for r in rewards])


@pytest.mark.parametrize(("kind", "n", "size"), [("comparison", 120, 2), ("rating", 150, 1),
                                                 ("choice", 60, 4), ("ranking", 40, 4)])
def test_each_kind_ranks_held_out_segments(kind, n, size):
    rng = np.random.default_rng(1)
    seg = _segments(rng, n, size)
    fb = SegmentFeedback(kind, seg, _labels(kind, seg, rng), n_classes=5)
    model = RewardEnsemble(D, n_members=2, hidden_sizes=(32,), lr=3e-3, seed=0)
    result = model.train_feedback([fb], batch_size=64, max_epochs=30)
    assert 0.0 <= result.accuracy <= 1.0 and result.minibatches >= 1
    rho = _spearman(model, rng)
    assert rho > 0.8, (kind, rho)
    # the answer distribution of the kind sums to 1 for every member and candidate
    probs = answer_probs(model, kind, seg[:5], n_classes=5)
    np.testing.assert_allclose(probs.sum(-1), 1.0, rtol=1e-6)


def test_mixed_kinds_train_together():
    rng = np.random.default_rng(2)
    sets = []
    for kind, n, size in (("rating", 80, 1), ("choice", 40, 3), ("comparison", 80, 2)):
        seg = _segments(rng, n, size)
        sets.append(SegmentFeedback(kind, seg, _labels(kind, seg, rng), n_classes=5))
    model = RewardEnsemble(D, n_members=2, hidden_sizes=(32,), lr=3e-3, seed=0)
    model.train_feedback(sets, batch_size=32, max_epochs=30)
    assert _spearman(model, rng) > 0.8
    with pytest.raises(ValueError, match="ranking must be a permutation"):
        SegmentFeedback("ranking", _segments(rng, 2, 3), np.array([[0, 0, 1], [0, 1, 2]]))


def test_text_with_per_objective_labels_ranks_held_out_segments():
    """MOSAIC's path: per-objective ensembles trained on the teacher's per-objective labels."""
    rng = np.random.default_rng(3)
    A = np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 0.5]])  # two objectives
    w = np.array([0.6, 0.4])
    teacher = MultiObjectiveTeacher(w, ("goal", "humans"), seed=0)
    seg0, seg1 = _segments(rng, 120), _segments(rng, 120)
    labels = []
    for a, b in zip(seg0, seg1, strict=True):
        vec = [(a @ A.T).tolist(), (b @ A.T).tolist()]
        answer = teacher.compare(Comparison(a, b, features=("goal", "humans"),
                                            context={"vector_rewards": vec}))
        assert answer.text  # the teacher explains itself in words too
        labels.append(answer.per_objective)
    labels = np.asarray(labels, dtype=float)
    reward = MultiObjectiveReward(D, 2, w, seed=0, n_members=2, hidden_sizes=(32,), lr=3e-3)
    for j, ens in enumerate(reward.ensembles):
        ens.train(seg0, seg1, labels[:, j], batch_size=64, max_epochs=30)
    held = _segments(rng, 300)
    pred = reward.predict(held.reshape(-1, D)).reshape(300, T).sum(1)
    true = (held @ A.T @ w).sum(1)
    assert stats.spearmanr(pred, true).statistic > 0.8
