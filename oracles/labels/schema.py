"""The JSON Schema of a labels-file line, shipped with the package and checked on every import.

``labels.schema.json`` (JSON Schema draft 2020-12, beside this module) describes one line of a
labels file: the envelope (``format``, ``version``, ``seq``, ``query_id``, ``teacher``,
``created``), the ``query`` payload of every kind (``choice``, ``rating``, ``comparison``,
``ranking``, dispatched on ``kind``) and the ``answer`` payload of every kind. Other tools can
validate a file with it; :func:`check_line` is what :mod:`oracles.labels.jsonl` runs on each
line. What a schema cannot say is checked in Python after it: array shapes agree with each
other and with their bytes, ``query_id`` is the query's content id, the answer fits its query
(an index in range, stars on the scale), teacher ids are printable, and one teacher gives one
query one answer at one ``created``.

Two validators, each compiled once per process: :mod:`jsonschema_rs` (Rust, draft 2020-12 as
the schema declares; about 15 us a line, a hundred times :mod:`jsonschema`'s 1.7 ms) decides
whether a line matches, and only a line it refuses goes to :mod:`jsonschema` (the reference
implementation), whose :func:`~jsonschema.exceptions.best_match` words the error. Where the two
disagree, the stricter wins: jsonschema-rs reads ``pattern`` as ECMA-262, where ``$`` does not
match before a final newline as Python's :mod:`re` does. Without jsonschema-rs installed,
:mod:`jsonschema` alone decides, slower.
"""

from __future__ import annotations

import json
from functools import cache
from importlib import resources
from typing import Any

from oracles.serialization import short_repr

__all__ = ["SCHEMA_FILE", "labels_schema", "check_line", "schema_errors"]

SCHEMA_FILE = "labels.schema.json"
"""File name of the schema inside the ``oracles.labels`` package."""


@cache
def labels_schema() -> dict[str, Any]:
    """The schema of one labels-file line, as a dict (read from the installed package)."""
    text = resources.files("oracles.labels").joinpath(SCHEMA_FILE).read_text(encoding="utf-8")
    return json.loads(text)


@cache
def _validator() -> Any:
    from jsonschema import Draft202012Validator

    schema = labels_schema()
    Draft202012Validator.check_schema(schema)
    return Draft202012Validator(schema)


@cache
def _rs_validator() -> Any | None:
    """jsonschema-rs's compiled validator of the schema, or None where it is not installed."""
    try:
        import jsonschema_rs
    except ImportError:  # a declared dependency; without it the reference validator decides
        return None
    return jsonschema_rs.validator_for(labels_schema())


def _where(path: Any) -> str:
    out = ""
    for part in path:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out or "the line"


def _message(err: Any) -> str:
    """The validator's message, or a short one where it would quote a long value."""
    if err.validator in ("maxLength", "minLength") and isinstance(err.instance, str):
        side = "longer" if err.validator == "maxLength" else "shorter"
        return (f"a str of {len(err.instance)} characters, {side} than the limit of "
                f"{err.validator_value} ({err.validator})")
    if len(err.message) <= 200:
        return err.message
    return (f"{short_repr(err.instance)} fails {err.validator} "
            f"{short_repr(err.validator_value)}")


def schema_errors(obj: Any) -> list[str]:
    """The schema's most relevant violation by ``obj`` (a parsed line), or [] if it matches.

    It reads ``"at <path>: <message>"``, e.g. ``"at answer.mu: 0.7 is not one of [0.0, 0.5,
    1.0, None]"``.
    """
    fast = _rs_validator()
    if (fast if fast is not None else _validator()).is_valid(obj):
        return []
    from jsonschema.exceptions import best_match

    err = best_match(_validator().iter_errors(obj))
    if err is not None:
        return [f"at {_where(err.absolute_path)}: {_message(err)}"]
    rs = next(fast.iter_errors(obj))  # only jsonschema-rs refused it (see the module)
    return [f"at {_where(rs.instance_path)}: {short_repr(rs.message, 200)}"]


def check_line(obj: Any) -> None:
    """Raise ValueError naming the first violations unless ``obj`` matches the line schema."""
    errors = schema_errors(obj)
    if errors:
        raise ValueError(f"does not match the labels schema ({SCHEMA_FILE}): " + "; ".join(errors))
