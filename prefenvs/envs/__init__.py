"""Gymnasium environments of prefenvs, registered under the ``prefenvs/`` namespace on import.

``import prefenvs`` imports this module, so ``gymnasium.make("prefenvs/<Name>-v0")`` works
after it. Each environment lives in its own module and is imported only when made.
"""

from __future__ import annotations

from gymnasium.envs.registration import register, registry

ENV_IDS: list[str] = []
"""Every id registered by prefenvs, in registration order (tests iterate over it)."""

_VECTOR_REWARD = {"disable_env_checker": True}
"""Registration of an env with a vector reward, as MO-Gymnasium's ``mo_gymnasium.make`` does:
gymnasium's passive checker would warn that the reward "must be a float" (run
``gymnasium.utils.env_checker.check_env`` on such an env to check it)."""


def _register(env_id: str, entry_point: str, **kwargs) -> None:
    if env_id not in registry:
        register(id=env_id, entry_point=entry_point, **kwargs)
    ENV_IDS.append(env_id)


# Registrations: one _register call per id (keep this list sorted by id).
_register(
    "prefenvs/CartPoleAbsorbing-v0",
    entry_point="prefenvs.envs.fixed_horizon:FixedHorizonCartPole",
    max_episode_steps=500,
    kwargs={"absorbing_steps": 25},
)
_register(
    "prefenvs/CartPoleFixedHorizon-v0",
    entry_point="prefenvs.envs.fixed_horizon:FixedHorizonCartPole",
    max_episode_steps=500,
)
_register(
    "prefenvs/CupAndBall-v0",
    entry_point="prefenvs.envs.cup_and_ball.env:CupAndBallEnv",
)
from prefenvs.envs.mo_metaworld import TASKS as _MO_METAWORLD_TASKS  # noqa: E402

for _name, _task in _MO_METAWORLD_TASKS.items():
    _register(
        f"prefenvs/{_name}",
        entry_point="prefenvs.envs.mo_metaworld:MOMetaWorldEnv",
        max_episode_steps=500,
        kwargs={"env_name": _task},
        **_VECTOR_REWARD,
    )
_register(
    "prefenvs/OptionSelection-v0",
    entry_point="prefenvs.envs.option_selection.env:OptionSelectionEnv",
    **_VECTOR_REWARD,
)
_register(
    "prefenvs/SocialNav-v0",
    entry_point="prefenvs.envs.social_nav:SocialNavEnv",
    max_episode_steps=200,
    **_VECTOR_REWARD,
)
_register(
    "prefenvs/SocialNavPaper-v0",
    entry_point="prefenvs.envs.social_nav:SocialNavEnv",
    max_episode_steps=200,
    kwargs={"objective_set": "paper"},
    **_VECTOR_REWARD,
)
