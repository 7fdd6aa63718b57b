"""Bounded reward training: a fixed number of minibatches per call, the same steps until then."""

import copy

import numpy as np
import pytest

from agents.common.reward_models import RewardEnsemble


def _pairs(rng, n, T=8, D=3):
    w = np.array([1.0, -0.5, 0.25])
    seg0 = rng.normal(size=(n, T, D)).astype(np.float32)
    seg1 = rng.normal(size=(n, T, D)).astype(np.float32)
    mu = ((seg1 @ w).sum(1) > (seg0 @ w).sum(1)).astype(np.float32)
    return seg0, seg1, mu


def _params(model):
    return [p.detach().clone() for p in model.members.parameters()]


def test_bound_counts_steps_and_keeps_the_full_schedule_until_then(rng):
    seg0, seg1, mu = _pairs(rng, 150)  # 3 minibatches of 64 per epoch (64, 64, 22)
    base = RewardEnsemble(3, n_members=2, hidden_sizes=(16,), lr=1e-3, precision="float32",
                          seed=0)
    full, bounded = copy.deepcopy(base), copy.deepcopy(base)
    steps = []
    bounded.optimizer.register_step_post_hook(lambda *_: steps.append(1))
    out = bounded.train(seg0, seg1, mu, batch_size=64, max_epochs=50, target_accuracy=2.0,
                        max_minibatches=5)
    assert len(steps) == 5 and out.minibatches == 5
    assert out.epochs == 2  # three steps of epoch 1, two of epoch 2
    # the same data order and steps as an unbounded call that stops at the same place: two
    # full epochs have six steps, so compare after exactly one epoch (three steps) instead
    one_full = full.train(seg0, seg1, mu, batch_size=64, max_epochs=1, target_accuracy=2.0)
    three = copy.deepcopy(base).train(seg0, seg1, mu, batch_size=64, max_epochs=50,
                                      target_accuracy=2.0, max_minibatches=3)
    assert one_full.minibatches == 3 and three.minibatches == 3
    assert three.loss == pytest.approx(one_full.loss, rel=1e-6)
    assert three.accuracy == pytest.approx(one_full.accuracy, rel=1e-6)
    # the cut-short epoch reports the pairs it saw: 2 x 64 of the 150
    assert 0.0 <= out.accuracy <= 1.0 and np.isfinite(out.loss)
    with pytest.raises(ValueError, match="max_minibatches must be >= 1"):
        base.train(seg0, seg1, mu, max_minibatches=0)


def test_cost_is_flat_in_the_labels(rng):
    model = RewardEnsemble(3, n_members=1, hidden_sizes=(8,), precision="float32", seed=1)
    counts = []
    for n in (40, 400, 1200):
        seg0, seg1, mu = _pairs(rng, n)
        out = model.train(seg0, seg1, mu, batch_size=32, max_epochs=10, target_accuracy=2.0,
                          max_minibatches=7)
        counts.append(out.minibatches)
    assert counts == [7, 7, 7]
