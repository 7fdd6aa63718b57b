"""B-Pref's SAC on stable-baselines3: its actor's log-std squashing and its hyper-parameters.

PEBBLE's published runs (B-Pref, ``rll-research/BPref``: ``agent/sac.py``, ``agent/actor.py``,
``config/agent/sac.yaml`` and the ``scripts/<task>/.../run_PEBBLE.sh`` lines) use a SAC that
differs from SB3's defaults. What can be set through SB3 and :class:`FastSAC` is set by
:func:`bpref_sac_kwargs`; the actor's log-std bounds need a policy, :class:`BPrefSACPolicy`.

- **Log-std.** B-Pref squashes the actor's raw log-std with tanh into ``[-5, 2]``:
  ``log_std = lo + (hi - lo) (tanh(x) + 1) / 2``. SB3 clamps it to ``[-20, 2]``.
- **Temperature.** Initial α = 0.1 (SB3: 1.0), its own Adam learning rate 1e-4 (SB3: the
  policy's), target entropy -|A| (the same).
- **Target network.** Soft update with τ = 0.005 every 2 gradient steps (SB3: every step).
- **Per task** (:data:`BPREF_SAC`): actor and critic learning rate, batch size and network.

Differences that remain (listed in ``docs/learners.md``): SB3's order of the updates (α first,
then critic, then actor; B-Pref: critic, actor, α), SB3's α loss on log α (B-Pref's on α, so its
gradient is α times SB3's), B-Pref's separate actor/critic Adam betas (both SB3's defaults
here), and B-Pref's critic hidden layers, which are SB3's ``net_arch`` here too.
"""

from __future__ import annotations

from typing import Any

import torch as th
from stable_baselines3.sac.policies import Actor, SACPolicy

__all__ = ["BPREF_LOG_STD_BOUNDS", "BPREF_SAC", "BPrefSACPolicy", "TanhLogStdActor",
           "bpref_sac_kwargs"]

BPREF_LOG_STD_BOUNDS: tuple[float, float] = (-5.0, 2.0)
"""B-Pref's ``diag_gaussian_actor.log_std_bounds``."""

_COMMON: dict[str, Any] = {
    "ent_coef": "auto_0.1",       # init_temperature 0.1, learnable
    "ent_coef_lr": 1e-4,          # alpha_lr
    "target_update_interval": 2,  # critic_target_update_frequency
    "tau": 0.005,                 # critic_tau
    "gamma": 0.99,                # discount
    "learning_starts": 1000,      # num_seed_steps
}
BPREF_SAC: dict[str, dict[str, Any]] = {
    # Meta-world: config/agent/sac_metaworld.yaml + every Meta-world run_PEBBLE.sh line
    "metaworld": {**_COMMON, "learning_rate": 3e-4, "batch_size": 512,
                  "net_arch": [256, 256, 256]},
    # DeepMind Control: config/agent/sac.yaml; the scripts set the learning rates per task
    "walker_walk": {**_COMMON, "learning_rate": 5e-4, "batch_size": 1024,
                    "net_arch": [1024, 1024]},
    "quadruped_walk": {**_COMMON, "learning_rate": 1e-4, "batch_size": 1024,
                       "net_arch": [1024, 1024]},
}
"""B-Pref's SAC per suite or task: SB3/:class:`FastSAC` keyword arguments (``net_arch`` goes
into ``policy_kwargs``). Meta-world's tasks (button-press, sweep-into) share one line."""


class TanhLogStdActor(Actor):
    """SB3's SAC actor with B-Pref's log-std: tanh-squashed into ``log_std_bounds``.

    Args:
        log_std_bounds: (low, high) of the log standard deviation (default (-5, 2), B-Pref's).
        *args, **kwargs: those of :class:`stable_baselines3.sac.policies.Actor`.
    """

    def __init__(self, *args: Any, log_std_bounds: tuple[float, float] = BPREF_LOG_STD_BOUNDS,
                 **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        lo, hi = (float(b) for b in log_std_bounds)
        if not lo < hi:
            raise ValueError(f"log_std_bounds must be (low, high) with low < high, got "
                             f"{log_std_bounds}")
        if self.use_sde:
            raise ValueError("TanhLogStdActor has no gSDE variant (use_sde=False)")
        self.log_std_bounds = (lo, hi)

    def get_action_dist_params(self, obs: Any) -> tuple[th.Tensor, th.Tensor, dict[str, Any]]:
        """Mean and log-std, lo + (hi - lo) (tanh(raw) + 1) / 2, shapes (B, act_dim)."""
        features = self.extract_features(obs, self.features_extractor)
        latent = self.latent_pi(features)
        lo, hi = self.log_std_bounds
        raw = self.log_std(latent)  # type: ignore[operator]
        return self.mu(latent), lo + 0.5 * (hi - lo) * (th.tanh(raw) + 1.0), {}


class BPrefSACPolicy(SACPolicy):
    """SB3's ``MlpPolicy`` for SAC with :class:`TanhLogStdActor` (B-Pref's log-std bounds).

    Args:
        log_std_bounds: passed to the actor (default (-5, 2)).
        *args, **kwargs: those of :class:`stable_baselines3.sac.policies.SACPolicy`.

    :class:`~agents.common.fast_sac.FastSAC`'s fast gradient step runs this actor too
    (:mod:`agents.common.squashed_gaussian`), with the same updates as SB3's step on it.
    """

    def __init__(self, *args: Any, log_std_bounds: tuple[float, float] = BPREF_LOG_STD_BOUNDS,
                 **kwargs: Any) -> None:
        self.log_std_bounds = (float(log_std_bounds[0]), float(log_std_bounds[1]))
        super().__init__(*args, **kwargs)

    def make_actor(self, features_extractor: Any = None) -> TanhLogStdActor:
        """SB3's actor with B-Pref's tanh-squashed log-std (``log_std_bounds``)."""
        kwargs = self._update_features_extractor(self.actor_kwargs, features_extractor)
        return TanhLogStdActor(**kwargs, log_std_bounds=self.log_std_bounds).to(self.device)

    def _get_constructor_parameters(self) -> dict[str, Any]:
        return {**super()._get_constructor_parameters(), "log_std_bounds": self.log_std_bounds}


def bpref_sac_kwargs(suite: str) -> dict[str, Any]:
    """:class:`FastSAC` / :class:`agents.PEBBLE` keyword arguments of B-Pref's SAC for ``suite``.

    Args:
        suite: a key of :data:`BPREF_SAC` ("metaworld", "walker_walk", "quadruped_walk").

    Returns:
        Keyword arguments with ``policy_kwargs={"net_arch": ...}``; pass
        :class:`BPrefSACPolicy` as the policy for B-Pref's log-std bounds.

    Raises:
        KeyError: naming the known suites.
    """
    if suite not in BPREF_SAC:
        raise KeyError(f"suite must be one of {sorted(BPREF_SAC)}, got {suite!r}")
    kwargs = dict(BPREF_SAC[suite])
    kwargs["policy_kwargs"] = {"net_arch": list(kwargs.pop("net_arch"))}
    return kwargs
