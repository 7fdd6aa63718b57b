import copy
import math
import re

import numpy as np
import pytest
import torch
from gymnasium import spaces
from scipy import stats

import agents.common.reward_models.precision as reward_models_module
from agents.common.buffers import TrueRewardReplayBuffer
from agents.common.cpu_kernels import bfloat16_autocast_error
from agents.common.reward_models import (
    RewardEnsemble,
    bradley_terry_loss,
    relabel_replay_buffer,
    replay_inputs,
)


def test_loss_by_hand():
    r0 = torch.tensor([1.0, 0.0, 2.0])
    r1 = torch.tensor([2.0, 0.0, 0.5])
    mu = torch.tensor([1.0, 0.5, 0.0])
    sp = lambda x: math.log1p(math.exp(x))  # -log sigmoid(-x)  # noqa: E731
    want = (sp(-1.0) + 0.5 * (sp(0.0) + sp(0.0)) + sp(-1.5)) / 3
    assert float(bradley_terry_loss(r0, r1, mu)) == pytest.approx(want, rel=1e-6)
    # leading member axis: summed
    two = bradley_terry_loss(torch.stack([r0, r0]), torch.stack([r1, r1]), mu)
    assert float(two) == pytest.approx(2 * want, rel=1e-6)


def _pairs(rng, n, T=10, D=3):
    w = np.array([1.0, -0.5, 0.25])
    seg0 = rng.normal(size=(n, T, D)).astype(np.float32)
    seg1 = rng.normal(size=(n, T, D)).astype(np.float32)
    mu = ((seg1 @ w).sum(1) > (seg0 @ w).sum(1)).astype(np.float32)
    return seg0, seg1, mu, w


def test_ensemble_learns_linear_reward_and_round_trips(rng, tmp_path):
    seg0, seg1, mu, w = _pairs(rng, 200)
    model = RewardEnsemble(3, n_members=2, hidden_sizes=(32,), lr=3e-3, seed=0)
    result = model.train(seg0, seg1, mu, batch_size=64, max_epochs=60)
    assert 1 <= result.epochs <= 60 and 0.0 <= result.accuracy <= 1.0
    t0, t1, tmu, _ = _pairs(rng, 200)
    probs = model.preference_probs(t0, t1)
    assert probs.shape == (2, 200)
    assert ((probs.mean(0) > 0.5) == (tmu > 0.5)).mean() > 0.9
    x = rng.normal(size=(17, 3)).astype(np.float32)
    out = model.predict(x, members=True)
    assert out.shape == (2, 17) and np.all(np.abs(out) < 1)  # tanh output
    np.testing.assert_allclose(model.predict(x), out.mean(0), rtol=1e-6)
    np.testing.assert_allclose(model.segment_returns(t0), model.predict(t0, members=True).sum(-1),
                               rtol=1e-5)
    model.save(tmp_path / "rm.pt")
    again = RewardEnsemble.load(tmp_path / "rm.pt")
    np.testing.assert_array_equal(again.predict(x), model.predict(x))


def test_bad_input():
    model = RewardEnsemble(3, n_members=1, hidden_sizes=(4,))
    with pytest.raises(ValueError, match=re.escape("x must have shape (..., 3)")):
        model.predict(np.zeros((2, 4)))
    with pytest.raises(ValueError, match=re.escape("mu must hold only 0.0, 0.5 and 1.0")):
        model.train(np.zeros((2, 5, 3)), np.zeros((2, 5, 3)), np.array([0.0, 0.3]))
    with pytest.raises(ValueError, match="n_members must be >= 1"):
        RewardEnsemble(3, n_members=0)


def test_relabel_sets_every_reward(rng):
    obs_space = spaces.Box(-1, 1, (2, 2), np.float32)
    act_space = spaces.Box(-1, 1, (1,), np.float32)
    buf = TrueRewardReplayBuffer(60, obs_space, act_space, device="cpu", n_envs=2)  # 30 slots
    for _ in range(25):
        o = rng.uniform(-1, 1, (2, 2, 2)).astype(np.float32)
        buf.add(o, o, rng.uniform(-1, 1, (2, 1)), np.ones(2), np.zeros(2), [{}, {}])
    model = RewardEnsemble(5, n_members=2, hidden_sizes=(8,), seed=1)
    assert relabel_replay_buffer(buf, model.predict, chunk_size=7) == 25
    rows = replay_inputs(buf)
    assert rows.shape == (25, 2, 5)
    want = np.concatenate([buf.observations[:25].reshape(25, 2, 4), buf.actions[:25]], axis=-1)
    np.testing.assert_array_equal(rows, want)
    np.testing.assert_allclose(buf.rewards[:25], model.predict(rows), rtol=1e-5, atol=1e-7)
    assert np.all(buf.rewards[25:] == 0)
    np.testing.assert_array_equal(buf.true_rewards[:25], 1.0)  # kept apart, untouched


def test_bfloat16_learns_the_ranking_float32_learns(rng):
    """bfloat16 training (autocast) ranks held-out segments like float32 training does."""
    seg0, seg1, mu, w = _pairs(rng, 200)
    test, *_ = _pairs(rng, 100)
    returns = {}
    precision = "bfloat16"
    for p in ("float32", precision):
        model = RewardEnsemble(3, n_members=2, hidden_sizes=(32,), lr=3e-3, seed=0, precision=p)
        runs_here = p == "float32" or bfloat16_autocast_error("cpu") is None
        assert model.train_dtype == (p if runs_here else "float32")  # the fallback, tested below
        model.train(seg0, seg1, mu, batch_size=64, max_epochs=40)
        returns[p] = model.segment_returns(test).mean(0)
    truth = (test @ w).sum(1)
    assert stats.spearmanr(returns[precision], truth).statistic > 0.9
    assert stats.spearmanr(returns[precision], returns["float32"]).statistic > 0.97


def test_precision_is_checked_and_saved(tmp_path):
    with pytest.raises(ValueError, match=re.escape("precision must be one of ('auto', ")):
        RewardEnsemble(3, precision="float16")
    auto = RewardEnsemble(3, n_members=1, hidden_sizes=(4,))
    assert auto.precision == "auto" and auto.train_dtype in ("float32", "bfloat16")
    model = RewardEnsemble(3, n_members=1, hidden_sizes=(4,), precision="float32")
    model.save(tmp_path / "rm.pt")
    assert RewardEnsemble.load(tmp_path / "rm.pt").train_dtype == "float32"


def test_bfloat16_falls_back_where_it_fails_here(monkeypatch):
    """Where bfloat16 autocast fails: "bfloat16" warns with the reason, "auto" is silent, and
    both train in float32."""
    monkeypatch.setattr(reward_models_module, "bfloat16_autocast_error",
                        lambda device_type: "RuntimeError: no kernel")
    monkeypatch.setattr(reward_models_module, "_has_fast_bfloat16", lambda device: True)
    with pytest.warns(UserWarning, match=r"'bfloat16' fails on this cpu \(RuntimeError: no "
                                         r"kernel\); reward training runs in float32"):
        asked = RewardEnsemble(3, n_members=1, hidden_sizes=(4,), precision="bfloat16")
    assert asked.precision == "bfloat16" and asked.train_dtype == "float32"
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert RewardEnsemble(3, n_members=1, hidden_sizes=(4,)).train_dtype == "float32"


def test_extra_loss_sees_each_member_s_minibatches(rng):
    """The hook gets every pair once per member per epoch, with that member's step rewards."""
    seg0, seg1, mu, _ = _pairs(rng, 50, T=6)
    model = RewardEnsemble(3, n_members=2, hidden_sizes=(8,), seed=0, precision="float32")
    seen: list[np.ndarray] = []

    def hook(index, rewards0, rewards1):
        assert rewards0.shape == rewards1.shape == (len(index), 6)
        assert rewards0.requires_grad and rewards0.dtype == torch.float32
        seen.append(index.numpy().copy())
        return rewards0.sum() * 0.0

    model.train(seg0, seg1, mu, batch_size=16, max_epochs=2, target_accuracy=2.0,
                extra_loss=hook)
    assert len(seen) == 2 * 2 * 4  # epochs x members x minibatches
    per_epoch = [np.concatenate(seen[e * 8 : (e + 1) * 8]) for e in range(2)]
    for ids in per_epoch:
        np.testing.assert_array_equal(np.sort(ids), np.sort(np.tile(np.arange(50), 2)))
    # the rewards handed over are the member's own rewards of the indexed pairs
    single = RewardEnsemble(3, n_members=1, hidden_sizes=(8,), seed=0, precision="float32")

    def compare(index, rewards0, rewards1):
        with torch.no_grad():
            own = single.members[0](torch.as_tensor(seg1[index.numpy()])).squeeze(-1)
        torch.testing.assert_close(rewards1.detach(), own)
        return rewards0.sum() * 0.0

    single.train(seg0, seg1, mu, batch_size=16, max_epochs=1, target_accuracy=2.0,
                 extra_loss=compare)
    # a zero term changes nothing: same seed, same weights as training without the hook
    plain = RewardEnsemble(3, n_members=2, hidden_sizes=(8,), seed=0, precision="float32")
    plain.train(seg0, seg1, mu, batch_size=16, max_epochs=2, target_accuracy=2.0)
    x = rng.normal(size=(9, 3)).astype(np.float32)
    np.testing.assert_allclose(model.predict(x), plain.predict(x), rtol=1e-6)


def test_small_inputs_take_the_stacked_pass_and_follow_weight_changes(rng):
    """One row (a new env step) goes through the stacked pass; it must track every update."""
    seg0, seg1, mu, _ = _pairs(rng, 40)
    model = RewardEnsemble(3, n_members=3, hidden_sizes=(16, 16), seed=0, precision="float32")
    x = rng.normal(size=(5, 3)).astype(np.float32)
    big = np.concatenate([x, rng.normal(size=(100, 3)).astype(np.float32)])  # chunked path

    def check():
        with torch.no_grad():
            want = model.forward(torch.as_tensor(x)).numpy()
        np.testing.assert_allclose(model.predict(x, members=True), want, rtol=1e-5, atol=1e-7)
        np.testing.assert_allclose(model.predict(big, members=True)[:, :5], want, rtol=1e-5,
                                   atol=1e-7)

    check()
    model.train(seg0, seg1, mu, max_epochs=3)  # optimizer steps change the weights in place
    check()
    other = RewardEnsemble(3, n_members=3, hidden_sizes=(16, 16), seed=5)
    model.members.load_state_dict(other.members.state_dict())  # what SB3's load does
    check()
    np.testing.assert_allclose(model.predict(x), other.predict(x), rtol=1e-6)
    model.members.load_state_dict(
        RewardEnsemble(3, n_members=3, hidden_sizes=(16, 16), seed=6).members.state_dict(),
        assign=True,  # new Parameter objects
    )
    check()
    for q in model.members.parameters():
        q.data = q.data * 1.5  # no in-place version bump, new storage
    check()
    clone = copy.deepcopy(model)
    for q in clone.members.parameters():
        q.data.mul_(0.5)
    with torch.no_grad():
        want = clone.forward(torch.as_tensor(x)).numpy()
    np.testing.assert_allclose(clone.predict(x, members=True), want, rtol=1e-5, atol=1e-7)


def test_input_columns_make_a_reward_of_the_leading_columns_alone(rng, tmp_path):
    """An ensemble reading 3 of 5 columns is the 3-column ensemble of the same seed, on the
    small (stacked) and the large (per-member) prediction paths, and after training."""
    rows = rng.normal(size=(3000, 5)).astype(np.float32)
    masked = RewardEnsemble(5, hidden_sizes=(8, 8), seed=3, input_columns=3)
    plain = RewardEnsemble(3, hidden_sizes=(8, 8), seed=3)
    for n in (4, 3000):  # the stacked pass for a few rows, the chunked one for many
        np.testing.assert_allclose(masked.predict(rows[:n]), plain.predict(rows[:n, :3]),
                                   rtol=1e-6, atol=1e-6)
    changed = rows.copy()
    changed[:, 3:] = rng.normal(size=(3000, 2))
    seg = rows[:600].reshape(60, 10, 5)
    mu = rng.integers(0, 2, size=30).astype(np.float32)
    masked.train(seg[:30], seg[30:], mu, max_epochs=2)
    np.testing.assert_array_equal(masked.predict(rows), masked.predict(changed))
    masked.save(tmp_path / "r.pt")
    again = RewardEnsemble.load(tmp_path / "r.pt")
    assert again.input_columns == 3 and "input_columns=3" in repr(again)
    np.testing.assert_array_equal(again.predict(rows), masked.predict(rows))
    for bad in (0, 6):
        with pytest.raises(ValueError, match="input_columns"):
            RewardEnsemble(5, input_columns=bad)
