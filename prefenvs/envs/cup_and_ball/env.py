"""The cup-and-ball gymnasium environment: one step is one roll-out of an RBF movement."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium import spaces

from prefenvs.envs.actions import refuse_non_real, reset_options
from prefenvs.envs.cup_and_ball.model import CAMERAS, CupGeometry
from prefenvs.envs.cup_and_ball.scoring import outcome_info
from prefenvs.envs.cup_and_ball.simulator import CupAndBallSim
from prefenvs.envs.cup_and_ball.start import load_start

__all__ = ["CupAndBallEnv", "W_MAX"]

W_MAX = 3.0
"""Bound of every weight of the action space, [rad]: actions must lie in [-W_MAX, W_MAX]."""


class CupAndBallEnv(gym.Env):
    """Cup-and-ball as an episodic task: one step is one roll-out of an RBF movement.

    ## Action Space
    ``Box(-3, 3, (50,), float32)``: the weights W (5 joints x 10 bases, row-major: joint
    :data:`JOINT_NAMES` ``[i]`` owns entries ``10 i .. 10 i + 9``) of x_t = x0 + W h(t) [rad].
    Float64 input is used as given (not rounded); anything but real numbers (complex, text,
    None), a wrong size, NaN or inf, or a weight outside [-3, 3] raises ValueError (also in
    :meth:`rollout_batch`): such an action is refused, never clipped, so the observation is
    always what was executed.

    ## Observation Space
    ``Box(-3, 3, (50,), float32)``: the weights of the last roll-out (the start W0 after reset),
    exactly the executed ones up to float32 rounding.

    ## Rewards
    ``-cost`` (the camera cost, metres; see :func:`score`).

    ## Episode End
    Every step terminates: one roll-out per episode.

    ## Info
    ``hit`` (bool), ``cost`` [m], ``crossed``, ``tracking_error`` [rad], ``rollout`` (F, 8)
    float32 at 60 Hz (:data:`ROLLOUT_FEATURES`) and ``trajectory`` (``t``, ``q``, ``ball``,
    ``rim``).

    ## Arguments
    - ``render_mode``: None or ``"rgb_array"`` (a 480 x 480 frame of the end of the last
      roll-out; :meth:`render_rollout` gives every frame).
    - ``camera``: ``"side"`` (the whole arm, the default) or ``"cup"`` (close, following the
      cup: the camera of the clips a person rates, see
      :class:`~prefenvs.envs.cup_and_ball.clips.ClipRenderer`).
    - ``start``: ``"near_miss"`` (the recorded W0, the default), ``"zero"`` (W = 0) or an
      array of 50 weights.
    - ``geometry``: a :class:`CupGeometry` (default: the paper's toy, bundled; the recorded
      start belongs to it).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 30}

    def __init__(self, render_mode: str | None = None, start: str | np.ndarray = "near_miss",
                 geometry: CupGeometry | None = None, camera: str = "side"):
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        if camera not in CAMERAS:
            raise ValueError(f"camera must be one of {CAMERAS}, got {camera!r}")
        self.render_mode = render_mode
        self.camera = camera
        self.sim = CupAndBallSim(geometry)
        if isinstance(start, str):
            if start not in ("near_miss", "zero"):
                raise ValueError(
                    f"start must be 'near_miss', 'zero' or 50 weights, got {start!r}")
            w0 = load_start()["w0"] if start == "near_miss" else np.zeros(50)
        else:
            w0 = self._check_action(start, "start")
        self.w0 = np.asarray(w0, dtype=float).reshape(-1)
        """Start weights, shape (50,) [rad] (full precision; the observation is float32)."""
        self.action_space = spaces.Box(-W_MAX, W_MAX, (50,), np.float32)
        self.observation_space = spaces.Box(-W_MAX, W_MAX, (50,), np.float32)
        self._obs = self.w0.astype(np.float32)
        self._last_state: np.ndarray | None = None
        self._last_states: np.ndarray | None = None
        self._renderer: mujoco.Renderer | None = None

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Back to the start weights (nothing random: the roll-outs are deterministic).

        Raises:
            ValueError: ``options`` is not None or an empty dict (the env takes none).
        """
        reset_options(options, (), "CupAndBall-v0")
        super().reset(seed=seed)
        self._obs = np.clip(self.w0, -3, 3).astype(np.float32)
        return self._obs.copy(), {}

    def _check_action(self, action: Any, name: str = "action", *, batch: bool = False
                      ) -> np.ndarray:
        """``action`` as (B, 5, 10) weights; refuses non-real, wrong sizes, NaN/inf, |w| > W_MAX."""
        refuse_non_real(action, "CupAndBall-v0", name)
        try:
            flat = np.asarray(action, dtype=float)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"{name} must be 50 weights [rad], got {action!r}") from exc
        if flat.size and not (np.isfinite(flat).all() and np.abs(flat).max() <= W_MAX):
            flat2 = flat.reshape(-1, 50) if flat.size % 50 == 0 else flat.reshape(1, -1)
            bad = ~(np.isfinite(flat2) & (np.abs(np.nan_to_num(flat2, nan=np.inf)) <= W_MAX))
            b, k = (int(i) for i in np.argwhere(bad)[0])
            what = "finite" if not np.isfinite(flat2[b, k]) else f"in [-{W_MAX}, {W_MAX}] rad"
            raise ValueError(
                f"{name}: weights must be {what} (the action space), got "
                f"{float(flat2[b, k])} at {f'roll-out {b}, ' if batch else ''}index {k} "
                f"({int(bad.sum())} of {flat.size} weights bad); out-of-space actions are "
                "refused, not clipped, so the observation is what was executed"
            )
        w = self.sim.check_weights(flat)
        if not batch and w.shape[0] != 1:
            raise ValueError(f"{name} must be one roll-out of 50 weights, got shape "
                             f"{np.shape(action)}")
        return w

    def step(self, action):
        """Roll out the weights ``action`` (50,) and score the roll-out.

        Raises:
            ValueError: if ``action`` is not 50 real, finite weights in [-3, 3] rad.
        """
        w = self._check_action(action)
        out = self.sim.run(w, keep_states=True)
        self._last_states = out.frames.pop("state")[0]
        self._obs = w.reshape(-1).astype(np.float32)
        info = outcome_info(out)
        return self._obs.copy(), -info["cost"], True, False, info

    def rollout_batch(self, actions: np.ndarray) -> list[dict[str, Any]]:
        """Roll out a batch of weight vectors (B, 50) in one call; the infos, in order.

        Raises:
            ValueError: as :meth:`step`, naming the first bad roll-out and weight.
        """
        out = self.sim.run(self._check_action(actions, "actions", batch=True))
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
        self._renderer.update_scene(d, camera=self.camera)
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
