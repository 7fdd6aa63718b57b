"""MOSAIC on PEBBLE: buffer vectors, highlight term, weighted variance, learn/save/load, errors."""

from __future__ import annotations

import re
import warnings

import numpy as np
import pytest
import torch as th

import prefenvs  # noqa: F401
from agents.common.reward_models import RewardEnsemble
from agents.common.text import features_for_env
from agents.mosaic import (
    MOSAIC,
    MultiObjectiveReward,
    ObjectiveMismatchError,
    highlight_loss,
    highlight_mask,
    search_highlights,
    train_with_highlights,
)
from oracles import LabelStore, MultiObjectiveTeacher, RecordingTeacher
from prefenvs.envs.multi_objective import make_mosaic_env

ENV_ID = "prefenvs/SocialNav-v0"
FEATURES = features_for_env(ENV_ID)
W = np.array([0.2, 0.3, 0.3, -0.1, 0.1])
TINY = dict(learning_starts=64, unsup_steps=64, num_interact=64, reward_batch=4, max_feedback=12,
            segment_len=8, large_batch=3, reward_hidden=(16, 16), reward_max_epochs=5,
            policy_kwargs={"net_arch": [32, 32]}, batch_size=32)


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    th.set_num_threads(1)
    tmp = tmp_path_factory.mktemp("mosaic")
    env = make_mosaic_env(ENV_ID, W)
    teacher = MultiObjectiveTeacher(W, FEATURES, seed=0, highlight_len=4)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = MOSAIC("MlpPolicy", env, RecordingTeacher(teacher, tmp / "labels.sqlite"),
                       features=FEATURES, weights="language", seed=0, **TINY)
        model.learn(320)
    return model, env, teacher, tmp


def test_rounds_labels_and_weights(trained):
    model, _, _, tmp = trained
    assert model.feedback == 12 and model.rounds == 3
    assert [len(d) for d in model.objective_data] == [12] * 5  # a label per objective per query
    assert len(model.parsed_texts) == 12
    w = model.reward_model.weights
    assert w.shape == (5,) and np.isclose(w.sum(), 1) and (w >= 0).all()
    with LabelStore(tmp / "labels.sqlite") as store:
        assert len(store.answers()) == 12  # every answer went through the label store


def test_every_objective_fit_is_recorded_with_why_it_stopped(trained):
    model, _, _, _ = trained
    fits = model.reward_fits
    assert len(fits) == model.rounds * len(FEATURES)  # every objective fitted every round
    assert [f["objective"] for f in fits[:5]] == list(FEATURES)
    assert [f["round"] for f in fits] == [r for r in range(1, 4) for _ in FEATURES]
    assert [f["answers"] for f in fits[::5]] == [4, 8, 12]  # reward_batch 4 a round
    last = fits[-5:]
    assert [f["accuracy"] for f in last] == [u.accuracy for u in model.objective_updates]
    assert all(f["stopped"] in ("target", "max_epochs") for f in fits)  # 5 epochs, no bound
    assert all(f["epochs"] <= 5 and f["minibatches"] >= f["epochs"] for f in fits)


def test_pairs_carry_the_buffer_vectors(trained):
    model, _, _, _ = trained
    pairs = model._sample_candidates(6)
    vec0, vec1 = pairs.vec0, pairs.vec1
    # LinearReward stores w . r as the true reward: it must match the vectors found by slot
    np.testing.assert_allclose(vec0 @ W, pairs.true0, atol=1e-4)
    np.testing.assert_allclose(vec1 @ W, pairs.true1, atol=1e-4)


def test_buffer_holds_r_omega(trained):
    model, _, _, _ = trained
    buf = model.replay_buffer
    n = buf.size()
    rows = np.concatenate([buf.observations[:n, 0], buf.actions[:n, 0]], axis=1)
    per = np.stack([e.predict(rows) for e in model.reward_model.ensembles])
    np.testing.assert_allclose(buf.rewards[:n, 0], model.reward_model.weights @ per, atol=1e-5)


def test_save_load_round_trip(trained):
    model, env, teacher, tmp = trained
    model.save(tmp / "model.zip")
    loaded = MOSAIC.load(tmp / "model.zip", env=env, teacher=teacher)
    obs = np.random.default_rng(0).uniform(-1, 1, (7, env.observation_space.shape[0]))
    obs = obs.astype(np.float32)
    np.testing.assert_allclose(loaded.predict(obs, deterministic=True)[0],
                               model.predict(obs, deterministic=True)[0])
    rows = np.concatenate([obs, np.zeros((7, 2), np.float32)], axis=1)
    np.testing.assert_allclose(loaded.reward_model.predict(rows), model.reward_model.predict(rows))
    np.testing.assert_allclose(loaded.reward_model.weights, model.reward_model.weights)
    assert loaded.feedback == model.feedback and loaded.features == FEATURES
    assert loaded.reward_fits == model.reward_fits  # a resumed run keeps its fits' record


def test_weighted_variance_brute_force():
    """The paper's Σ_i Ω_wi (Σ_t r_i^m - μ̄_i)² over each objective's members, per segment."""
    rng = np.random.default_rng(0)
    model = MultiObjectiveReward(3, 2, [0.25, 0.75], seed=1, n_members=4, hidden_sizes=(8,))
    seg0, seg1 = rng.normal(size=(2, 6, 5, 3)).astype(np.float32)
    expected = np.zeros(6)
    for w, ens in zip(model.weights, model.ensembles, strict=True):
        for seg in (seg0, seg1):
            with th.no_grad():  # each member's segment returns, step by step: (M, B)
                R = np.array([[sum(float(m(th.as_tensor(seg[b, t]))) for t in range(5))
                               for b in range(6)] for m in ens.members])
            expected += w * ((R - R.mean(axis=0)) ** 2).mean(axis=0)
    np.testing.assert_allclose(model.weighted_variance(seg0, seg1), expected, rtol=1e-4)
    uniform = model.weighted_variance(seg0, seg1, [0.5, 0.5])
    np.testing.assert_allclose(uniform, sum(0.5 * model.segment_variance(s, [1, 0])
                                            + 0.5 * model.segment_variance(s, [0, 1])
                                            for s in (seg0, seg1)), rtol=1e-6)


def test_weighted_preference_variance_brute_force():
    rng = np.random.default_rng(0)
    model = MultiObjectiveReward(3, 2, [0.25, 0.75], seed=1, n_members=4, hidden_sizes=(8,))
    seg0, seg1 = rng.normal(size=(2, 6, 5, 3)).astype(np.float32)
    expected = np.zeros(6)
    for w, ens in zip(model.weights, model.ensembles, strict=True):
        r0 = ens.predict(seg0, members=True).sum(-1)
        r1 = ens.predict(seg1, members=True).sum(-1)
        p = 1 / (1 + np.exp(-(r1 - r0)))
        expected += w * p.var(axis=0)
    np.testing.assert_allclose(model.weighted_preference_variance(seg0, seg1), expected,
                               rtol=1e-5)


def test_highlight_mask_discounts_backward_from_the_end():
    mask, counts = highlight_mask([(0, 1, 4, True), (1, 0, 2, False), (1, 1, 3, False)], T=5,
                                  lam=0.5, weights=[1.0, 2.0, 1.0])
    np.testing.assert_allclose(mask[0, 0], [0, 0.25, 0.5, 1, 0])  # j = 3: λ^2, λ^1, λ^0
    np.testing.assert_allclose(mask[1, 1], [2 * 0.5, 2 * 1 + 0.5, 1, 0, 0])
    assert not mask[0, 1].any() and not mask[1, 0].any()
    np.testing.assert_allclose(counts, [1.0, 3.0])
    with pytest.raises(ValueError, match="lam must be in"):
        highlight_mask([], 5, 1.5)


def test_highlight_loss_closed_form_and_gradient_sign():
    """Value by hand, and its gradient raises liked rewards (descent direction -grad > 0)."""
    mask, counts = highlight_mask([(0, 0, 2, True), (1, 1, 3, False)], T=3, lam=0.5)
    r0 = th.tensor([[0.3, -0.2, 0.9]], requires_grad=True)
    r1 = th.tensor([[0.1, 0.4, -0.6]], requires_grad=True)
    loss = highlight_loss(r0, r1, th.as_tensor(mask[None]), th.as_tensor(counts[None]))
    expected = -(0.5 * 0.3 + 1 * -0.2) + (0.5 * 0.4 + 1 * -0.6)
    assert float(loss.detach()) == pytest.approx(expected)
    loss.backward()
    np.testing.assert_allclose(r0.grad.numpy(), [[-0.5, -1.0, 0.0]])  # descent raises h+
    np.testing.assert_allclose(r1.grad.numpy(), [[0.0, 0.5, 1.0]])  # and lowers h-


def test_highlight_term_matches_finite_differences():
    """The training loss's gradient (through a real member) equals central differences."""
    rng = np.random.default_rng(1)
    ens = RewardEnsemble(3, n_members=1, hidden_sizes=(4,), seed=0)
    seg = th.as_tensor(rng.normal(size=(2, 4, 3)), dtype=th.float32)
    mask, counts = highlight_mask([(0, 1, 4, True), (1, 0, 2, False)], T=4, lam=0.8)
    tm, tc = th.as_tensor(mask[None]), th.as_tensor(counts[None])
    member = ens.members[0]

    def loss() -> th.Tensor:
        return highlight_loss(member(seg[0]).reshape(1, 4), member(seg[1]).reshape(1, 4), tm, tc)

    p = next(member.parameters())
    member.zero_grad()
    loss().backward()
    grad = p.grad.detach().clone().reshape(-1)
    eps, flat = 1e-3, p.data.reshape(-1)
    for k in range(3):
        old = float(flat[k])
        flat[k] = old + eps
        up = float(loss())
        flat[k] = old - eps
        down = float(loss())
        flat[k] = old
        assert float(grad[k]) == pytest.approx((up - down) / (2 * eps), abs=1e-3)


def test_highlight_term_pushes_rewards():
    """With uninformative labels, only the highlight term can separate the marked steps."""
    rng = np.random.default_rng(0)
    n, T, D = 32, 6, 4
    seg0 = rng.normal(size=(n, T, D)).astype(np.float32)
    seg1 = rng.normal(size=(n, T, D)).astype(np.float32)
    mu = np.full(n, 0.5, dtype=np.float32)
    m, c = highlight_mask([(0, 0, 3, True), (1, 3, 6, False)], T, 1.0)
    mask, counts = np.stack([m] * n), np.stack([c] * n)

    def gap(weight: float) -> float:
        ens = RewardEnsemble(D, n_members=2, hidden_sizes=(16,), lr=1e-2, seed=0)
        train_with_highlights(ens, seg0, seg1, mu, mask, counts, weight=weight, max_epochs=150,
                              target_accuracy=1.1)
        return float(ens.predict(seg0[:, :3]).mean() - ens.predict(seg1[:, 3:]).mean())

    assert gap(1.0) > 0.3  # best steps pushed up, worst down (tanh outputs in (-1, 1))
    assert abs(gap(0.0)) < 0.1


def test_search_functions_find_highlights_from_text():
    """g_i: a named part of the segment, else the best/worst window of the current model."""
    T, D = 8, 2
    seg0 = np.zeros((T, D), np.float32)
    seg1 = np.zeros((T, D), np.float32)
    seg1[5:7, 0] = 3.0  # a stretch a model rewarding x0 ranks highest
    found = search_highlights([(0, False, "end", 1.5), (1, True, "start", 1.0)], seg0, seg1, 3,
                              None)
    assert found == [((0, 5, 8, False), 1.5), ((1, 0, 3, True), 1.0)]
    assert search_highlights([(1, True, None, 1.0)], seg0, seg1, 3, None) == []

    class Linear:
        def predict(self, rows):
            return rows[:, 0]

    assert search_highlights([(1, True, None, 1.0)], seg0, seg1, 3, Linear()) == [
        ((1, 4, 7, True), 1.0)]
    assert search_highlights([(1, False, None, 1.0)], seg0, seg1, 2, Linear())[0][0][1] == 0


def test_text_cues_become_highlights_and_click_only_inherits_mu(tmp_path):
    """A talking teacher's "at the end" makes a highlight; a clicking one labels every objective."""
    from oracles import ComparisonAnswer

    env = make_mosaic_env(ENV_ID, W)

    class Talker:
        def compare(self, query):
            return ComparisonAnswer(mu=1.0, text="At the end, A hit the wall.")

    class Clicker:
        def compare(self, query):
            return ComparisonAnswer(mu=0.0)

    small = {**TINY, "max_feedback": 4}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        talk = MOSAIC("MlpPolicy", env, Talker(), features=FEATURES, seed=0, highlight_len=3,
                      **small)
        talk.learn(140)
        click = MOSAIC("MlpPolicy", env, Clicker(), features=FEATURES, seed=0, **small)
        click.learn(140)
    walls = talk.objective_data[FEATURES.index("walls")]
    assert len(walls) == 4 and walls.cues[0] == [(0, False, "end", 1.0)]
    mask, counts = walls.masks(0.5, 3, None)
    T = TINY["segment_len"]
    np.testing.assert_allclose(mask[0, 1, 0], [0] * (T - 3) + [0.25, 0.5, 1.0])
    np.testing.assert_allclose(counts[:, 1], 1.0)
    # walls' label came from the text (A disliked -> B better), the rest inherit mu = 1
    assert all(data.mu == [1.0] * 4 for data in talk.objective_data)
    assert [len(d) for d in click.objective_data] == [4] * 5
    assert all(d.mu == [0.0] * 4 for d in click.objective_data)
    assert all(u is not None for u in click.objective_updates)  # every objective trained
    assert "%" in click.explain()


def test_language_weights_use_the_parser_s_weights_method():
    """A parser with ``weights`` (an LLM's LLM_weights) sets Ω_w; the offline vote otherwise."""
    from agents.common.text import OfflineParser

    class FakeLLM(OfflineParser):
        def __init__(self):
            super().__init__()
            self.calls = []

        def weights(self, texts, features):
            self.calls.append(list(texts))
            return np.array([0.0, 0.1, 0.6, 0.1, 0.2])

    env = make_mosaic_env(ENV_ID, W)
    teacher = MultiObjectiveTeacher(W, FEATURES, seed=0, highlight_len=4)
    llm = FakeLLM()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = MOSAIC("MlpPolicy", env, teacher, features=FEATURES, parser=llm, seed=0,
                       **{**TINY, "max_feedback": 4})
        model.learn(140)
    np.testing.assert_allclose(model.reward_model.weights, [0.0, 0.1, 0.6, 0.1, 0.2])
    assert len(llm.calls[-1]) == 4  # every text so far, in one call
    assert model.explain().startswith("You care most about keeping away from people (60%)")


def test_learn_warns_when_the_budget_asks_nothing():
    env = make_mosaic_env(ENV_ID, W)
    model = MOSAIC("MlpPolicy", env, MultiObjectiveTeacher(W, FEATURES), features=FEATURES,
                   policy_kwargs={"net_arch": [8]})
    with pytest.warns(UserWarning, match="lower unsup_steps or learning_starts"):
        model.learn(5)


def test_objective_mismatch_errors(tmp_path):
    with pytest.raises(ObjectiveMismatchError, match=re.escape("weights must have the env's")):
        make_mosaic_env(ENV_ID, [1.0, 2.0])
    env = make_mosaic_env(ENV_ID, W)
    teacher = MultiObjectiveTeacher(W, FEATURES)
    with pytest.raises(ObjectiveMismatchError, match="reward_dim is 5"):
        MOSAIC("MlpPolicy", env, teacher, features=("a", "b"))
    with pytest.raises(ObjectiveMismatchError, match="one entry per feature"):
        MOSAIC("MlpPolicy", env, teacher, features=FEATURES, weights=[1.0])
    with pytest.raises(ValueError, match="weights must be 'uniform', 'language'"):
        MOSAIC("MlpPolicy", env, teacher, features=FEATURES, weights="magic")
    with pytest.raises(ValueError, match="query_sampling must be one of"):
        MOSAIC("MlpPolicy", env, teacher, features=FEATURES, query_sampling="entropy")


def test_env_without_vector_rewards(tmp_path):
    import gymnasium as gym

    teacher = MultiObjectiveTeacher([1.0], ("task",))
    model = MOSAIC("MlpPolicy", gym.make("Pendulum-v1"), teacher, features=("task",),
                   learning_starts=4, unsup_steps=0)
    with pytest.raises(ObjectiveMismatchError, match=re.escape("info['vector_reward']")):
        model.learn(3)


def test_bounded_training_with_highlights_stops_after_the_bound():
    rng = np.random.default_rng(1)
    n, T, D = 100, 6, 4  # 4 minibatches of 32 per epoch
    seg0 = rng.normal(size=(n, T, D)).astype(np.float32)
    seg1 = rng.normal(size=(n, T, D)).astype(np.float32)
    mu = rng.integers(0, 2, n).astype(np.float32)
    m, c = highlight_mask([(0, 0, 3, True)], T, 1.0)
    ens = RewardEnsemble(D, n_members=2, hidden_sizes=(8,), seed=0)
    steps = []
    ens.optimizer.register_step_post_hook(lambda *_: steps.append(1))
    out = train_with_highlights(ens, seg0, seg1, mu, np.stack([m] * n), np.stack([c] * n),
                                batch_size=32, max_epochs=50, target_accuracy=2.0,
                                max_minibatches=6)
    assert len(steps) == 6 and out.epochs == 2
