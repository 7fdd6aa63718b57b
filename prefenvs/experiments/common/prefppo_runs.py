"""PrefPPO as the learner of the ``pebble`` and ``feedback_kinds`` experiment kinds.

``learner: prefppo`` in either config trains :class:`agents.PrefPPO` (the PPO settings of
:class:`~prefenvs.experiments.common.settings.PpoSettings`, the feedback settings of the ``pebble``
section) where PEBBLE would be trained; the true-reward baseline is then SB3's PPO with the same
settings. These helpers build both.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

__all__ = ["make_vec", "prefppo_builder", "ppo_kwargs", "train_ppo_baseline"]


def ppo_kwargs(ppo: Any, seed: int, verbose: int, device: str) -> dict[str, Any]:
    """SB3 PPO keyword arguments of a :class:`~prefenvs.experiments.common.settings.PpoSettings`."""
    settings = ppo.model_dump()
    net_arch = settings.pop("net_arch")
    for own in ("n_envs", "unsup_n_epochs", "segment_buffer_size"):
        settings.pop(own)
    if settings.pop("linear_decay"):
        from stable_baselines3.common.utils import LinearSchedule

        for name in ("learning_rate", "clip_range"):
            settings[name] = LinearSchedule(settings[name], 0.0, 1.0)
    return {**settings, "policy_kwargs": {"net_arch": net_arch}, "seed": seed,
            "verbose": max(0, verbose - 1), "device": device}


def make_vec(make_env: Callable[[], Any], n_envs: int, seed: int) -> Any:
    """A VecEnv of ``n_envs`` Monitor-wrapped copies of ``make_env()`` (SB3's make_vec_env)."""
    from stable_baselines3.common.env_util import make_vec_env

    return make_vec_env(make_env, n_envs=n_envs, seed=seed)


SAC_ONLY_SETTINGS = ("query_episodes", "intrinsic_input", "reset_update")
"""Keys of the ``pebble`` section that only PEBBLE's SAC schedule has (B-Pref's replay query
pool, the entropy input of SAC pre-training, the gradient steps after the critic reset): PrefPPO
has its own segment buffer, pre-training and value-function reset, so they are left out."""


def prefppo_builder(ppo: Any, feedback: dict[str, Any], make_env: Callable[[], Any],
                    teacher: Any, seed: int, verbose: int, device: str
                    ) -> tuple[Any, Any, Callable[[], Any]]:
    """``(PrefPPO, vec_env, build)`` for :func:`~prefenvs.experiments.checkpoints.start_or_resume`.

    Args:
        ppo: the run's :class:`~prefenvs.experiments.common.settings.PpoSettings`.
        feedback: PrefPPO's feedback arguments (the ``pebble`` section, possibly with a
            budget's ``max_feedback`` and ``reward_batch`` and a ``feedback_kind``).
        make_env: makes one env of the task.
        teacher: the (recording) teacher.
        seed: the run's seed (PPO's and the envs').
        verbose: 0 silent, 2 also the rounds.
        device: torch device of the policy and the ensemble.
    """
    from agents.prefppo import PrefPPO

    env = make_vec(make_env, ppo.n_envs, seed)
    own = {"unsup_n_epochs": ppo.unsup_n_epochs, "segment_buffer_size": ppo.segment_buffer_size}
    shared = {k: v for k, v in feedback.items() if k not in SAC_ONLY_SETTINGS}
    kwargs = {**shared, **own, **ppo_kwargs(ppo, seed, verbose, device)}
    return PrefPPO, env, lambda: PrefPPO("MlpPolicy", env, teacher, **kwargs)


def train_ppo_baseline(ppo: Any, make_env: Callable[[], Any], total_timesteps: int, seed: int,
                       verbose: int, device: str, callback: Any = None,
                       logger: Any = None) -> tuple[Any, float]:
    """SB3's PPO with the run's PPO settings on the true reward; ``(model, seconds)``.

    Not checkpointed (PPO keeps no replay buffer; a crashed baseline starts again).
    """
    from stable_baselines3 import PPO

    model = PPO("MlpPolicy", make_vec(make_env, ppo.n_envs, seed),
                **ppo_kwargs(ppo, seed, verbose, device))
    if logger is not None:  # an SB3 Logger (e.g. pebble's run_logger)
        model.set_logger(logger)
    start = time.perf_counter()
    model.learn(total_timesteps, callback=callback)
    return model, time.perf_counter() - start
