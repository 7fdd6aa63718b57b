"""PrefPPO: PPO on a learned reward, with PEBBLE's teachers, feedback kinds, store and resume."""

import collections

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from stable_baselines3.common.env_util import make_vec_env

from agents import PrefPPO
from agents.common.learned_reward_env import LearnedRewardVecEnv, flat_actions
from oracles import Comparison, LabelStore, RecordingTeacher, ScriptedTeacher

SMALL = dict(max_feedback=12, reward_batch=4, num_interact=64, segment_len=5, unsup_steps=0,
             large_batch=2, reward_hidden=(16, 16), reward_max_epochs=3, n_steps=32,
             batch_size=32, n_epochs=1, policy_kwargs={"net_arch": [16]})


def _model(env_id="CartPole-v1", n_envs=2, teacher=None, seed=0, **changes):
    env = make_vec_env(env_id, n_envs=n_envs, seed=seed)
    return PrefPPO("MlpPolicy", env, teacher or ScriptedTeacher("oracle", rng=seed),
                   **{**SMALL, **changes}, seed=seed)


@pytest.mark.parametrize("env_id", ["CartPole-v1", "Pendulum-v1"])
def test_the_rollout_buffer_holds_the_learned_reward_never_the_true_one(env_id):
    model = _model(env_id)
    model.learn(256)
    assert model.rounds >= 2 and model.feedback == 12
    buf = model.rollout_buffer
    n = buf.buffer_size * buf.n_envs
    assert buf.generator_ready  # PPO's update flattened the arrays env by env, except rewards
    rewards = buf.rewards.swapaxes(0, 1).reshape(n)
    obs = buf.observations.reshape(n, -1)
    # the env saw clipped Box actions, the rollout buffer keeps PPO's unclipped samples
    acts = buf.actions.reshape(n, -1)
    if isinstance(model.action_space, gym.spaces.Box):
        acts = np.clip(acts, model.action_space.low, model.action_space.high)
    acts = flat_actions(model.action_space, acts, n)
    learned = model.reward_model.predict(np.concatenate([obs, acts], axis=1))
    np.testing.assert_allclose(rewards, learned, rtol=1e-5, atol=1e-6)
    # the true rewards went to the segment buffer only (CartPole: 1 per step; Pendulum <= 0)
    true = model.replay_buffer.true_rewards[: model.replay_buffer.size()]
    assert (true == 1).all() if env_id == "CartPole-v1" else (true <= 0).all()
    assert not np.allclose(buf.rewards, true[-buf.buffer_size:])
    assert not np.allclose(rewards, 1.0)
    assert isinstance(model.get_env(), LearnedRewardVecEnv)


def test_discrete_segments_hold_one_hot_actions_of_every_env():
    model = _model(n_envs=3)
    model.learn(128)
    acts = model.replay_buffer.actions[: model.replay_buffer.size()]  # (steps, 3 envs, 2)
    assert acts.shape[1:] == (3, 2)
    assert set(np.unique(acts)) == {0.0, 1.0} and (acts.sum(axis=-1) == 1).all()
    seg = model.dataset.seg0
    assert seg.shape[1:] == (5, 4 + 2)  # CartPole: 4 observation + 2 one-hot action columns


def test_flat_actions_of_every_space():
    assert flat_actions(gym.spaces.Discrete(3, start=1), np.array([1, 3]), 2).tolist() == [
        [1, 0, 0], [0, 0, 1]]
    multi = flat_actions(gym.spaces.MultiDiscrete([2, 3]), np.array([[1, 2], [0, 0]]), 2)
    assert multi.tolist() == [[0, 1, 0, 0, 1], [1, 0, 1, 0, 0]]
    box = flat_actions(gym.spaces.Box(-1, 1, (2,)), np.array([[0.5, -1.0]]), 1)
    assert box.dtype == np.float32 and box.tolist() == [[0.5, -1.0]]


@pytest.mark.parametrize("kind", ["rating", "choice", "ranking"])
def test_every_feedback_kind_trains_the_ensemble(kind):
    model = _model(feedback_kind=kind, feedback_k=3)
    model.learn(192)
    assert model.kind_feedback[kind] == model.feedback > 0
    assert model.kind_data.count(kind) == model.feedback
    assert model.last_reward_update is not None


def test_pre_training_rewards_state_entropy_then_resets_the_value_function():
    model = _model(unsup_steps=128, unsup_n_epochs=2)
    with pytest.warns(UserWarning, match="before the first feedback round"):
        model.learn(64)
    assert not model.reward_ready and model.feedback == 0
    assert model._n_updates == 2  # PPO trained on the intrinsic reward, unsup_n_epochs epochs
    intrinsic = model.rollout_buffer.rewards
    assert (intrinsic >= 0).all() and intrinsic.std() > 0
    value_before = model.policy.value_net.weight.detach().clone()
    model.learn(128, reset_num_timesteps=False)
    assert model.reward_ready and model.rounds >= 1
    assert not np.allclose(model.policy.value_net.weight.detach(), value_before)


def test_bad_settings_are_refused_early():
    with pytest.raises(ValueError, match="observation space must be a Box"):
        PrefPPO("MlpPolicy", gym.make("Blackjack-v1"), ScriptedTeacher("oracle"))
    with pytest.raises(ValueError, match="max_feedback must be >= reward_batch"):
        _model(max_feedback=2)
    with pytest.raises(TypeError, match="teacher must"):
        PrefPPO("MlpPolicy", "CartPole-v1", None)
    with pytest.raises(ValueError, match="reward_inputs must be one of"):
        _model(reward_inputs="action")


def test_an_observation_reward_ignores_the_action_and_survives_save_and_load(tmp_path):
    model = _model(reward_inputs="observation")
    model.learn(160)
    assert model.reward_ready
    obs = np.random.default_rng(0).normal(size=(50, 4)).astype(np.float32)
    left = np.concatenate([obs, np.tile([1.0, 0.0], (50, 1))], axis=1).astype(np.float32)
    right = np.concatenate([obs, np.tile([0.0, 1.0], (50, 1))], axis=1).astype(np.float32)
    np.testing.assert_array_equal(model.reward_model.predict(left),
                                  model.reward_model.predict(right))
    model.save(tmp_path / "m")
    loaded = PrefPPO.load(tmp_path / "m", teacher=ScriptedTeacher("oracle", rng=0))
    assert loaded.reward_inputs == "observation"
    np.testing.assert_array_equal(loaded.reward_model.predict(left),
                                  model.reward_model.predict(left))
    # B-Pref's default reads the action too
    sa = _model().reward_model
    assert not np.array_equal(sa.predict(left), sa.predict(right))


def test_the_value_reset_initializes_as_sb3_and_leaves_the_policy():
    model = _model(policy_kwargs={"net_arch": [16, 16]})
    model.learn(160)
    policy = model.policy
    actor_before = [p.detach().clone() for p in policy.mlp_extractor.policy_net.parameters()]
    model._reset_critic()
    for layer in [m for m in policy.mlp_extractor.value_net if isinstance(m, th.nn.Linear)]:
        w = layer.weight.detach()  # orthogonal, gain sqrt(2): the smaller Gram matrix is 2 I
        gram = w @ w.T if w.shape[0] <= w.shape[1] else w.T @ w
        np.testing.assert_allclose(gram.numpy(), 2 * np.eye(gram.shape[0]), atol=1e-5)
        assert not layer.bias.detach().any()
    head = policy.value_net.weight.detach()
    np.testing.assert_allclose(float(head @ head.T), 1.0, rtol=1e-5)
    for p in [*policy.mlp_extractor.value_net.parameters(), *policy.value_net.parameters()]:
        assert p not in policy.optimizer.state  # fresh Adam moments
    for before, after in zip(actor_before, policy.mlp_extractor.policy_net.parameters(),
                             strict=True):
        assert th.equal(before, after.detach())


def test_a_discrete_segment_round_trips_through_the_store_and_the_page(tmp_path):
    from oracles.human import create_app

    store = tmp_path / "labels.sqlite"
    recorder = RecordingTeacher(ScriptedTeacher("oracle", rng=0), store, session="s")
    model = _model(teacher=recorder, max_feedback=8)
    model.learn(128)  # one round, at step 64
    recorder.close()
    with LabelStore(store, create=False) as labels:
        stored = labels.queries(kind="comparison", session="s")
    assert len(stored) == 4
    # the learner's labelled pairs are the stored segments, one-hot actions included
    np.testing.assert_array_equal(np.stack([q.seg0 for q in stored]), model.dataset.seg0)
    assert model._pairs_from_queries(stored).seg0.shape == (4, 5, 6)

    # a new query of the learner, shown on the labelling page and answered there
    pairs = model._sample_candidates(1)
    query = model._make_query(pairs, 0, margin=0.0)
    app = create_app(store, token="t" * 20)
    app.config["LABEL_STORE"].add_query(query, session="s")
    client = app.test_client()
    client.environ_base["HTTP_X_PREFENVS_TOKEN"] = app.config["LABEL_TOKEN"]
    page = client.get(f"/query/{query.query_id}")
    assert page.status_code == 200 and "already answered" not in page.get_data(as_text=True)
    posted = client.post(f"/api/answer/{query.query_id}", json={"labeller": "ann",
                                                                 "answer": {"mu": 1.0}})
    assert posted.status_code == 200
    app.config["LABEL_STORE"].close()
    with LabelStore(store, create=False) as labels:
        back = labels.get_query(query.query_id)
        answer = labels.latest_answer(query.query_id)
    assert isinstance(back, Comparison) and answer.answer.mu == 1.0
    np.testing.assert_array_equal(back.seg0, pairs.seg0[0])
    np.testing.assert_array_equal(back.seg0[:, 4:].sum(axis=1), np.ones(5))  # one-hot kept
    model.resume_round([(back, answer.answer)])  # the learner takes the page's answer
    assert model.labeled_feedback == 5


def test_save_load_resume_asks_no_query_twice(tmp_path):
    store = tmp_path / "labels.sqlite"
    recorder = RecordingTeacher(ScriptedTeacher("oracle", rng=0), store, session="s")
    model = _model(teacher=recorder)
    model.learn(128)
    asked = model.feedback
    model.save(tmp_path / "model.zip")
    model.save_replay_buffer(tmp_path / "buffer.pkl")
    # the crash: round r was being asked; two of its answers are in the store only
    pairs = model._sample_candidates(2)
    margin = model._margin(model.replay_buffer)
    answered = [(q, recorder.compare(q)) for q in
                (model._make_query(pairs, i, margin) for i in range(2))]
    env = make_vec_env("CartPole-v1", n_envs=2, seed=1)
    loaded = PrefPPO.load(tmp_path / "model.zip", env=env, teacher=recorder)
    loaded.load_replay_buffer(tmp_path / "buffer.pkl")
    assert (loaded.feedback, loaded.rounds) == (asked, model.rounds)
    np.testing.assert_array_equal(loaded.reward_model.predict(pairs.seg0[0]),
                                  model.reward_model.predict(pairs.seg0[0]))
    assert loaded.resume_round(answered) == 2
    loaded.learn(256, reset_num_timesteps=False)
    recorder.close()
    assert loaded.feedback == 12 and loaded.num_timesteps >= 384
    with LabelStore(store, create=False) as labels:
        per_query = collections.Counter(a.query_id for a in labels.answers())
        assert sum(per_query.values()) == 12 and max(per_query.values()) == 1
