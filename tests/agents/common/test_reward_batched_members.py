"""``member_pass="batched"`` fits what ``"sequential"`` fits, on every feedback kind.

The two paths run the same draws, loss terms and Adam; they differ only in the order the
matrix products sum in (one batched product against M products). With plain SGD the fits
agree to float32 rounding. With Adam, whose step divides by the gradient's running scale, a
rounding difference in a gradient near 0 can move a weight by up to the learning rate, so
those fits are compared on their outcomes (epochs, stop, best epoch, held-out answers exactly;
losses and predictions to 1e-4).
"""

import dataclasses
import pickle
import re

import numpy as np
import pytest
import torch

from agents.common.cpu_kernels import bfloat16_autocast_error
from agents.common.reward_models import MEMBER_PASSES, RewardEnsemble, SegmentFeedback

D, T = 4, 10
SGD_LR = 0.003


def _answers(rng: np.random.Generator, n: int) -> dict[str, SegmentFeedback]:
    """n answers of each kind from a linear true reward (rankings top-2)."""
    w = rng.normal(size=D)

    def segments(S):
        return rng.normal(size=(n, S, T, D)).astype(np.float32)

    def returns(x):
        return (x @ w).sum(-1)

    cs, rs, hs, ks = segments(2), segments(1), segments(4), segments(4)
    r = returns(rs)[:, 0]
    return {
        "comparison": SegmentFeedback(
            "comparison", cs, (returns(cs)[:, 1] > returns(cs)[:, 0]).astype(np.float32)),
        "rating": SegmentFeedback(
            "rating", rs, np.digitize(r, np.quantile(r, [0.2, 0.4, 0.6, 0.8])), n_classes=5),
        "choice": SegmentFeedback("choice", hs, returns(hs).argmax(1)),
        "ranking": SegmentFeedback("ranking", ks, np.argsort(-returns(ks), axis=1),
                                   n_ranked=np.full(n, 2)),
    }


@pytest.fixture(scope="module")
def answers():
    return _answers(np.random.default_rng(1), 150)


KINDS = ["pairs", "comparison", "rating", "choice", "ranking", "all"]
"""``pairs``: :meth:`RewardEnsemble.train`; ``all``: every kind in one train_feedback."""


def _fit(answers, kind, member_pass, *, sgd=False, seed=3, lr=3e-4, **settings):
    model = RewardEnsemble(D, hidden_sizes=(16, 16), lr=lr, precision="float32", seed=seed,
                           member_pass=member_pass)
    if sgd:
        model.optimizer = torch.optim.SGD(model.members.parameters(), lr=SGD_LR)
    settings = {"batch_size": 32, "max_epochs": 15, "target_accuracy": 1.1, **settings}
    if kind == "pairs":
        segs = answers["comparison"].segments
        result = model.train(segs[:, 0], segs[:, 1], answers["comparison"].labels, **settings)
    else:
        result = model.train_feedback(
            list(answers.values()) if kind == "all" else [answers[kind]], **settings)
    return model, result


def _check_outcome(answers, seq, bat, *, loss_tol, param_tol, pred_tol=None):
    (m_seq, r_seq), (m_bat, r_bat) = seq, bat
    for field in dataclasses.fields(r_seq):
        a, b = getattr(r_seq, field.name), getattr(r_bat, field.name)
        if isinstance(a, float):
            assert b == pytest.approx(a, abs=loss_tol, nan_ok=True), field.name
        else:
            assert a == b, field.name
    for p, q in zip(m_seq.members.parameters(), m_bat.members.parameters(), strict=True):
        torch.testing.assert_close(q, p, rtol=0, atol=param_tol)
    rows = answers["choice"].segments[:40].reshape(-1, D)  # 1,600 rows: the chunked path
    np.testing.assert_allclose(m_bat.predict(rows, members=True),
                               m_seq.predict(rows, members=True), rtol=0,
                               atol=loss_tol if pred_tol is None else pred_tol)


@pytest.mark.parametrize("validation_fraction", [0.0, 0.2], ids=["whole", "split"])
@pytest.mark.parametrize("kind", KINDS)
def test_batched_sgd_fit_equals_sequential(answers, kind, validation_fraction):
    """Plain SGD (gradients in, weights out, no scaling): equal to float32 rounding.

    Measured: weights within 2e-7 after 5 epochs (25 steps), 1.2e-5 for all kinds together,
    where the rating's min-max normalization sends the gradient to the lowest and highest
    return of a minibatch and a rounding near a tie moves it.
    """
    settings = {"validation_fraction": validation_fraction, "max_epochs": 5}
    seq = _fit(answers, kind, "sequential", sgd=True, **settings)
    bat = _fit(answers, kind, "batched", sgd=True, **settings)
    _check_outcome(answers, seq, bat, loss_tol=1e-5, param_tol=5e-5)


STOPS = {
    "target": {"max_epochs": 60, "target_accuracy": 0.9},
    "validation": {"max_epochs": 60, "validation_fraction": 0.2, "patience": 1, "lr": 0.03},
    "max_epochs": {"max_epochs": 8, "target_accuracy": 1.1},
    "max_minibatches": {"max_epochs": 60, "max_minibatches": 7},  # cut within an epoch
}
"""Settings that stop a fit for each reason (:attr:`TrainResult.stopped`)."""


@pytest.mark.parametrize(("kind", "stop"), [(kind, stop) for kind in KINDS
                                            for stop in ("target", "validation")]
                         + [("all", "max_epochs"), ("pairs", "max_minibatches")])
def test_batched_adam_fit_stops_where_sequential_does(answers, kind, stop):
    """The ensemble's Adam: the same epochs, steps, stop, best epoch and held-out answers.

    Losses agree to 1e-4; weights and predictions to 5e-3 (Adam's scaling of gradients near
    0, see the module docstring; measured up to 1e-3).
    """
    seq = _fit(answers, kind, "sequential", **STOPS[stop])
    bat = _fit(answers, kind, "batched", **STOPS[stop])
    assert seq[1].stopped == stop or stop == "target"  # not every kind reaches 0.9 by then
    _check_outcome(answers, seq, bat, loss_tol=1e-4, param_tol=5e-3, pred_tol=5e-3)
    opt_seq, opt_bat = seq[0].optimizer.state_dict(), bat[0].optimizer.state_dict()
    assert opt_seq["param_groups"] == opt_bat["param_groups"]
    assert opt_seq["state"].keys() == opt_bat["state"].keys()
    for i, state in opt_seq["state"].items():
        assert torch.equal(state["step"], opt_bat["state"][i]["step"])


def test_batched_extra_loss_and_input_columns(answers):
    """An extra loss gets each member's own (b, T) rewards; input_columns is kept."""
    segs, mu = answers["comparison"].segments, answers["comparison"].labels
    seen = {}

    def extra(index, r0, r1):
        seen.setdefault(len(seen), (tuple(index.shape), tuple(r0.shape)))
        return 0.1 * (r0 ** 2).mean() + 0.05 * r1.mean()

    fits = []
    for member_pass in MEMBER_PASSES:
        model = RewardEnsemble(D, hidden_sizes=(8,), precision="float32", seed=0,
                               input_columns=2, member_pass=member_pass)
        model.optimizer = torch.optim.SGD(model.members.parameters(), lr=SGD_LR)
        fits.append((model, model.train(segs[:, 0], segs[:, 1], mu, batch_size=32,
                                        max_epochs=5, target_accuracy=1.1, extra_loss=extra)))
    assert seen[0] == ((32,), (32, T))
    _check_outcome(answers, fits[0], fits[1], loss_tol=1e-5, param_tol=1e-5)
    x = np.zeros((3, D), np.float32)
    x[:, 2:] = 1.0  # the columns the members do not read
    np.testing.assert_array_equal(fits[1][0].predict(x), fits[1][0].predict(np.zeros_like(x)))


@pytest.mark.parametrize("saved_by", MEMBER_PASSES)
def test_either_path_loads_the_others_state(answers, saved_by, tmp_path):
    """Same state_dict keys and shapes; a saved model keeps its member_pass."""
    other = "batched" if saved_by == "sequential" else "sequential"
    model, _ = _fit(answers, "choice", saved_by, max_epochs=2)
    model.save(tmp_path / "rm.pt")
    again = RewardEnsemble.load(tmp_path / "rm.pt")
    assert again.member_pass == saved_by
    fresh = RewardEnsemble(D, hidden_sizes=(16, 16), precision="float32", member_pass=other)
    assert fresh.members.state_dict().keys() == model.members.state_dict().keys()
    fresh.members.load_state_dict(model.members.state_dict())
    fresh.optimizer.load_state_dict(model.optimizer.state_dict())
    rows = answers["choice"].segments[:2].reshape(-1, D)
    np.testing.assert_array_equal(fresh.predict(rows), model.predict(rows))


def test_pickles_from_before_the_option_train_sequentially():
    model = RewardEnsemble(D, hidden_sizes=(8,), member_pass="batched")
    state = model.__getstate__()
    del state["member_pass"]
    old = RewardEnsemble.__new__(RewardEnsemble)
    old.__setstate__(state)
    assert old.member_pass == "sequential"
    assert pickle.loads(pickle.dumps(model)).member_pass == "batched"


def test_bad_member_pass():
    with pytest.raises(ValueError, match=re.escape(
            "member_pass must be one of ('sequential', 'batched'), got 'vmap'")):
        RewardEnsemble(D, member_pass="vmap")


@pytest.mark.skipif(bfloat16_autocast_error("cpu") is not None,
                    reason="bfloat16 autocast does not run on this CPU")
def test_batched_bfloat16_fits_as_sequential_does(answers):
    """bfloat16 autocast runs batched too; its rounding differs more, so looser bounds."""
    segs, mu = answers["comparison"].segments, answers["comparison"].labels
    fits = {}
    for member_pass in MEMBER_PASSES:
        model = RewardEnsemble(D, hidden_sizes=(16, 16), precision="bfloat16", seed=0,
                               member_pass=member_pass)
        assert model.train_dtype == "bfloat16"
        fits[member_pass] = model.train(segs[:, 0], segs[:, 1], mu, batch_size=32,
                                        max_epochs=3, target_accuracy=1.1)
    assert fits["batched"].minibatches == fits["sequential"].minibatches
    assert fits["batched"].loss == pytest.approx(fits["sequential"].loss, abs=0.02)


def test_mosaic_highlight_fit_batched_equals_sequential(answers):
    """MOSAIC's ensembles take member_pass through their keywords; L_MOSAIC fits agree."""
    from agents.mosaic.reward import MultiObjectiveReward, train_with_highlights

    segs, mu = answers["comparison"].segments[:64], answers["comparison"].labels[:64]
    mask = np.zeros((64, 2, 2, T), np.float32)
    mask[:, 0, 0, :3] = 1.0  # the first three steps of the first segment highlighted good
    counts = np.zeros((64, 2), np.float32)
    counts[:, 0] = 1.0
    fits = []
    for member_pass in MEMBER_PASSES:
        reward = MultiObjectiveReward(D, 2, seed=0, hidden_sizes=(8,), precision="float32",
                                      member_pass=member_pass)
        ensemble = reward.ensembles[1]
        assert ensemble.member_pass == member_pass
        ensemble.optimizer = torch.optim.SGD(ensemble.members.parameters(), lr=SGD_LR)
        fits.append((ensemble, train_with_highlights(ensemble, segs[:, 0], segs[:, 1], mu, mask,
                                                     counts, batch_size=32, max_epochs=4,
                                                     target_accuracy=1.1)))
    _check_outcome(answers, fits[0], fits[1], loss_tol=1e-5, param_tol=1e-5)
