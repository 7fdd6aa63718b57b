"""Segments as a person sees them: the env's own frames where it can replay them, named columns."""

import gymnasium as gym
import numpy as np
import pytest

from oracles import Comparison
from prefenvs.envs.segment_views import SegmentRenderer, segment_dimension_names


def test_known_envs_name_their_columns_and_others_get_indices():
    env = gym.make("Pendulum-v1")
    assert segment_dimension_names(env) == ("cos θ", "sin θ", "θ̇ [rad/s]", "torque [N m]")
    env.close()
    env = gym.make("MountainCarContinuous-v0")
    assert segment_dimension_names(env) == ("position [m]", "velocity [m/s]", "force")

    class Named(gym.Wrapper):  # a user's env names its columns itself
        pass

    env.unwrapped.observation_names = ("where", "how fast")
    assert segment_dimension_names(Named(env))[:2] == ("where", "how fast")
    env.close()
    import prefenvs  # noqa: F401  (registers its ids)

    env = gym.make("prefenvs/SocialNav-v0")  # names nothing: indices
    n_obs, n_act = env.observation_space.shape[0], env.action_space.shape[0]
    assert segment_dimension_names(env) == (tuple(f"x{i}" for i in range(n_obs))
                                            + tuple(f"a{i}" for i in range(n_act)))
    env.close()


def _pendulum_segment(angles, thdot=0.0, torque=0.5):
    return np.array([[np.cos(a), np.sin(a), thdot, torque] for a in angles])


def test_pendulum_segments_are_replayed_with_its_own_frames():
    renderer = SegmentRenderer(gym.make("Pendulum-v1", render_mode="rgb_array"))
    assert renderer.renders
    angles = [0.0, np.pi / 2, np.pi]
    frames = renderer.frames(_pendulum_segment(angles))
    assert frames.shape == (3, 500, 500, 3) and frames.dtype == np.uint8
    # each frame is what the env itself draws in that state
    check = gym.make("Pendulum-v1", render_mode="rgb_array")
    check.reset(seed=1)
    for frame, a in zip(frames, angles, strict=True):
        check.unwrapped.state = np.array([a, 0.0])
        check.unwrapped.last_u = 0.5
        np.testing.assert_array_equal(frame, check.render())
    assert not np.array_equal(frames[0], frames[2])  # the pole moved
    clips = renderer(Comparison(_pendulum_segment(angles), _pendulum_segment(angles[::-1])))
    assert sorted(clips) == ["seg0", "seg1"]
    np.testing.assert_array_equal(clips["seg1"][0], frames[2])
    check.close()
    renderer.close()


def test_an_env_that_does_not_render_gets_named_plots():
    renderer = SegmentRenderer(gym.make("Pendulum-v1"))  # no render_mode
    assert not renderer.renders
    seg = _pendulum_segment(np.linspace(0, 1, 6))
    clips = renderer(Comparison(seg, seg[::-1]))
    assert clips["seg0"].shape[0] == 6 and clips["seg0"].shape[-1] == 3
    assert renderer(Comparison(seg[:, :3], seg[:, :3])) == {}  # other width: left to the page
    renderer.close()


def test_an_env_whose_rendering_fails_falls_back_to_plots():
    class Broken(gym.Wrapper):
        def render(self):
            raise RuntimeError("no OpenGL context")

    with pytest.warns(UserWarning, match="cannot render .*line plots"):
        renderer = SegmentRenderer(Broken(gym.make("Pendulum-v1", render_mode="rgb_array")))
    assert not renderer.renders
    seg = _pendulum_segment(np.linspace(0, 1, 4))
    assert renderer(Comparison(seg, seg))["seg0"].shape[0] == 4
    renderer.close()


HOPPER = """
import gymnasium as gym, numpy as np
from prefenvs.envs.segment_views import SegmentRenderer
renderer = SegmentRenderer(gym.make("Hopper-v5", render_mode="rgb_array"))
assert renderer.renders
env = gym.make("Hopper-v5", render_mode="rgb_array")
obs, _ = env.reset(seed=3)
rows = []
for _ in range(3):
    action = env.action_space.sample()
    rows.append(np.concatenate([obs, action]))
    obs, *_ = env.step(action)
frames = renderer.frames(np.array(rows))
# the same observation set on a fresh env draws the same picture; the hopper moves
check = gym.make("Hopper-v5", render_mode="rgb_array")
check.reset(seed=0)
base = check.unwrapped
qpos = np.concatenate([[0.0], rows[1][:5]])
base.set_state(qpos, rows[1][5:11])
assert np.array_equal(frames[1], check.render())
assert not np.array_equal(frames[0], frames[2])
print("ok", frames.shape)
"""


def test_mujoco_locomotion_segments_are_replayed_with_their_frames():
    """Hopper's observation is qpos[1:], qvel: set with x = 0 and drawn by MuJoCo (EGL)."""
    import os
    import subprocess
    import sys

    env = {**os.environ, "MUJOCO_GL": "egl"}
    done = subprocess.run([sys.executable, "-c", HOPPER], capture_output=True, text=True,
                          env=env, timeout=300)
    assert done.returncode == 0 and "ok (3, 480, 480, 3)" in done.stdout, done.stderr[-2000:]
