"""Which CPU kernels work here, per dtype: probed once, never assumed from the CPU's name.

oneDNN builds its primitives for the instruction sets it finds at run time (and
``ONEDNN_MAX_CPU_ISA`` caps them). Some exist only on some CPUs: its fused bfloat16 linear +
ReLU (``torch.ops.mkldnn._linear_pointwise``) needs AVX512 (or AMX) and raises "could not
create a primitive descriptor" on an AVX2-only CPU, while bfloat16 ``addmm`` works everywhere
(emulated where there is no hardware support). The learners ask these probes before they
choose a kernel, so every precision runs on every x86-64 CPU, falling back with a warning.

Each probe runs a tiny product once (first call; cached) and returns None when the kernel works
or the reason it does not.
"""

from __future__ import annotations

import functools

import torch as th

__all__ = ["bfloat16_autocast_error", "bfloat16_matmul_error", "fused_linear_relu_error"]

_PROBE_INPUTS = 32
"""Width of the probes' products (as wide as the layers the learners run in these kernels)."""

_PROBE_ERRORS = (RuntimeError, AttributeError, NotImplementedError, TypeError)


def _reason(error: BaseException) -> str:
    return f"{type(error).__name__}: {str(error).splitlines()[0] if str(error) else ''}".strip()


@functools.cache
def fused_linear_relu_error(dtype: th.dtype = th.float32) -> str | None:
    """Why oneDNN's fused linear + ReLU kernel fails on CPU tensors of ``dtype``, or None.

    Also None only when the kernel's result is right (a ReLU of an all-threes product).
    """
    try:
        x = th.ones(2, _PROBE_INPUTS, dtype=dtype)
        w = th.full((4, _PROBE_INPUTS), 1.0 / _PROBE_INPUTS, dtype=dtype)
        b = th.tensor([-2.0, 0.0, 2.0, -0.5], dtype=dtype)
        out = th.ops.mkldnn._linear_pointwise(x, w, b, "relu", [], "")
    except _PROBE_ERRORS as error:
        return _reason(error)
    expected = th.tensor([0.0, 1.0, 3.0, 0.5]).expand(2, 4)
    if not th.allclose(out.float(), expected, atol=1e-2):
        return f"wrong result {out.float().tolist()} (expected {expected.tolist()})"
    return None


@functools.cache
def bfloat16_matmul_error() -> str | None:
    """Why the fast SAC step's bfloat16 products (addmm, mm, ReLU mask) fail here, or None."""
    try:
        x = th.ones(3, _PROBE_INPUTS, dtype=th.bfloat16)
        w = th.ones(4, _PROBE_INPUTS, dtype=th.bfloat16)
        h = th.addmm(th.zeros(4, dtype=th.bfloat16), x, w.t())
        g = th.ops.aten.threshold_backward(th.mm(h, w), x, 0)
        dw = th.mm(h.t(), x)
    except _PROBE_ERRORS as error:
        return _reason(error)
    if not (th.all(h == _PROBE_INPUTS) and th.all(dw == 3 * _PROBE_INPUTS) and
            th.all(g == 4 * _PROBE_INPUTS)):
        return "bfloat16 products gave wrong results"
    return None


@functools.cache
def bfloat16_autocast_error(device_type: str = "cpu") -> str | None:
    """Why a bfloat16-autocast linear layer's forward and backward pass fail, or None.

    Args:
        device_type: "cpu" or "cuda" (a torch device type).
    """
    try:
        layer = th.nn.Linear(_PROBE_INPUTS, 4, device=device_type)
        x = th.ones(3, _PROBE_INPUTS, device=device_type)
        with th.autocast(device_type, dtype=th.bfloat16):
            out = layer(x)
        out.float().sum().backward()
    except _PROBE_ERRORS as error:
        return _reason(error)
    if layer.weight.grad is None or not th.isfinite(layer.weight.grad).all():
        return "bfloat16 autocast gave no finite gradient"
    return None
