"""Hostile actions and reset options: each is a ValueError naming the problem, never a silent
conversion (complex -> real part, True -> 1, 5.0 -> 1.0, unknown option keys ignored), for every
registered id, and under ``python -O`` too (where an ``assert`` checks nothing)."""

from __future__ import annotations

import json
import re
import subprocess
import sys
import warnings
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.envs.registration import load_env_creator
from gymnasium.utils.env_checker import check_env

import prefenvs  # noqa: F401 - registers the prefenvs ids
from prefenvs.envs import ENV_IDS
from prefenvs.envs.social_nav import SocialNavEnv

MO_IDS = [f"prefenvs/{name}" for name in prefenvs.envs.mo_metaworld.TASKS]


def _make(env_id: str, **kwargs) -> gym.Env:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return gym.make(env_id, **kwargs).unwrapped  # the env's own checks, not a wrapper's


def own(env_id: str) -> gym.Env:
    """What the id's entry point builds: no ``gym.make`` wrappers, and a wrapper env (the
    CartPole ones) itself rather than its ``.unwrapped`` CartPoleEnv."""
    spec = gym.spec(env_id)
    kwargs = dict(spec.kwargs)
    if env_id == "prefenvs/OptionSelection-v0":  # a small front, as tests/conftest.py's
        from prefenvs.elmap.synthetic import synthetic_demo

        kwargs.update(demonstration=synthetic_demo("reach", n=60, noise=0.002, seed=0),
                      front_kwargs={"n_evals": 200, "pop_size": 50, "seed": 0})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return load_env_creator(spec.entry_point)(**kwargs)


def bad_actions(env: gym.Env) -> list[tuple[str, object, str]]:
    """(kind, action, regex of its ValueError) of every kind of bad action for ``env``."""
    space = env.action_space
    if isinstance(space, gym.spaces.Discrete):
        top = rf"action must be an integer in \[0, {space.n - 1}\], got "
        kinds = {"complex": 1 + 1j, "nan": float("nan"), "past the end": int(space.n),
                 "negative": -1, "float": 1.0, "text": "1", "bool": True,
                 "numpy bool": np.bool_(False), "None": None, "shape (1,)": np.array([1])}
        return [(kind, a, top + re.escape(repr(a))) for kind, a in kinds.items()]
    zero = np.zeros(space.shape)
    complex_ = zero.astype(complex)
    complex_[1] = 0.5j
    nan, inf, out = zero.copy(), zero.copy(), zero.copy()
    nan[1], inf[-1], out[-1] = np.nan, -np.inf, float(space.high[-1]) + 4.0
    found = [("complex", complex_, r"action must be real numbers, got complex"),
             ("nan", nan, r"must be finite"), ("inf", inf, r"must be finite"),
             ("text", [str(v) for v in zero], r"action must be numbers, got text \['0.0'"),
             ("None", None, r"action must be numbers, got None"),
             ("object", object(), r"action must be numbers, got object"),
             ("too long", np.zeros(zero.size + 1), r"shape")]
    if not isinstance(env, SocialNavEnv):  # it clips finite actions, as its docstring says
        found.append(("outside the space", out, r"action space"))
    return found


BAD_OPTIONS = [
    ("x", r"reset options must be a dict or None, got str 'x'"),
    ([1], r"reset options must be a dict or None, got list \[1\]"),
    ({"speed": 2}, r"unknown reset option\(s\) 'speed'"),
]


@pytest.fixture(scope="module")
def own_envs():
    """``own(env_id)``, made once per id for this module."""
    made: dict[str, gym.Env] = {}

    def get(env_id: str) -> gym.Env:
        if env_id not in made:
            made[env_id] = own(env_id)
        return made[env_id]

    yield get
    for env in made.values():
        env.close()


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_every_env_refuses_every_kind_of_bad_action(env_id, own_envs):
    env = own_envs(env_id)
    env.reset(seed=0)
    for _, action, message in bad_actions(env):
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # refused before any conversion warns
            with pytest.raises(ValueError, match=message):
                env.step(action)
    env.action_space.seed(0)
    obs, *_ = env.step(env.action_space.sample())  # the refusals changed nothing
    assert env.observation_space.contains(obs)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_reset_refuses_options_it_does_not_take(env_id, own_envs):
    env = own_envs(env_id)
    for options, message in BAD_OPTIONS:
        with pytest.raises(ValueError, match=message):
            env.reset(seed=0, options=options)
    env.reset(seed=0, options={})  # an empty dict is no options


CARTPOLES = ["prefenvs/CartPoleAbsorbing-v0", "prefenvs/CartPoleFixedHorizon-v0"]


@pytest.mark.parametrize("env_id", CARTPOLES)
def test_cartpole_refuses_bad_actions_in_the_absorbing_state_too(env_id, own_envs):
    env = own_envs(env_id)
    env.reset(seed=0)
    for _ in range(100):  # always pushing left falls within ~10 steps
        _, reward, *_ = env.step(0)
        if reward == 0.0:
            break
    assert reward == 0.0  # absorbing: no action matters, yet a bad one is still refused
    for _, action, message in bad_actions(env):
        with pytest.raises(ValueError, match=message):
            env.step(action)
    assert env.step(1)[1] == 0.0


@pytest.mark.parametrize("env_id", CARTPOLES)
def test_cartpole_wrapper_passes_the_env_checker_and_takes_cartpoles_options(env_id):
    env = own(env_id)  # test_registry.py checks .unwrapped, which is CartPoleEnv here
    with pytest.raises(RuntimeError, match="call reset"):
        env.step(0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # "the environment is a wrapper"
        check_env(env, skip_render_check=True)
    plain = gym.make("CartPole-v1").unwrapped
    for options in (None, {}, {"low": -0.2, "high": np.float32(0.2)}, {"high": 0.01}):
        np.testing.assert_array_equal(env.reset(seed=3, options=options)[0],
                                      plain.reset(seed=3, options=options)[0])
    for bad in ("0.1", True, np.nan, np.inf, None, 1j):
        with pytest.raises(ValueError, match=re.escape(
                f"options['low'] must be a finite real number, got {bad!r}")):
            env.reset(seed=0, options={"low": bad})
    with pytest.raises(ValueError, match="Lower bound"):  # CartPole-v1's own ValueError
        env.reset(seed=0, options={"low": 0.1, "high": -0.1})


UNDER_O = r"""
import json, re, sys
sys.path.insert(0, sys.argv[1])
from test_hostile_inputs import BAD_OPTIONS, ENV_IDS, bad_actions, own

assert not __debug__, "run with python -O"
wrong = []
for env_id in ENV_IDS:
    env = own(env_id)
    env.reset(seed=0)
    cases = [("step", kind, a, message) for kind, a, message in bad_actions(env)]
    cases += [("reset", repr(o), o, message) for o, message in BAD_OPTIONS]
    for call, kind, value, message in cases:
        try:
            env.step(value) if call == "step" else env.reset(seed=0, options=value)
        except Exception as error:  # noqa: BLE001 - any other error is a finding too
            if not (isinstance(error, ValueError) and re.search(message, str(error))):
                wrong.append(f"{env_id} {call} {kind}: {type(error).__name__}: {error}")
        else:
            wrong.append(f"{env_id} {call} {kind}: accepted")
    env.close()
print(json.dumps(wrong))
"""


def test_every_env_still_refuses_under_python_O():
    res = subprocess.run([sys.executable, "-O", "-c", UNDER_O, str(Path(__file__).parent)],
                         capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr[-3000:]
    assert json.loads(res.stdout.strip().splitlines()[-1]) == []


@pytest.fixture(scope="module")
def cup():
    env = _make("prefenvs/CupAndBall-v0")
    yield env
    env.close()


@pytest.fixture(scope="module")
def button():
    env = _make("prefenvs/MO-ButtonPress-v0")
    yield env
    env.close()


def test_cup_and_ball_refuses_complex_weights(cup):
    obs, _ = cup.reset()
    w = obs.astype(complex)
    w[3] += 0.5j
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no ComplexWarning either: refused before converting
        with pytest.raises(ValueError, match="action must be real numbers, got complex"):
            cup.step(w)
        with pytest.raises(ValueError, match="actions must be real numbers"):
            cup.rollout_batch(np.stack([w, w]))
        with pytest.raises(ValueError, match="start must be real numbers"):
            type(cup)(start=w)


@pytest.mark.parametrize("env_id", MO_IDS)
def test_every_mo_env_refuses_complex_and_out_of_box_actions(env_id):
    env = _make(env_id, task_index=0)
    env.reset(seed=0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(ValueError, match="real numbers, got complex"):
            env.step(np.array([0.1 + 1j, 0, 0, 0]))
    for value in (5.0, 1e300, -1.0001):
        with pytest.raises(ValueError, match=re.escape(f"action space [-1.0, 1.0], got {value!r} "
                                                       "at index 2")):
            env.step(np.array([0.0, 0.0, value, 0.0]))
    obs, *_ = env.step(np.array([1.0, -1.0, 0.0, 0.5], dtype=np.float32))  # the bounds are in
    assert np.isfinite(obs).all()
    env.close()


def test_social_nav_refuses_complex_actions():
    env = _make("prefenvs/SocialNav-v0")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="SocialNav: action must be real numbers"):
        env.step([0.5j, 0.0])


def test_option_selection_refuses_true_as_option_one(small_demo, small_front):
    env = _make("prefenvs/OptionSelection-v0", demonstration=small_demo,
                front_kwargs=small_front)
    env.reset(seed=0)
    for bad in (True, False, np.bool_(True)):
        with pytest.raises(ValueError, match=rf"action must be an integer in \[0, 3\], got "
                                             rf"{bad!r}"):
            env.step(bad)
    _, _, _, _, info = env.step(1)  # an int still chooses
    assert info["screen"] == "refined"


@pytest.mark.parametrize("index", ["x", True, 1.5, 50, -1])
def test_mo_env_task_index_must_be_an_index(button, index):
    with pytest.raises(ValueError, match=r"options\['task_index'\] must be"):
        button.reset(seed=0, options={"task_index": index})
    _, info = button.reset(seed=0, options={"task_index": np.int64(7)})
    assert info["task_index"] == 7


def test_reset_options_lists_what_an_env_takes():
    from prefenvs.envs.actions import reset_options

    assert reset_options(None, (), "E") == {}
    assert reset_options({"a": 1}, ("a", "b"), "E") == {"a": 1}
    with pytest.raises(ValueError, match="E: unknown reset option.*takes: 'a', 'b'"):
        reset_options({"c": 1}, ("a", "b"), "E")
    with pytest.raises(ValueError, match="takes: none"):
        reset_options({"c": 1}, (), "E")
