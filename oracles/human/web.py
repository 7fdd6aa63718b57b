"""The learner side of the labelling page: a teacher that waits for a person's answer."""

from __future__ import annotations

import os
import sys
import time
from typing import IO

from oracles.errors import PrefenvsError
from oracles.human import app as _app
from oracles.human.app import LabelServer
from oracles.human.ids import check_labeller
from oracles.human.render import Renderer, ensure_media
from oracles.labels.store import LabelStore, StoredAnswer, UsesLabelStore
from oracles.protocols import AnswersEveryKind
from oracles.queries import (
    Answer,
    Query,
    check_answer,
)

__all__ = ["WebTeacher", "LabelTimeoutError"]


class LabelTimeoutError(PrefenvsError, TimeoutError):
    """No person answered a query within the teacher's timeout (the query stays open)."""


class WebTeacher(AnswersEveryKind, UsesLabelStore):
    """Asks people through the labelling page: writes each query, waits for its answer.

    Implements :class:`~oracles.protocols.ChoiceTeacher`, :class:`~oracles.protocols.RatingTeacher`
    and :class:`~oracles.protocols.ComparisonTeacher`. Each call stores the query (so the page
    shows it), renders its clips when ``render`` is given, and polls the store until an answer
    to that query is there; training pauses meanwhile and resumes with the answer.

    Restarts lose nothing: the page commits answers to the store, not to this object, and a
    query's id is its content, so a learner re-run with the same seed asks the same query again
    and gets the answer given while it was down at once; a restarted page shows the queries that
    are still open. A query asked again after it was answered gets that answer again (to ask a
    person twice, make the queries differ, e.g. in ``context``).

    Args:
        store: the label store (or its path, created when missing) that the page serves.
        timeout: longest wait for one answer [s]; None waits forever. On timeout
            :class:`LabelTimeoutError` is raised and the query stays open.
        poll_interval: seconds between looks at the store (default 0.5).
        remind_every: seconds between "still waiting" messages (default 30).
        render: real frames for the clips (e.g. from the env's ``rgb_array`` rendering), see
            :func:`oracles.human.render.ensure_media`; None lets the page draw trajectory plots.
        serve: start the labelling page in this process (on a background thread).
        host: interface of that page (default 127.0.0.1).
        port: port of that page (default 8765; 0 picks a free one).
        url: where people find the page, for the waiting message when it runs elsewhere; None
            says how to start it.
        labeller: with ``serve``, the labeller id the page is pre-filled with; the printed
            URL then ends in ``&labeller=<id>`` ("" lets the person type it on the page).
        session: session recorded with each new query.
        verbose: 0 silent, 1 (default) the waiting messages.
        stream: where messages go (default ``sys.stderr``).
    """

    def __init__(
        self,
        store: LabelStore | str | os.PathLike[str],
        *,
        timeout: float | None = None,
        poll_interval: float = 0.5,
        remind_every: float = 30.0,
        render: Renderer | None = None,
        serve: bool = False,
        host: str = "127.0.0.1",
        port: int = 8765,
        url: str | None = None,
        labeller: str = "",
        session: str | None = None,
        verbose: int = 1,
        stream: IO[str] | None = None,
    ):
        if timeout is not None and timeout < 0:
            raise ValueError(f"timeout must be >= 0 seconds or None, got {timeout}")
        if not poll_interval > 0:
            raise ValueError(f"poll_interval must be > 0 seconds, got {poll_interval}")
        if not remind_every > 0:
            raise ValueError(f"remind_every must be > 0 seconds, got {remind_every}")
        if labeller:
            check_labeller(labeller)
        self._open_store(store)  # self.store: where queries go and answers come from
        self.timeout = timeout
        self.poll_interval = poll_interval
        self.remind_every = remind_every
        self.render = render
        self.session = session
        self.verbose = verbose
        self.stream = stream
        self.server: LabelServer | None = None
        """The page started by ``serve=True``, else None."""
        if serve:
            self.server = _app.serve(self.store, host=host, port=port, render=render,
                                     labeller=labeller)
            url = self.server.url
        self.url = url
        """Where the page is, or None when unknown."""
        if self.server is not None:
            self._say(f"labelling page: {self.url} (label store {self.store.path})")
        self.last_answer: StoredAnswer | None = None
        """The stored answer returned last (its ``teacher`` is the person, ``human:<id>``)."""

    @property
    def teacher_id(self) -> str:
        """Who gave the answer returned last (``human:<labeller>``); ``"human"`` before any.

        A :class:`~oracles.labels.recording.RecordingTeacher` around this teacher records each
        answer under the person who gave it on the page.
        """
        return self.last_answer.teacher if self.last_answer is not None else "human"

    def _say(self, message: str) -> None:
        if self.verbose >= 1:
            out = self.stream if self.stream is not None else sys.stderr
            out.write(f"prefenvs: {message}\n")
            out.flush()

    def _where(self) -> str:
        if self.url is not None:
            return f"open {self.url}"
        return f"start the page with `prefenvs label --store {self.store.path}`"

    def _handle(self, query: Query, expected: type) -> Answer:
        if not isinstance(query, expected):
            raise TypeError(
                f"WebTeacher expected a {expected.__name__} query, got {type(query).__name__}"
            )
        qid = self.store.add_query(query, session=self.session)
        if self.render is not None:
            ensure_media(self.store.path, query, self.render)
        start = time.monotonic()
        next_reminder = start + self.remind_every
        announced = False
        while True:
            stored = self.store.answers(query_id=qid, limit=1)
            if stored:
                answer = stored[0].answer
                check_answer(query, answer)
                self.last_answer = stored[0]
                if announced:
                    self._say(
                        f"got the answer to {query.kind} query {qid} from {stored[0].teacher}"
                    )
                return answer
            now = time.monotonic()
            if not announced:
                self._say(
                    f"waiting for a person to answer {query.kind} query {qid}: {self._where()}"
                )
                announced = True
            elif now >= next_reminder:
                self._say(
                    f"still waiting for {query.kind} query {qid} ({now - start:.0f} s): "
                    f"{self._where()}"
                )
                next_reminder = now + self.remind_every
            if self.timeout is not None and now - start >= self.timeout:
                raise LabelTimeoutError(
                    f"no answer to {query.kind} query {qid} within timeout={self.timeout} s; "
                    f"the query stays open in {self.store.path}, so a re-run gets its answer "
                    "once someone gives it"
                )
            wait = self.poll_interval
            if self.timeout is not None:
                wait = min(wait, max(self.timeout - (now - start), 0.0) + 1e-3)
            time.sleep(wait)

    def close(self) -> None:
        """Stop the page started here (if any) and close a store opened here."""
        if self.server is not None:
            self.server.shutdown()
            self.server = None
        super().close()

    def __repr__(self) -> str:
        return f"WebTeacher({str(self.store.path)!r}, url={self.url!r}, timeout={self.timeout})"

