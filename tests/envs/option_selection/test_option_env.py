import re
import warnings

import gymnasium as gym
import mo_gymnasium as mo_gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import prefenvs  # noqa: F401  (registers the ids)
from oracles import Choice, ChoiceAnswer
from oracles.errors import DemonstrationError
from oracles.simulated.preference_space import PreferenceSpaceUser
from prefenvs.envs import ENV_IDS
from prefenvs.envs.option_selection.env import BACK, OptionSelectionEnv, action_for


def make(small_demo, small_front, presenter="paper", **kw):
    return gym.make("prefenvs/OptionSelection-v0", demonstration=small_demo, presenter=presenter,
                    front_kwargs=small_front, **kw)


@pytest.mark.parametrize("presenter", ["paper", "infogain"])
def test_check_env(small_demo, small_front, presenter):
    assert "prefenvs/OptionSelection-v0" in ENV_IDS
    check_env(make(small_demo, small_front, presenter).unwrapped, skip_render_check=True)


@pytest.mark.parametrize("presenter", ["paper", "infogain"])
def test_same_seed_same_session(small_demo, small_front, presenter):
    def run():
        env = make(small_demo, small_front, presenter)
        user = PreferenceSpaceUser([0.1, 0.4, 0.3], temperature=0.05, seed=3)
        obs, _ = env.reset(seed=7)
        trace, done = [], False
        while not done:
            obs, r, done, _, info = env.step(user.act(obs))
            assert env.unwrapped.reward_space.contains(r)
            trace.append((obs["options"].copy(), r.copy()))
        return trace

    a, b = run(), run()
    assert len(a) == len(b) == 10  # 5 executions, each a broad and a refined pick
    for (oa, ra), (ob, rb) in zip(a, b, strict=True):
        np.testing.assert_array_equal(oa, ob)
        np.testing.assert_array_equal(ra, rb)


def test_screens_rewards_and_termination(small_demo, small_front):
    env = make(small_demo, small_front, executions=2)
    obs, info = env.reset(seed=0)
    assert obs["screen"] == 0 and info["screen"] == "broad" and not info["has_estimate"]
    front = env.unwrapped.front
    obs, r, term, trunc, info = env.step(1)  # broad pick -> refined screen
    np.testing.assert_array_equal(r, 0.0)
    assert obs["screen"] == 1 and not term and not trunc
    refined = info["front_indices"]
    np.testing.assert_array_equal(info["preference"], front.preference[refined])
    assert info["reproductions"].shape == (3, 60, 3) and info["weights"].shape == (3, 5)
    assert isinstance(info["query"], Choice) and info["query"].allow_back
    obs, r, term, _, info = env.step(2)  # execute
    assert info["executed"] == refined[2]
    np.testing.assert_allclose(r, -front.preference[refined[2]], rtol=1e-6)
    assert obs["executions"] == 1 and not term and info["has_estimate"]
    env.step(0)
    _, _, term, _, _ = env.step(0)
    assert term
    with pytest.raises(RuntimeError, match="session has ended"):
        env.step(0)


def test_back_returns_to_the_same_broad_screen(small_demo, small_front):
    env = make(small_demo, small_front)
    _, info = env.reset(seed=1)
    broad = info["front_indices"]
    _, _, _, _, info = env.step(0)
    _, r, _, _, info = env.step(BACK)
    np.testing.assert_array_equal(info["front_indices"], broad)
    assert info["screen"] == "broad" and not np.any(r)
    _, _, _, _, info = env.step(BACK)  # back on the broad screen: a no-op, flagged
    assert info["invalid_action"] and info["action_mask"][BACK] == 0
    np.testing.assert_array_equal(info["front_indices"], broad)


def test_estimate_carries_over_and_forget(small_demo, small_front):
    env = make(small_demo, small_front, executions=1)
    env.reset(seed=0)
    env.step(0)
    env.step(0)
    est = env.unwrapped.presenter.estimate.copy()
    obs, info = env.reset(options={"task": "second"})  # no seed: keep the estimate
    np.testing.assert_allclose(obs["estimate"], est, rtol=1e-6)
    assert info["task"] == "second"
    _, info = env.reset(options={"forget": True})
    assert not info["has_estimate"]


def test_linear_scalarization_wrapper(small_demo, small_front):
    env = mo_gym.wrappers.LinearReward(make(small_demo, small_front),
                                       weight=np.array([0.5, 0.3, 0.2]))
    env.reset(seed=0)
    env.step(0)
    _, r, _, _, info = env.step(0)
    assert np.isscalar(r) or np.ndim(r) == 0
    np.testing.assert_allclose(r, np.dot([0.5, 0.3, 0.2], info["vector_reward"]), rtol=1e-6)


def test_teacher_answers_drive_the_env(small_demo, small_front):
    env = make(small_demo, small_front)
    _, info = env.reset(seed=0)
    user = PreferenceSpaceUser([0.0, 0.0, 1.0], mode="nearest")
    answer = user.choose(info["query"])
    expected = int(np.argmin(np.linalg.norm(info["preference"] - [0, 0, 1], axis=1)))
    assert answer == ChoiceAnswer(index=expected)
    assert action_for(ChoiceAnswer(index=None, back=True)) == BACK


def test_render_rgb_array(small_demo, small_front):
    env = make(small_demo, small_front, render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    assert frame.std() > 0


def test_front_cache_on_disk(small_demo, small_front, tmp_path):
    env = OptionSelectionEnv(small_demo, front_kwargs=small_front, cache_dir=tmp_path)
    env.reset(seed=0)
    files = list(tmp_path.glob("front-*.npz"))
    assert len(files) == 1
    again = OptionSelectionEnv(small_demo, front_kwargs=small_front, cache_dir=tmp_path)
    again.reset(seed=0)
    np.testing.assert_array_equal(again.front.weights, env.front.weights)


def test_bad_input(small_demo, small_front):
    with pytest.raises(ValueError, match=re.escape("unknown presenter 'oracle'; choose one of")):
        OptionSelectionEnv(small_demo, presenter="oracle")
    with pytest.raises(DemonstrationError, match="NaN"):
        OptionSelectionEnv(np.full((10, 3), np.nan))
    env = OptionSelectionEnv(small_demo, front_kwargs=small_front)
    with pytest.raises(RuntimeError, match="call reset"):
        env.step(0)
    env.reset(seed=0)
    with pytest.raises(ValueError, match=re.escape("action must be an integer in [0, 3], got 4")):
        env.step(4)
    with pytest.raises(ValueError, match="unknown reset option"):
        env.reset(options={"demo": small_demo})


@pytest.mark.parametrize("presenter, key_points", [("paper", "paper"), ("infogain", "paper"),
                                                   ("paper", "ends")])
def test_every_screen_shows_options_that_differ(small_demo, small_front, presenter, key_points):
    from prefenvs.elmap.separation import demo_extent, min_pairwise_difference

    env = make(small_demo, small_front, presenter, min_separation=0.02, min_points=3,
               key_points=key_points).unwrapped
    user = PreferenceSpaceUser([0.2, 0.5, 0.1], temperature=0.05, seed=0)
    with warnings.catch_warnings():
        # the paper's key points pin this small 60-node demo: its floor may be lowered
        warnings.simplefilter("ignore" if key_points == "paper" else "error")
        obs, info = env.reset(seed=0)
    floor, done = env.front.min_separation, False
    assert floor >= (0.01 if key_points == "paper" else 0.02)
    while not done:
        assert min_pairwise_difference(info["reproductions"], demo_extent(small_demo)) >= floor
        obs, _, done, _, info = env.step(user.act(obs))
    with pytest.raises(ValueError, match="min_separation must be a finite number"):
        OptionSelectionEnv(small_demo, min_separation=-1)
    with pytest.raises(ValueError, match="key_points must be one of"):
        OptionSelectionEnv(small_demo, key_points="corners")


def test_the_default_key_points_are_the_papers_and_ends_stays_selectable(small_demo,
                                                                       small_front):
    """Sec. 2.1: start and end, the per-axis max/min in Cartesian space, gripper events."""
    paper = np.unique(np.r_[0, len(small_demo) - 1, small_demo.argmin(axis=0),
                            small_demo.argmax(axis=0)])
    assert paper.size > 2  # the reaching demo has interior extrema
    env = make(small_demo, small_front, min_points=3).unwrapped
    _, info = env.reset(seed=0)
    np.testing.assert_array_equal(info["key_points"], paper)
    for y in info["reproductions"]:
        np.testing.assert_allclose(y[paper], small_demo[paper], atol=1e-12)
    ends = make(small_demo, small_front, key_points="ends", min_points=3).unwrapped
    _, info = ends.reset(seed=0)
    np.testing.assert_array_equal(info["key_points"], [0, len(small_demo) - 1])


def test_a_task_with_a_new_start_and_end_reuses_the_front_weights(small_demo, small_front):
    from prefenvs.elmap import generalization_targets
    from prefenvs.elmap.reference import reproduce_dense_kkt

    env = make(small_demo, small_front).unwrapped
    _, here = env.reset(seed=0)
    start, end = small_demo[0] + [0.1, -0.05, 0.0], small_demo[-1] + [0.0, 0.1, 0.05]
    _, moved = env.reset(seed=0, options={"start": start, "end": end, "task": "moved"})
    np.testing.assert_array_equal(moved["front_indices"], here["front_indices"])
    np.testing.assert_array_equal(moved["preference"], here["preference"])
    targets = generalization_targets(small_demo, env.front.key_points, start, end)
    np.testing.assert_allclose(moved["targets"], targets)
    for i, y in zip(moved["front_indices"], moved["reproductions"], strict=True):
        dense = reproduce_dense_kkt(small_demo, env.front.weights[i], env.front.key_points,
                                    targets)
        assert np.abs(y - dense).max() < 1e-8 * np.abs(dense).max()
    np.testing.assert_allclose(moved["reproductions"][:, 0], np.tile(start, (3, 1)))
    np.testing.assert_allclose(moved["query"].options[0].trajectory[-1], end)
    # an execution on the moved task runs, and the next task without start/end is the demo's
    env.step(0)
    _, _, _, _, info = env.step(0)
    assert "executed" in info
    _, back = env.reset(options={"task": "home"})
    np.testing.assert_allclose(back["targets"], small_demo[env.front.key_points])


def test_bad_generalization_options_are_refused(small_demo, small_front):
    env = make(small_demo, small_front).unwrapped
    with pytest.raises(ValueError, match=re.escape("start must be a point of shape (3,)")):
        env.reset(seed=0, options={"start": [0.0, 1.0]})
    with pytest.raises(ValueError, match="targets must hold one position per key point"):
        env.reset(seed=0, options={"targets": np.zeros((7, 3))})
    with pytest.raises(ValueError, match="targets or start/end, not both"):
        env.reset(seed=0, options={"targets": np.zeros((2, 3)), "end": [0.0, 0.0, 0.0]})
    with pytest.raises(ValueError, match="unknown reset option"):
        env.reset(seed=0, options={"goal": [0.0, 0.0, 0.0]})


def test_gripper_events_become_key_points_that_move_with_the_task(tmp_path, small_demo,
                                                                  small_front):
    gripper = np.zeros(len(small_demo))
    gripper[25:40] = 1.0
    np.savetxt(tmp_path / "pick.csv", np.column_stack([small_demo, gripper]), delimiter=",",
               header="x,y,z,gripper", comments="")
    env = gym.make("prefenvs/OptionSelection-v0", demonstration=str(tmp_path / "pick.csv"),
                   presenter="paper", front_kwargs=small_front, gripper="gripper").unwrapped
    _, info = env.reset(seed=0)
    np.testing.assert_array_equal(env.demo, small_demo)  # the gripper column is no position
    np.testing.assert_array_equal(env.front.gripper_key_points, [25, 40])
    extrema = np.r_[small_demo.argmin(axis=0), small_demo.argmax(axis=0)]  # the paper's set
    np.testing.assert_array_equal(info["key_points"],
                                  np.unique(np.r_[0, 25, 40, len(small_demo) - 1, extrema]))
    for y in info["reproductions"]:
        np.testing.assert_allclose(y[[25, 40]], env.demo[[25, 40]], atol=1e-12)
    array_env = make(small_demo, small_front, gripper=gripper).unwrapped
    array_env.reset(seed=0)
    np.testing.assert_array_equal(array_env.front.key_points, env.front.key_points)
    with pytest.raises(ValueError, match="one value per demonstration point"):
        make(small_demo, small_front, gripper=gripper[:-1])
    with pytest.raises(ValueError, match="with an array demonstration"):
        make(small_demo, small_front, gripper="gripper")
