"""The members' layers stacked over members, for one pass that runs all of them at once.

An ensemble's members have the same layers; stacking each linear layer's weights over the M
members turns M matrix products into one batched product (``torch.baddbmm``). The prediction
of a few rows (:meth:`RewardEnsemble.predict
<agents.common.reward_models.RewardEnsemble.predict>`) and the batched training pass
(``member_pass="batched"``) both run the members this way.

The stack is made from the members' own parameters, differentiably: a training pass's
gradients flow back into each member's weights, so the members, the ensemble's one Adam and
every ``state_dict`` stay what they are with ``member_pass="sequential"``.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Literal, get_args

import torch as th
from torch import nn

__all__ = ["MEMBER_PASSES", "MemberPass", "StackedLayer", "stack_layers", "stacked_forward"]

MemberPass = Literal["sequential", "batched"]
"""The type of :class:`RewardEnsemble`'s ``member_pass`` argument: how a training step runs
the members (one after another, or all in one batched pass)."""

MEMBER_PASSES: tuple[str, ...] = get_args(MemberPass)
"""Accepted ``member_pass`` values."""

StackedLayer = tuple[th.Tensor, th.Tensor] | nn.Module
"""One layer of all members: a linear layer as (weights (M, in, out), biases (M, 1, out)), a
parameter-free layer (an activation, :class:`LeadingColumns`) as the module itself."""


def stack_layers(members: Iterable[nn.Module]) -> list[StackedLayer] | None:
    """The members' layers stacked over members, differentiable in the members' parameters.

    Args:
        members: M ``nn.Sequential`` networks with the same layers.

    Returns:
        One :data:`StackedLayer` per layer (new contiguous tensors); None when a member has a
        layer with parameters other than ``nn.Linear``.
    """
    layers: list[StackedLayer] = []
    for parts in zip(*members, strict=True):
        if isinstance(parts[0], nn.Linear):
            layers.append((th.stack([lin.weight.T for lin in parts]),
                           th.stack([lin.bias for lin in parts])[:, None, :]))
        elif any(True for _ in parts[0].parameters()):
            return None
        else:
            layers.append(parts[0])
    return layers


def stacked_forward(layers: Sequence[StackedLayer], rows: th.Tensor, *,
                    output_as_sum: bool = False) -> th.Tensor:
    """All members' outputs of their own rows in one pass: (M, N, D) -> (M, N, out).

    Args:
        layers: from :func:`stack_layers`.
        rows: member m's rows in ``rows[m]``.
        output_as_sum: compute a linear layer with one output as a product and a sum over its
            inputs instead of a batched matrix product with one column; the same arithmetic
            summed in another order, faster in training on CPUs (the batched product's
            backward pass is slow for one column). Off for predictions, which stay those of
            earlier versions bit for bit.
    """
    h = rows
    for layer in layers:
        if not isinstance(layer, tuple):
            h = layer(h)
        elif output_as_sum and layer[0].shape[-1] == 1:
            h = (h * layer[0].transpose(1, 2)).sum(-1, keepdim=True) + layer[1]
        else:
            h = th.baddbmm(layer[1], h, layer[0])
    return h
