"""The labelling page's HTTP server: bounded threads, read timeouts, and a log without the token.

Werkzeug's threaded development server starts one thread per connection with no limit and no
timeout, so a client that opens connections and sends nothing holds a thread each for ever
(2,000 of them held 2,004 threads, and a real request timed out). :func:`make_label_server`
serves the same WSGI app with:

- a per-connection socket timeout (``read_timeout`` seconds without a byte from the client, or
  without the client taking a byte of the response, closes the connection);
- at most ``max_connections`` connections served at once; a connection beyond that gets an
  immediate ``503`` (``Retry-After: 1``) and is closed, so slow clients cannot starve the
  server of threads and a labeller is told to retry instead of waiting;
- an access log that never shows the secret token (``token=[redacted]``).

A client that sends one byte just inside each timeout keeps its connection (a per-read timeout
cannot tell it from a slow network); ``max_connections`` bounds how many such clients can be
served at once.
"""

from __future__ import annotations

import json
import re
import socket
import threading
from typing import Any

from werkzeug.serving import ThreadedWSGIServer, WSGIRequestHandler

__all__ = ["DEFAULT_MAX_CONNECTIONS", "DEFAULT_READ_TIMEOUT", "make_label_server", "redact"]

DEFAULT_READ_TIMEOUT = 10.0
"""Seconds a connection may stay silent (or not read the response) before it is closed."""
DEFAULT_MAX_CONNECTIONS = 64
"""Connections served at once; a browser opens about 6 per labeller."""

_TOKEN_PARAM = re.compile(r"(token=)[^&\s\"']*", re.IGNORECASE)


def redact(text: str, secret: str) -> str:
    """``text`` with every ``token=...`` value and every copy of ``secret`` replaced."""
    text = _TOKEN_PARAM.sub(r"\1[redacted]", text)
    return text.replace(secret, "[redacted]") if secret else text


class _LabelRequestHandler(WSGIRequestHandler):
    """Werkzeug's handler with a socket timeout and a log that redacts the token."""

    timeout: float | None = DEFAULT_READ_TIMEOUT  # applied by StreamRequestHandler.setup
    secret: str = ""

    def log(self, type: str, message: str, *args: Any) -> None:
        text = message % args if args else message
        super().log(type, "%s", redact(text, self.secret))


class _BoundedServer(ThreadedWSGIServer):
    """Werkzeug's threaded server with at most ``max_connections`` connections at once."""

    def __init__(self, *args: Any, max_connections: int, **kwargs: Any):
        super().__init__(*args, **kwargs)
        self.max_connections = max_connections
        self._slots = threading.BoundedSemaphore(max_connections)

    def process_request(self, request: Any, client_address: Any) -> None:
        if not self._slots.acquire(blocking=False):
            self._refuse(request)
            return
        try:
            super().process_request(request, client_address)  # starts the connection's thread
        except BaseException:
            self._slots.release()
            raise

    def process_request_thread(self, request: Any, client_address: Any) -> None:
        try:
            super().process_request_thread(request, client_address)
        finally:
            self._slots.release()

    def _refuse(self, request: socket.socket) -> None:
        self.log("warning", f"refused a connection with 503: {self.max_connections} connections "
                 "are being served already")
        body = json.dumps({"error": f"the labelling server is serving {self.max_connections} "
                                    "connections already; try again in a moment"}).encode()
        head = ("HTTP/1.1 503 Service Unavailable\r\nContent-Type: application/json\r\n"
                f"Retry-After: 1\r\nConnection: close\r\nContent-Length: {len(body)}\r\n\r\n")
        try:
            request.settimeout(1.0)  # never let a refused client block the accept loop
            request.sendall(head.encode() + body)
        except OSError:
            pass
        finally:
            self.shutdown_request(request)


def make_label_server(
    host: str,
    port: int,
    app: Any,
    *,
    token: str,
    read_timeout: float | None = DEFAULT_READ_TIMEOUT,
    max_connections: int = DEFAULT_MAX_CONNECTIONS,
) -> ThreadedWSGIServer:
    """A threaded WSGI server for ``app``: read timeout, connection bound, redacted log.

    Args:
        host: interface to bind.
        port: TCP port (0 picks a free one).
        app: the WSGI app (the labelling app of :func:`oracles.human.app.create_app`).
        token: the app's secret, redacted from every log line.
        read_timeout: seconds of silence after which a connection is closed (> 0), or None
            for none (not recommended off loopback).
        max_connections: connections served at once (>= 1); more get 503 at once.

    Raises:
        ValueError: if ``read_timeout`` or ``max_connections`` is out of range.
        OSError: if the port cannot be bound.
    """
    if read_timeout is not None and not (
        isinstance(read_timeout, (int, float)) and 0 < read_timeout < float("inf")
    ):
        raise ValueError(f"read_timeout must be > 0 seconds or None, got {read_timeout!r}")
    if isinstance(max_connections, bool) or not isinstance(max_connections, int) or (
        max_connections < 1
    ):
        raise ValueError(f"max_connections must be an int >= 1, got {max_connections!r}")
    handler = type("LabelRequestHandler", (_LabelRequestHandler,),
                   {"timeout": read_timeout, "secret": token, "protocol_version": "HTTP/1.1"})
    return _BoundedServer(host, port, app, handler, max_connections=max_connections)
