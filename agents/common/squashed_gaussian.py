"""SB3's SAC actor in closed form: squashed-Gaussian samples, log-probabilities and gradients.

:class:`SquashedGaussianActor` is what the fast SAC step (:mod:`agents.common.fast_sac`) reads
from an SB3 SAC actor: a ReLU body (:mod:`agents.common.relu_mlp`), a mean head and a log-std
head. Its log-std is SB3's (the raw head clamped to [-20, 2]) or B-Pref's
(:class:`~agents.common.bpref_sac.TanhLogStdActor`: ``lo + (hi - lo) (tanh(raw) + 1) / 2``).
:meth:`~SquashedGaussianActor.sample` draws ``tanh(mean + eps std)`` with the log-probability
of SB3's ``SquashedDiagGaussianDistribution`` (the same noise draw as ``Normal.rsample``), and
:meth:`~SquashedGaussianActor.backward` writes the parameter gradients of a loss that depends on
the action and linearly on the log-probability (SAC's actor loss) without autograd.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import torch as th
from torch import nn

from agents.common import relu_mlp
from agents.common.relu_mlp import ReluMLP, Weights

__all__ = ["ActorWeights", "SquashedGaussianActor"]

_HALF_LOG_2PI = 0.5 * math.log(2.0 * math.pi)
_LOG_STD_MIN, _LOG_STD_MAX = -20.0, 2.0  # SB3's sac.policies caps
_SQUASH_EPS = 1e-6  # SB3's SquashedDiagGaussianDistribution epsilon

ActorWeights = tuple[Weights, th.Tensor, th.Tensor]
"""The body's weights, and both heads stacked: weight (2 act_dim, h), bias (2 act_dim,)."""


@dataclass(frozen=True)
class SquashedGaussianActor:
    """The layers of an SB3 SAC actor and its log-std rule (modules, read at each step)."""

    body: ReluMLP
    """The hidden layers (``latent_pi``), each followed by a ReLU."""
    mu: nn.Linear
    """The mean head."""
    log_std: nn.Linear
    """The raw log-standard-deviation head."""
    log_std_bounds: tuple[float, float] | None = None
    """(low, high): the raw head squashed by tanh into them (B-Pref's actor); None: SB3's
    clamp to [-20, 2]."""

    def weights(self, low: th.dtype | None) -> ActorWeights:
        """The body's weights (hidden layers in ``low`` if given) and both heads stacked."""
        heads_w = th.cat([self.mu.weight.detach(), self.log_std.weight.detach()])
        heads_b = th.cat([self.mu.bias.detach(), self.log_std.bias.detach()])
        return relu_mlp.weights(self.body, low), heads_w, heads_b

    def bounded_log_std(self, raw: th.Tensor) -> th.Tensor:
        """The log-std of the raw head's output (B, act_dim), as the SB3 or B-Pref actor."""
        if self.log_std_bounds is None:
            return th.clamp(raw, _LOG_STD_MIN, _LOG_STD_MAX)
        lo, hi = self.log_std_bounds  # TanhLogStdActor.get_action_dist_params' arithmetic
        return lo + 0.5 * (hi - lo) * (th.tanh(raw) + 1.0)

    def _log_std_slope(self, raw: th.Tensor) -> th.Tensor:
        """The slope d log_std / d raw (B, act_dim): torch.clamp's 0/1 mask, or tanh's."""
        if self.log_std_bounds is None:
            return ((raw >= _LOG_STD_MIN) & (raw <= _LOG_STD_MAX)).to(raw.dtype)
        lo, hi = self.log_std_bounds
        return 0.5 * (hi - lo) * (1.0 - th.tanh(raw).square())

    def explore(self, obs: th.Tensor) -> th.Tensor:
        """An exploration action in [-1, 1] (n, act_dim) for flat observations (n, obs_dim).

        SB3's ``predict(deterministic=False)`` without its round trip: the same noise draw;
        float32 always (a few rows gain nothing from bfloat16).
        """
        latent, _ = relu_mlp.forward(relu_mlp.weights(self.body, None), obs, relu_last=True)
        mean = th.addmm(self.mu.bias, latent, self.mu.weight.t())
        raw = th.addmm(self.log_std.bias, latent, self.log_std.weight.t())
        std = self.bounded_log_std(raw).exp()
        return th.tanh(mean + th.empty_like(mean).normal_() * std)

    def sample(self, ws: ActorWeights, obs: th.Tensor) -> dict[str, Any]:
        """Squashed-Gaussian action and log-probability, as SB3's ``actor.action_log_prob``.

        Args:
            ws: from :meth:`weights`.
            obs: flat float observations, shape (B, obs_dim).

        Returns:
            "action" in [-1, 1] (B, act_dim), "log_prob" (B, 1), and what :meth:`backward`
            needs.
        """
        body_ws, heads_w, heads_b = ws
        latent, inputs = relu_mlp.forward(body_ws, obs, relu_last=True)
        heads = th.addmm(heads_b, latent, heads_w.t())
        mean, log_std_raw = heads.chunk(2, dim=1)
        log_std = self.bounded_log_std(log_std_raw)
        std = log_std.exp()
        eps = th.empty_like(mean).normal_()  # the draw of torch's Normal.rsample
        action = th.tanh(mean + eps * std)
        squash = 1 - action.square()
        # Normal log-density of the draw (((g - mean) / std)^2 = eps^2), minus tanh's Jacobian
        log_prob = (-0.5 * eps.square() - log_std - _HALF_LOG_2PI).sum(dim=1)
        log_prob = log_prob - th.log(squash + _SQUASH_EPS).sum(dim=1)
        return {"action": action, "log_prob": log_prob.reshape(-1, 1), "latent": latent,
                "inputs": inputs, "eps": eps, "std": std, "squash": squash,
                "log_std_raw": log_std_raw}

    def backward(self, ws: ActorWeights, sample: dict[str, Any], d_action: th.Tensor,
                 d_log_prob: float) -> None:
        """Write the actor's parameter gradients of a loss into their ``.grad``.

        Args:
            ws: the weights ``sample`` was drawn with.
            sample: from :meth:`sample`.
            d_action: d loss / d action through everything but the log-probability, (B, act).
            d_log_prob: d loss / d log_prob of every row (the loss is linear in it).
        """
        body_ws, heads_w, _ = ws
        action, squash = sample["action"], sample["squash"]
        # log_prob = sum(-eps^2 / 2 - log_std - c) - sum(log(1 - a^2 + eps0)), a = tanh(g)
        d_action = d_action + d_log_prob * 2 * action / (squash + _SQUASH_EPS)
        d_gauss = d_action * squash
        slope = self._log_std_slope(sample["log_std_raw"])
        d_log_std_raw = (d_gauss * sample["eps"] * sample["std"] - d_log_prob) * slope
        d_heads = th.cat([d_gauss, d_log_std_raw], dim=1)
        latent = sample["latent"]
        d_heads_w = th.mm(d_heads.t(), latent)
        d_heads_b = d_heads.sum(dim=0)
        act_dim = d_gauss.shape[1]
        relu_mlp.set_grads((self.mu, self.log_std), [
            (d_heads_w[:act_dim], d_heads_b[:act_dim]), (d_heads_w[act_dim:], d_heads_b[act_dim:])
        ])
        if body_ws:
            d_latent = th.ops.aten.threshold_backward(th.mm(d_heads, heads_w), latent, 0)
            grads, _ = relu_mlp.backward(body_ws, sample["inputs"], d_latent)
            relu_mlp.set_grads(self.body.linears, grads)
