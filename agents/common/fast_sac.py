"""A faster SAC core for small networks on a CPU: SB3's SAC, same algorithm, less overhead.

:class:`FastSAC` is a :class:`stable_baselines3.SAC` whose gradient step computes exactly what
SB3's ``SAC.train`` computes (same losses, same order of updates, same random draws), with

- fused Adam (``torch.optim.Adam(fused=True)``: one kernel per step instead of about ten
  tensor operations per parameter) for the actor, the critic and the entropy coefficient;
- the gradients derived by hand for SB3's ReLU MLPs (no autograd graph,
  :mod:`agents.common.relu_mlp`): each layer one ``addmm`` + ReLU forward (SB3's arithmetic;
  oneDNN's fused linear + ReLU in bfloat16), two products and a ReLU mask backward; the
  squashed-Gaussian log-probability in closed form, with SB3's clamped log-std or B-Pref's
  tanh-bounded one (:mod:`agents.common.squashed_gaussian`); the entropy coefficient's gradient
  written directly (it is ``-mean(log_prob + target_entropy)``); the actor on observations and
  next observations in one pass;
- the actor loss back-propagated into the actor only (SB3 also computes the critics' weight
  gradients there, which are thrown away before they are used);
- the Polyak update as two foreach operations (the same arithmetic as SB3's
  :func:`~stable_baselines3.common.utils.polyak_update`), every ``target_update_interval``
  updates counted over the run (SB3 counts within one ``train`` call, so with one gradient step
  per call its interval has no effect; B-Pref updates every 2 steps);
- B-Pref's temperature learning rate (``ent_coef_lr``), also under SB3's own step;
- exploration actions drawn the same lean way (SB3's ``predict`` round trip is skipped);
- optionally (``precision="bfloat16"``) the hidden layers' matrix products in bfloat16 (AMX
  on recent Intel CPUs); the output layers, weights, optimizer state and losses stay float32.
  The kernels are probed on the machine (:mod:`agents.common.cpu_kernels`): without oneDNN's
  fused bfloat16 linear + ReLU (AVX2-only CPUs) the layers run as bfloat16 ``addmm`` + ReLU, and
  where bfloat16 products fail the step runs in float32 (:attr:`FastSAC.step_precision`), each
  with a warning that names the reason.

Everything else is SB3's: policies, replay buffers (and their hooks), callbacks, loggers,
``save``/``load``. SB3's ``MlpPolicy`` and B-Pref's
:class:`~agents.common.bpref_sac.BPrefSACPolicy` take the fast step; a model it cannot read
(another actor, gSDE, image or dict observations, a
features extractor other than flattening, networks other than ``nn.Linear`` layers each
followed by SB3's default ``nn.ReLU``, batch norm) falls back to SB3's own ``train`` and
``_sample_action``, as does ``core="sb3"``, which makes a :class:`FastSAC` exactly SB3's SAC.
"""

from __future__ import annotations

import warnings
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

from agents.common import relu_mlp
from agents.common.bpref_sac import BPrefSACPolicy, TanhLogStdActor
from agents.common.cpu_kernels import bfloat16_matmul_error, fused_linear_relu_error
from agents.common.relu_mlp import ReluMLP, read_relu_mlp
from agents.common.squashed_gaussian import SquashedGaussianActor

__all__ = ["SAC_CORES", "SAC_PRECISIONS", "FastSAC", "SACCore", "SACPrecision", "fast_step_plan"]

SACCore = Literal["fast", "sb3"]
"""The type of a ``core`` argument: the fast gradient step, or SB3's own."""

SAC_CORES: tuple[str, ...] = get_args(SACCore)
"""Accepted ``core`` values."""

SACPrecision = Literal["float32", "bfloat16"]
"""The type of a ``precision`` argument of :class:`FastSAC`."""

SAC_PRECISIONS: tuple[str, ...] = get_args(SACPrecision)
"""Accepted ``precision`` values."""


@dataclass(frozen=True)
class FastStepPlan:
    """The networks the fast step runs; built from a policy by :func:`fast_step_plan`."""

    actor: SquashedGaussianActor
    """The actor's body, heads and log-std rule."""
    critics: tuple[ReluMLP, ...]
    """Each Q-network."""
    targets: tuple[ReluMLP, ...]
    """Each target Q-network."""
    obs_dim: int
    """Width of a flattened observation."""


def fast_step_plan(model: SAC) -> FastStepPlan | None:
    """What the fast gradient step needs from ``model``'s policy, or None if it cannot run.

    It runs for SB3's ``MlpPolicy`` with its default activation and for B-Pref's
    :class:`~agents.common.bpref_sac.BPrefSACPolicy` (tanh-bounded log-std): a Box observation
    that is not an image, flattening features extractors, MLPs of ``nn.Linear`` layers each
    followed by ``nn.ReLU`` (but the Q-networks' last), no gSDE and no batch-norm statistics.
    """
    policy = model.policy
    if model.use_sde or not isinstance(model.observation_space, spaces.Box):
        return None
    if is_image_space(model.observation_space, check_channels=False):
        return None
    actor, critic, target = policy.actor, policy.critic, policy.critic_target
    dist_params = type(actor).get_action_dist_params
    if dist_params is Actor.get_action_dist_params:
        log_std_bounds = None  # SB3's clamp
    elif dist_params is TanhLogStdActor.get_action_dist_params:
        log_std_bounds = actor.log_std_bounds  # B-Pref's tanh bounds
    else:
        return None  # an actor with distribution parameters of its own
    for net in (actor, critic, target):
        if type(net.features_extractor) is not FlattenExtractor:
            return None
    if model.batch_norm_stats or model.batch_norm_stats_target:
        return None
    body = (read_relu_mlp(actor.latent_pi, relu_last=True) if len(actor.latent_pi)
            else ReluMLP((), True))
    if body is None or type(actor.mu) is not nn.Linear or type(actor.log_std) is not nn.Linear:
        return None
    critics = tuple(read_relu_mlp(q, relu_last=False) for q in critic.q_networks)
    targets = tuple(read_relu_mlp(q, relu_last=False) for q in target.q_networks)
    if any(c is None for c in (*critics, *targets)) or not critics:
        return None
    obs_dim = int(np.prod(model.observation_space.shape))
    return FastStepPlan(SquashedGaussianActor(body, actor.mu, actor.log_std, log_std_bounds),
                        critics, targets, obs_dim)  # type: ignore[arg-type]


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
            B-Pref's actor does (:class:`~agents.common.bpref_sac.BPrefSACPolicy`, on the fast
            step too); None (default): SB3's clamp to [-20, 2].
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

        actor = plan.actor
        actor_ws = actor.weights(low)
        # the actor on obs and next obs in one pass; its noise is drawn in SB3's order (obs
        # rows first), the same numbers as SB3's two draws when n x act_dim is a multiple of 16
        both = actor.sample(actor_ws, th.cat([obs, next_obs]))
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
            relu_mlp.forward(relu_mlp.weights(net, low), x_next, relu_last=False)[0]
            for net in plan.targets
        ]).amin(dim=0)
        next_q = next_q - ent_coef * nxt["log_prob"]
        target_q = data.rewards + (1 - data.dones) * discounts * next_q

        # critic: loss = 0.5 * sum_i mean((q_i - target)^2)
        x = th.cat([obs, data.actions], dim=1)
        critic_loss = th.zeros(())
        for net in plan.critics:
            ws = relu_mlp.weights(net, low)
            q, inputs = relu_mlp.forward(ws, x, relu_last=False)
            err = q - target_q
            critic_loss = critic_loss + 0.5 * err.square().mean()
            grads, _ = relu_mlp.backward(ws, inputs, err / n)
            relu_mlp.set_grads(net.linears, grads)
        self.critic.optimizer.step()

        # actor: loss = mean(ent_coef * log_prob - min_i q_i(obs, pi)), with the updated critic
        x_pi = th.cat([obs, pi["action"]], dim=1)
        runs = []
        for net in plan.critics:
            ws = relu_mlp.weights(net, low)
            runs.append((ws, *relu_mlp.forward(ws, x_pi, relu_last=False)))
        q_pi = th.stack([q for _, q, _ in runs])
        min_q, which = q_pi.min(dim=0)  # first minimum on ties, as SB3's th.min
        actor_loss = (ent_coef * log_prob - min_q).mean()
        d_action = th.zeros_like(pi["action"])
        for i, (ws, _, inputs) in enumerate(runs):
            d_q = -(which == i).to(obs.dtype) / n
            _, d_x = relu_mlp.backward(ws, inputs, d_q, param_grads=False, input_grad=True)
            assert d_x is not None
            d_action += d_x[:, plan.obs_dim:]
        actor.backward(actor_ws, pi, d_action, float(ent_coef) / n)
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
            action = plan.actor.explore(obs)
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
