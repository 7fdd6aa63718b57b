"""The arithmetic of reward training: float32 or bfloat16 autocast, and where each is used."""

from __future__ import annotations

import contextlib
import warnings
from typing import Any, Literal, get_args

import torch as th

from agents.common.cpu_kernels import bfloat16_autocast_error

__all__ = ["PRECISIONS", "Precision", "resolve_precision", "training_autocast"]


Precision = Literal["auto", "float32", "bfloat16"]
"""The type of a ``precision`` argument."""

PRECISIONS: tuple[str, ...] = get_args(Precision)
"""Accepted ``precision`` values of :class:`RewardEnsemble`."""


def _has_fast_bfloat16(device: th.device) -> bool:
    """Whether bfloat16 matrix products run faster than float32 here (AMX CPUs, recent GPUs)."""
    if device.type == "cuda":  # native bfloat16 tensor cores from Ampere (compute 8.x) on
        return th.cuda.is_available() and th.cuda.get_device_capability(device)[0] >= 8
    if device.type == "cpu":
        is_amx = getattr(th.cpu, "_is_amx_tile_supported", None)
        try:
            return bool(is_amx()) if is_amx is not None else False
        except RuntimeError:
            return False
    return False


def resolve_precision(precision: str, device: th.device) -> Literal["float32", "bfloat16"]:
    """Turn a ``precision`` argument into the one used on ``device`` ("auto" decides).

    bfloat16 is used only where a bfloat16-autocast layer's forward and backward pass work here
    (probed once, :func:`agents.common.cpu_kernels.bfloat16_autocast_error`): "auto" then
    takes float32 silently, an explicit "bfloat16" with a warning that names the reason.

    Raises:
        ValueError: for a value outside :data:`PRECISIONS`.
    """
    if precision not in PRECISIONS:
        raise ValueError(f"precision must be one of {PRECISIONS}, got {precision!r}")
    if precision == "float32":
        return "float32"
    if precision == "auto" and not _has_fast_bfloat16(device):
        return "float32"
    error = bfloat16_autocast_error(device.type) if device.type in ("cpu", "cuda") else None
    if error is not None:
        if precision == "bfloat16":
            warnings.warn(f"reward precision 'bfloat16' fails on this {device.type} ({error}); "
                          "reward training runs in float32", stacklevel=3)
        return "float32"
    return "bfloat16"


def training_autocast(train_dtype: Literal["float32", "bfloat16"], device: th.device
                      ) -> contextlib.AbstractContextManager[Any]:
    """The context a training pass runs in on ``device``.

    Args:
        train_dtype: the resolved precision (:func:`resolve_precision`).
        device: where the pass runs.

    Returns:
        bfloat16 autocast for "bfloat16" (matrix products in bfloat16, float32 accumulation),
        a no-op context for "float32".
    """
    if train_dtype == "bfloat16":
        return th.autocast(device.type, dtype=th.bfloat16)
    return contextlib.nullcontext()
