"""A faster SAC core for small networks on a CPU: SB3's SAC, same algorithm, less overhead.

:class:`FastSAC` is a :class:`stable_baselines3.SAC` whose gradient step computes exactly what
SB3's ``SAC.train`` computes (same losses, same order of updates, same random draws), with

- fused Adam (``torch.optim.Adam(fused=True)``: one kernel per step instead of about ten
  tensor operations per parameter) for the actor, the critic and the entropy coefficient;
- the gradients derived by hand for SB3's ReLU MLPs (no autograd graph): each layer one fused
  oneDNN linear + ReLU forward, two products and a ReLU mask backward; the squashed-Gaussian
  log-probability in closed form; the entropy coefficient's gradient written directly (it is
  ``-mean(log_prob + target_entropy)``); the actor on observations and next observations in one
  pass;
- the actor loss back-propagated into the actor only (SB3 also computes the critics' weight
  gradients there, which are thrown away before they are used);
- the Polyak update as two foreach operations (the same arithmetic as SB3's
  :func:`~stable_baselines3.common.utils.polyak_update`), every ``target_update_interval``
  updates counted over the run (SB3 counts within one ``train`` call, so with one gradient step
  per call its interval has no effect; B-Pref updates every 2 steps);
- exploration actions drawn the same lean way (SB3's ``predict`` round trip is skipped);
- optionally (``precision="bfloat16"``) the hidden layers' matrix products in bfloat16 (AMX
  on recent Intel CPUs); the output layers, weights, optimizer state and losses stay float32.
  The kernels are probed on the machine (:mod:`agents.common.cpu_kernels`): without oneDNN's
  fused bfloat16 linear + ReLU (AVX2-only CPUs) the layers run as bfloat16 ``addmm`` + ReLU, and
  where bfloat16 products fail the step runs in float32 (:attr:`FastSAC.step_precision`), each
  with a warning that names the reason.

Everything else is SB3's: policies, replay buffers (and their hooks), callbacks, loggers,
``save``/``load``. A model the fast step cannot read (gSDE, image or dict observations, a
features extractor other than flattening, networks other than ``nn.Linear`` layers each
followed by SB3's default ``nn.ReLU``, batch norm) falls back to SB3's own ``train`` and
``_sample_action``, as does ``core="sb3"``, which makes a :class:`FastSAC` exactly SB3's SAC.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Literal, get_args

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3 import SAC
from stable_baselines3.common.noise import ActionNoise
from stable_baselines3.common.preprocessing import is_image_space
from stable_baselines3.common.torch_layers import FlattenExtractor
from stable_baselines3.common.type_aliases import GymEnv
from stable_baselines3.sac.policies import Actor
from torch import nn

from agents.common.cpu_kernels import bfloat16_matmul_error, fused_linear_relu_error

__all__ = ["SAC_CORES", "SAC_PRECISIONS", "FastSAC", "SACCore", "SACPrecision", "fast_step_plan"]

SACCore = Literal["fast", "sb3"]
"""The type of a ``core`` argument: the fast gradient step, or SB3's own."""

SAC_CORES: tuple[str, ...] = get_args(SACCore)
"""Accepted ``core`` values."""

SACPrecision = Literal["float32", "bfloat16"]
"""The type of a ``precision`` argument of :class:`FastSAC`."""

SAC_PRECISIONS: tuple[str, ...] = get_args(SACPrecision)
"""Accepted ``precision`` values."""

_HALF_LOG_2PI = 0.5 * math.log(2.0 * math.pi)
_LOG_STD_MIN, _LOG_STD_MAX = -20.0, 2.0  # SB3's sac.policies caps
_SQUASH_EPS = 1e-6  # SB3's SquashedDiagGaussianDistribution epsilon

_LOW_MIN_INPUTS = 16
"""Layers with fewer inputs stay float32 in bfloat16 mode (the cast costs more than it saves)."""


@dataclass(frozen=True)
class ReluMLP:
    """The Linear layers of an MLP with a ReLU after each hidden layer (SB3's ``create_mlp``).

    Modules, not tensors, are kept: the fast step reads each layer's current ``weight`` and
    ``bias``, so in-place updates, ``load_state_dict`` and ``reset_parameters`` stay seen.
    """

    linears: tuple[nn.Linear, ...]
    """The layers, input first."""
    relu_last: bool
    """Whether a ReLU follows the last layer too (the actor's body)."""


@dataclass(frozen=True)
class FastStepPlan:
    """The networks the fast step runs; built from a policy by :func:`fast_step_plan`."""

    actor_body: ReluMLP
    """The actor's hidden layers (``latent_pi``), each followed by a ReLU."""
    mu: nn.Linear
    """The actor's mean head."""
    log_std: nn.Linear
    """The actor's log-standard-deviation head."""
    critics: tuple[ReluMLP, ...]
    """Each Q-network."""
    targets: tuple[ReluMLP, ...]
    """Each target Q-network."""
    obs_dim: int
    """Width of a flattened observation."""


def _relu_mlp(module: nn.Module, relu_last: bool) -> ReluMLP | None:
    """Read ``Linear, ReLU, ..., Linear[, ReLU]`` from an ``nn.Sequential``, else None."""
    if not isinstance(module, nn.Sequential):
        return None
    layers = list(module)
    linears: list[nn.Linear] = []
    i = 0
    while i < len(layers):
        layer = layers[i]
        if type(layer) is not nn.Linear or layer.bias is None:
            return None
        linears.append(layer)
        i += 1
        if i < len(layers) or relu_last:
            if i >= len(layers) or type(layers[i]) is not nn.ReLU:
                return None
            i += 1
    if not linears and not relu_last:
        return None
    return ReluMLP(tuple(linears), relu_last)


def fast_step_plan(model: SAC) -> FastStepPlan | None:
    """What the fast gradient step needs from ``model``'s policy, or None if it cannot run.

    It runs for SB3's ``MlpPolicy`` with its default activation: a Box observation that is not
    an image, flattening features extractors, MLPs of ``nn.Linear`` layers each followed by
    ``nn.ReLU`` (but the Q-networks' last), no gSDE and no batch-norm statistics.
    """
    policy = model.policy
    if model.use_sde or not isinstance(model.observation_space, spaces.Box):
        return None
    if is_image_space(model.observation_space, check_channels=False):
        return None
    actor, critic, target = policy.actor, policy.critic, policy.critic_target
    if type(actor).get_action_dist_params is not Actor.get_action_dist_params:
        return None  # e.g. B-Pref's tanh-bounded log-std (agents.common.bpref_sac)
    for net in (actor, critic, target):
        if type(net.features_extractor) is not FlattenExtractor:
            return None
    if model.batch_norm_stats or model.batch_norm_stats_target:
        return None
    body = _relu_mlp(actor.latent_pi, relu_last=True) if len(actor.latent_pi) else ReluMLP((), True)
    if body is None or type(actor.mu) is not nn.Linear or type(actor.log_std) is not nn.Linear:
        return None
    critics = tuple(_relu_mlp(q, relu_last=False) for q in critic.q_networks)
    targets = tuple(_relu_mlp(q, relu_last=False) for q in target.q_networks)
    if any(c is None for c in (*critics, *targets)) or not critics:
        return None
    obs_dim = int(np.prod(model.observation_space.shape))
    return FastStepPlan(body, actor.mu, actor.log_std, critics, targets, obs_dim)  # type: ignore[arg-type]


Weights = list[tuple[th.Tensor, th.Tensor]]


def _weights(net: ReluMLP, low: th.dtype | None) -> Weights:
    """(weight (out, in), bias (out,)) per layer, detached, in the dtype each layer runs in.

    With ``low`` (bfloat16) the hidden layers with at least :data:`_LOW_MIN_INPUTS` inputs run
    in ``low``; a Q-network's output layer always runs in float32.
    """
    out: Weights = []
    last = len(net.linears) - 1
    for j, lin in enumerate(net.linears):
        w, b = lin.weight.detach(), lin.bias.detach()
        hidden = net.relu_last or j != last
        if low is not None and hidden and w.shape[1] >= _LOW_MIN_INPUTS:
            w, b = w.to(low), b.to(low)
        out.append((w, b))
    return out


def _forward(ws: Weights, x: th.Tensor, relu_last: bool) -> tuple[th.Tensor, list[th.Tensor]]:
    """Run a ReLU MLP on rows ``x`` (B, D_in); returns the output (float32) and each layer's input.

    Each layer's input is kept (in the dtype it ran in) for :func:`_backward`; a hidden layer's
    input is also the previous layer's ReLU output, whose sign gives the ReLU's gradient mask.
    """
    inputs: list[th.Tensor] = []
    last = len(ws) - 1
    for j, (w, b) in enumerate(ws):
        x = x.to(w.dtype)
        inputs.append(x)
        if not (relu_last or j != last):
            x = th.addmm(b, x, w.t())
        elif x.device.type == "cpu" and w.shape[1] >= _LOW_MIN_INPUTS and \
                fused_linear_relu_error(w.dtype) is None:
            x = th.ops.mkldnn._linear_pointwise(x, w, b, "relu", [], "")
        else:
            x = th.addmm(b, x, w.t()).relu_()
    return x.float(), inputs


def _backward(
    ws: Weights, inputs: list[th.Tensor], grad: th.Tensor, *, param_grads: bool = True,
    input_grad: bool = False,
) -> tuple[list[tuple[th.Tensor, th.Tensor]], th.Tensor | None]:
    """Back-propagate ``grad`` (d loss / d output, (B, D_out)) through a ReLU MLP.

    Args:
        ws: the weights the forward pass ran with (:func:`_weights`).
        inputs: each layer's input from :func:`_forward`.
        grad: gradient of the loss with respect to the last layer's output (before a
            ReLU that follows it, if any: the caller applies that ReLU's mask), float32.
        param_grads: compute (d weight (out, in), d bias (out,)) per layer, float32.
        input_grad: also return d loss / d input (B, D_in), float32.

    Returns:
        The parameter gradients (empty when not asked) and the input gradient (or None).
    """
    grads: list[tuple[th.Tensor, th.Tensor]] = []
    g = grad
    for j in range(len(ws) - 1, -1, -1):
        w, _ = ws[j]
        x = inputs[j]
        g = g.to(w.dtype)
        if param_grads:
            grads.append((th.mm(g.t(), x).float(), g.sum(dim=0, dtype=th.float32)))
        if j > 0:
            g = th.ops.aten.threshold_backward(th.mm(g, w), x, 0)
        elif input_grad:
            g = th.mm(g, w)
    grads.reverse()
    return grads, (g.float() if input_grad else None)


def _set_grads(linears: Sequence[nn.Linear], grads: list[tuple[th.Tensor, th.Tensor]]) -> None:
    for lin, (dw, db) in zip(linears, grads, strict=True):
        if lin.weight.requires_grad:
            lin.weight.grad = dw
        if lin.bias.requires_grad:
            lin.bias.grad = db


class FastSAC(SAC):
    """SB3's SAC with a faster gradient step (same algorithm; see the module docstring).

    Every argument of :class:`stable_baselines3.SAC` is accepted, plus:

    Args:
        policy: SAC policy ("MlpPolicy", or a class).
        env: environment, VecEnv or registered id.
        core: "fast" (default) or "sb3" (SB3's own ``train``; the model is then SB3's SAC).
        precision: "float32" (default; the same arithmetic as SB3 up to rounding) or
            "bfloat16" (hidden-layer products in bfloat16 with float32 weights, optimizer,
            outputs and losses; fast on CPUs with AMX; a departure, measured in
            ``bench/sac_equivalence.py``). Ignored by ``core="sb3"``.
        ent_coef_lr: the temperature's own Adam learning rate (B-Pref's ``alpha_lr``); None
            (default) keeps SB3's rule, the policy's learning rate.
        log_std_bounds: (low, high): the actor's log-std squashed into them with tanh, as
            B-Pref's actor does (:class:`~agents.common.bpref_sac.BPrefSACPolicy`; SB3's own
            step then, the fast one covers the clamp only); None (default): SB3's clamp to
            [-20, 2].
        **kwargs: passed to :class:`stable_baselines3.SAC`. With ``core="fast"`` and SB3's
            default Adam, ``policy_kwargs["optimizer_kwargs"]`` gets ``fused=True`` unless it
            names ``fused`` or ``foreach`` itself.

    Raises:
        ValueError: for an unknown ``core`` or ``precision``.
    """

    def __init__(
        self,
        policy: str | type,
        env: GymEnv | str | None,
        *,
        core: SACCore = "fast",
        precision: SACPrecision = "float32",
        ent_coef_lr: float | None = None,
        log_std_bounds: tuple[float, float] | None = None,
        _init_setup_model: bool = True,
        **kwargs: Any,
    ):
        if log_std_bounds is not None:  # B-Pref's actor: "MlpPolicy" becomes BPrefSACPolicy
            from agents.common.bpref_sac import BPrefSACPolicy

            if policy not in ("MlpPolicy", BPrefSACPolicy):
                raise ValueError(f"log_std_bounds needs policy 'MlpPolicy', got {policy!r}")
            policy = BPrefSACPolicy
            kwargs["policy_kwargs"] = {**(kwargs.get("policy_kwargs") or {}),
                                       "log_std_bounds": tuple(log_std_bounds)}
        if ent_coef_lr is not None and not ent_coef_lr > 0:
            raise ValueError(f"ent_coef_lr must be > 0 or None, got {ent_coef_lr}")
        self.ent_coef_lr = None if ent_coef_lr is None else float(ent_coef_lr)
        """Adam learning rate of the temperature (None: the policy's, SB3's rule)."""
        if core not in SAC_CORES:
            raise ValueError(f"core must be one of {SAC_CORES}, got {core!r}")
        if precision not in SAC_PRECISIONS:
            raise ValueError(f"precision must be one of {SAC_PRECISIONS}, got {precision!r}")
        self.core: SACCore = core
        """"fast" or "sb3"."""
        self.precision: SACPrecision = precision
        """Arithmetic of the fast step's hidden layers."""
        if core == "fast":
            kwargs["policy_kwargs"] = _with_fused_adam(kwargs.get("policy_kwargs"))
        self.step_precision: SACPrecision = precision
        """The arithmetic the fast step runs in here: ``precision``, or "float32" where this
        CPU's bfloat16 products fail (probed in ``_setup_model``, with a warning)."""
        self._plan: FastStepPlan | None = None
        super().__init__(policy, env, _init_setup_model=False, **kwargs)  # type: ignore[arg-type]
        if _init_setup_model:
            self._setup_model()

    def _setup_model(self) -> None:
        super()._setup_model()
        self.step_precision = self._resolve_step_precision()
        if self.core == "fast" and self.ent_coef_optimizer is not None:
            self.ent_coef_optimizer = th.optim.Adam(
                [self.log_ent_coef], lr=self.lr_schedule(1), **_fused_kwargs(self.device)
            )
        self._plan = fast_step_plan(self) if self.core == "fast" else None

    def _resolve_step_precision(self) -> SACPrecision:
        """The arithmetic the fast step can run here for ``precision``; warns of any fallback.

        bfloat16 on a CPU is probed (:mod:`agents.common.cpu_kernels`), never assumed: where its
        products fail the step runs in float32; where only oneDNN's fused bfloat16 linear + ReLU
        is missing (AVX2-only CPUs) the hidden layers run as bfloat16 ``addmm`` + ReLU.
        """
        if self.core != "fast" or self.precision != "bfloat16" or self.device.type != "cpu":
            return self.precision
        notes = []
        step: SACPrecision = "bfloat16"
        matmul_error = bfloat16_matmul_error()
        if matmul_error is not None:
            step = "float32"
            notes.append(f"bfloat16 products fail on this CPU ({matmul_error}); the fast step "
                         "runs in float32")
        else:
            fused_error = fused_linear_relu_error(th.bfloat16)
            if fused_error is not None:
                notes.append("oneDNN's fused bfloat16 linear + ReLU kernel is missing on this "
                             f"CPU ({fused_error}); hidden layers run as bfloat16 addmm + ReLU")
            if not cpu_has_bfloat16():
                notes.append("on a CPU without AMX or AVX512-BF16 its bfloat16 products are "
                             "emulated and slower than float32 (0.5-0.6x SB3 on such a CPU, "
                             "bench/sac_speed.py); use 'float32' here")
        if notes:
            warnings.warn("sac_precision='bfloat16': " + "; ".join(notes), stacklevel=4)
        return step

    def _excluded_save_params(self) -> list[str]:
        # step_precision is probed again on the machine that loads the model
        return [*super()._excluded_save_params(), "_plan", "step_precision"]

    @property
    def uses_fast_step(self) -> bool:
        """Whether gradient steps and exploration actions take the fast path."""
        return self._plan is not None

    # ----------------------------------------------------------------------------- the step
    def _low(self) -> th.dtype | None:
        return th.bfloat16 if self.step_precision == "bfloat16" else None

    def _actor_weights(self, low: th.dtype | None) -> tuple[Weights, th.Tensor, th.Tensor]:
        """The body's weights, and both heads stacked: weight (2 act_dim, h), bias (2 act_dim,)."""
        plan = self._plan
        assert plan is not None
        heads_w = th.cat([plan.mu.weight.detach(), plan.log_std.weight.detach()])
        heads_b = th.cat([plan.mu.bias.detach(), plan.log_std.bias.detach()])
        return _weights(plan.actor_body, low), heads_w, heads_b

    def _actor_sample(
        self, actor_ws: tuple[Weights, th.Tensor, th.Tensor], obs: th.Tensor
    ) -> dict[str, Any]:
        """Squashed-Gaussian action and log-probability, as SB3's ``actor.action_log_prob``.

        Args:
            actor_ws: from :meth:`_actor_weights`.
            obs: flat float observations, shape (B, obs_dim).

        Returns:
            "action" in [-1, 1] (B, act_dim), "log_prob" (B, 1), and what
            :meth:`_actor_backward` needs.
        """
        body_ws, heads_w, heads_b = actor_ws
        latent, inputs = _forward(body_ws, obs, relu_last=True)
        heads = th.addmm(heads_b, latent, heads_w.t())
        mean, log_std_raw = heads.chunk(2, dim=1)
        log_std = th.clamp(log_std_raw, _LOG_STD_MIN, _LOG_STD_MAX)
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

    def _actor_backward(
        self, actor_ws: tuple[Weights, th.Tensor, th.Tensor], sample: dict[str, Any],
        d_action: th.Tensor, d_log_prob: float,
    ) -> None:
        """Write the actor's parameter gradients of a loss into their ``.grad``.

        Args:
            actor_ws: the weights ``sample`` was drawn with.
            sample: from :meth:`_actor_sample`.
            d_action: d loss / d action through everything but the log-probability, (B, act).
            d_log_prob: d loss / d log_prob of every row (the loss is linear in it).
        """
        plan = self._plan
        assert plan is not None
        body_ws, heads_w, _ = actor_ws
        action, squash = sample["action"], sample["squash"]
        # log_prob = sum(-eps^2 / 2 - log_std - c) - sum(log(1 - a^2 + eps0)), a = tanh(g)
        d_action = d_action + d_log_prob * 2 * action / (squash + _SQUASH_EPS)
        d_gauss = d_action * squash
        raw = sample["log_std_raw"]
        in_range = (raw >= _LOG_STD_MIN) & (raw <= _LOG_STD_MAX)  # torch.clamp's gradient
        d_log_std = (d_gauss * sample["eps"] * sample["std"] - d_log_prob) * in_range
        d_heads = th.cat([d_gauss, d_log_std], dim=1)
        latent = sample["latent"]
        d_heads_w = th.mm(d_heads.t(), latent)
        d_heads_b = d_heads.sum(dim=0)
        act_dim = d_gauss.shape[1]
        _set_grads((plan.mu, plan.log_std), [
            (d_heads_w[:act_dim], d_heads_b[:act_dim]), (d_heads_w[act_dim:], d_heads_b[act_dim:])
        ])
        if body_ws:
            d_latent = th.ops.aten.threshold_backward(th.mm(d_heads, heads_w), latent, 0)
            grads, _ = _backward(body_ws, sample["inputs"], d_latent)
            _set_grads(plan.actor_body.linears, grads)

    def _update_learning_rate(self, optimizers: Any) -> None:
        super()._update_learning_rate(optimizers)
        if self.ent_coef_lr is not None and self.ent_coef_optimizer is not None:
            for group in self.ent_coef_optimizer.param_groups:
                group["lr"] = self.ent_coef_lr

    def train(self, gradient_steps: int, batch_size: int = 64) -> None:
        """``gradient_steps`` SAC updates on minibatches of ``batch_size`` (SB3's meaning)."""
        plan = self._plan
        if plan is None:
            return super().train(gradient_steps, batch_size)
        # The fast step's networks have no layer whose output depends on the mode; the flag is
        # set as SB3 sets it so that anything reading it sees the same.
        self.policy.set_training_mode(True)
        optimizers = [self.actor.optimizer, self.critic.optimizer]
        if self.ent_coef_optimizer is not None:
            optimizers += [self.ent_coef_optimizer]
        self._update_learning_rate(optimizers)
        critic_params = list(self.critic.parameters())
        target_params = list(self.critic_target.parameters())
        log_ent_coef = self.log_ent_coef
        learn_ent = self.ent_coef_optimizer is not None and log_ent_coef is not None
        low = self._low()
        stats: list[th.Tensor] = []
        with th.no_grad():
            for gradient_step in range(gradient_steps):
                stats.append(self._fast_step(plan, batch_size, low, learn_ent))
                # counted over all updates, not within one call as SB3 counts, so that an
                # interval > 1 acts with one gradient step per env step (B-Pref's every 2)
                if (self._n_updates + gradient_step) % self.target_update_interval == 0:
                    th._foreach_mul_(target_params, 1 - self.tau)
                    th._foreach_add_(target_params, critic_params, alpha=self.tau)

        self._n_updates += gradient_steps
        values = th.stack(stats).mean(dim=0).tolist() if stats else [float("nan")] * 4
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        self.logger.record("train/ent_coef", values[0])
        self.logger.record("train/actor_loss", values[1])
        self.logger.record("train/critic_loss", values[2])
        if learn_ent:
            self.logger.record("train/ent_coef_loss", values[3])

    def _fast_step(self, plan: FastStepPlan, batch_size: int, low: th.dtype | None,
                   learn_ent: bool) -> th.Tensor:
        """One SAC update in SB3's order; returns (ent_coef, actor, critic, ent_coef losses)."""
        data = self.replay_buffer.sample(batch_size, env=self._vec_normalize_env)  # type: ignore[union-attr]
        discounts = data.discounts if data.discounts is not None else self.gamma
        obs = data.observations.reshape(data.observations.shape[0], -1).float()
        next_obs = data.next_observations.reshape(obs.shape[0], -1).float()
        n = obs.shape[0]

        actor_ws = self._actor_weights(low)
        # the actor on obs and next obs in one pass; its noise is drawn in SB3's order (obs
        # rows first), the same numbers as SB3's two draws when n x act_dim is a multiple of 16
        both = self._actor_sample(actor_ws, th.cat([obs, next_obs]))
        pi, nxt = _rows(both, slice(0, n)), _rows(both, slice(n, 2 * n))
        log_prob = pi["log_prob"]
        if learn_ent:
            log_ent_coef = self.log_ent_coef
            assert log_ent_coef is not None and self.ent_coef_optimizer is not None
            ent_coef = th.exp(log_ent_coef.detach())
            # loss = -mean(log_ent_coef * (log_prob + target_entropy)): its gradient is -mean(.)
            ent_grad = (log_prob + self.target_entropy).mean()
            ent_loss = -(log_ent_coef.detach() * ent_grad)
            log_ent_coef.grad = (-ent_grad).reshape(log_ent_coef.shape)
            self.ent_coef_optimizer.step()
        else:
            ent_coef = self.ent_coef_tensor
            ent_loss = th.zeros(1)

        x_next = th.cat([next_obs, nxt["action"]], dim=1)
        next_q = th.stack([
            _forward(_weights(net, low), x_next, relu_last=False)[0] for net in plan.targets
        ]).amin(dim=0)
        next_q = next_q - ent_coef * nxt["log_prob"]
        target_q = data.rewards + (1 - data.dones) * discounts * next_q

        # critic: loss = 0.5 * sum_i mean((q_i - target)^2)
        x = th.cat([obs, data.actions], dim=1)
        critic_loss = th.zeros(())
        for net in plan.critics:
            ws = _weights(net, low)
            q, inputs = _forward(ws, x, relu_last=False)
            err = q - target_q
            critic_loss = critic_loss + 0.5 * err.square().mean()
            grads, _ = _backward(ws, inputs, err / n)
            _set_grads(net.linears, grads)
        self.critic.optimizer.step()

        # actor: loss = mean(ent_coef * log_prob - min_i q_i(obs, pi)), with the updated critic
        x_pi = th.cat([obs, pi["action"]], dim=1)
        runs = []
        for net in plan.critics:
            ws = _weights(net, low)
            runs.append((ws, *_forward(ws, x_pi, relu_last=False)))
        q_pi = th.stack([q for _, q, _ in runs])
        min_q, which = q_pi.min(dim=0)  # first minimum on ties, as SB3's th.min
        actor_loss = (ent_coef * log_prob - min_q).mean()
        d_action = th.zeros_like(pi["action"])
        for i, (ws, _, inputs) in enumerate(runs):
            d_q = -(which == i).to(obs.dtype) / n
            _, d_x = _backward(ws, inputs, d_q, param_grads=False, input_grad=True)
            assert d_x is not None
            d_action += d_x[:, plan.obs_dim:]
        self._actor_backward(actor_ws, pi, d_action, float(ent_coef) / n)
        self.actor.optimizer.step()
        return th.stack([ent_coef.reshape(()), actor_loss, critic_loss, ent_loss.reshape(())])

    def _sample_action(
        self,
        learning_starts: int,
        action_noise: ActionNoise | None = None,
        n_envs: int = 1,
    ) -> tuple[np.ndarray, np.ndarray]:
        """SB3's exploration action (a policy sample after ``learning_starts``), drawn leanly.

        Returns:
            The action for the env (in the action space's bounds) and the one for the buffer
            (scaled to [-1, 1]), each shape (n_envs, act_dim).
        """
        if (
            self._plan is None
            or self.num_timesteps < learning_starts
            or not isinstance(self._last_obs, np.ndarray)
        ):
            return super()._sample_action(learning_starts, action_noise, n_envs)
        plan = self._plan
        with th.no_grad():
            obs = th.as_tensor(self._last_obs, device=self.device).reshape(n_envs, -1).float()
            # float32 always: a few rows gain nothing from bfloat16
            latent, _ = _forward(_weights(plan.actor_body, None), obs, relu_last=True)
            mean = th.addmm(plan.mu.bias, latent, plan.mu.weight.t())
            log_std = th.addmm(plan.log_std.bias, latent, plan.log_std.weight.t())
            std = th.clamp(log_std, _LOG_STD_MIN, _LOG_STD_MAX).exp()
            action = th.tanh(mean + th.empty_like(mean).normal_() * std)
        scaled_action = action.cpu().numpy().reshape((-1, *self.action_space.shape))  # type: ignore[misc]
        if action_noise is not None:
            scaled_action = np.clip(scaled_action + action_noise(), -1, 1)
        return self.policy.unscale_action(scaled_action), scaled_action


def _rows(sample: dict[str, Any], rows: slice) -> dict[str, Any]:
    """The given rows of every tensor of an actor sample (lists: of each tensor in them)."""
    return {k: [t[rows] for t in v] if isinstance(v, list) else v[rows] for k, v in sample.items()}


def cpu_has_bfloat16() -> bool:
    """Whether this CPU multiplies bfloat16 in hardware (AMX tiles or AVX512-BF16).

    Reads torch's CPU feature probes; True when torch does not have them (nothing to warn of).
    """
    probes = [getattr(th.cpu, name, None)
              for name in ("_is_amx_tile_supported", "_is_avx512_bf16_supported")]
    if any(probe is None for probe in probes):
        return True
    return any(probe() for probe in probes)


def _fused_kwargs(device: th.device) -> dict[str, Any]:
    return {"fused": True} if device.type in ("cpu", "cuda") else {}


def _with_fused_adam(policy_kwargs: dict[str, Any] | None) -> dict[str, Any]:
    """``policy_kwargs`` with ``fused=True`` for SB3's default Adam (unless chosen already)."""
    kwargs = dict(policy_kwargs or {})
    if kwargs.get("optimizer_class", th.optim.Adam) not in (th.optim.Adam, th.optim.AdamW):
        return kwargs
    opt = dict(kwargs.get("optimizer_kwargs") or {})
    if "fused" not in opt and "foreach" not in opt:
        opt["fused"] = True
    kwargs["optimizer_kwargs"] = opt
    return kwargs
