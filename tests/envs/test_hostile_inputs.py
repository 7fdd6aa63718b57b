"""Hostile actions and reset options: each is a ValueError naming the problem, never a silent
conversion (complex -> real part, True -> 1, 5.0 -> 1.0, unknown option keys ignored)."""

from __future__ import annotations

import re
import warnings

import gymnasium as gym
import numpy as np
import pytest

import prefenvs  # noqa: F401 - registers the prefenvs ids

MO_IDS = [f"prefenvs/{name}" for name in prefenvs.envs.mo_metaworld.TASKS]


def _make(env_id: str, **kwargs) -> gym.Env:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return gym.make(env_id, **kwargs).unwrapped  # the env's own checks, not a wrapper's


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


BAD_OPTIONS = [
    ("x", r"reset options must be a dict or None, got str 'x'"),
    ([1], r"reset options must be a dict or None, got list \[1\]"),
    ({"speed": 2}, r"unknown reset option\(s\) 'speed'"),
]


@pytest.mark.parametrize("options, message", BAD_OPTIONS)
@pytest.mark.parametrize("env_id", ["prefenvs/CupAndBall-v0", "prefenvs/SocialNav-v0",
                                    "prefenvs/MO-DrawerClose-v0"])
def test_reset_refuses_options_it_does_not_take(env_id, options, message):
    env = _make(env_id)
    with pytest.raises(ValueError, match=message):
        env.reset(seed=0, options=options)
    env.reset(seed=0, options={})  # an empty dict is no options
    env.close()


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
