"""What a person sees of a segment: the env's own frames where it can replay one, else named plots.

A learner's segment is an array (T, obs_dim + act_dim): each step's flattened observation, then
its action (:func:`agents.common.buffers.sample_segment_pairs`). :func:`segment_dimension_names`
names those columns, so a plot says "cos θ" rather than "x0", and :class:`SegmentRenderer` is an
:data:`oracles.human.render.Renderer` that draws each step with the env's ``rgb_array``
rendering after putting the env into the state the observation describes.

Both look an env up the same three ways, first hit wins:

1. the env's own attributes (on ``env.unwrapped``): ``observation_names`` and ``action_names``
   (sequences of strings), and ``set_state_from_observation(obs, action)``; a user's env
   opts in by defining them;
2. the registries :data:`DIMENSION_NAMES` and :data:`STATE_SETTERS`, keyed by the gymnasium
   id's name without its version (``"Pendulum"`` for ``Pendulum-v1``);
3. for the names, ``x0, x1, ...`` and ``a0, a1, ...``; for frames, gymnasium's MuJoCo
   locomotion envs whose observation is ``qpos[k:]`` then ``qvel`` (k = 0, 1 or 2 leading
   positions excluded, Hopper, Walker2d, HalfCheetah, Swimmer, InvertedPendulum): the
   excluded positions are set to 0 (the camera follows the body, so a person sees the motion).

An env none of these covers is drawn as a line plot of the named columns, all clips of a query
on one y-scale (:func:`oracles.human.render.plot_clips`).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable
from typing import Any

import numpy as np

from oracles.human.render import clip_names, clips_of, plot_clips
from oracles.queries import Query

__all__ = [
    "DIMENSION_NAMES",
    "STATE_SETTERS",
    "SegmentRenderer",
    "segment_dimension_names",
    "state_setter",
]

DIMENSION_NAMES: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "Pendulum": (("cos θ", "sin θ", "θ̇ [rad/s]"), ("torque [N m]",)),
    "MountainCarContinuous": (("position [m]", "velocity [m/s]"), ("force",)),
    "InvertedPendulum": (("cart x [m]", "pole angle [rad]", "cart velocity [m/s]",
                          "pole angular velocity [rad/s]"), ("cart force",)),
}
"""Observation and action names by gymnasium id name (without ``-vN``), from each env's
documentation; add an entry (or give the env ``observation_names``) for another env."""

StateSetter = Callable[[Any, np.ndarray, np.ndarray], None]
"""``(unwrapped_env, observation, action) -> None``: put the env where ``observation`` says."""


def _set_pendulum(env: Any, obs: np.ndarray, action: np.ndarray) -> None:
    env.state = np.array([math.atan2(float(obs[1]), float(obs[0])), float(obs[2])])
    env.last_u = float(action[0]) if action.size else None  # the torque arrow


def _set_mountain_car(env: Any, obs: np.ndarray, action: np.ndarray) -> None:
    env.state = np.array([float(obs[0]), float(obs[1])])


STATE_SETTERS: dict[str, StateSetter] = {
    "Pendulum": _set_pendulum,
    "MountainCarContinuous": _set_mountain_car,
}
"""How to put an env into an observation's state, by gymnasium id name (without ``-vN``)."""


def _id_name(env: Any) -> str | None:
    spec = getattr(env, "spec", None) or getattr(getattr(env, "unwrapped", None), "spec", None)
    return getattr(spec, "name", None)


def _flat_size(space: Any) -> int:
    import gymnasium as gym

    return int(gym.spaces.flatdim(space))


def segment_dimension_names(env: Any) -> tuple[str, ...]:
    """Names of a segment's columns for ``env``: its observation's, then its action's.

    Args:
        env: a gymnasium env (wrapped or not).

    Returns:
        ``obs_dim + act_dim`` names (flattened spaces), e.g. Pendulum's ``("cos θ", "sin θ",
        "θ̇ [rad/s]", "torque [N m]")``; ``x<i>``/``a<i>`` where the env names nothing.
    """
    n_obs, n_act = _flat_size(env.observation_space), _flat_size(env.action_space)
    base = env.unwrapped
    known = DIMENSION_NAMES.get(_id_name(env) or "", ((), ()))
    obs = tuple(getattr(base, "observation_names", None) or known[0])
    act = tuple(getattr(base, "action_names", None) or known[1])
    if len(obs) != n_obs:
        obs = tuple(f"x{i}" for i in range(n_obs))
    if len(act) != n_act:
        act = tuple(f"a{i}" for i in range(n_act))
    return obs + act


def _mujoco_setter(env: Any) -> StateSetter | None:
    """The setter of a MuJoCo env whose observation is ``qpos[k:], qvel`` (k in 0..2), or None."""
    model = getattr(env, "model", None)
    if model is None or not hasattr(env, "set_state"):
        return None
    k = model.nq + model.nv - _flat_size(env.observation_space)
    if k not in (0, 1, 2):
        return None
    nq = model.nq

    def setter(base: Any, obs: np.ndarray, action: np.ndarray) -> None:
        qpos = np.concatenate([np.zeros(k), obs[: nq - k]])
        base.set_state(qpos, np.asarray(obs[nq - k:], dtype=np.float64))

    return setter


def state_setter(env: Any) -> StateSetter | None:
    """How to put ``env`` into an observation's state (see the module's lookup order), or None."""
    base = env.unwrapped
    own = getattr(base, "set_state_from_observation", None)
    if callable(own):
        return lambda _env, obs, action: own(obs, action)
    known = STATE_SETTERS.get(_id_name(env) or "")
    return known if known is not None else _mujoco_setter(base)


class SegmentRenderer:
    """A :data:`oracles.human.render.Renderer` of segments with an env's own ``rgb_array`` frames.

    For each clip (T, obs_dim + act_dim) it sets the env into each step's observed state and
    renders it: T frames, one per step. An env it cannot replay (no setter, or not made with
    ``render_mode="rgb_array"``) gets line plots of the columns named by
    :func:`segment_dimension_names`, one y-scale per query. Clips of another width are left
    out (:func:`oracles.human.render.ensure_media` then plots them unnamed).

    Args:
        env: a gymnasium env, made with ``render_mode="rgb_array"`` for frames; this renderer
            owns its state (reset once here), so give it an env of its own.
    """

    def __init__(self, env: Any):
        self.env = env
        self.names = segment_dimension_names(env)
        self.setter = state_setter(env) if getattr(env, "render_mode", None) == "rgb_array" \
            else None
        self.n_obs = _flat_size(env.observation_space)
        self.n_act = _flat_size(env.action_space)
        if self.setter is not None:
            env.reset(seed=0)
            try:  # e.g. MuJoCo without an OpenGL back end (MUJOCO_GL=egl) cannot draw
                env.render()
            except Exception as exc:  # noqa: BLE001 - any back-end failure: plots instead
                warnings.warn(f"{_id_name(env) or type(env.unwrapped).__name__} cannot render "
                              f"({type(exc).__name__}: {exc}); its clips are line plots",
                              stacklevel=2)
                self.setter = None

    @property
    def renders(self) -> bool:
        """Whether this env's frames are drawn (else every clip is left to the plots)."""
        return self.setter is not None

    def frames(self, segment: np.ndarray) -> np.ndarray:
        """Frames of one segment, shape (T, H, W, 3) uint8."""
        if self.setter is None:
            raise ValueError("this env cannot replay observations (no state setter or no "
                             "rgb_array rendering); draw its segments as plots")
        seg = np.asarray(segment, dtype=np.float64)
        if seg.ndim != 2 or seg.shape[1] != self.n_obs + self.n_act:
            raise ValueError(f"segment must have shape (T, {self.n_obs + self.n_act}) "
                             f"(observation then action), got {seg.shape}")
        base = self.env.unwrapped
        out = []
        for row in seg:
            self.setter(base, row[: self.n_obs], row[self.n_obs:])
            out.append(np.asarray(self.env.render(), dtype=np.uint8))
        return np.stack(out)

    def __call__(self, query: Query) -> dict[str, np.ndarray]:
        """Frames (or plots) of the query's clips of this env's width, by clip name."""
        arrays = clips_of(query)
        fits = tuple(name for name in clip_names(query)
                     if np.asarray(arrays[name]).shape[-1] == self.n_obs + self.n_act)
        if self.setter is None:
            return plot_clips(query, labels=self.names, names=fits) if fits else {}
        return {name: self.frames(arrays[name]) for name in fits}

    def close(self) -> None:
        """Close the env."""
        self.env.close()
