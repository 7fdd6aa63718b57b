"""A social-navigation corridor (numpy): a robot drives to a star past walking people.

Like the user study of MOSAIC: a straight corridor with walls on both sides, a robot that
starts at the left end, a goal star near the right end, and people walking towards the robot
along the corridor with a slight sway. Everything is plain numpy (thousands of steps per
second) and the frame is drawn with numpy, so people can watch segments to compare them.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from prefenvs.envs.actions import box_action, reset_options

OBJECTIVES: tuple[str, ...] = ("task", "goal", "humans", "speed", "walls")
"""The five objectives, in the order of the vector reward (``objective_set="extended"``)."""

PAPER_OBJECTIVES: tuple[str, ...] = ("goal", "humans", "speed", "walls")
"""MOSAIC's four SocialNav features (Sec. V: distance to the goal, proximity to humans, the
robot's speed, distance to walls), ``objective_set="paper"`` (id ``prefenvs/SocialNavPaper-v0``)."""

OBJECTIVE_SETS: dict[str, tuple[str, ...]] = {"extended": OBJECTIVES, "paper": PAPER_OBJECTIVES}
"""The selectable objective sets. "extended" (``prefenvs/SocialNav-v0``) adds "task" to the
paper's four, a departure: a sparse success bonus (10 on reaching the star) that "goal"'s dense
distance does not give."""

HUMAN_CAP = 2.0
"""Distances to people beyond this [m] count as this much (far enough is far enough)."""
WALL_CAP = 1.0
"""Distances to walls beyond this [m] count as this much."""


class SocialNavEnv(gym.Env):
    """Drive a point robot along a corridor to a goal star past walking people.

    ## Observation Space
    Box(-(length + 1), length + 1, (6 + 4 * n_humans,), float32): robot position x, y [m]
    (corridor frame, x along the corridor from 0 to ``length``, y across from 0 to
    ``width``), robot velocity [m/s], goal position relative to the robot [m], then per
    person the position relative to the robot [m] and the velocity [m/s].

    ## Action Space
    Box(-1, 1, (2,), float32): commanded velocity as a fraction of ``max_speed`` per axis; the
    robot's speed is capped at ``max_speed``. Finite values outside [-1, 1] are clipped; NaN or
    inf (it would poison the rest of the episode), anything but 2 real numbers (complex, text,
    None) and ``reset`` options (it takes none) raise ValueError.

    ## Rewards
    A vector of shape (5,), float64, one entry per :data:`OBJECTIVES` (higher = more of it); with
    ``objective_set="paper"`` shape (4,), the paper's :data:`PAPER_OBJECTIVES` (no "task"):

    - task: 10 on reaching the goal, else the progress towards it this step [m] (in [-0.5, 10]).
    - goal: minus the distance to the goal [m] (in [-hypot(length, width), 0]).
    - humans: distance to the nearest person, capped at :data:`HUMAN_CAP` [m].
    - speed: the robot's speed [m/s] (in [0, max_speed]); whether faster is better is the
      teacher's business (a hidden weight may be negative).
    - walls: distance to the nearer wall, capped at :data:`WALL_CAP` [m].

    ``info["vector_reward"]`` holds the same vector and ``info["true_reward"]`` the task entry.

    ## Episode End
    Terminated when the robot is within ``goal_radius`` of the goal; truncated after
    ``max_episode_steps`` (registered with 200 steps of ``dt`` = 0.1 s).

    ## Arguments
    length, width: corridor size [m]; n_humans: walking people; max_speed [m/s]; dt [s];
    render_mode: None or "rgb_array" (frames of shape (height, width_px, 3), uint8);
    objective_set: a key of :data:`OBJECTIVE_SETS` ("extended", default of
    ``prefenvs/SocialNav-v0``, or "paper").
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(
        self,
        render_mode: str | None = None,
        *,
        length: float = 10.0,
        width: float = 3.0,
        n_humans: int = 3,
        max_speed: float = 1.5,
        dt: float = 0.1,
        goal_radius: float = 0.4,
        max_episode_steps: int = 200,
        pixels_per_metre: int = 32,
        objective_set: str = "extended",
    ) -> None:
        if objective_set not in OBJECTIVE_SETS:
            raise ValueError(f"objective_set must be one of {sorted(OBJECTIVE_SETS)}, got "
                             f"{objective_set!r}")
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        if not (length > 2.0 and width > 1.0):
            raise ValueError(f"length and width must exceed 2 m and 1 m, got {length}, {width}")
        if n_humans < 0:
            raise ValueError(f"n_humans must be >= 0, got {n_humans}")
        if not (max_speed > 0 and dt > 0):
            raise ValueError(f"max_speed and dt must be > 0, got {max_speed}, {dt}")
        self.render_mode = render_mode
        self.length, self.width = float(length), float(width)
        self.n_humans = int(n_humans)
        self.max_speed, self.dt = float(max_speed), float(dt)
        self.goal_radius = float(goal_radius)
        self.max_episode_steps = int(max_episode_steps)
        self.ppm = int(pixels_per_metre)
        n_obs = 6 + 4 * self.n_humans
        bound = self.length + 1.0  # positions, offsets [m] and velocities [m/s] all fit
        self.observation_space = spaces.Box(-bound, bound, (n_obs,), np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, (2,), np.float32)
        diag = float(np.hypot(self.length, self.width))
        self.objectives = OBJECTIVE_SETS[objective_set]
        self._columns = [OBJECTIVES.index(o) for o in self.objectives]
        self.reward_space = spaces.Box(
            low=np.array([-self.max_speed * self.dt, -diag, 0.0, 0.0, 0.0])[self._columns],
            high=np.array([10.0, 0.0, HUMAN_CAP, self.max_speed, WALL_CAP])[self._columns],
            dtype=np.float64,
        )
        self.reward_dim = len(self.objectives)
        self._pos = np.zeros(2)
        self._vel = np.zeros(2)
        self._goal = np.zeros(2)
        self._hpos = np.zeros((self.n_humans, 2))
        self._hvel = np.zeros((self.n_humans, 2))
        self._hphase = np.zeros(self.n_humans)
        self._t = 0

    # ------------------------------------------------------------------ dynamics
    def _spawn_humans(self, idx: np.ndarray, x: np.ndarray) -> None:
        rng = self.np_random
        n = len(idx)
        self._hpos[idx, 0] = x
        self._hpos[idx, 1] = rng.uniform(0.4, self.width - 0.4, n)
        self._hvel[idx, 0] = -rng.uniform(0.5, 1.2, n)
        self._hvel[idx, 1] = 0.0
        self._hphase[idx] = rng.uniform(0, 2 * np.pi, n)

    def _move_humans(self) -> None:
        self._hphase += self.dt * 1.5
        self._hvel[:, 1] = 0.3 * np.cos(self._hphase)
        self._hpos += self._hvel * self.dt
        self._hpos[:, 1] = np.clip(self._hpos[:, 1], 0.25, self.width - 0.25)
        gone = np.flatnonzero(self._hpos[:, 0] < -0.5)
        if len(gone):
            self._spawn_humans(gone, np.full(len(gone), self.length + 0.5))

    def _obs(self) -> np.ndarray:
        parts = [self._pos, self._vel, self._goal - self._pos]
        for i in range(self.n_humans):
            parts += [self._hpos[i] - self._pos, self._hvel[i]]
        return np.concatenate(parts).astype(np.float32)

    def _features(self) -> tuple[float, float, float, float]:
        goal = -float(np.linalg.norm(self._goal - self._pos))
        if self.n_humans:
            humans = float(np.linalg.norm(self._hpos - self._pos, axis=1).min())
        else:
            humans = HUMAN_CAP
        speed = float(np.linalg.norm(self._vel))
        walls = float(min(self._pos[1], self.width - self._pos[1]))
        return goal, min(humans, HUMAN_CAP), min(speed, self.max_speed), min(walls, WALL_CAP)

    def _info(self) -> dict[str, Any]:
        return {"goal": self._goal.copy(), "humans": self._hpos.copy()}

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Place the robot at the left end, the star near the right end and the people.

        Raises:
            ValueError: ``options`` is not None or an empty dict (the env takes none).
        """
        reset_options(options, (), "SocialNav-v0")
        super().reset(seed=seed)
        rng = self.np_random
        self._pos = np.array([0.5, rng.uniform(0.5, self.width - 0.5)])
        self._vel = np.zeros(2)
        self._goal = np.array([self.length - 0.7, rng.uniform(0.5, self.width - 0.5)])
        idx = np.arange(self.n_humans)
        self._spawn_humans(idx, rng.uniform(0.35, 1.0, self.n_humans) * self.length)
        self._t = 0
        return self._obs(), self._info()

    def step(
        self, action: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, bool, bool, dict[str, Any]]:
        """Move the robot by the commanded velocity, then the people; return the vector reward.

        Raises:
            ValueError: if ``action`` is not 2 real numbers or holds NaN/inf (finite values outside
                [-1, 1] are clipped, and the observed velocity is the clipped one).
        """
        a = np.clip(box_action(action, (2,), "SocialNav"), -1.0, 1.0)
        vel = a * self.max_speed
        speed = float(np.linalg.norm(vel))
        if speed > self.max_speed:
            vel *= self.max_speed / speed
        before = float(np.linalg.norm(self._goal - self._pos))
        new = self._pos + vel * self.dt
        new = np.clip(new, [0.0, 0.0], [self.length, self.width])
        self._vel = (new - self._pos) / self.dt
        self._pos = new
        self._move_humans()
        self._t += 1
        goal, humans, speed, walls = self._features()
        reached = -goal <= self.goal_radius
        task = 10.0 if reached else before + goal
        vec = np.array([task, goal, humans, speed, walls], dtype=np.float64)[self._columns]
        info = self._info()
        info["vector_reward"] = vec
        info["true_reward"] = float(task)
        truncated = (not reached) and self._t >= self.max_episode_steps
        return self._obs(), vec, bool(reached), bool(truncated), info

    # ------------------------------------------------------------------ rendering
    def render(self) -> np.ndarray | None:
        """Draw the corridor from above: shape (width * ppm + 2 * wall, length * ppm, 3) uint8."""
        if self.render_mode is None:
            return None
        ppm, wall = self.ppm, max(2, self.ppm // 4)
        h, w = int(round(self.width * ppm)) + 2 * wall, int(round(self.length * ppm))
        img = np.full((h, w, 3), 235, dtype=np.uint8)
        img[:wall], img[-wall:] = 90, 90
        yy, xx = np.mgrid[0:h, 0:w]

        def to_px(p: np.ndarray) -> tuple[float, float]:
            return p[0] * ppm, h - wall - p[1] * ppm  # y up in the world, down in the image

        def disc(p: np.ndarray, r: float, color: tuple[int, int, int]) -> None:
            cx, cy = to_px(p)
            img[(xx - cx) ** 2 + (yy - cy) ** 2 <= (r * ppm) ** 2] = color

        # the goal star: a five-pointed star as a polar inequality
        cx, cy = to_px(self._goal)
        ang = np.arctan2(yy - cy, xx - cx)
        rad = np.hypot(xx - cx, yy - cy)
        star_r = 0.3 * ppm * (0.55 + 0.45 * np.cos(5 * (ang + np.pi / 2)))
        img[rad <= star_r] = (240, 190, 0)
        for p in self._hpos:
            disc(p, 0.25, (40, 90, 200))
        disc(self._pos, 0.22, (200, 40, 40))
        head = self._pos + 0.15 * (self._vel / max(np.linalg.norm(self._vel), 1e-9))
        disc(head, 0.07, (255, 255, 255))
        return img
