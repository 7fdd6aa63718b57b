r"""The labelling page: a small Flask app that shows the open queries of a label store.

One query at a time, oldest first: a :class:`~oracles.queries.Comparison` as two videos with
left / right / equal / skip and a reason box, a :class:`~oracles.queries.Rating` as a video with
stars and confirm, a :class:`~oracles.queries.Choice` as interactive plotly plots of its options
against the demonstration with their objective values, a preview, and "back" where allowed, a
:class:`~oracles.queries.Ranking` as the same plots with an order built by keys or by dragging.
Every answer is validated, committed to the store (exclusively: the first answer to a query
wins), and only then acknowledged to the page.

HTTP interface (all JSON errors are ``{"error": message}``):

=====================================  =========================================================
``GET /``                              the next open query's page, or a page that waits for one
``GET /query/<id>``                    one query's page
``GET /media/<id>/<clip>.webm``        a clip of the query (rendered on first request)
``GET /api/next``                      ``{"query_id", "kind", "url", "pending"}`` (id None: none)
``POST /api/answer/<id>``              body ``{"labeller": str, "answer": {fields}}``;
                                       200 ``{"seq", "query_id", "teacher"}`` once committed
``GET /history``                       the answers recorded so far (text shown escaped)
=====================================  =========================================================

The routes are one Flask blueprint (:mod:`oracles.human.routes`) that :func:`create_app`
registers with the app's settings; the request checks below are in :mod:`oracles.human.guards`.

Security (the page answers for a person, so a stranger must not): every request must carry the
server's secret token (:attr:`LabelServer.url` ends in ``?token=...``; the page's script sends it
in the ``X-Prefenvs-Token`` header), except the static scripts. A write (POST) must also send it
in that header, be ``Content-Type: application/json`` (415 otherwise), and come from the page's
own origin: an ``Origin`` (or ``Sec-Fetch-Site``) naming another site is refused. Every request's
``Host`` must be an address of this server (no DNS rebinding). Refusals are 403 and change
nothing. The default host 127.0.0.1 keeps the page on this machine; another host warns (see
:func:`exposure_warning`).

Answer fields are those of the answer class: ``{"index": 1}`` or ``{"back": true}`` (choice),
``{"stars": 4}`` (rating), ``{"mu": 1.0, "text": "...", "per_objective": [...]}``
(comparison; ``mu`` null skips), ``{"tiers": [[2], [0, 1]]}`` (ranking, best first).
Status codes: 400 malformed request (not strict JSON, see below; missing or bad labeller),
403 wrong token, origin or host, 404 unknown query, 408 body not sent within the read timeout,
409 already answered, 413 request too large, 415 not JSON, 422 an answer that does not fit
the query (out of range, text too long), 503 the store is busy or the server is serving its
maximum of connections. A rejected request changes nothing, and no message shows the store's
path. Strict JSON (:func:`oracles.serialization.strict_loads`): UTF-8 only (no byte-order mark,
UTF-16 or UTF-32), no lone surrogates (``"\ud800"`` or the bytes ED A0 80), no key twice in
an object, no NaN/Infinity, no number that overflows or underflows a float64 (``1e400``,
``1e-400``) and no integer beyond its range (over 309 digits), no nesting deeper than the
parser allows. The server (:mod:`oracles.human.serving`) closes a connection silent for
``read_timeout`` seconds, serves at most ``max_connections`` at once, and logs requests with
the token redacted.
"""

from __future__ import annotations

import functools
import os
import re
import secrets
import threading
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any
from urllib.parse import urlencode

from flask import Flask
from werkzeug.serving import BaseWSGIServer

from oracles.human.guards import TOKEN_HEADER, allowed_host_names, exposure_warning, is_loopback
from oracles.human.ids import LABELLER_PATTERN, teacher_id
from oracles.human.render import Renderer
from oracles.human.routes import PageSettings, answer_summary, register_pages
from oracles.human.serving import (
    DEFAULT_MAX_CONNECTIONS,
    DEFAULT_READ_TIMEOUT,
    make_label_server,
)
from oracles.labels.jsonl import MAX_TEXT_CHARS
from oracles.labels.store import LabelStore

__all__ = [
    "LABELLER_PATTERN",
    "TOKEN_HEADER",
    "LabelServer",
    "create_app",
    "serve",
    "answer_summary",
    "check_port",
    "exposure_warning",
    "is_loopback",
    "teacher_id",
]

_TOKEN_PATTERN = re.compile(r"[A-Za-z0-9_-]{16,128}")
_HERE = Path(__file__).resolve().parent


_BUILD_LOCK = threading.Lock()
"""Builds apps one at a time: werkzeug compiles every route with :func:`ast.parse`, and on
CPython 3.11 two threads parsing at once can fail with "AST constructor recursion depth
mismatch" (a run serving its page in one thread while another builds a second app)."""


def _one_at_a_time(build: Callable[..., Flask]) -> Callable[..., Flask]:
    """``build`` under :data:`_BUILD_LOCK` (its signature and docstring kept)."""
    @functools.wraps(build)
    def locked(*args: Any, **kwargs: Any) -> Flask:
        with _BUILD_LOCK:
            return build(*args, **kwargs)
    return locked


@_one_at_a_time
def create_app(
    store: LabelStore | str | os.PathLike[str],
    *,
    render: Renderer | None = None,
    max_text: int = MAX_TEXT_CHARS,
    max_request_bytes: int = 1 << 20,
    labeller: str = "",
    token: str | None = None,
    host: str = "127.0.0.1",
    port: int | None = None,
) -> Flask:
    """Build the labelling app on a label store.

    Args:
        store: the label store, or its path (created when missing).
        render: real frames for the clips (see :func:`oracles.human.render.ensure_media`);
            None draws trajectory plots for clips a learner did not render ahead.
        max_text: longest reason text accepted, in characters (longer: 422).
        max_request_bytes: largest request body accepted, in bytes (larger: 413).
        labeller: labeller id pre-filled on the page ("" for none).
        token: the secret every request must carry (16-128 letters, digits, ``_`` or ``-``);
            None draws a fresh one (``secrets.token_urlsafe``).
        host: the address the server binds; decides which ``Host`` headers are accepted
            (loopback: localhost, 127.0.0.1, ::1; a wildcard such as 0.0.0.0: any IP literal and
            this machine's names; another name or IP: that one and this machine's names).
        port: the port served; None accepts any port in ``Host`` (:func:`serve` sets
            ``app.config["LABEL_PORT"]`` once bound).

    Returns:
        The Flask app; ``app.config["LABEL_STORE"]`` is the store, ``app.config["LABEL_TOKEN"]``
        the token. Apps are built one at a time, so threads may each build one.

    Raises:
        ValueError: if ``max_text`` is negative or ``token`` is malformed.
    """
    if max_text < 0:
        raise ValueError(f"max_text must be >= 0 characters, got {max_text}")
    token = secrets.token_urlsafe(24) if token is None else token
    if not isinstance(token, str) or not _TOKEN_PATTERN.fullmatch(token):
        raise ValueError(
            "token must be 16-128 letters, digits, '_' or '-' (or None for a fresh one), "
            f"got {'a str of length ' + str(len(token)) if isinstance(token, str) else token!r}"
        )
    allowed_hosts = allowed_host_names(host)
    store = store if isinstance(store, LabelStore) else LabelStore(store)
    app = Flask(
        "oracles.human",
        template_folder=str(_HERE / "templates"),
        static_folder=str(_HERE / "static"),
    )
    app.config.update(
        LABEL_STORE=store, MAX_CONTENT_LENGTH=max_request_bytes, LABEL_TOKEN=token,
        LABEL_PORT=port,
    )
    register_pages(app, PageSettings(
        store=store, token=token, allowed_hosts=allowed_hosts, render=render, max_text=max_text,
        max_request_bytes=max_request_bytes, labeller=labeller,
    ))
    return app


@dataclass
class LabelServer:
    """A labelling app served on a background thread (see :func:`serve`)."""

    server: BaseWSGIServer
    """The werkzeug server."""
    thread: threading.Thread
    """The thread running ``serve_forever``."""
    store: LabelStore
    """The label store the app answers from."""
    owns_store: bool = field(default=False)

    token: str = ""
    """The secret every request must carry (part of :attr:`url`)."""
    labeller: str = ""
    """The labeller id the page is pre-filled with; :attr:`url` carries it when set."""

    @property
    def base_url(self) -> str:
        """Address of the page without the token, e.g. ``http://127.0.0.1:8765/``."""
        host, port = self.server.server_address[:2]
        host = f"[{host}]" if ":" in host else host
        return f"http://{host}:{port}/"

    @property
    def url(self) -> str:
        """URL to open: ``http://127.0.0.1:8765/?token=...`` (share it only with labellers).

        With a :attr:`labeller`, ``&labeller=<id>`` follows, so the page knows who answers.
        """
        args = {"token": self.token, **({"labeller": self.labeller} if self.labeller else {})}
        return f"{self.base_url}?{urlencode(args)}"

    def shutdown(self) -> None:
        """Stop serving and wait for the thread (answers already committed are kept)."""
        self.server.shutdown()
        self.thread.join()
        self.server.server_close()
        if self.owns_store:
            self.store.close()

    def __enter__(self) -> LabelServer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.shutdown()


def check_port(port: object) -> int:
    """Return ``port`` if it is a TCP port in [1, 65535] or 0 (pick a free one), else raise.

    Raises:
        ValueError: naming the port and the range.
    """
    if isinstance(port, bool) or not isinstance(port, int) or not 0 <= port <= 65535:
        raise ValueError(
            f"port must be an int in [1, 65535], or 0 to pick a free one, got {port!r}"
        )
    return port


def serve(
    store: LabelStore | str | os.PathLike[str],
    *,
    host: str = "127.0.0.1",
    port: int = 8765,
    render: Renderer | None = None,
    background: bool = True,
    read_timeout: float | None = DEFAULT_READ_TIMEOUT,
    max_connections: int = DEFAULT_MAX_CONNECTIONS,
    **app_kwargs: Any,
) -> LabelServer:
    """Serve the labelling page for a label store.

    Args:
        store: the label store, or its path (created when missing).
        host: interface to bind; the default 127.0.0.1 keeps the page on this machine.
            Another host (e.g. 0.0.0.0) warns (:func:`exposure_warning`): the token is then
            all that keeps the network out.
        port: TCP port in [1, 65535], or 0 to pick a free one (read it from
            :attr:`LabelServer.url`).
        render: real frames for clips, see :func:`create_app`.
        background: True serves on a daemon thread and returns at once; False serves in this
            thread until interrupted (Ctrl-C) and then returns the stopped server.
        read_timeout: seconds a connection may stay silent before it is closed (default 10;
            None: no timeout), see :mod:`oracles.human.serving`.
        max_connections: connections served at once (default 64); one more gets 503.
        **app_kwargs: passed to :func:`create_app` (``max_text``, ``labeller``, ...).

    Returns:
        The :class:`LabelServer` (call :meth:`LabelServer.shutdown` when done).

    Raises:
        ValueError: if ``port`` is not an int in [0, 65535], or ``read_timeout`` or
            ``max_connections`` is out of range.
        OSError: if the port is taken.
    """
    check_port(port)
    warning = exposure_warning(host)
    if warning is not None:
        warnings.warn(warning, stacklevel=2)
    owns = not isinstance(store, LabelStore)
    store = store if isinstance(store, LabelStore) else LabelStore(store)
    try:
        app = create_app(store, render=render, host=host, **app_kwargs)
        server = make_label_server(host, port, app, token=app.config["LABEL_TOKEN"],
                                   read_timeout=read_timeout, max_connections=max_connections)
    except SystemExit:  # werkzeug reports a bind failure by printing it and exiting
        if owns:
            store.close()
        raise OSError(f"cannot listen on {host}:{port} (address in use or not allowed)") from None
    except BaseException:
        if owns:
            store.close()
        raise
    app.config["LABEL_PORT"] = server.server_port
    thread = threading.Thread(target=server.serve_forever, name="prefenvs-label", daemon=True)
    handle = LabelServer(server=server, thread=thread, store=store, owns_store=owns,
                         token=app.config["LABEL_TOKEN"],
                         labeller=app_kwargs.get("labeller", ""))
    if background:
        thread.start()
        return handle
    try:
        server.serve_forever()
    except KeyboardInterrupt:
        pass
    finally:
        server.server_close()
        if owns:
            store.close()
    return handle
