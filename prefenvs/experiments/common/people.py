"""People as teachers of an experiment: the labelling page or this terminal.

One place for the configs' ``teacher: web|terminal`` (``option_session``, ``validation_study``)
and ``answered_by: web|terminal`` (``feedback_kinds``): all build their person here, so the
page, the terminal prompts and the label store behave the same in every experiment kind.
"""

from __future__ import annotations

import os
from typing import Any, Literal

from oracles.labels.store import LabelStore

PersonKind = Literal["web", "terminal"]


def person_teacher(kind: PersonKind, store: LabelStore | str | os.PathLike[str], *,
                   labeller: str = "", session: str | None = None, render: Any = None,
                   reuse_answers: bool = False) -> Any:
    """A person who answers every query kind, each answer committed to ``store`` first.

    Args:
        kind: ``"web"``, the labelling page served on ``store`` in this process (on a free
            port; the URL is printed); ``"terminal"``, prompts at this terminal.
        store: the run's label store (or its path).
        labeller: the person's labeller id. With ``web``, "" lets the page ask for it and a
            set id is carried by the printed URL (``&labeller=``); with ``terminal``, ""
            means ``terminal``.
        session: the session recorded with each answer.
        render: real frames for the clips (:func:`oracles.human.render.ensure_media`); None
            draws plots of the queries.
        reuse_answers: with ``terminal``, answer a query already answered in ``store`` from
            it without asking again (a resumed run; the page always does).

    Returns:
        A :class:`oracles.human.WebTeacher` (call ``close()`` to stop its page), or a
        :class:`oracles.labels.recording.RecordingTeacher` around a
        :class:`oracles.human.TerminalTeacher`.

    Raises:
        ValueError: for an unknown ``kind`` or an invalid labeller id.
    """
    if kind == "web":
        from oracles.human.web import WebTeacher

        return WebTeacher(store, serve=True, port=0, timeout=None, labeller=labeller,
                          session=session, render=render)
    if kind == "terminal":
        from oracles.human.terminal import TerminalTeacher
        from oracles.labels.recording import RecordingTeacher

        return RecordingTeacher(TerminalTeacher(labeller=labeller or "terminal", render=render),
                                store, session=session, reuse_answers=reuse_answers)
    raise ValueError(f"a person answers at 'web' or 'terminal', got {kind!r}")
