"""Reward fits that converge or say they did not: the validation split of
:meth:`RewardEnsemble.train` and :meth:`RewardEnsemble.train_feedback`, early stopping on the
validation loss, the best epoch's weights, and :attr:`TrainResult.stopped`."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch as th

from agents.common.reward_models import (
    MIN_VALIDATION_ANSWERS,
    RewardEnsemble,
    SegmentFeedback,
    TrainResult,
    bradley_terry_loss,
    choice_loss,
)

W = np.array([1.0, -0.5, 0.25])
"""The linear true reward per step of the separable problems."""


def _pairs(seed: int, n: int, T: int = 8, D: int = 3
           ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    seg0 = rng.normal(size=(n, T, D)).astype(np.float32)
    seg1 = rng.normal(size=(n, T, D)).astype(np.float32)
    mu = ((seg1 @ W).sum(1) > (seg0 @ W).sum(1)).astype(np.float32)
    return seg0, seg1, mu


def _choices(seed: int, n: int, k: int = 4, T: int = 8) -> SegmentFeedback:
    rng = np.random.default_rng(seed)
    segs = rng.normal(size=(n, k, T, 3)).astype(np.float32)
    return SegmentFeedback("choice", segs, np.argmax((segs @ W).sum(-1), axis=1))


def _model(seed: int = 0) -> RewardEnsemble:
    return RewardEnsemble(3, n_members=2, hidden_sizes=(16,), lr=3e-3, precision="float32",
                          seed=seed)


def _weights(model: RewardEnsemble) -> list[th.Tensor]:
    return [p.detach().clone() for p in model.members.parameters()]


def _assert_same_weights(a: RewardEnsemble, b: RewardEnsemble) -> None:
    for p, q in zip(_weights(a), _weights(b), strict=True):
        assert th.equal(p, q)


def _old_train(model: RewardEnsemble, seg0: np.ndarray, seg1: np.ndarray, mu: np.ndarray,
               batch_size: int, epochs: int) -> tuple[float, int]:
    """The training loop as it was before the validation split, written out: every member
    its own permutation of all pairs per epoch, member losses summed before each Adam step.

    Returns (mean loss per member over the last epoch, minibatches).
    """
    n = len(mu)
    t0, t1, tmu = th.as_tensor(seg0), th.as_tensor(seg1), th.as_tensor(mu)
    model.members.train()
    steps = 0
    for _ in range(epochs):
        perms = np.stack([model.rng.permutation(n) for _ in range(model.n_members)])
        loss_sum = np.zeros(model.n_members)
        for start in range(0, n, batch_size):
            idx = th.as_tensor(perms[:, start:start + batch_size])
            losses = []
            for m, net in enumerate(model.members):
                r0 = net(t0[idx[m]]).squeeze(-1).sum(-1)
                r1 = net(t1[idx[m]]).squeeze(-1).sum(-1)
                loss = bradley_terry_loss(r0, r1, tmu[idx[m]])
                loss_sum[m] += loss.item() * idx.shape[1]
                losses.append(loss)
            model.optimizer.zero_grad()
            th.stack(losses).sum().backward()
            model.optimizer.step()
            steps += 1
    model.members.eval()
    return float(loss_sum.mean() / n), steps


def test_no_split_is_the_old_fit_bit_for_bit():
    seg0, seg1, mu = _pairs(0, 50)
    # target 1.0 is never exceeded: every fit runs its 4 epochs
    settings = {"batch_size": 16, "max_epochs": 4, "target_accuracy": 1.0}
    plain, zero, old = _model(), _model(), _model()
    a = plain.train(seg0, seg1, mu, **settings)
    b = zero.train(seg0, seg1, mu, **settings, validation_fraction=0.0, patience=3)
    loss, steps = _old_train(old, seg0, seg1, mu, 16, 4)
    _assert_same_weights(plain, zero)
    _assert_same_weights(plain, old)
    assert a == b
    assert (a.epochs, a.minibatches, a.stopped, a.n_validation) == (4, steps, "max_epochs", 0)
    assert a.loss == pytest.approx(loss, rel=1e-12)
    assert math.isnan(a.val_loss) and math.isnan(a.val_accuracy) and a.validation_index == ()
    # the feedback path: 0 and the argument left out are the same fit
    fb = _choices(1, 40)
    x, y = _model(), _model()
    ra = x.train_feedback([fb], batch_size=16, max_epochs=3)
    rb = y.train_feedback([fb], batch_size=16, max_epochs=3, validation_fraction=0.0)
    _assert_same_weights(x, y)
    assert ra == rb and ra.n_validation == 0


def test_too_few_answers_fall_back_to_no_split():
    n = 4 * MIN_VALIDATION_ANSWERS - 4  # a quarter of them is one short of a split
    seg0, seg1, mu = _pairs(2, n)
    plain, asked = _model(), _model()
    a = plain.train(seg0, seg1, mu, batch_size=16, max_epochs=3)
    b = asked.train(seg0, seg1, mu, batch_size=16, max_epochs=3, validation_fraction=0.25)
    _assert_same_weights(plain, asked)
    assert a == b and b.n_validation == 0 and math.isnan(b.val_loss)
    fb = _choices(3, n)
    x, y = _model(), _model()
    x.train_feedback([fb], batch_size=16, max_epochs=3)
    r = y.train_feedback([fb], batch_size=16, max_epochs=3, validation_fraction=0.25)
    _assert_same_weights(x, y)
    assert r.n_validation == 0 and r.validation_index == ()
    # 4 answers more: a quarter is MIN_VALIDATION_ANSWERS, and a split is made
    seg0, seg1, mu = _pairs(2, n + 4)
    split = _model().train(seg0, seg1, mu, batch_size=16, max_epochs=3,
                           validation_fraction=0.25)
    assert split.n_validation == MIN_VALIDATION_ANSWERS


@pytest.mark.parametrize("garbage", [False, True])
def test_validation_pairs_are_never_trained_on(garbage):
    """The split fit's weights are those of a fit on the training pairs alone (no split) run
    for ``best_epoch`` epochs with the same draws, whatever the held-out pairs hold."""
    n, fraction = 100, 0.25
    seg0, seg1, mu = _pairs(4, n)
    n_val = round(fraction * n)
    perm = np.random.default_rng(0).permutation(n)  # the documented split: the rng's first draw
    val, train = np.sort(perm[:n_val]), np.sort(perm[n_val:])
    if garbage:  # held-out labels flipped, segments noise: the training must not notice
        seg0, seg1, mu = seg0.copy(), seg1.copy(), mu.copy()
        mu[val] = 1.0 - mu[val]
        seg0[val] = np.random.default_rng(9).normal(scale=5.0, size=seg0[val].shape)
    split = _model()
    r = split.train(seg0, seg1, mu, batch_size=16, max_epochs=30, target_accuracy=1.0,
                    validation_fraction=fraction, patience=4)
    assert r.validation_index == (tuple(int(i) for i in val),) and r.n_validation == n_val
    assert 1 <= r.best_epoch <= r.epochs and r.stopped in ("validation", "max_epochs")

    alone = _model()
    alone.rng.permutation(n)  # the split's draw, so the minibatches are drawn alike
    a = alone.train(seg0[train], seg1[train], mu[train], batch_size=16,
                    max_epochs=r.best_epoch, target_accuracy=1.0)
    _assert_same_weights(split, alone)
    assert r.loss == pytest.approx(a.loss, rel=1e-12)
    assert r.accuracy == pytest.approx(a.accuracy, rel=1e-12)


def test_feedback_validation_answers_are_never_trained_on():
    n, fraction = 120, 0.2
    fb = _choices(5, n)
    n_val = round(fraction * n)
    perm = np.random.default_rng(0).permutation(n)
    val, train = np.sort(perm[:n_val]), np.sort(perm[n_val:])
    labels = fb.labels.copy()
    labels[val] = (labels[val] + 1) % 4  # wrong choices in the held-out part
    bad = SegmentFeedback("choice", fb.segments, labels)
    split = _model()
    r = split.train_feedback([bad], batch_size=16, max_epochs=25, target_accuracy=1.0,
                             validation_fraction=fraction, patience=3)
    assert r.validation_index == (tuple(int(i) for i in val),)
    alone = _model()
    alone.rng.permutation(n)
    alone.train_feedback([SegmentFeedback("choice", fb.segments[train], fb.labels[train])],
                         batch_size=16, max_epochs=r.best_epoch, target_accuracy=1.0)
    _assert_same_weights(split, alone)


def test_stopped_names_the_cap_that_binds_and_converges_on_a_linear_reward():
    seg0, seg1, mu = _pairs(6, 200)
    capped = _model().train(seg0, seg1, mu, batch_size=32, max_epochs=100, max_minibatches=1,
                            validation_fraction=0.2)
    assert (capped.stopped, capped.minibatches, capped.epochs) == ("max_minibatches", 1, 1)
    short = _model().train(seg0, seg1, mu, batch_size=32, max_epochs=1, target_accuracy=1.0)
    assert short.stopped == "max_epochs"
    free = _model().train(seg0, seg1, mu, batch_size=32, max_epochs=5000,
                          validation_fraction=0.2, patience=5)
    assert free.stopped in ("validation", "target") and free.epochs < 5000
    assert free.val_accuracy > 0.85  # a linear reward is learned, held-out pairs agree
    target = _model().train(seg0, seg1, mu, batch_size=32, max_epochs=5000,
                            target_accuracy=0.9)
    assert target.stopped == "target" and target.accuracy > 0.9
    fb = _choices(7, 200)
    assert _model().train_feedback([fb], max_minibatches=2, validation_fraction=0.2
                                   ).stopped == "max_minibatches"
    done = _model().train_feedback([fb], batch_size=32, max_epochs=5000,
                                   validation_fraction=0.2, patience=5)
    assert done.stopped in ("validation", "target") and done.epochs < 5000


def test_returned_validation_loss_is_that_of_the_returned_weights():
    seg0, seg1, mu = _pairs(8, 120)
    model = _model()
    r = model.train(seg0, seg1, mu, batch_size=32, max_epochs=40, validation_fraction=0.3,
                    patience=3, target_accuracy=1.0)
    (val,) = r.validation_index
    val = np.asarray(val)
    r0, r1 = model.segment_returns(seg0[val]), model.segment_returns(seg1[val])  # (M, B)
    want = float(bradley_terry_loss(th.as_tensor(r0), th.as_tensor(r1),
                                    th.as_tensor(mu[val]))) / model.n_members
    assert r.val_loss == pytest.approx(want, rel=1e-6)
    right = ((r1 > r0) == (mu[val] > 0.5))[:, mu[val] != 0.5]
    assert r.val_accuracy == pytest.approx(right.mean(), rel=1e-12)

    fb = _choices(9, 100)
    model = _model()
    r = model.train_feedback([fb], batch_size=32, max_epochs=40, validation_fraction=0.3,
                             patience=3, target_accuracy=1.0)
    val = np.asarray(r.validation_index[0])
    segs = fb.segments[val]  # (B, k, T, D)
    returns = model.segment_returns(segs.reshape(-1, *segs.shape[2:])).reshape(2, len(val), 4)
    want = float(choice_loss(th.as_tensor(returns), th.as_tensor(fb.labels[val]))) / 2
    assert r.val_loss == pytest.approx(want, rel=1e-6)
    chosen = np.take_along_axis(returns, fb.labels[val][None, :, None], axis=2)
    assert r.val_accuracy == pytest.approx((chosen > returns).sum() / (2 * len(val) * 3))


def test_settings_are_checked_and_old_results_still_construct():
    seg0, seg1, mu = _pairs(10, 20)
    for kwargs, match in (({"validation_fraction": 1.0}, "validation_fraction must be in"),
                          ({"validation_fraction": -0.1}, "validation_fraction must be in"),
                          ({"validation_fraction": 0.2, "patience": 0}, "patience must be")):
        with pytest.raises(ValueError, match=match):
            _model().train(seg0, seg1, mu, **kwargs)
        with pytest.raises(ValueError, match=match):
            _model().train_feedback([_choices(0, 20)], **kwargs)
    old = TrainResult(3, 0.5, 0.9)
    assert old.minibatches == 0 and old.stopped == "" and math.isnan(old.val_loss)
