"""Cup-and-ball in MuJoCo: a 5-joint arm swings a ball on a string into the cup on its hand.

The model (:func:`model_xml`, bundled as ``prefenvs/assets/cup_and_ball.xml``) is a 5-joint arm
(shoulder yaw, pitch and roll, elbow pitch, wrist pitch) mounted 1 m above the floor. The hand
carries an open cylindrical cup (16 wall boxes on a disc); a 20 mm ball (10 g; it collides
with the cup, the arm links, the hand and the post) hangs from the cup's base on a string, a
limited spatial tendon of ``string_length`` (0.23 m), so the string goes slack and the ball
flies freely (the string itself passes through the arm). Each joint is driven by a stiff PD
servo with velocity and inverse-dynamics feed-forward (a position actuator with ``kp``, a
velocity actuator with ``kv`` and a motor carrying the torque the desired motion needs, from
``mj_inverse`` on the arm alone): the arm follows the commanded movement to within about a
milliradian (see :attr:`Outcome.tracking_error`), while the string still pulls on the hand.

A roll-out plays x_t = x0 + W h(t) (:class:`~prefenvs.envs.rbf.RBFMovement`, 10 bases per joint,
T = 2 s) and then holds x0 for ``hold`` seconds; all roll-outs of a batch run in C through
``mujoco.rollout``. What a camera at 60 Hz would see is scored by :func:`score`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium import spaces
from mujoco import rollout as mj_rollout

from prefenvs.envs.rbf import RBFMovement

__all__ = [
    "CupGeometry",
    "Outcome",
    "CupAndBallSim",
    "CupAndBallEnv",
    "model_xml",
    "X0",
    "JOINT_NAMES",
    "ASSET",
    "START_ASSET",
    "load_start",
]

ASSET = Path(__file__).resolve().parent.parent / "assets" / "cup_and_ball.xml"
"""The bundled model, written by :func:`model_xml` with the default :class:`CupGeometry`."""
START_ASSET = Path(__file__).resolve().parent.parent / "assets" / "cup_and_ball_start.npz"
"""The recorded near-miss start W0 and the catch it was made from (tools/find_cup_start.py)."""

JOINT_NAMES = ("shoulder_yaw", "shoulder_pitch", "shoulder_roll", "elbow", "wrist")
"""The five arm joints, in the order of the weight matrix rows."""
X0 = np.array([0.0, 0.5, 0.0, -1.0, 0.5])
"""Rest posture [rad]: upper arm 0.5 rad below horizontal, forearm 0.5 rad above, cup upright."""
N_BASES = 10
FRAME_RATE = 60.0
"""Camera frames per second at which the cost and hits are scored."""


@dataclass(frozen=True)
class CupGeometry:
    """Cup, ball and string dimensions [m, kg] (the calibration documented in the README)."""

    cup_radius: float = 0.055
    """Inner radius of the cup [m]."""
    cup_depth: float = 0.085
    """Inner depth of the cup, base to rim [m]."""
    wall: float = 0.01
    """Wall and base thickness [m]."""
    string_length: float = 0.23
    """Maximal ball-centre to anchor distance [m] (the anchor is under the cup's base)."""
    ball_radius: float = 0.02
    """Ball radius [m]."""
    ball_mass: float = 0.01
    """Ball mass [kg]."""

    def __post_init__(self) -> None:
        for name in ("cup_radius", "cup_depth", "wall", "string_length", "ball_radius",
                     "ball_mass"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a positive number, got {value}")
        if self.ball_radius >= self.cup_radius:
            raise ValueError(
                f"ball_radius ({self.ball_radius}) must be smaller than cup_radius "
                f"({self.cup_radius}) or the ball cannot enter the cup"
            )


def model_xml(geometry: CupGeometry = CupGeometry(), *, timestep: float = 1 / 480,
              kp: float = 4000.0, kv: float = 60.0, ball: bool = True,
              arm_contacts: bool = True) -> str:
    """MJCF text of the cup-and-ball model.

    Args:
        geometry: cup, string and ball dimensions.
        timestep: physics step [s]; 1/480 puts 8 steps in each 60 Hz camera frame.
        kp: servo stiffness of every joint [N m / rad].
        kv: servo damping of every joint [N m s / rad].
        ball: include ball and string (False gives the bare arm used for inverse dynamics).
        arm_contacts: the ball collides with the arm links, the hand and the post (collision
            bit 2; the links never collide with each other or with the cup, bit 1). False makes
            them transparent to the ball.
    """
    g = geometry
    n = 16
    r, t, depth = g.cup_radius, g.wall, g.cup_depth
    half_w = (r + t / 2) * np.tan(np.pi / n) + 0.002
    walls = []
    for i in range(n):
        a = 2 * np.pi * i / n
        x, y = (r + t / 2) * np.cos(a), (r + t / 2) * np.sin(a)
        walls.append(
            f'        <geom name="wall{i}" class="cup" type="box" '
            f'size="{t / 2:.5f} {half_w:.5f} {depth / 2:.5f}" '
            f'pos="{x:.5f} {y:.5f} {depth / 2:.5f}" euler="0 0 {np.degrees(a):.3f}"/>'
        )
    walls_text = "\n".join(walls)
    cup_x = 0.05 + r + t
    actuators = []
    for j in JOINT_NAMES:
        actuators.append(f'    <position name="{j}_p" joint="{j}" kp="{kp:g}"/>')
    for j in JOINT_NAMES:
        actuators.append(f'    <velocity name="{j}_v" joint="{j}" kv="{kv:g}"/>')
    for j in JOINT_NAMES:
        actuators.append(f'    <motor name="{j}_ff" joint="{j}"/>')
    act_text = "\n".join(actuators)
    ball_body = f"""    <body name="ball" pos="{cup_x + 0.47:.5f} 0 {1 - g.string_length:.5f}">
      <freejoint name="ball"/>
      <geom name="ball" type="sphere" size="{g.ball_radius:.5f}" mass="{g.ball_mass:.5g}"
            contype="1" conaffinity="{3 if arm_contacts else 1}" friction="0.6 0.005 0.0001"
            solref="0.005 1" rgba="0.95 0.85 0.2 1"/>
      <site name="ball" size="0.003"/>
    </body>""" if ball else ""
    tendon = f"""  <tendon>
    <spatial name="string" limited="true" range="0 {g.string_length:.5f}" width="0.0015"
             solreflimit="0.005 1" rgba="0.9 0.9 0.9 1">
      <site site="anchor"/>
      <site site="ball"/>
    </spatial>
  </tendon>""" if ball else ""
    ball_sensors = """    <framepos name="ball_pos" objtype="site" objname="ball"/>
    <framelinvel name="ball_vel" objtype="site" objname="ball"/>""" if ball else ""
    return f"""<mujoco model="cup_and_ball">
  <!-- Generated by prefenvs.envs.cup_and_ball.model_xml; edit the generator, not this file. -->
  <compiler angle="radian" autolimits="true"/>
  <option timestep="{timestep:.10g}" integrator="implicitfast" gravity="0 0 -9.81"/>
  <visual><global offwidth="480" offheight="480"/></visual>
  <default>
    <joint damping="0.05" armature="0.02" limited="false"/>
    <geom contype="0" conaffinity="0" rgba="0.6 0.6 0.7 1"/>
    <default class="link">
      <geom contype="2" conaffinity="0" friction="0.6 0.005 0.0001" solref="0.005 1"/>
    </default>
    <default class="cup">
      <geom contype="1" conaffinity="1" friction="0.6 0.005 0.0001" solref="0.005 1"
            rgba="0.85 0.3 0.2 1"/>
    </default>
  </default>
  <asset>
    <texture name="grid" type="2d" builtin="checker" width="256" height="256"
             rgb1="0.2 0.3 0.4" rgb2="0.3 0.4 0.5"/>
    <material name="grid" texture="grid" texrepeat="6 6"/>
  </asset>
  <worldbody>
    <light pos="0.5 -1 2.5" dir="0 0.4 -1"/>
    <geom name="floor" type="plane" size="2 2 0.1" material="grid"/>
    <camera name="side" pos="0.45 -1.6 1.1" xyaxes="1 0 0 0 0.2 1"/>
    <geom name="post" class="link" type="capsule" fromto="0 0 0 0 0 1" size="0.03"
          rgba="0.3 0.3 0.3 1"/>
    <body name="upper_arm" pos="0 0 1" gravcomp="1">
      <joint name="shoulder_yaw" axis="0 0 1"/>
      <joint name="shoulder_pitch" axis="0 1 0"/>
      <joint name="shoulder_roll" axis="1 0 0"/>
      <geom name="upper_arm" class="link" type="capsule" fromto="0 0 0 0.25 0 0" size="0.025"
            mass="0.4"/>
      <body name="forearm" pos="0.25 0 0" gravcomp="1">
        <joint name="elbow" axis="0 1 0"/>
        <geom name="forearm" class="link" type="capsule" fromto="0 0 0 0.22 0 0" size="0.02"
              mass="0.3"/>
        <body name="hand" pos="0.22 0 0" gravcomp="1">
          <joint name="wrist" axis="0 1 0"/>
          <geom name="hand" class="link" type="capsule"
                fromto="0 0 0 {cup_x:.5f} 0 -{t + 0.012:.5f}" size="0.012" mass="0.05"/>
          <body name="cup" pos="{cup_x:.5f} 0 0" gravcomp="1">
            <geom name="base" class="cup" type="cylinder" size="{r + t:.5f} {t / 2:.5f}"
                  pos="0 0 {-t / 2:.5f}" mass="0.05"/>
{walls_text}
            <site name="anchor" pos="0 0 {-t:.5f}" size="0.004"/>
            <site name="cup_base" pos="0 0 0" size="0.003"/>
            <site name="rim" pos="0 0 {depth:.5f}" size="0.003"/>
          </body>
        </body>
      </body>
    </body>
{ball_body}
  </worldbody>
{tendon}
  <actuator>
{act_text}
  </actuator>
  <sensor>
    <framepos name="rim_pos" objtype="site" objname="rim"/>
    <framezaxis name="rim_z" objtype="site" objname="rim"/>
{ball_sensors}
    <framelinvel name="rim_vel" objtype="site" objname="rim"/>
    <jointpos name="q0" joint="shoulder_yaw"/>
    <jointpos name="q1" joint="shoulder_pitch"/>
    <jointpos name="q2" joint="shoulder_roll"/>
    <jointpos name="q3" joint="elbow"/>
    <jointpos name="q4" joint="wrist"/>
  </sensor>
</mujoco>
"""


@dataclass
class Outcome:
    """What a batch of roll-outs did; every array has the batch size B as first axis."""

    hit: np.ndarray
    """Ball resting in the upright cup during the last 0.25 s, shape (B,) bool."""
    cost: np.ndarray
    """Camera cost [m], shape (B,): see :func:`score`."""
    crossed: np.ndarray
    """Whether the ball descended across the rim plane of the upright cup, shape (B,) bool."""
    tracking_error: np.ndarray
    """Largest |q - q_commanded| over joints and time [rad], shape (B,)."""
    frames: dict[str, np.ndarray] = field(default_factory=dict)
    """60 Hz camera-frame series: ``t`` (F,), ``q`` (B, F, 5) [rad], ``ball`` and ``rim``
    (B, F, 3) [m], ``rim_z`` (B, F, 3), ``height`` (B, F) [m], ``radial`` (B, F) [m]."""


class CupAndBallSim:
    """Batched roll-outs of the cup-and-ball model through ``mujoco.rollout``.

    Args:
        geometry: cup, string and ball; the default is the bundled calibration.
        movement: the RBF layout; default :class:`RBFMovement` (T = 2 s, windowed).
        hold: seconds x0 is held after the movement before the hit is judged.
        x0: rest posture, shape (5,) [rad]; default :data:`X0`.
        nthread: threads for one batch (1 inside worker processes).
        upright_deg: largest cup tilt [deg] at which crossings and hits count.
        feedforward: add the inverse-dynamics torque of the desired arm motion.
    """

    def __init__(
        self,
        geometry: CupGeometry | None = None,
        movement: RBFMovement | None = None,
        *,
        hold: float = 0.6,
        x0: np.ndarray | None = None,
        nthread: int = 1,
        upright_deg: float = 30.0,
        feedforward: bool = True,
    ):
        self.geometry = geometry or CupGeometry()
        self.movement = movement or RBFMovement()
        self.x0 = np.array(X0 if x0 is None else x0, dtype=float)
        if self.x0.shape != (5,):
            raise ValueError(f"x0 must have shape (5,), got {self.x0.shape}")
        if hold < 0.25:
            raise ValueError(f"hold must be >= 0.25 s (hits are judged over 0.25 s), got {hold}")
        if nthread < 1:
            raise ValueError(f"nthread must be >= 1, got {nthread}")
        self.hold = float(hold)
        self.upright_cos = float(np.cos(np.radians(upright_deg)))
        self.feedforward = feedforward
        if self.geometry == CupGeometry() and ASSET.exists():
            self.model = mujoco.MjModel.from_xml_path(str(ASSET))
        else:
            self.model = mujoco.MjModel.from_xml_string(model_xml(self.geometry))
        self.datas = [mujoco.MjData(self.model) for _ in range(nthread)]
        dt = self.model.opt.timestep
        self.dt = dt
        self.duration = self.movement.duration + self.hold
        self.nstep = int(round(self.duration / dt))
        self.steps_per_frame = int(round(1 / (FRAME_RATE * dt)))
        # control at step i drives the step from t_i to t_{i+1}: aim at t_{i+1}
        self.t_ctrl = (np.arange(self.nstep) + 1) * dt
        self.t_step = self.t_ctrl  # state after step i is at t_{i+1}
        self._arm_model = self._make_arm_model()
        self._arm_data = mujoco.MjData(self._arm_model)
        self._init_state = self._initial_state()

    # ------------------------------------------------------------------------------ set-up
    def _make_arm_model(self) -> mujoco.MjModel:
        """The same arm without ball and string, for inverse dynamics of the desired motion."""
        return mujoco.MjModel.from_xml_string(model_xml(self.geometry, ball=False))

    def _initial_state(self) -> np.ndarray:
        m, d = self.model, self.datas[0]
        mujoco.mj_resetData(m, d)
        d.qpos[:5] = self.x0
        mujoco.mj_forward(m, d)
        anchor = d.site("anchor").xpos.copy()
        d.qpos[5:8] = anchor - np.array([0, 0, self.geometry.string_length * 0.999])
        d.qpos[8:12] = [1, 0, 0, 0]
        d.ctrl[:5] = self.x0
        mujoco.mj_forward(m, d)
        spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
        state = np.empty(mujoco.mj_stateSize(m, spec))
        mujoco.mj_getState(m, d, state, spec)
        return state

    def check_weights(self, weights: Any) -> np.ndarray:
        """Turn ``weights`` (50,), (5, 10) or a batch (B, 50) / (B, 5, 10) into (B, 5, 10).

        Raises:
            ValueError: wrong size, or NaN/inf entries.
        """
        w = np.asarray(weights, dtype=float)
        per = 5 * self.movement.n_bases
        if w.ndim in (1, 2) and w.shape in ((per,), (5, self.movement.n_bases)):
            w = w.reshape(1, 5, self.movement.n_bases)
        elif w.ndim == 2 and w.shape[1] == per:
            w = w.reshape(-1, 5, self.movement.n_bases)
        elif w.ndim != 3 or w.shape[1:] != (5, self.movement.n_bases):
            raise ValueError(
                f"weights must have {per} values per roll-out (shape ({per},), "
                f"(5, {self.movement.n_bases}) or a batch (B, {per})), got shape {w.shape}"
            )
        if not np.all(np.isfinite(w)):
            bad = np.argwhere(~np.isfinite(w))[0]
            raise ValueError(f"weights must be finite, got {w[tuple(bad)]} at index {tuple(bad)}")
        return w

    def commanded(self, weights: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Commanded q, qd, qdd at the control times, each (B, nstep, 5)."""
        return self.movement.trajectory(self.check_weights(weights), self.x0, self.t_ctrl)

    def _feedforward(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray,
                     every: int = 4) -> np.ndarray:
        """Inverse-dynamics torque of the arm alone for the desired motion, (B, nstep, 5).

        ``mj_inverse`` (mass matrix with armature, Coriolis, joint damping; gravity is
        cancelled by gravcomp) runs on every ``every``-th step (120 Hz) and is interpolated
        linearly in between: the torque is as smooth as the Gaussian bases (width 0.22 s), so
        this changes the tracking error by less than 0.1 mrad at a quarter of the cost.
        """
        m, d = self._arm_model, self._arm_data
        n = q.shape[1]
        coarse = np.unique(np.r_[np.arange(0, n, every), n - 1])
        vals = np.empty((q.shape[0], coarse.size, q.shape[2]))
        for b in range(q.shape[0]):
            for j, i in enumerate(coarse):
                d.qpos[:] = q[b, i]
                d.qvel[:] = qd[b, i]
                d.qacc[:] = qdd[b, i]
                mujoco.mj_inverse(m, d)
                vals[b, j] = d.qfrc_inverse
        steps = np.arange(n)
        out = np.empty_like(q)
        for b in range(q.shape[0]):
            for k in range(q.shape[2]):
                out[b, :, k] = np.interp(steps, coarse, vals[b, :, k])
        return out

    # ------------------------------------------------------------------------------ roll-out
    def run(self, weights: Any, *, keep_states: bool = False) -> Outcome:
        """Roll out every weight matrix of the batch and score it.

        Args:
            weights: (50,), (5, 10), (B, 50) or (B, 5, 10) [rad].
            keep_states: also return the full physics states in ``frames["state"]``.
        """
        W = self.check_weights(weights)
        q, qd, qdd = self.movement.trajectory(W, self.x0, self.t_ctrl)
        ff = self._feedforward(q, qd, qdd) if self.feedforward else np.zeros_like(q)
        ctrl = np.concatenate([q, qd, ff], axis=2)
        B = W.shape[0]
        state, sens = mj_rollout.rollout(
            self.model, self.datas[: max(1, min(len(self.datas), B))],
            np.tile(self._init_state, (B, 1)), ctrl, nstep=self.nstep,
        )
        outcome = score(sens, q, self)
        if keep_states:
            outcome.frames["state"] = state
        return outcome


def _entered_over_rim(sens: np.ndarray, sim: CupAndBallSim) -> np.ndarray:
    """Whether the ball last entered the cup through its opening, at the physics rate, (B,).

    The last physics step at which the ball was outside the cup's inner cylinder
    (``rho >= cup_radius`` or ``s`` outside ``[-depth, ball_radius]``) must have the ball at or
    above the rim plane (``s > -ball_radius``, within one ball radius of the opening). A ball
    that tunnels through a wall or the base at speed fails this.
    """
    g = sim.geometry
    rel = sens[:, :, 6:9] - sens[:, :, 0:3]
    z = sens[:, :, 3:6]
    s = np.einsum("bfi,bfi->bf", rel, z)
    rho = np.linalg.norm(rel - s[..., None] * z, axis=2)
    inside = (rho < g.cup_radius) & (s >= -g.cup_depth) & (s <= g.ball_radius)
    outside = ~inside
    last = np.where(outside.any(axis=1), sens.shape[1] - 1 - np.argmax(outside[:, ::-1], axis=1),
                    0)
    s_last = s[np.arange(s.shape[0]), last]
    return outside.any(axis=1) & (s_last > -g.ball_radius)


def score(sens: np.ndarray, q_cmd: np.ndarray, sim: CupAndBallSim) -> Outcome:
    """Hits, camera cost and tracking error from the sensor series of a batch.

    The camera sees every 8th physics step (60 Hz). In the frame of the rim (the centre of the
    cup's opening, axis along the cup), the ball has a height ``s`` above the rim plane and a
    radial distance ``rho`` from the cup axis. The cost is the smallest ``rho`` at which the ball
    descends across the rim plane (``s`` from > 0 to <= 0 between two frames, linearly
    interpolated) while the cup is upright (tilt <= 30 deg in both frames). A ball that never
    does so costs ``string_length + max(0, -max s)`` (over upright frames; ``2 L + depth``
    without any), more than any crossing can cost, and less the closer the ball came to rising
    above the rim. A hit is the ball inside the upright cup (``rho < cup_radius``,
    ``-depth <= s <= ball_radius``) with relative speed < 0.3 m/s in every frame of the last
    0.25 s, having entered through the opening (:func:`_entered_over_rim`).
    """
    g = sim.geometry
    k = sim.steps_per_frame
    idx = np.arange(k - 1, sim.nstep, k)
    rim = sens[:, idx, 0:3]
    z = sens[:, idx, 3:6]
    ball = sens[:, idx, 6:9]
    vrel = sens[:, idx, 9:12] - sens[:, idx, 12:15]
    q = sens[:, :, 15:20]
    rel = ball - rim
    s = np.einsum("bfi,bfi->bf", rel, z)
    rho = np.linalg.norm(rel - s[..., None] * z, axis=2)
    upright = z[..., 2] >= sim.upright_cos
    prev_s, cur_s = s[:, :-1], s[:, 1:]
    cross = (prev_s > 0) & (cur_s <= 0) & upright[:, :-1] & upright[:, 1:]
    lam = np.where(cross, prev_s / np.where(cross, prev_s - cur_s, 1.0), 0.0)
    rho_c = (1 - lam) * rho[:, :-1] + lam * rho[:, 1:]
    crossed = cross.any(axis=1)
    best = np.where(cross, rho_c, np.inf).min(axis=1)
    s_up = np.where(upright, s, -np.inf).max(axis=1)
    fallback = np.where(
        np.isfinite(s_up), g.string_length + np.maximum(0.0, -s_up),
        2 * g.string_length + g.cup_depth,
    )
    cost = np.where(crossed, best, fallback)
    n_last = int(round(0.25 * FRAME_RATE))
    inside = (
        upright & (rho < g.cup_radius) & (s >= -g.cup_depth) & (s <= g.ball_radius)
        & (np.linalg.norm(vrel, axis=2) < 0.3)
    )
    hit = inside[:, -n_last:].all(axis=1) & _entered_over_rim(sens, sim)
    track = np.abs(q - q_cmd).max(axis=(1, 2))
    frames = {
        "t": sim.t_step[idx], "q": q[:, idx], "ball": ball, "rim": rim, "rim_z": z,
        "height": s, "radial": rho,
    }
    return Outcome(hit=hit, cost=cost, crossed=crossed, tracking_error=track, frames=frames)


def load_start(path: str | Path | None = None) -> dict[str, np.ndarray]:
    """The recorded near-miss start: ``w0`` (5, 10) [rad], ``catch`` (5, 10), ``sigma0`` [rad].

    Raises:
        FileNotFoundError: if the start file is missing (run tools/find_cup_start.py).
    """
    path = Path(path) if path is not None else START_ASSET
    if not path.exists():
        raise FileNotFoundError(
            f"no recorded cup-and-ball start at {path}; run tools/find_cup_start.py to make one"
        )
    with np.load(path) as f:
        return {k: f[k].copy() for k in f.files}


ROLLOUT_FEATURES = ("ball_x", "ball_y", "ball_z", "rim_x", "rim_y", "rim_z", "height", "radial")
"""Columns of ``info["rollout"]`` (60 Hz frames): ball and rim centre [m], ball height above
the rim plane and distance from the cup axis [m]."""


def rollout_array(outcome: Outcome, b: int = 0) -> np.ndarray:
    """The 60 Hz roll-out a person would see, shape (F, 8) float32 (:data:`ROLLOUT_FEATURES`)."""
    f = outcome.frames
    return np.concatenate(
        [f["ball"][b], f["rim"][b], f["height"][b][:, None], f["radial"][b][:, None]], axis=1
    ).astype(np.float32)


def outcome_info(outcome: Outcome, b: int = 0) -> dict[str, Any]:
    """The ``info`` dict of roll-out ``b`` of a batch."""
    f = outcome.frames
    return {
        "hit": bool(outcome.hit[b]),
        "cost": float(outcome.cost[b]),
        "crossed": bool(outcome.crossed[b]),
        "tracking_error": float(outcome.tracking_error[b]),
        "rollout": rollout_array(outcome, b),
        "trajectory": {"t": f["t"], "q": f["q"][b], "ball": f["ball"][b], "rim": f["rim"][b]},
    }


class CupAndBallEnv(gym.Env):
    """Cup-and-ball as an episodic task: one step is one roll-out of an RBF movement.

    ## Action Space
    ``Box(-3, 3, (50,), float32)``: the weights W (5 joints x 10 bases, row-major: joint
    :data:`JOINT_NAMES` ``[i]`` owns entries ``10 i .. 10 i + 9``) of x_t = x0 + W h(t) [rad].
    Float64 input is used as given (not rounded); a wrong size or NaN raises ValueError.

    ## Observation Space
    ``Box(-3, 3, (50,), float32)``: the weights of the last roll-out (the start W0 after reset).

    ## Rewards
    ``-cost`` (the camera cost, metres; see :func:`score`).

    ## Episode End
    Every step terminates: one roll-out per episode.

    ## Info
    ``hit`` (bool), ``cost`` [m], ``crossed``, ``tracking_error`` [rad], ``rollout`` (F, 8)
    float32 at 60 Hz (:data:`ROLLOUT_FEATURES`) and ``trajectory`` (``t``, ``q``, ``ball``,
    ``rim``).

    ## Arguments
    - ``render_mode``: None or ``"rgb_array"`` (a 480 x 480 frame from the side camera of the
      end of the last roll-out; :meth:`render_rollout` gives every frame).
    - ``start``: ``"near_miss"`` (the recorded W0, the default), ``"zero"`` (W = 0) or an
      array of 50 weights.
    - ``geometry``: a :class:`CupGeometry` (default: the bundled calibration).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 30}

    def __init__(self, render_mode: str | None = None, start: str | np.ndarray = "near_miss",
                 geometry: CupGeometry | None = None):
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.render_mode = render_mode
        self.sim = CupAndBallSim(geometry)
        if isinstance(start, str):
            if start not in ("near_miss", "zero"):
                raise ValueError(
                    f"start must be 'near_miss', 'zero' or 50 weights, got {start!r}")
            w0 = load_start()["w0"] if start == "near_miss" else np.zeros(50)
        else:
            w0 = self.sim.check_weights(start)
            if w0.shape[0] != 1:
                raise ValueError(f"start must be one weight vector of 50, got {np.shape(start)}")
        self.w0 = np.asarray(w0, dtype=float).reshape(-1)
        """Start weights, shape (50,) [rad] (full precision; the observation is float32)."""
        self.action_space = spaces.Box(-3.0, 3.0, (50,), np.float32)
        self.observation_space = spaces.Box(-3.0, 3.0, (50,), np.float32)
        self._obs = self.w0.astype(np.float32)
        self._last_state: np.ndarray | None = None
        self._last_states: np.ndarray | None = None
        self._renderer: mujoco.Renderer | None = None

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Back to the start weights (nothing random: the roll-outs are deterministic)."""
        super().reset(seed=seed)
        self._obs = np.clip(self.w0, -3, 3).astype(np.float32)
        return self._obs.copy(), {}

    def step(self, action):
        """Roll out the weights ``action`` (50,) and score the roll-out."""
        w = self.sim.check_weights(action)
        if w.shape[0] != 1:
            raise ValueError(f"action must be one roll-out of 50 weights, got shape "
                             f"{np.shape(action)}")
        out = self.sim.run(w, keep_states=True)
        self._last_states = out.frames.pop("state")[0]
        self._obs = np.clip(w.reshape(-1), -3, 3).astype(np.float32)
        info = outcome_info(out)
        return self._obs.copy(), -info["cost"], True, False, info

    def rollout_batch(self, actions: np.ndarray) -> list[dict[str, Any]]:
        """Roll out a batch of weight vectors (B, 50) in one call; the infos, in order."""
        out = self.sim.run(actions)
        return [outcome_info(out, b) for b in range(len(out.hit))]

    # ----------------------------------------------------------------------------- render
    def _frame(self, state: np.ndarray | None) -> np.ndarray:
        m = self.sim.model
        d = mujoco.MjData(m)
        if state is None:
            mujoco.mj_setState(m, d, self.sim._init_state, mujoco.mjtState.mjSTATE_FULLPHYSICS)
        else:
            mujoco.mj_setState(m, d, state, mujoco.mjtState.mjSTATE_FULLPHYSICS)
        mujoco.mj_forward(m, d)
        if self._renderer is None:
            self._renderer = mujoco.Renderer(m, 480, 480)
        self._renderer.update_scene(d, camera="side")
        return self._renderer.render().copy()

    def render(self):
        """The end of the last roll-out (the start before any), (480, 480, 3) uint8."""
        if self.render_mode != "rgb_array":
            return None
        last = None if self._last_states is None else self._last_states[-1]
        return self._frame(last)

    def render_rollout(self, fps: float = 30.0) -> list[np.ndarray]:
        """Every frame of the last roll-out at ``fps`` [Hz], each (480, 480, 3) uint8."""
        if self._last_states is None:
            return [self._frame(None)]
        k = max(1, int(round(1 / (fps * self.sim.dt))))
        return [self._frame(s) for s in self._last_states[k - 1 :: k]]

    def close(self) -> None:
        """Free the renderer."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
