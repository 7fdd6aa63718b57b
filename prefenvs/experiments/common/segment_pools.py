"""Pools of segments from a spread of behaviours, made once from a seed and cached.

Shared by the kinds that fit rewards on fixed pools (``reward_learning``, ``mosaic_rewards``);
moved here from ``reward_learning/pools.py``, which re-exports it.

A reward-learning experiment (:mod:`prefenvs.experiments.reward_learning`) asks for feedback on
segments of a *training* pool and scores the learned reward on a disjoint *held-out* pool. Both
come from the same behaviours (:class:`BehaviourConfig`):

- ``random``: uniform random actions;
- ``sac``: SAC (``agents.common.fast_sac.FastSAC``) trained on the true reward for ``steps``
  env steps; one SAC run per task trains up to the largest ``steps`` and the pool is rolled out
  from its stochastic policy at each requested count (early to good);
- ``expert``: Meta-world's scripted policy of the task (``metaworld.policies``) with Gaussian
  action noise of standard deviation ``noise`` (a spread at no training cost).

Episodes are cut into non-overlapping windows of ``segment_len`` steps. Training and held-out
segments come from different episodes (env seeds from disjoint streams), so no transition is in
both. A pool is a dict of arrays (:data:`POOL_KEYS`) saved as ``<cache>/<key>.npz``, the key a
hash of everything that makes it (task, behaviours, sizes, seed, SAC settings); the same seed
gives the same arrays.

The true reward of some tasks is also known as a function of any transition
(:data:`TRANSITION_REWARDS`), which EPIC needs; :func:`make_pool` checks it against the rewards
the env returned.
"""

from __future__ import annotations

import hashlib
import importlib
import json
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any, Literal

import numpy as np
from pydantic import Field

from prefenvs.experiments.config import Seed, StrictModel
from prefenvs.experiments.runs import open_output

__all__ = ["BehaviourConfig", "POOL_KEYS", "PoolSettings", "TRANSITION_REWARDS", "load_pool",
           "make_env", "make_pool", "pool_key", "task_pools", "transition_reward",
           "watch_seconds"]

POOL_KEYS = ("obs", "actions", "next_obs", "rewards", "vector_rewards", "behaviour")
"""Arrays of a pool split: obs (N, T, O), actions (N, T, A), next_obs (N, T, O), rewards
(N, T) (the true scalar reward, w·r on a multi-objective task), vector_rewards (N, T, k) (k = 0
on single-objective tasks), behaviour (N,) (index into the behaviours)."""


class BehaviourConfig(StrictModel):
    """One behaviour segments are drawn from."""

    kind: Literal["random", "sac", "expert"]
    steps: int = Field(0, ge=0)
    """``sac``: env steps of SAC training on the true reward before rolling out."""
    noise: float = Field(0.0, ge=0)
    """``expert`` (and ``sac``): std of Gaussian noise added to each action, in action units
    (clipped to the action bounds)."""

    @property
    def name(self) -> str:
        """Short label, e.g. ``sac@3000`` or ``expert+0.5``."""
        if self.kind == "sac":
            return f"sac@{self.steps}" + (f"+{self.noise:g}" if self.noise else "")
        if self.kind == "expert":
            return f"expert+{self.noise:g}"
        return "random"


class PoolSettings(StrictModel):
    """Sizes of the pools and the SAC that makes the ``sac`` behaviours."""

    segments_per_behaviour: int = Field(200, ge=1)
    """Training segments of each behaviour."""
    heldout_per_behaviour: int = Field(100, ge=1)
    """Held-out segments of each behaviour."""
    segment_len: int = Field(25, ge=2)
    seed: Seed = 0
    """Seeds SAC, the env resets and the random and noisy actions."""
    sac_learning_rate: float = Field(1e-3, gt=0)
    sac_net_arch: list[int] = [64, 64]
    sac_learning_starts: int = Field(500, ge=0)
    sac_batch_size: int = Field(128, ge=1)


def make_env(env_id: str, weights: list[float] | None = None, env_kwargs: dict[str, Any] | None
             = None, env_imports: list[str] | tuple[str, ...] = ()) -> Any:
    """The task's env: ``gymnasium.make``, or w·r of a multi-objective id when ``weights``."""
    import gymnasium as gym

    import prefenvs  # noqa: F401  (registers the ids)

    for module in env_imports:
        importlib.import_module(module)
    if weights is not None:
        from prefenvs.envs.multi_objective import make_mosaic_env

        return make_mosaic_env(env_id, weights, **(env_kwargs or {}))
    return gym.make(env_id, **(env_kwargs or {}))


def watch_seconds(task: Any, T: int) -> float:
    """Seconds a person watches a segment of T steps: ``seconds_per_step`` or the env's dt.

    ``task``: a kind's task config (``env_id``, ``weights``, ``env_kwargs``, ``env_imports``,
    ``seconds_per_step``; None: the env's ``dt``, else 0.05 s).
    """
    if task.seconds_per_step is not None:
        return task.seconds_per_step * T
    env = make_env(task.env_id, task.weights, task.env_kwargs, task.env_imports)
    dt = float(getattr(env.unwrapped, "dt", 0.05) or 0.05)
    env.close()
    return dt * T



# ------------------------------------------------------------------- closed-form rewards
def _pendulum_reward(obs: np.ndarray, act: np.ndarray, next_obs: np.ndarray) -> np.ndarray:
    """Pendulum-v1: -(theta^2 + 0.1 theta_dot^2 + 0.001 u^2), theta from obs (cos, sin)."""
    theta = np.arctan2(obs[:, 1], obs[:, 0])
    u = np.clip(act[:, 0], -2.0, 2.0)
    return -(theta**2 + 0.1 * obs[:, 2] ** 2 + 0.001 * u**2)


def _reacher_reward(obs: np.ndarray, act: np.ndarray, next_obs: np.ndarray) -> np.ndarray:
    """Reacher-v5 (default weights 1, 1): -||fingertip - target|| after the step - ||a||^2."""
    return -np.linalg.norm(next_obs[:, 8:10], axis=1) - np.square(act).sum(axis=1)


TRANSITION_REWARDS: dict[str, Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]] = {
    "Pendulum-v1": _pendulum_reward,
    "Reacher-v5": _reacher_reward,
}
"""Tasks whose true reward is a known function of (s, a, s') over (N, O), (N, A), (N, O)."""


def transition_reward(env_id: str, weights: list[float] | None, env_kwargs: dict[str, Any]
                      ) -> Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray] | None:
    """The task's true reward as a function of transitions, or None where it is not known.

    Only the default reward settings are known (no ``env_kwargs`` that change the reward) and
    only for single-objective ids: Meta-world's task reward needs the simulator's state.
    """
    reward_keys = {k for k in env_kwargs if "reward" in k or "weight" in k}
    if weights is not None or reward_keys:
        return None
    return TRANSITION_REWARDS.get(env_id)


# ------------------------------------------------------------------------------ rollouts
def _expert_policy(env: Any) -> Callable[[np.ndarray], np.ndarray]:
    """Meta-world's scripted policy of the env's task, e.g. ``SawyerButtonPressV3Policy``."""
    import metaworld.policies as policies

    name = getattr(env.unwrapped, "env_name", None)
    if name is None:
        raise ValueError(f"behaviour 'expert' needs a Meta-world task (prefenvs/MO-...), got "
                         f"{env.spec.id if env.spec else env}")
    cls_name = "Sawyer" + "".join(p.capitalize() for p in name.split("-")) + "Policy"
    if not hasattr(policies, cls_name):
        raise ValueError(f"metaworld.policies has no {cls_name} for task {name!r}")
    policy = getattr(policies, cls_name)()
    return lambda obs: np.asarray(policy.get_action(obs), dtype=np.float64)


MAX_SHORT_EPISODES = 1000
"""Consecutive episodes shorter than a segment after which a pool's rollouts give up."""


def _rollouts(env: Any, policy: Callable[[np.ndarray], np.ndarray], n_segments: int, T: int,
              seeds: np.random.SeedSequence) -> dict[str, np.ndarray]:
    """Episodes of ``policy`` cut into non-overlapping windows of T steps until n_segments.

    An episode that ends (terminated or truncated) before T steps gives no window and is
    skipped, so a behaviour's pool holds only episodes that lasted at least T steps (a hopper
    that falls at once contributes nothing).

    Raises:
        RuntimeError: if :data:`MAX_SHORT_EPISODES` episodes in a row end before T steps.
    """
    parts: dict[str, list[np.ndarray]] = {k: [] for k in POOL_KEYS[:-1]}
    have, short = 0, 0
    while have < n_segments:
        (child,) = seeds.spawn(1)
        obs, _ = env.reset(seed=int(child.generate_state(1)[0]))
        ep: dict[str, list[Any]] = {k: [] for k in parts}
        done = False
        while not done:
            act = policy(obs)
            nxt, reward, term, trunc, info = env.step(act)
            vec = np.asarray(info.get("vector_reward", np.zeros(0)), dtype=np.float64)
            for key, value in zip(parts, (obs, act, nxt, float(reward), vec), strict=True):
                ep[key].append(value)
            obs, done = nxt, term or trunc
        cut = (len(ep["obs"]) // T) * T
        if cut == 0:
            short += 1
            if short >= MAX_SHORT_EPISODES:
                raise RuntimeError(
                    f"{short} episodes in a row ended before segment_len {T} steps (the last "
                    f"after {len(ep['obs'])}): lower pool.segment_len or change the behaviour")
            continue
        short = 0
        for key in parts:
            arr = np.asarray(ep[key][:cut], dtype=np.float64)
            parts[key].append(arr.reshape(cut // T, T, *arr.shape[1:]))
        have += cut // T
    return {k: np.concatenate(v)[:n_segments] for k, v in parts.items()}


def _noisy(policy: Callable[[np.ndarray], np.ndarray], noise: float, space: Any,
           rng: np.random.Generator) -> Callable[[np.ndarray], np.ndarray]:
    low, high = np.asarray(space.low, float), np.asarray(space.high, float)

    def act(obs: np.ndarray) -> np.ndarray:
        a = np.asarray(policy(obs), dtype=np.float64)
        if noise > 0:
            a = a + noise * rng.normal(size=a.shape)
        return np.clip(a, low, high).astype(space.dtype)

    return act


def pool_key(task: dict[str, Any], behaviours: list[BehaviourConfig], settings: PoolSettings
             ) -> str:
    """Cache key: a hash of everything that makes the pool (and of the format version)."""
    blob = json.dumps({"v": 1, "task": task, "behaviours": [b.model_dump() for b in behaviours],
                       "settings": settings.model_dump()}, sort_keys=True)
    name = str(task.get("env_id", "task")).replace("/", "_")
    return f"{name}-{hashlib.sha256(blob.encode()).hexdigest()[:16]}"


def make_pool(env_id: str, behaviours: list[BehaviourConfig], settings: PoolSettings, *,
              weights: list[float] | None = None, env_kwargs: dict[str, Any] | None = None,
              env_imports: list[str] | tuple[str, ...] = ()
              ) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """Roll out every behaviour: ``(train, heldout)`` pools (dicts of :data:`POOL_KEYS`).

    Raises:
        ValueError: for no behaviours, an ``expert`` on a task without a scripted policy, or a
            closed-form reward (:data:`TRANSITION_REWARDS`) that disagrees with the env's.
    """
    if not behaviours:
        raise ValueError("a pool needs at least one behaviour")
    env_kwargs = dict(env_kwargs or {})
    root = np.random.SeedSequence(settings.seed)
    train_seeds, held_seeds, sac_seed, noise_seed = root.spawn(4)
    env = make_env(env_id, weights, env_kwargs, env_imports)
    space = env.action_space
    rng = np.random.default_rng(noise_seed)
    T = settings.segment_len
    splits: dict[str, list[dict[str, np.ndarray]]] = {"train": [], "heldout": []}
    sac_model, sac_done = None, 0
    order = sorted(range(len(behaviours)), key=lambda i: (behaviours[i].kind != "sac",
                                                          behaviours[i].steps))
    made: dict[int, tuple[dict[str, np.ndarray], dict[str, np.ndarray]]] = {}
    tr_children = train_seeds.spawn(len(behaviours))
    ho_children = held_seeds.spawn(len(behaviours))
    for i in order:
        b = behaviours[i]
        if b.kind == "random":
            base: Callable[[np.ndarray], np.ndarray] = lambda obs: rng.uniform(  # noqa: E731
                space.low, space.high)
        elif b.kind == "expert":
            base = _expert_policy(env)
        else:
            if sac_model is None:
                sac_model = _sac(env_id, weights, env_kwargs, env_imports, settings,
                                 int(sac_seed.generate_state(1)[0]))
            if b.steps > sac_done:
                sac_model.learn(b.steps - sac_done, reset_num_timesteps=sac_done == 0)
                sac_done = b.steps
            model = sac_model
            base = lambda obs, m=model: m.predict(obs, deterministic=False)[0]  # noqa: E731
        policy = _noisy(base, b.noise, space, rng)
        tr = _rollouts(env, policy, settings.segments_per_behaviour, T, tr_children[i])
        ho = _rollouts(env, policy, settings.heldout_per_behaviour, T, ho_children[i])
        made[i] = (tr, ho)
    env.close()
    for i in range(len(behaviours)):
        for split, part in zip(("train", "heldout"), made[i], strict=True):
            splits[split].append({**part, "behaviour": np.full(len(part["obs"]), i)})
    out = tuple({k: np.concatenate([p[k] for p in splits[s]]) for k in POOL_KEYS}
                for s in ("train", "heldout"))
    fn = transition_reward(env_id, weights, env_kwargs)
    if fn is not None:
        for pool in out:
            flat = [pool[k].reshape(-1, pool[k].shape[-1]) for k in ("obs", "actions", "next_obs")]
            err = np.abs(fn(*flat) - pool["rewards"].ravel()).max()
            if err > 1e-4:
                raise ValueError(f"the closed-form reward of {env_id} differs from the env's by "
                                 f"{err:.3g}; TRANSITION_REWARDS is out of date")
    return out[0], out[1]


def _sac(env_id: str, weights: list[float] | None, env_kwargs: dict[str, Any],
         env_imports: list[str] | tuple[str, ...], settings: PoolSettings, seed: int) -> Any:
    from stable_baselines3.common.logger import Logger

    from agents.common.fast_sac import FastSAC

    env = make_env(env_id, weights, env_kwargs, env_imports)
    env.reset(seed=seed)
    model = FastSAC("MlpPolicy", env, learning_rate=settings.sac_learning_rate,
                    learning_starts=settings.sac_learning_starts,
                    batch_size=settings.sac_batch_size, buffer_size=100_000,
                    policy_kwargs={"net_arch": list(settings.sac_net_arch)}, seed=seed,
                    device="cpu", verbose=0)
    model.set_logger(Logger(folder=None, output_formats=[]))  # no SB3-<date> folder in /tmp
    return model


def task_pools(cache_dir: str | Path, tasks: Sequence[Any], settings: PoolSettings,
               pool_seeds: Sequence[int]
               ) -> Iterator[tuple[int, Any, int, dict[str, np.ndarray], Path]]:
    """Every task's training pool at every pool seed, made (and cached) on first use.

    ``tasks``: a kind's task configs (``env_id``, ``behaviours``, ``weights``, ``env_kwargs``,
    ``env_imports``). Yields ``(task index, task, pool seed, training pool, path of its .npz)``,
    tasks outermost, in the order the kinds have always made them.
    """
    for ti, task in enumerate(tasks):
        for pool_seed in pool_seeds:
            train, _, path = load_pool(cache_dir, task.env_id, task.behaviours,
                                       settings.model_copy(update={"seed": pool_seed}),
                                       weights=task.weights, env_kwargs=task.env_kwargs,
                                       env_imports=task.env_imports)
            yield ti, task, pool_seed, train, path


def load_pool(cache_dir: str | Path, env_id: str, behaviours: list[BehaviourConfig],
              settings: PoolSettings, *, weights: list[float] | None = None,
              env_kwargs: dict[str, Any] | None = None,
              env_imports: list[str] | tuple[str, ...] = ()
              ) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray], Path]:
    """The cached pools of this task and settings, made (and saved) on first use.

    Returns:
        ``(train, heldout, path of the .npz)``.
    """
    task = {"env_id": env_id, "weights": weights, "env_kwargs": env_kwargs or {},
            "env_imports": list(env_imports)}
    path = Path(cache_dir) / f"{pool_key(task, behaviours, settings)}.npz"
    if not path.is_file():
        train, held = make_pool(env_id, behaviours, settings, weights=weights,
                                env_kwargs=env_kwargs, env_imports=env_imports)
        with open_output(path, "wb") as fh:  # whole or absent: a crash leaves no half pool
            np.savez_compressed(fh, **{f"train_{k}": v for k, v in train.items()},
                                **{f"heldout_{k}": v for k, v in held.items()})
    with np.load(path) as data:
        train = {k: data[f"train_{k}"] for k in POOL_KEYS}
        held = {k: data[f"heldout_{k}"] for k in POOL_KEYS}
    return train, held, path

