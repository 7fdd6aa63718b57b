"""Multi-objective Meta-world v3 tasks: [task reward, closeness, avoid-left] as a vector reward.

The MOSAIC paper trains on Meta-world tasks with three objectives but defines only the first
(the task's own reward). We define the other two from the observation, where obs[0:3] is the
hand (end-effector) position and obs[4:7] the object's position, both in metres in the world
frame (x to the robot's right, y away from the robot base towards the table's far edge, z up):

- **task**: Meta-world's own dense reward (reward function v2), in [0, 10].
- **closeness**: ``-||hand - object||`` in metres, in [-MAX_DIST, 0]; higher is closer.
- **avoid-left**: ``-max(0, plane_x - hand_x)`` in metres, in [-MAX_LEFT, 0]. The plane is
  vertical, parallel to the y-z plane, at ``plane_x = object_x0 - left_margin`` where
  ``object_x0`` is the object's x position at reset (so it moves with the random variant).
  "Left" is the -x side as seen by a viewer standing behind the robot base and looking along
  +y (the robot's own view, and the view of Meta-world's ``behindGripper`` camera); it is the
  *right* side of the image of the ``corner`` camera, which faces the robot. The hand is
  penalized by how far (metres) it passes the plane on that side; 0 while it stays right of it.

Resets draw one of Meta-world's 50 MT1 variants (object and goal positions) with the env's
``np_random``, so ``reset(seed=s)`` reproduces the variant and the whole episode; pass
``options={"task_index": i}`` to pick variant ``i`` or construct with ``task_index=i`` to fix it.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from oracles.errors import PrefenvsError
from prefenvs.envs.actions import box_action, reset_options

OBJECTIVES: tuple[str, ...] = ("task", "closeness", "avoid_left")
"""Names of the three objectives, in the order of the vector reward."""

TASKS: dict[str, str] = {
    "MO-ButtonPress-v0": "button-press-v3",
    "MO-ButtonPressWall-v0": "button-press-wall-v3",
    "MO-DrawerClose-v0": "drawer-close-v3",
    "MO-WindowOpen-v0": "window-open-v3",
}
"""prefenvs id (without the ``prefenvs/`` namespace) -> Meta-world v3 task name."""

MAX_DIST = 2.0
"""Bound of the closeness objective [m] (the workspace diagonal is about 1.4 m)."""
MAX_LEFT = 1.2
"""Bound of the avoid-left penalty [m] (the hand's x range is [-0.525, 0.525])."""


class MetaWorldError(PrefenvsError, ValueError):
    """A Meta-world task name or variant index is invalid."""


class MOMetaWorldEnv(gym.Env):
    """A Meta-world v3 task with a vector reward [task, closeness, avoid-left].

    ## Observation Space
    Meta-world's Box of shape (39,), float64: hand xyz [m] (0:3), gripper opening (3), object
    position [m] (4:7) and quaternion (7:11), a second object (11:18), the same 18 values of
    the previous step (18:36) and the goal (36:39; zero, since MT1 hides it). Reset
    observations are clipped to the space as step observations are.

    ## Action Space
    Box(-1, 1, (4,), float32): hand displacement (x, y, z) and gripper effort. An action
    outside the box, of another size, complex, NaN or inf, or anything but real numbers (text,
    None) is refused with a ValueError (not clipped).

    ## Rewards
    Vector of shape (3,), float64: see the module docstring. ``info["vector_reward"]`` holds
    the same vector (MO-Gymnasium's convention) and ``info["true_reward"]`` the task reward.

    ## Episode End
    Truncated after ``max_episode_steps`` (default 500, Meta-world's path length); never
    terminated (Meta-world does not end on success; ``info["success"]`` says when it happens).

    ## Arguments
    env_name: Meta-world v3 task name, e.g. "button-press-v3".
    task_index: fix the MT1 variant (0..49); None draws one per reset.
    left_margin: distance [m] of the avoid-left plane to the left of the object's start.
    render_mode: None or "rgb_array" (needs MuJoCo offscreen rendering, e.g. MUJOCO_GL=egl).
    camera_name, width, height: passed to Meta-world's renderer (pixels).
    task_seed: seed of Meta-world's MT1 variant list (the 50 variants themselves).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 80}

    def __init__(
        self,
        env_name: str = "button-press-v3",
        *,
        task_index: int | None = None,
        left_margin: float = 0.05,
        max_episode_steps: int = 500,
        render_mode: str | None = None,
        camera_name: str = "corner",
        width: int = 240,
        height: int = 240,
        task_seed: int = 0,
    ) -> None:
        import metaworld  # slow import, only when made

        envs = metaworld.env_dict.ALL_V3_ENVIRONMENTS
        if env_name not in envs:
            raise MetaWorldError(
                f"env_name must be a Meta-world v3 task such as 'button-press-v3', got "
                f"{env_name!r}"
            )
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        if not 1 <= max_episode_steps <= 500:
            raise ValueError(f"max_episode_steps must be in [1, 500], got {max_episode_steps}")
        self._tasks = list(metaworld.MT1(env_name, seed=task_seed).train_tasks)
        if task_index is not None and not 0 <= task_index < len(self._tasks):
            raise MetaWorldError(
                f"task_index must be in [0, {len(self._tasks) - 1}] or None, got {task_index}"
            )
        self.env_name = env_name
        self.task_index = task_index
        self.left_margin = float(left_margin)
        self.max_episode_steps = int(max_episode_steps)
        self.render_mode = render_mode
        self._sim = envs[env_name](
            render_mode=render_mode, camera_name=camera_name, width=width, height=height
        )
        self._sim.set_task(self._tasks[0])
        box = self._sim.sawyer_observation_space
        self.observation_space = spaces.Box(box.low, box.high, dtype=np.float64)
        self.action_space = spaces.Box(-1.0, 1.0, (4,), np.float32)
        self.reward_space = spaces.Box(
            low=np.array([0.0, -MAX_DIST, -MAX_LEFT]),
            high=np.array([10.0, 0.0, 0.0]),
            dtype=np.float64,
        )
        self.reward_dim = 3
        self.objectives = OBJECTIVES
        self._plane_x = 0.0
        self._t = 0

    def _vector(self, obs: np.ndarray, task_reward: float) -> np.ndarray:
        hand, obj = obs[0:3], obs[4:7]
        closeness = -min(float(np.linalg.norm(hand - obj)), MAX_DIST)
        avoid_left = -min(max(0.0, self._plane_x - float(hand[0])), MAX_LEFT)
        return np.array([float(np.clip(task_reward, 0.0, 10.0)), closeness, avoid_left])

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Draw a variant (or take ``options["task_index"]``) and reset the simulation.

        Raises:
            ValueError: ``options`` is not a dict, holds a key other than ``task_index``, or
                a ``task_index`` that is not an integer in [0, 49] (:class:`MetaWorldError`).
        """
        opts = reset_options(options, ("task_index",), self.env_name)
        super().reset(seed=seed)
        index = opts.get("task_index", self.task_index)
        if index is None:
            index = int(self.np_random.integers(len(self._tasks)))
        elif isinstance(index, (bool, np.bool_)) or not isinstance(index, (int, np.integer)):
            raise MetaWorldError(f"options['task_index'] must be an integer in "
                                 f"[0, {len(self._tasks) - 1}], got {index!r}")
        elif not 0 <= int(index) < len(self._tasks):
            raise MetaWorldError(
                f"options['task_index'] must be in [0, {len(self._tasks) - 1}], got {index}"
            )
        self._sim.set_task(self._tasks[int(index)])
        obs, _ = self._sim.reset()
        box = self.observation_space
        obs = np.clip(obs, box.low, box.high).astype(np.float64)
        self._plane_x = float(obs[4]) - self.left_margin
        self._t = 0
        return obs, {"task_index": int(index), "plane_x": self._plane_x}

    def step(
        self, action: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, bool, bool, dict[str, Any]]:
        """Step the simulation; the reward is the vector [task, closeness, avoid-left].

        Raises:
            ValueError: if ``action`` is not 4 real numbers, holds NaN/inf or a value outside
                the action space [-1, 1] (refused, not clipped: Meta-world would clip it).
        """
        a = box_action(action, (4,), self.env_name, bounds=(-1.0, 1.0))
        obs, reward, _, _, info = self._sim.step(a.astype(np.float32))
        self._t += 1
        vec = self._vector(obs, float(reward))
        info = dict(info)
        info["vector_reward"] = vec
        info["true_reward"] = float(vec[0])
        return obs, vec, False, self._t >= self.max_episode_steps, info

    def render(self) -> np.ndarray | None:
        """Return an RGB frame, shape (height, width, 3) uint8, upright; None without a mode."""
        if self.render_mode is None:
            return None
        frame = self._sim.render()
        return np.ascontiguousarray(frame[::-1]) if frame is not None else None

    def close(self) -> None:
        """Release the MuJoCo renderer."""
        self._sim.close()
