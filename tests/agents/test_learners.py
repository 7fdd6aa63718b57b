"""Behaviour every preference learner shares, run over each of them (as SB3's test_save_load.py
runs over its MODEL_LIST): save and load, a resume between feedback rounds that goes on bit for
bit, a crash mid-round whose resumed run asks no query twice, the ``pebble/*`` logger keys, and
(PEBBLE, PrefPPO) every feedback kind."""

from __future__ import annotations

import collections
import pickle
import random
import shutil
import sqlite3
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import cloudpickle
import gymnasium as gym
import numpy as np
import pytest
import torch as th
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.logger import KVWriter, Logger

import prefenvs  # noqa: F401  (registers the multi-objective env ids)
from agents.common.kinds import FEEDBACK_KINDS
from agents.common.text import features_for_env
from agents.mosaic import MOSAIC
from agents.pebble import PEBBLE
from agents.prefppo import PrefPPO
from oracles import (
    Choice,
    Comparison,
    LabelStore,
    MultiObjectiveTeacher,
    Ranking,
    Rating,
    RecordingTeacher,
    ScriptedTeacher,
)
from prefenvs.envs.multi_objective import make_mosaic_env

PENDULUM = (-16.2736044, 0.0)
"""Pendulum-v1's lowest and highest reward per step (a scripted teacher's rating range)."""

SOCIAL_NAV = "prefenvs/SocialNav-v0"
SOCIAL_NAV_FEATURES = features_for_env(SOCIAL_NAV)
SOCIAL_NAV_W = np.array([0.2, 0.3, 0.3, -0.1, 0.1])

FEEDBACK = dict(max_feedback=6, reward_batch=2, num_interact=20, segment_len=5, large_batch=2,
                reward_hidden=(8,), reward_members=2, reward_max_epochs=2, seed=0)
"""Three rounds of two queries, on 8-unit reward members."""

SAC_TINY = dict(FEEDBACK, learning_starts=20, unsup_steps=20, reset_update=5, batch_size=16,
                buffer_size=1000, policy_kwargs={"net_arch": [8]})
"""Rounds at env steps 40 (the end of pre-training), 60 and 80."""

PPO_TINY = dict(FEEDBACK, num_interact=32, unsup_steps=32, unsup_n_epochs=1, n_steps=16,
                batch_size=16, n_epochs=1, policy_kwargs={"net_arch": [8]})
"""Two envs of 16 steps a rollout: rounds at env steps 32 (after pre-training), 64 and 96."""

EPISODE = 25
"""Steps per episode: short, so that episodes end and the logs are written."""


@dataclass(frozen=True)
class Case:
    """One learner, with an env, a teacher and settings small enough for a unit test."""

    name: str
    cls: type
    make_env: Callable[[], Any]
    make_teacher: Callable[[], Any]
    settings: dict[str, Any]
    first: int
    """Env steps of the first ``learn``: its first round is over, the second not yet asked."""
    second: int
    """Env steps of the rest, which ask the remaining rounds."""
    extra: dict[str, Any] = field(default_factory=dict)
    """Constructor arguments of this learner only."""

    def build(self, teacher: Any, **changes: Any) -> Any:
        return self.cls("MlpPolicy", self.make_env(), teacher,
                        **{**self.settings, **self.extra, **changes})

    def __repr__(self) -> str:
        return self.name


def _pendulum() -> gym.Env:
    return gym.make("Pendulum-v1", max_episode_steps=EPISODE)


def _scripted() -> ScriptedTeacher:
    return ScriptedTeacher("mistake", rng=0, rating_range=PENDULUM)  # it draws: its rng matters


PEBBLE_CASE = Case("PEBBLE", PEBBLE, _pendulum, _scripted, SAC_TINY, first=50, second=40)
PREFPPO_CASE = Case(
    "PrefPPO", PrefPPO,
    lambda: make_vec_env("Pendulum-v1", n_envs=2, seed=0,
                         env_kwargs={"max_episode_steps": EPISODE}),
    _scripted, PPO_TINY, first=64, second=64)
MOSAIC_CASE = Case(
    "MOSAIC", MOSAIC,
    lambda: make_mosaic_env(SOCIAL_NAV, SOCIAL_NAV_W, max_episode_steps=EPISODE),
    lambda: MultiObjectiveTeacher(SOCIAL_NAV_W, SOCIAL_NAV_FEATURES, seed=0, highlight_len=2,
                                  text=False),  # its text path: tests/agents/mosaic
    SAC_TINY, first=50, second=40, extra={"features": SOCIAL_NAV_FEATURES, "use_text": False})
LEARNERS = [PEBBLE_CASE, PREFPPO_CASE, MOSAIC_CASE]
KIND_LEARNERS = [PEBBLE_CASE, PREFPPO_CASE]

PEBBLE_KEYS = {"pebble/feedback", "pebble/labeled_feedback", "pebble/rounds",
               "pebble/reward_accuracy", "pebble/reward_loss", "pebble/reward_epochs",
               "pebble/intrinsic_reward", "pebble/true_return"}
"""The keys every preference learner logs (agents/pebble.py's module docstring)."""


# ------------------------------------------------------------------------------------- helpers
class Crash(Exception):
    """The process dies (here: an exception out of the teacher)."""


class CrashingTeacher:
    """Answers as ``inner`` until its ``crash_at``-th query, where it dies."""

    uses_true_reward = True

    def __init__(self, inner: Any, crash_at: int) -> None:
        self.inner, self.crash_at, self.calls = inner, crash_at, 0

    def compare(self, query: Comparison) -> Any:
        self.calls += 1
        if self.calls == self.crash_at:
            raise Crash
        return self.inner.compare(query)


def _random_states(model: Any) -> dict[str, Any]:
    """The global generators and the model's spaces' (SB3's load reseeds them)."""
    return {"random": random.getstate(), "numpy": np.random.get_state(),
            "torch": th.get_rng_state(),
            "spaces": [s.np_random.bit_generator.state
                       for s in (model.action_space, model.observation_space)]}


def _put_random_states(model: Any, states: dict[str, Any]) -> None:
    random.setstate(states["random"])
    np.random.set_state(states["numpy"])
    th.set_rng_state(states["torch"])
    for space, state in zip((model.action_space, model.observation_space), states["spaces"],
                            strict=True):
        space.np_random.bit_generator.state = state


@dataclass
class Snapshot:
    """A learner stopped between two feedback rounds: everything a checkpoint keeps."""

    folder: Path
    env: bytes
    """The training env, pickled mid-episode."""
    teacher: bytes
    """The inner teacher, pickled with its generator."""
    random_states: dict[str, Any]

    def take(self, model: Any, teacher: RecordingTeacher) -> None:
        model.save(self.folder / "model.zip")
        model.save_replay_buffer(self.folder / "buffer.pkl")
        source = sqlite3.connect(teacher.store.path)  # through its write-ahead log
        target = sqlite3.connect(self.folder / "labels.sqlite")
        source.backup(target)
        source.close()
        target.close()

    def store_copy(self, where: Path) -> Path:
        where.parent.mkdir(parents=True, exist_ok=True)
        return Path(shutil.copy(self.folder / "labels.sqlite", where))

    def resume(self, case: Case, teacher: Any) -> Any:
        """The saved learner, loaded with its env mid-episode and every generator as it was."""
        model = case.cls.load(self.folder / "model.zip", env=pickle.loads(self.env),
                              teacher=teacher, force_reset=False)
        model.load_replay_buffer(self.folder / "buffer.pkl")
        _put_random_states(model, self.random_states)
        return model


def _stop_between_rounds(case: Case, folder: Path) -> tuple[Any, RecordingTeacher, Snapshot]:
    """Run ``case`` for ``first`` steps and take a snapshot there."""
    folder.mkdir(parents=True, exist_ok=True)
    teacher = RecordingTeacher(case.make_teacher(), folder / "run.sqlite", session="s")
    model = case.build(teacher)
    model.learn(case.first)
    assert model.rounds == 1 and model.feedback == model.reward_batch
    snap = Snapshot(folder, cloudpickle.dumps(model.env), pickle.dumps(teacher.inner),
                    _random_states(model))
    snap.take(model, teacher)
    return model, teacher, snap


def _answers(store_path: Path) -> list[tuple[str, Any]]:
    with LabelStore(store_path, create=False) as store:
        return [(a.query_id, a.answer.to_payload()) for a in store.answers()]


def _state(model: Any) -> dict[str, Any]:
    """What two runs that went alike share: parameters, reward state, counters, rewards."""
    n = model.replay_buffer.size()
    return {
        "policy": {k: v.detach().clone() for k, v in model.policy.state_dict().items()},
        "reward": {k: v.detach().clone() for k, v in model.reward_model.members.state_dict()
                   .items()},
        "counters": (model.num_timesteps, model.feedback, model.labeled_feedback, model.rounds,
                     model.interact_count, dict(model.kind_feedback)),
        "rewards": np.array(model.replay_buffer.rewards[:n]),
        "query_rng": model.query_rng.bit_generator.state,
    }


def _assert_same(state: dict[str, Any], want: dict[str, Any]) -> None:
    assert state["counters"] == want["counters"]
    assert state["query_rng"] == want["query_rng"]
    np.testing.assert_array_equal(state["rewards"], want["rewards"])
    for part in ("policy", "reward"):
        assert state[part].keys() == want[part].keys()
        for name, value in state[part].items():  # on the CPU: not one bit differs
            assert th.equal(value, want[part][name]), f"{part}.{name}"


@dataclass
class Uninterrupted:
    """A run of ``case`` stopped (a snapshot taken) after ``first`` steps, then finished."""

    case: Case
    snapshot: Snapshot
    answers: list[tuple[str, Any]]
    state: dict[str, Any]


@pytest.fixture(scope="module", params=LEARNERS, ids=repr)
def uninterrupted(request: Any, tmp_path_factory: Any) -> Uninterrupted:
    case = request.param
    model, teacher, snap = _stop_between_rounds(case, tmp_path_factory.mktemp(case.name))
    model.learn(case.second, reset_num_timesteps=False)
    teacher.close()
    assert model.feedback == model.max_feedback and model.rounds == 3
    return Uninterrupted(case, snap, _answers(teacher.store.path), _state(model))


# --------------------------------------------------------------------------------------- tests
@pytest.mark.parametrize("case", LEARNERS, ids=repr)
def test_save_and_load_keep_predictions_and_the_reward_state(case, tmp_path):
    model = case.build(case.make_teacher())
    model.learn(case.first)
    model.save(tmp_path / "model.zip")
    model.save_replay_buffer(tmp_path / "buffer.pkl")
    loaded = case.cls.load(tmp_path / "model.zip", env=case.make_env(),
                           teacher=case.make_teacher())
    loaded.load_replay_buffer(tmp_path / "buffer.pkl")
    assert type(loaded) is case.cls
    obs = np.stack([model.observation_space.sample() for _ in range(7)])
    np.testing.assert_array_equal(loaded.predict(obs, deterministic=True)[0],
                                  model.predict(obs, deterministic=True)[0])
    rows = np.concatenate([obs, np.zeros((7, model.replay_buffer.actions.shape[-1]))], axis=1)
    rows = rows.astype(np.float32)
    np.testing.assert_array_equal(loaded.reward_model.predict(rows),
                                  model.reward_model.predict(rows))
    for name, value in model.reward_model.members.state_dict().items():
        assert th.equal(loaded.reward_model.members.state_dict()[name], value), name
    assert loaded.reward_model.optimizer.state_dict().keys() == \
        model.reward_model.optimizer.state_dict().keys()
    assert [g.bit_generator.state for g in loaded._reward_generators()] == \
        [g.bit_generator.state for g in model._reward_generators()]
    assert loaded.query_rng.bit_generator.state == model.query_rng.bit_generator.state
    assert (loaded.feedback, loaded.labeled_feedback, loaded.rounds, loaded.reward_ready,
            loaded.interact_count, loaded.kind_feedback) == (
        model.feedback, model.labeled_feedback, model.rounds, model.reward_ready,
        model.interact_count, model.kind_feedback)
    assert loaded.feedback_schedule == model.feedback_schedule == ("comparison",)
    n = model.replay_buffer.size()
    np.testing.assert_array_equal(loaded.replay_buffer.rewards[:n], model.replay_buffer.rewards[:n])
    np.testing.assert_array_equal(loaded.replay_buffer.true_rewards[:n],
                                  model.replay_buffer.true_rewards[:n])


def test_a_learner_resumed_between_rounds_goes_on_bit_for_bit(uninterrupted, tmp_path):
    case, snap = uninterrupted.case, uninterrupted.snapshot
    store = snap.store_copy(tmp_path / "labels.sqlite")
    teacher = RecordingTeacher(pickle.loads(snap.teacher), store, session="s")
    model = snap.resume(case, teacher)
    model.learn(case.second, reset_num_timesteps=False)
    teacher.close()
    _assert_same(_state(model), uninterrupted.state)
    assert _answers(store) == uninterrupted.answers  # the same queries, answered alike


def test_a_crash_mid_round_resumed_asks_no_query_twice(uninterrupted, tmp_path):
    case, snap = uninterrupted.case, uninterrupted.snapshot
    store = snap.store_copy(tmp_path / "labels.sqlite")
    # the crash: the 2nd query after the snapshot (in its next round) kills the run
    dying = RecordingTeacher(CrashingTeacher(pickle.loads(snap.teacher), 2), store, session="s")
    with pytest.raises(Crash):
        snap.resume(case, dying).learn(case.second, reset_num_timesteps=False)
    dying.close()
    with LabelStore(store, create=False) as labels:
        assert len(labels.pending()) == 1 and labels.count() == len(uninterrupted.answers) - 3
    # run again from the snapshot: the replayed query is answered from the store
    teacher = RecordingTeacher(pickle.loads(snap.teacher), store, session="s",
                               reuse_answers=True)
    model = snap.resume(case, teacher)
    model.learn(case.second, reset_num_timesteps=False)
    teacher.close()
    answers = _answers(store)
    assert max(collections.Counter(q for q, _ in answers).values()) == 1
    assert answers == uninterrupted.answers
    _assert_same(_state(model), uninterrupted.state)


def test_resume_round_keeps_a_cut_round_and_the_next_rounds_ask_new_queries(uninterrupted,
                                                                            tmp_path):
    case, snap = uninterrupted.case, uninterrupted.snapshot
    store = snap.store_copy(tmp_path / "labels.sqlite")
    dying = RecordingTeacher(CrashingTeacher(pickle.loads(snap.teacher), 2), store, session="s")
    with pytest.raises(Crash):
        snap.resume(case, dying).learn(case.second, reset_num_timesteps=False)
    with LabelStore(store, create=False) as labels:
        asked = labels.queries()
        cut = asked[len(uninterrupted.answers) // 3:]  # the round cut short: after the first
        answered = [(q, labels.latest_answer(q.query_id).answer) for q in cut
                    if labels.latest_answer(q.query_id) is not None]
    dying.close()
    assert len(cut) == 2 and len(answered) == 1
    teacher = RecordingTeacher(pickle.loads(snap.teacher), store, session="s")
    model = snap.resume(case, teacher)
    assert model.resume_round(answered) == 1
    assert (model.feedback, model.rounds) == (3, 2)
    model.learn(case.second, reset_num_timesteps=False)  # the next round starts its count anew
    teacher.close()
    answers = _answers(store)
    assert model.feedback > 3 and len(answers) == model.feedback
    assert max(collections.Counter(q for q, _ in answers).values()) == 1
    assert not {q.query_id for q in asked} & {q for q, _ in answers[3:]}


class KeyCollector(KVWriter):
    """A logger output that keeps every key written."""

    def __init__(self) -> None:
        self.keys: set[str] = set()

    def write(self, key_values: dict[str, Any], key_excluded: dict[str, Any],
              step: int = 0) -> None:
        self.keys |= set(key_values)


@pytest.mark.parametrize("case", LEARNERS, ids=repr)
def test_the_pebble_logger_keys(case):
    model = case.build(case.make_teacher())
    keys = KeyCollector()
    model.set_logger(Logger(folder=None, output_formats=[keys]))
    model.learn(case.first + case.second, log_interval=1)
    assert PEBBLE_KEYS <= keys.keys
    if case.cls is MOSAIC:
        assert {f"mosaic/weight_{f}" for f in SOCIAL_NAV_FEATURES} <= keys.keys


@pytest.mark.parametrize("kind", FEEDBACK_KINDS)
@pytest.mark.parametrize("case", KIND_LEARNERS, ids=repr)
def test_every_feedback_kind(case, kind, tmp_path):
    teacher = RecordingTeacher(case.make_teacher(), tmp_path / "labels.sqlite", session="s")
    model = case.build(teacher, feedback_kind=kind, feedback_k=3)
    model.learn(case.first + case.second)
    teacher.close()
    n = model.max_feedback
    assert model.feedback == model.labeled_feedback == n and model.rounds == 3
    assert model.kind_feedback == {kind: n}
    assert (len(model.dataset) if kind == "comparison" else model.kind_data.count(kind)) == n
    assert np.isfinite(model.last_reward_update.loss)
    with LabelStore(tmp_path / "labels.sqlite", create=False) as store:
        queries = store.queries()
    want = {"comparison": Comparison, "rating": Rating, "choice": Choice, "ranking": Ranking}
    assert len(queries) == n and all(isinstance(q, want[kind]) for q in queries)
    model.save(tmp_path / "model.zip")
    loaded = case.cls.load(tmp_path / "model.zip", env=case.make_env(),
                           teacher=case.make_teacher())
    assert loaded.kind_feedback == model.kind_feedback
    if kind != "comparison":
        np.testing.assert_array_equal(loaded.kind_data.labels[kind], model.kind_data.labels[kind])


@pytest.mark.parametrize("case", LEARNERS, ids=repr)
def test_every_learner_is_one_preference_learner_and_keeps_its_class_path(case):
    from agents.common.preference_learner import PreferenceLearner

    assert issubclass(case.cls, PreferenceLearner)
    module = {"PEBBLE": "agents.pebble", "PrefPPO": "agents.prefppo",
              "MOSAIC": "agents.mosaic.learner"}[case.name]
    assert (case.cls.__module__, case.cls.__qualname__) == (module, case.name)  # saved pickles


def test_prefppo_borrows_nothing_from_pebble():
    import ast
    import inspect

    import agents.prefppo

    assert not issubclass(PrefPPO, PEBBLE)
    borrowed = [name for name, value in vars(PrefPPO).items()
                if getattr(value, "__qualname__", "").startswith("PEBBLE.")]
    assert not borrowed
    tree = ast.parse(inspect.getsource(agents.prefppo))
    assert not [node for node in ast.walk(tree)
                if isinstance(node, ast.ImportFrom) and node.module == "agents.pebble"]
