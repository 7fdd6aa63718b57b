"""Checks shared by the envs: actions and ``reset(options=...)``.

Continuous actions must be real numbers, of the right size, finite and (optionally) in range;
discrete actions an integer (not a bool) of the space; reset options a mapping of known keys.
Each check raises ValueError naming the problem (gymnasium's convention), never ``assert``,
which ``python -O`` removes.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Collection, Mapping
from typing import Any

import numpy as np

__all__ = ["box_action", "discrete_action", "refuse_non_real", "reset_options"]


def refuse_non_real(values: Any, where: str, name: str = "action") -> None:
    """Raise ValueError if ``values`` holds complex numbers, text or other non-numbers.

    ``np.asarray(values, dtype=float)`` would drop the imaginary part of complex numbers with
    only a ``ComplexWarning``, parse ``"0.5"`` as 0.5 and turn ``None`` into NaN, so such an
    action would run as another action (or fail with an unrelated message). Bools are numbers
    here, as for :class:`gymnasium.spaces.Box`.

    Args:
        values: what the caller passed (a number, a sequence, an array).
        where: the env's name, for the message.
        name: what ``values`` is, for the message (``"action"``, ``"start"``).

    Raises:
        ValueError: ``values`` is complex, strings or bytes, or holds anything that is not a
            real number (None, objects).
    """
    try:
        arr = np.asarray(values)
    except (TypeError, ValueError):
        return  # ragged or otherwise not an array: the float conversion names the problem
    kind = arr.dtype.kind
    if kind == "c":
        raise ValueError(f"{where}: {name} must be real numbers, got complex values "
                         f"{values!r}; the imaginary part would be dropped")
    if kind in "USV" or (kind == "O" and not all(
            isinstance(v, numbers.Real) for v in arr.flat)):
        what = "text " if kind in "US" else "" if values is None else f"{type(values).__name__} "
        raise ValueError(f"{where}: {name} must be numbers, got {what}{values!r}")


def discrete_action(action: Any, n: int, where: str) -> int:
    """Return ``action`` as an int in ``[0, n - 1]``, or raise ValueError saying why not.

    Accepts what :meth:`gymnasium.spaces.Discrete.contains` accepts (a Python or NumPy integer,
    or a 0-d integer array, as SB3 passes) except bools: ``True`` is not action 1.

    Args:
        action: the action an agent passed to ``step``.
        n: the number of actions (``Discrete(n)``, starting at 0).
        where: the env's name, for the message.

    Raises:
        ValueError: ``action`` is a bool, not an integer (a float, complex, NaN, text, None, an
            array of shape other than ()) or outside ``[0, n - 1]``.
    """
    integral = isinstance(action, numbers.Integral) or (
        isinstance(action, (np.ndarray, np.generic)) and action.shape == ()
        and np.issubdtype(action.dtype, np.integer))
    if (isinstance(action, (bool, np.bool_)) or not integral
            or not 0 <= int(action) < n):
        raise ValueError(f"{where}: action must be an integer in [0, {n - 1}], got {action!r}")
    return int(action)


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
        ValueError: if ``action`` is not real numbers (complex, text, None), has another
            number of entries, holds NaN or inf, or (with ``bounds``) a value outside them; the
            message names the index.
    """
    refuse_non_real(action, where)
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
