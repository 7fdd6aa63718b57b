"""Exact, JSON-able encoding of arrays and metadata for queries, answers and the label store.

Arrays are stored as ``{"dtype": "<f8", "shape": [n, d], "data": "<base64>"}``: the bytes are
little-endian and C-ordered, so a float64 array comes back bit for bit (including ``-0.0``).
Metadata (``meta``/``context`` dicts) must be plain JSON: string keys; str, int, float, bool,
None, lists and dicts; no NaN or infinity. :func:`canonical_json` gives one byte string per value
(sorted keys, no whitespace), which is what content ids are hashed from.
"""

from __future__ import annotations

import base64
import codecs
import hashlib
import json
import math
import re
import sys
from collections.abc import Mapping
from typing import Any

import numpy as np

__all__ = [
    "encode_array",
    "decode_array",
    "json_copy",
    "canonical_json",
    "content_id",
    "canonical_id",
    "strict_loads",
    "check_text",
    "replace_lone_surrogates",
    "short_repr",
]

_ARRAY_KEYS = frozenset({"dtype", "shape", "data"})


def encode_array(arr: np.ndarray) -> dict[str, Any]:
    """Encode a numeric array exactly as a JSON-able dict.

    Args:
        arr: any real numeric array (bool, int, uint or float dtype).

    Returns:
        ``{"dtype": str, "shape": list[int], "data": str}`` with little-endian, C-ordered bytes
        in base64.

    Raises:
        ValueError: if the dtype is not a real numeric type.
    """
    arr = np.asarray(arr)
    if arr.dtype.kind not in "biuf":
        raise ValueError(f"only real numeric arrays can be encoded, got dtype {arr.dtype}")
    little = np.ascontiguousarray(arr, dtype=arr.dtype.newbyteorder("<"))
    return {
        "dtype": little.dtype.str,
        "shape": list(little.shape),
        "data": base64.b64encode(little.tobytes()).decode("ascii"),
    }


def decode_array(obj: Any, *, field: str = "array") -> np.ndarray:
    """Decode an array written by :func:`encode_array`.

    Args:
        obj: the dict written by :func:`encode_array`.
        field: name used in error messages.

    Returns:
        A new read-only array with the stored dtype, shape and bytes.

    Raises:
        ValueError: if ``obj`` is not a well-formed encoded array.
    """
    if not isinstance(obj, Mapping) or set(obj) != _ARRAY_KEYS:
        raise ValueError(
            f"{field} must be an encoded array (a dict with keys 'data', 'dtype', 'shape'), "
            f"got {_describe(obj)}"
        )
    try:
        dtype = np.dtype(obj["dtype"])
        shape = tuple(int(s) for s in obj["shape"])
        raw = base64.b64decode(obj["data"], validate=True)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{field} is not a valid encoded array: {exc}") from exc
    if dtype.kind not in "biuf":
        raise ValueError(f"{field} must have a real numeric dtype, got {dtype}")
    expected = math.prod(shape) * dtype.itemsize
    if len(raw) != expected:
        raise ValueError(
            f"{field} holds {len(raw)} bytes, but dtype {dtype.str} and shape {shape} "
            f"need {expected}"
        )
    arr = np.frombuffer(raw, dtype=dtype).reshape(shape).copy()
    arr.flags.writeable = False
    return arr


def json_copy(value: Any, *, field: str) -> Any:
    """Return a plain-JSON deep copy of ``value``, or raise naming the offending entry.

    Tuples become lists and numpy scalars become Python scalars; everything else must already
    be plain JSON.

    Args:
        value: a dict, list, str, int, float, bool or None (nested).
        field: name used in error messages, e.g. ``"Choice.context"``.

    Returns:
        The copy.

    Raises:
        ValueError: for non-string keys, NaN/inf, arrays or other non-JSON values.
    """
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, str):
        return check_text(value, field)
    if value is None or isinstance(value, (bool, int)):
        return value
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ValueError(f"{field} must be finite, got {value}")
        return float(value)
    if isinstance(value, Mapping):
        out = {}
        for key, item in value.items():
            if not isinstance(key, str):
                raise ValueError(
                    f"{field} must have string keys (JSON), got key {key!r} of type "
                    f"{type(key).__name__}"
                )
            check_text(key, f"{field} key")
            out[key] = json_copy(item, field=f"{field}[{key!r}]")
        return out
    if isinstance(value, (list, tuple)):
        return [json_copy(item, field=f"{field}[{i}]") for i, item in enumerate(value)]
    hint = "; convert arrays with .tolist()" if isinstance(value, np.ndarray) else ""
    raise ValueError(
        f"{field} must be plain JSON (dict, list, str, int, float, bool, None), "
        f"got {type(value).__name__}{hint}"
    )


def canonical_json(value: Any) -> str:
    """Serialize plain JSON with sorted keys and no whitespace (one string per value)."""
    return json.dumps(value, sort_keys=True, separators=(",", ":"), allow_nan=False)


def _reject_constant(name: str) -> float:
    raise ValueError(f"{name} is not allowed (only finite numbers)")


_FLOAT_MAX_DIGITS = len(str(int(sys.float_info.max)))  # 309
_NONZERO_MANTISSA = re.compile(r"[1-9]")
_SURROGATE = re.compile("[\ud800-\udfff]")
_SURROGATE_ESCAPE = re.compile(r"\\u[dD][89a-fA-F]")
"""A JSON escape of a surrogate (``\\ud800``): the only way parsed UTF-8 text gets one."""


def _finite_float(text: str) -> float:
    value = float(text)
    if not math.isfinite(value):
        raise ValueError(f"the number {text[:40]} overflows a float64 (it must be finite)")
    if value == 0.0:
        mantissa = re.split(r"[eE]", text, maxsplit=1)[0]
        if _NONZERO_MANTISSA.search(mantissa):
            raise ValueError(
                f"the number {text[:40]} underflows a float64 (it would be read as 0.0; write 0 "
                "or a number of magnitude at least 5e-324)"
            )
    return value


def _float64_int(text: str) -> int:
    """An integer JSON number, refused beyond the float64 range (|n| > 1.8e308)."""
    digits = text.lstrip("-")
    if len(digits) > _FLOAT_MAX_DIGITS or abs(value := int(text)) > sys.float_info.max:
        raise ValueError(
            f"the integer {text[:20]}... ({len(digits)} digits) is out of range: JSON numbers "
            "here must fit a float64 (magnitude at most 1.8e308)"
        )
    return value


def _unique_keys(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in pairs:
        if key in out:
            raise ValueError(f"duplicate key {short_repr(key)} in an object (each key once)")
        out[key] = value
    return out


def check_text(text: str, name: str) -> str:
    r"""Return ``text`` if it is valid Unicode (encodable as UTF-8), else raise ValueError.

    A lone surrogate (``"\ud800"`` in JSON, or the bytes ED A0 80) is not a character: it
    cannot be written as UTF-8, so a page or a file holding it could not be shown or exported.
    """
    try:
        text.encode("utf-8")
    except UnicodeEncodeError as exc:
        raise ValueError(
            f"{name} holds a lone surrogate {text[exc.start]!r} at position {exc.start}, "
            "which is not a Unicode character (text must be valid UTF-8)"
        ) from None
    return text


def replace_lone_surrogates(value: Any) -> Any:
    """A copy of parsed JSON with each lone surrogate in a str value replaced by U+FFFD.

    For reading stores written before lone surrogates were refused: their text can then be
    shown and exported (keys are left as they are).
    """
    if isinstance(value, str):
        return _SURROGATE.sub("\ufffd", value)
    if isinstance(value, dict):
        return {k: replace_lone_surrogates(v) for k, v in value.items()}
    if isinstance(value, list):
        return [replace_lone_surrogates(v) for v in value]
    return value


def _check_strings(value: Any) -> None:
    """Refuse any str (key or value, at any depth) holding a lone surrogate."""
    stack = [value]
    while stack:
        item = stack.pop()
        if isinstance(item, str):
            check_text(item, "a JSON string")
        elif isinstance(item, dict):
            for key, sub in item.items():
                check_text(key, "a JSON key")
                stack.append(sub)
        elif isinstance(item, list):
            stack.extend(item)


_UTF_BOMS = (
    (codecs.BOM_UTF32_LE, "UTF-32"), (codecs.BOM_UTF32_BE, "UTF-32"),
    (codecs.BOM_UTF8, "UTF-8 with a byte-order mark"),
    (codecs.BOM_UTF16_LE, "UTF-16"), (codecs.BOM_UTF16_BE, "UTF-16"),
)


def _utf8_text(raw: bytes) -> str:
    """Decode JSON bytes as UTF-8 only: no BOM, no UTF-16/32, no surrogates (strict)."""
    for bom, name in _UTF_BOMS:
        if raw.startswith(bom):
            raise ValueError(f"the text is {name}; only UTF-8 without a byte-order mark is read")
    if b"\x00" in raw[:4]:  # JSON text starts with ASCII, so a NUL there is UTF-16 or UTF-32
        raise ValueError("the text is UTF-16 or UTF-32 (NUL bytes); only UTF-8 is read")
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ValueError(f"the text is not UTF-8: {exc}") from None


def strict_loads(text: str | bytes) -> Any:
    r"""Parse JSON from a file or a request, refusing what plain :func:`json.loads` lets through.

    Refused:

    - text that is not UTF-8 (bytes are decoded strictly: no byte-order mark, no UTF-16 or
      UTF-32, no encoded surrogates such as ED A0 80), and strings holding a lone surrogate
      (``"\ud800"``);
    - an object with a key twice (plain JSON readers keep the last silently);
    - ``NaN``/``Infinity``, floats that overflow a float64 (``1e400``) or underflow to zero
      (``1e-400``; subnormals such as ``5e-324`` are kept), integers beyond the float64 range
      (more than 1.8e308, i.e. over 309 digits);
    - nesting too deep for the parser.

    Raises:
        ValueError: for all of those and malformed JSON (the message says which).
    """
    if isinstance(text, (bytes, bytearray)):
        text = _utf8_text(bytes(text))
    elif text.startswith("\ufeff"):
        raise ValueError("the text starts with a byte-order mark; only UTF-8 without one is read")
    try:
        value = json.loads(text, parse_constant=_reject_constant, parse_float=_finite_float,
                           parse_int=_float64_int, object_pairs_hook=_unique_keys)
    except RecursionError:
        raise ValueError("nested too deeply") from None
    if _SURROGATE_ESCAPE.search(text) or not _is_utf8_text(text):  # else no string can hold one
        _check_strings(value)
    return value


def _is_utf8_text(text: str) -> bool:
    try:
        text.encode("utf-8")
    except UnicodeEncodeError:
        return False
    return True


def short_repr(value: Any, limit: int = 60) -> str:
    """``repr`` of an untrusted value for an error message, cut to ``limit`` characters."""
    try:
        text = repr(value)
    except ValueError:  # an int too long to print
        return "an int too long to print"
    return text if len(text) <= limit else text[: limit - 3] + "..."


def content_id(payload: Mapping[str, Any], *, length: int = 16) -> str:
    """Short hex SHA-256 of the canonical JSON of ``payload``."""
    return canonical_id(canonical_json(payload), length=length)


def canonical_id(canonical: str, *, length: int = 16) -> str:
    """:func:`content_id` of a payload already written as :func:`canonical_json` text."""
    return hashlib.sha256(canonical.encode("utf-8")).hexdigest()[:length]


def _describe(obj: Any) -> str:
    if isinstance(obj, Mapping):
        return f"a dict with keys {sorted(map(str, obj))}"
    return f"{type(obj).__name__}"
