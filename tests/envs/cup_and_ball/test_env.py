import os
import re
import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import prefenvs  # noqa: F401  (registers the ids)
from prefenvs.envs.cup_and_ball import (
    ASSET,
    CALIBRATED_GEOMETRY,
    FRAME_RATE,
    ROLLOUT_FEATURES,
    X0,
    CupGeometry,
    load_start,
    model_xml,
    score,
)


def test_bundled_model_is_the_generator_output():
    assert ASSET.read_text() == model_xml(CupGeometry())


def test_default_geometry_is_the_papers_toy():
    """Seed 001: a cup 2.2 in across and 2.2 in high, a 1 in ball, a 9 in string."""
    from oracles.simulated.cup_and_ball import CUP_RADIUS

    g, inch = CupGeometry(), 0.0254
    assert 2 * g.cup_radius == pytest.approx(2.2 * inch)
    assert g.cup_depth == pytest.approx(2.2 * inch)
    assert 2 * g.ball_radius == pytest.approx(1.0 * inch)
    assert g.string_length == pytest.approx(9.0 * inch)
    assert CUP_RADIUS == pytest.approx(g.cup_radius, abs=1e-6)  # the teachers' unit
    assert CALIBRATED_GEOMETRY.cup_radius == pytest.approx(2 * g.cup_radius, rel=0.02)


def test_cup_wall_boxes_are_tangent_to_the_circle():
    """Each of the 16 wall boxes is rotated by its angle (radians) so its face is tangential."""
    import mujoco

    m = mujoco.MjModel.from_xml_string(model_xml())
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    cup = d.body("cup")
    for i in range(16):
        g = m.geom(f"wall{i}").id
        radial = d.geom_xpos[g] - cup.xpos
        radial[2] = 0.0
        # the box's local x axis (its thickness) points along the radius
        x_axis = d.geom_xmat[g].reshape(3, 3)[:, 0]
        assert abs(x_axis @ radial / np.linalg.norm(radial)) == pytest.approx(1.0, abs=1e-6)


def test_registered_env_passes_check_env():
    env = gym.make("prefenvs/CupAndBall-v0")
    check_env(env.unwrapped, skip_render_check=True)
    obs, _ = env.reset(seed=0)
    assert obs.shape == (50,) and env.action_space.shape == (50,)


def test_step_is_deterministic_and_reports_info():
    env = gym.make("prefenvs/CupAndBall-v0")
    env.reset(seed=0)
    w = load_start()["w0"].reshape(-1)
    _, r1, term, trunc, info1 = env.step(w)
    _, r2, _, _, info2 = env.step(w)
    assert term and not trunc
    assert r1 == r2 == -info1["cost"]
    assert info1["hit"] == info2["hit"]
    assert info1["rollout"].shape[1] == len(ROLLOUT_FEATURES) == 13
    assert info1["rollout"].dtype == np.float32
    # the joint columns are the recorded joint angles (a clip replays them)
    q_cols = [ROLLOUT_FEATURES.index(f"q{j}") for j in range(5)]
    np.testing.assert_allclose(info1["rollout"][:, q_cols], info1["trajectory"]["q"], atol=1e-6)
    assert set(info1["trajectory"]) == {"t", "q", "ball", "rim"}


def test_unknown_camera():
    with pytest.raises(ValueError, match="camera must be one of"):
        gym.make("prefenvs/CupAndBall-v0", camera="top")


@pytest.mark.parametrize("bad, match", [
    (np.zeros(49), "weights must have 50 values"),
    (np.full(50, np.nan), "weights must be finite"),
])
def test_bad_weights(bad, match):
    env = gym.make("prefenvs/CupAndBall-v0")
    env.reset(seed=0)
    with pytest.raises(ValueError, match=re.escape(match)):
        env.step(bad)


def test_tracking_within_a_few_mrad(sim):
    """The swing-up-and-under catch (joint speeds up to several rad/s) is tracked closely."""
    catch = load_start()["catch"]
    q, qd, _ = sim.commanded(catch)
    assert np.abs(qd).max() > 3.0  # a fast movement, not a trivial one
    out = sim.run(catch)
    assert out.tracking_error[0] < 5e-3


def test_recorded_catch_is_a_real_catch_and_w0_a_near_miss(sim):
    start = load_start()
    out = sim.run(np.stack([start["catch"], start["w0"]]))
    r = sim.geometry.cup_radius
    assert out.hit[0] and out.cost[0] < r
    # at the end the ball lies on the cup's base, inside, with the cup at rest and upright
    f = out.frames
    assert f["rim_z"][0, -1, 2] > 0.99
    g = sim.geometry
    assert -g.cup_depth - 1e-3 <= f["height"][0, -1] <= -g.cup_depth + 2 * g.ball_radius
    # W0 misses by 1-2 cup radii (0.093 m recorded; 5 mm slack for other CPUs' rounding)
    assert not out.hit[1] and r <= out.cost[1] <= 2 * r + 5e-3


def test_rest_posture_never_crosses_and_gets_the_fallback(sim):
    out = sim.run(np.zeros(50))
    g = sim.geometry
    assert not out.hit[0] and not out.crossed[0]
    # hanging ball: string_length below the anchor, which is wall below the base
    deficit = g.string_length + g.wall + g.cup_depth
    assert out.cost[0] == pytest.approx(g.string_length + deficit, abs=2e-3)


# ----------------------------------------------------------------- scoring on synthetic data
def _sens(sim, rim, z, ball, vrel=None):
    """Sensor series (1, nstep, 20) with given rim/z/ball per step (arrays (nstep, 3))."""
    n = sim.nstep
    s = np.zeros((1, n, 20))
    s[0, :, 0:3], s[0, :, 3:6], s[0, :, 6:9] = rim, z, ball
    if vrel is not None:
        s[0, :, 9:12] = vrel
    s[0, :, 15:20] = X0
    return s


def _q(sim):
    return np.tile(X0, (1, sim.nstep, 1))


def test_ball_descending_into_upright_cup_scores_its_offset(sim):
    n = sim.nstep
    t = np.arange(n) * sim.dt
    rim = np.zeros((n, 3))
    z = np.tile([0.0, 0.0, 1.0], (n, 1))
    # ball falls straight down 1 cm off the axis, from 10 cm above the rim to the base
    height = np.maximum(0.10 - 0.5 * 9.81 * t**2, -sim.geometry.cup_depth + 0.02)
    ball = np.stack([np.full(n, 0.01), np.zeros(n), height], axis=1)
    out = score(_sens(sim, rim, z, ball), _q(sim), sim)
    assert out.crossed[0] and out.cost[0] == pytest.approx(0.01, abs=1e-9)
    assert out.hit[0]


def test_ball_against_outside_of_sideways_cup_is_no_hit(sim):
    n = sim.nstep
    rim = np.zeros((n, 3))
    z = np.tile([1.0, 0.0, 0.0], (n, 1))  # cup lying on its side, opening along +x
    ball = np.tile([-0.05, 0.0, 0.0], (n, 1))  # inside the cylinder region, cup sideways
    out = score(_sens(sim, rim, z, ball), _q(sim), sim)
    assert not out.hit[0] and not out.crossed[0]


def test_ball_through_the_wall_is_no_hit(sim):
    n = sim.nstep
    rim = np.zeros((n, 3))
    z = np.tile([0.0, 0.0, 1.0], (n, 1))
    x = np.linspace(0.2, 0.0, n).clip(0.0, None)  # slides in sideways below the rim
    ball = np.stack([x, np.zeros(n), np.full(n, -0.05)], axis=1)
    out = score(_sens(sim, rim, z, ball), _q(sim), sim)
    assert not out.hit[0]


def test_crossing_of_a_tilted_cup_does_not_count(sim):
    n = sim.nstep
    t = np.arange(n) * sim.dt
    rim = np.zeros((n, 3))
    tilt = np.radians(60)
    z = np.tile([np.sin(tilt), 0.0, np.cos(tilt)], (n, 1))
    height = 0.10 - 0.5 * 9.81 * t**2
    ball = height[:, None] * z  # ball moves along the (tilted) axis through the rim centre
    out = score(_sens(sim, rim, z, ball), _q(sim), sim)
    assert not out.crossed[0] and out.cost[0] >= sim.geometry.string_length


def test_frames_are_60_hz(sim):
    assert sim.steps_per_frame * sim.dt == pytest.approx(1 / FRAME_RATE)


def test_render_rgb_array():
    """Offscreen rendering through EGL (Mesa llvmpipe without a GPU), in a fresh process
    because MuJoCo picks its GL back end at import."""
    code = (
        "import gymnasium as gym, numpy as np, prefenvs\n"
        "env = gym.make('prefenvs/CupAndBall-v0', render_mode='rgb_array')\n"
        "env.reset(seed=0)\n"
        "f = env.render()\n"
        "print(f.shape, f.dtype, float(f.std()) > 0)\n"
    )
    env = dict(os.environ, MUJOCO_GL="egl", PYOPENGL_PLATFORM="egl")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                         timeout=120)
    assert res.returncode == 0, res.stderr[-2000:]
    assert res.stdout.split("\n")[-2] == "(480, 480, 3) uint8 True"


def test_recorded_catch_survives_exploration_and_hits_come_over_the_opening(sim, rng):
    """With the paper's cup a catch is fragile: the kept catch survives small perturbations
    (0.005 rad per weight, the search's first curriculum step) at least as often as the first
    catch; hits come down over the opening; the start's first exploration rarely catches."""
    start = load_start()
    noise = rng.normal(0, 0.005, (48, 5, 10))
    out = sim.run(start["catch"][None] + noise)
    first = sim.run(start["first_catch"][None] + noise)
    r = sim.geometry.cup_radius
    assert out.hit.mean() >= max(0.05, first.hit.mean() - 0.1)
    assert np.mean(out.cost[out.hit] < r) >= 0.9
    near = sim.run(start["w0"][None] + rng.normal(0, float(start["sigma0"]), (48, 5, 10)))
    assert near.hit.mean() <= 0.15  # the search kept starts with <= 5 % on 100 samples


def test_recorded_start_explores_as_the_default_reading_and_its_catch_was_made_robust():
    """The start file records the learners' default exploration (Table I's rate 0.01 read as
    an SD, decayed as an SD) and a catch the fixed robust step moved off the first catch."""
    from agents.blackbox import DEFAULT_DECAY_ON, DEFAULT_SIGMA0

    start = load_start()
    assert float(start["sigma0"]) == DEFAULT_SIGMA0
    assert str(start["decay_on"]) == DEFAULT_DECAY_ON
    assert float(start["robust_sigma"]) == pytest.approx(DEFAULT_SIGMA0)
    assert not np.array_equal(start["catch"], start["first_catch"])
    assert 0 < float(start["robustness"]) <= 1


def _drop_ball_on_forearm(arm_contacts: bool) -> float:
    """Drop the ball from 3 cm above the resting forearm; closest ball-centre to axis distance."""
    import mujoco

    m = mujoco.MjModel.from_xml_string(model_xml(arm_contacts=arm_contacts))
    d = mujoco.MjData(m)
    d.qpos[:5], d.ctrl[:5] = X0, X0
    mujoco.mj_forward(m, d)
    g = m.geom("forearm").id
    radius, half = m.geom_size[g][0], m.geom_size[g][1]
    centre, axis = d.geom_xpos[g].copy(), d.geom_xmat[g].reshape(3, 3)[:, 2].copy()
    # the point over the axis with slack string (0.15 m from the anchor)
    along = np.linspace(-half, half, 41)
    above = centre + along[:, None] * axis + [0, 0, radius + CupGeometry().ball_radius + 0.03]
    i = int(np.argmin(np.abs(np.linalg.norm(above - d.site("anchor").xpos, axis=1) - 0.15)))
    d.qpos[5:8], d.qpos[8:12] = above[i], [1, 0, 0, 0]
    closest = np.inf
    for _ in range(240):  # 0.5 s
        mujoco.mj_step(m, d)
        rel = d.qpos[5:8] - d.geom_xpos[g]
        t = np.clip(rel @ axis, -half, half)
        closest = min(closest, float(np.linalg.norm(rel - t * axis)))
    return closest - radius - CupGeometry().ball_radius


def test_ball_collides_with_the_arm():
    """The ball lands on the forearm (no more than 2 mm of penetration) instead of passing."""
    assert _drop_ball_on_forearm(arm_contacts=True) > -0.002
    assert _drop_ball_on_forearm(arm_contacts=False) < -0.02


def test_collision_filter_pairs():
    """Ball vs cup and links collide; links never collide with each other or with the cup."""
    import mujoco

    m = mujoco.MjModel.from_xml_string(model_xml())

    def collide(a: str, b: str) -> bool:
        i, j = m.geom(a).id, m.geom(b).id
        return bool((m.geom_contype[i] & m.geom_conaffinity[j])
                    or (m.geom_contype[j] & m.geom_conaffinity[i]))

    links = ("upper_arm", "forearm", "hand", "post")
    cup = ("base", "wall0", "wall7")
    for name in links + cup:
        assert collide("ball", name), name
    for k, a in enumerate(links):
        for b in links[k + 1:] + cup:
            assert not collide(a, b), (a, b)
    assert not any(collide("floor", name) for name in links + cup)
