"""Checks shared by the envs: continuous actions and ``reset(options=...)``.

Actions must be real, of the right size, finite and (optionally) in range; reset options a
mapping of known keys.
"""

from __future__ import annotations

import math
from collections.abc import Collection, Mapping
from typing import Any

import numpy as np

__all__ = ["box_action", "refuse_complex", "reset_options"]


def refuse_complex(values: Any, where: str, name: str = "action") -> None:
    """Raise ValueError if ``values`` holds complex numbers.

    ``np.asarray(values, dtype=float)`` would drop their imaginary part with only a
    ``ComplexWarning``, so an agent's complex action would run as another action.
    """
    try:
        kind = np.asarray(values).dtype.kind
    except (TypeError, ValueError):
        return  # not an array at all: the float conversion names the problem
    if kind == "c":
        raise ValueError(f"{where}: {name} must be real numbers, got complex values "
                         f"{values!r}; the imaginary part would be dropped")


def reset_options(options: Any, allowed: Collection[str], where: str) -> dict[str, Any]:
    """``reset(options=...)`` as a dict, or raise ValueError naming the problem.

    Args:
        options: what the caller passed; None is no options.
        allowed: the option keys the env takes (empty: none).
        where: the env's name, for the message.

    Raises:
        ValueError: ``options`` is not a mapping, or holds a key not in ``allowed``.
    """
    if options is None:
        return {}
    if not isinstance(options, Mapping):
        raise ValueError(f"{where}: reset options must be a dict or None, got "
                         f"{type(options).__name__} {options!r}")
    unknown = sorted(map(repr, set(options) - set(allowed)))
    if unknown:
        takes = ", ".join(repr(k) for k in allowed) if allowed else "none"
        raise ValueError(f"{where}: unknown reset option(s) {', '.join(unknown)}; "
                         f"the options it takes: {takes}")
    return dict(options)


def box_action(
    action: Any,
    shape: tuple[int, ...],
    where: str,
    *,
    bounds: tuple[float, float] | None = None,
) -> np.ndarray:
    """Return ``action`` as a float64 array of ``shape``, or raise ValueError saying why not.

    Args:
        action: the action an agent passed to ``step``.
        shape: the shape of the env's action space.
        where: the env's name, for the message (e.g. ``"SocialNav-v0"``).
        bounds: ``(low, high)`` to refuse values outside (the action space), or None to leave
            range handling to the env (e.g. clipping).

    Raises:
        ValueError: if ``action`` is not real numbers, has another number of entries, holds
            NaN or inf, or (with ``bounds``) a value outside them; the message names the index.
    """
    refuse_complex(action, where)
    try:
        a = np.asarray(action, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(
            f"{where}: action must be numbers of shape {shape}, got {action!r}"
        ) from exc
    if a.size != math.prod(shape):
        raise ValueError(f"{where}: action must have shape {shape}, got shape {a.shape}")
    a = a.reshape(shape)
    bad = ~np.isfinite(a)
    if bad.any():
        i = tuple(int(k) for k in np.argwhere(bad)[0])
        raise ValueError(
            f"{where}: action must be finite, got {a[i]} at index {i[0] if len(i) == 1 else i} "
            f"({int(bad.sum())} non-finite of {a.size})"
        )
    if bounds is not None:
        low, high = bounds
        out = (a < low) | (a > high)
        if out.any():
            i = tuple(int(k) for k in np.argwhere(out)[0])
            raise ValueError(
                f"{where}: action must lie in the action space [{low}, {high}], got "
                f"{float(a[i])!r} at index {i[0] if len(i) == 1 else i} "
                f"({int(out.sum())} of {a.size} outside)"
            )
    return a
