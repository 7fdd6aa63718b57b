"""How a person sees an option's objectives, on the labelling page and at the terminal alike.

Each objective gets a name (the query's ``context["objective_names"]``, else ``SSE``,
``angular``, ``jerk`` for three objectives, else ``objective 1``, ...) and, where the option
has preference-space coordinates, its place on the front's scale: the objective min-max
normalized over the front, 0 = the front's best, 1 = its worst. A person reads that at a
glance; the raw value (often 1e-9 for an SSE in m^2) comes after it.
"""

from __future__ import annotations

from typing import NamedTuple

from oracles.queries import Choice, Option, Ranking

__all__ = ["ObjectiveRow", "objective_names", "objective_rows", "format_objectives"]

_ELMAP_NAMES = ("SSE", "angular", "jerk")
"""The elastic-map objectives, in the order their fronts give them."""


class ObjectiveRow(NamedTuple):
    """One objective of one option, as a person is shown it."""

    name: str
    """The objective's name."""
    fraction: float | None
    """Its place on the front's scale, in [0, 1] (0 = the front's best); None when unknown."""
    value: float
    """Its raw value."""


def objective_names(query: Choice | Ranking) -> list[str]:
    """The names of the options' objectives (see the module's docstring)."""
    k = query.options[0].objectives.shape[0]
    names = query.context.get("objective_names")
    if isinstance(names, list) and len(names) == k and all(isinstance(n, str) for n in names):
        return names
    return list(_ELMAP_NAMES) if k == 3 else [f"objective {i + 1}" for i in range(k)]


def objective_rows(query: Choice | Ranking, option: Option) -> list[ObjectiveRow]:
    """One :class:`ObjectiveRow` per objective of ``option`` (an option of ``query``)."""
    names = objective_names(query)
    fractions = (option.preference.tolist() if option.preference is not None
                 else [None] * len(names))
    return [ObjectiveRow(n, f, v) for n, f, v in
            zip(names, fractions, option.objectives.tolist(), strict=True)]


def format_objectives(rows: list[ObjectiveRow]) -> str:
    """One line of text: ``"SSE 0.12 (1.328e-09), angular 0.50 (64.61), jerk 0.00 (2.9e-07)"``.

    Each fraction is printed with two decimals and the raw value in brackets with four
    significant digits (the page's bar label and its hover text); without a fraction, only the
    raw value.
    """
    return ", ".join(f"{r.name} {r.fraction:.2f} ({r.value:.4g})" if r.fraction is not None
                     else f"{r.name} {r.value:.4g}" for r in rows)
