"""SB3's ReLU MLPs run without autograd: forward passes and hand-derived backward passes.

The fast SAC step (:mod:`agents.common.fast_sac`) reads each network of an SB3 SAC policy as a
:class:`ReluMLP` (``Linear, ReLU, ..., Linear[, ReLU]``, SB3's ``create_mlp``), runs it with
:func:`forward` (each hidden layer ``addmm`` + ReLU in float32; in bfloat16 one fused oneDNN
linear + ReLU where this CPU has the kernel, :mod:`agents.common.cpu_kernels`,
:data:`FUSED_DTYPES`) and back-propagates with :func:`backward` (two products and a ReLU mask
per layer). Optionally the hidden layers run in bfloat16 (:func:`weights`' ``low``);
outputs and gradients are float32.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import torch as th
from torch import nn

from agents.common.cpu_kernels import fused_linear_relu_error

__all__ = ["FUSED_DTYPES", "LOW_MIN_INPUTS", "ReluMLP", "Weights", "backward", "forward",
           "read_relu_mlp", "set_grads", "weights"]

LOW_MIN_INPUTS = 16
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


def read_relu_mlp(module: nn.Module, relu_last: bool) -> ReluMLP | None:
    """Read ``Linear, ReLU, ..., Linear[, ReLU]`` from an ``nn.Sequential``, else None.

    An empty ``nn.Sequential`` with ``relu_last`` is an actor without hidden layers.
    """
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


Weights = list[tuple[th.Tensor, th.Tensor]]
"""(weight (out, in), bias (out,)) per layer, input first."""


def weights(net: ReluMLP, low: th.dtype | None) -> Weights:
    """(weight (out, in), bias (out,)) per layer, detached, in the dtype each layer runs in.

    With ``low`` (bfloat16) the hidden layers with at least :data:`LOW_MIN_INPUTS` inputs run
    in ``low``; a Q-network's output layer always runs in float32.
    """
    out: Weights = []
    last = len(net.linears) - 1
    for j, lin in enumerate(net.linears):
        w, b = lin.weight.detach(), lin.bias.detach()
        hidden = net.relu_last or j != last
        if low is not None and hidden and w.shape[1] >= LOW_MIN_INPUTS:
            w, b = w.to(low), b.to(low)
        out.append((w, b))
    return out


FUSED_DTYPES: frozenset[th.dtype] = frozenset({th.bfloat16})
"""Dtypes whose hidden layers run oneDNN's fused linear + ReLU (where this CPU has it); the
others run ``addmm`` + ReLU, SB3's own arithmetic bit for bit. float32 is not among them: on an
AVX2-only AMD EPYC the fused kernel made the whole step 1.07-1.10x slower
(``bench/sac_step_speed.py --compare-kernels``); bfloat16 keeps it for AMX CPUs."""


def _fused(dtype: th.dtype) -> bool:
    return dtype in FUSED_DTYPES and fused_linear_relu_error(dtype) is None


def forward(ws: Weights, x: th.Tensor, relu_last: bool) -> tuple[th.Tensor, list[th.Tensor]]:
    """Run a ReLU MLP on rows ``x`` (B, D_in); returns the output (float32) and each layer's input.

    Each layer's input is kept (in the dtype it ran in) for :func:`backward`; a hidden layer's
    input is also the previous layer's ReLU output, whose sign gives the ReLU's gradient mask.
    """
    inputs: list[th.Tensor] = []
    last = len(ws) - 1
    for j, (w, b) in enumerate(ws):
        x = x.to(w.dtype)
        inputs.append(x)
        if not (relu_last or j != last):
            x = th.addmm(b, x, w.t())
        elif x.device.type == "cpu" and w.shape[1] >= LOW_MIN_INPUTS and _fused(w.dtype):
            x = th.ops.mkldnn._linear_pointwise(x, w, b, "relu", [], "")
        else:
            x = th.addmm(b, x, w.t()).relu_()
    return x.float(), inputs


def backward(
    ws: Weights, inputs: list[th.Tensor], grad: th.Tensor, *, param_grads: bool = True,
    input_grad: bool = False,
) -> tuple[list[tuple[th.Tensor, th.Tensor]], th.Tensor | None]:
    """Back-propagate ``grad`` (d loss / d output, (B, D_out)) through a ReLU MLP.

    Args:
        ws: the weights the forward pass ran with (:func:`weights`).
        inputs: each layer's input from :func:`forward`.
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


def set_grads(linears: Sequence[nn.Linear], grads: list[tuple[th.Tensor, th.Tensor]]) -> None:
    """Store (d weight, d bias) per layer in the layers' ``.grad`` (trainable ones only)."""
    for lin, (dw, db) in zip(linears, grads, strict=True):
        if lin.weight.requires_grad:
            lin.weight.grad = dw
        if lin.bias.requires_grad:
            lin.bias.grad = db
