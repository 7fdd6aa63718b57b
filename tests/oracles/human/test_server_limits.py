"""The labelling server against slow clients, and its access log without the token.

Before: no read timeout and one thread per connection without a bound (2,000 slow connections
held 2,004 threads and a real request timed out), and the secret token in every log line.
"""

import http.client
import json
import logging
import socket
import threading
import time

import pytest
from _human_queries import rating

from oracles.human import serve
from oracles.human.app import TOKEN_HEADER


def _silent(port: int, first: bytes = b"GET /hist") -> socket.socket:
    """A client that sends the start of a request and then nothing."""
    s = socket.create_connection(("127.0.0.1", port), timeout=30)
    s.sendall(first)
    return s


def _closed_by_server(s: socket.socket, within: float) -> bool:
    s.settimeout(within)
    try:
        while s.recv(4096):  # an error response, if any, then EOF
            pass
    except TimeoutError:
        return False
    except ConnectionResetError:
        pass
    return True


def _get(port: int, path: str, token: str) -> tuple[int, str]:
    conn = http.client.HTTPConnection("127.0.0.1", port, timeout=30)
    conn.request("GET", path, headers={TOKEN_HEADER: token})
    r = conn.getresponse()
    body = r.read().decode()
    conn.close()
    return r.status, body


def _wait(predicate, timeout: float = 10.0) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return True
        time.sleep(0.02)
    return predicate()


@pytest.fixture
def store(store):
    store.add_query(rating())
    return store


def test_a_silent_connection_is_closed_after_the_read_timeout(store):
    with serve(store, port=0, read_timeout=0.5) as server:
        port = server.server.server_port
        s = _silent(port)
        assert _closed_by_server(s, within=15.0)  # never closed before the fix
        s.close()
        assert _get(port, "/history", server.token)[0] == 200


def test_a_body_that_never_arrives_is_408_and_stores_nothing(store):
    with serve(store, port=0, read_timeout=0.5) as server:
        port = server.server.server_port
        s = socket.create_connection(("127.0.0.1", port), timeout=30)
        head = (f"POST /api/answer/{rating().query_id} HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\n"
                f"{TOKEN_HEADER}: {server.token}\r\nContent-Type: application/json\r\n"
                "Content-Length: 200\r\n\r\n")
        s.sendall(head.encode() + b'{"labeller": "a", ')  # 18 of the 200 bytes promised
        s.settimeout(15.0)
        reply = b""
        try:
            while chunk := s.recv(4096):
                reply += chunk
        except (TimeoutError, ConnectionResetError):
            pass
        s.close()
        assert reply.startswith(b"HTTP/1.1 408"), reply[:200]
        assert b"nothing was saved" in reply
    assert len(store) == 0


def _connection_threads() -> int:
    return sum("process_request_thread" in t.name for t in threading.enumerate())


def test_connections_beyond_the_bound_get_503_and_threads_stay_bounded(store):
    before = _connection_threads()
    with serve(store, port=0, read_timeout=5.0, max_connections=4) as server:
        port = server.server.server_port
        slow = [_silent(port) for _ in range(4)]
        assert _wait(lambda: _connection_threads() >= before + 4)  # one thread each
        extra = [_silent(port) for _ in range(40)]
        for s in extra:  # each refused at once, with a reason
            s.settimeout(15.0)
            reply = s.recv(4096)
            assert reply.startswith(b"HTTP/1.1 503"), reply[:100]
            assert b"try again" in reply
            s.close()
        assert _connection_threads() <= before + 4  # not one thread per connection
        for s in slow:
            s.close()
        # the slots free up as their threads end; a real request is then served
        assert _wait(lambda: _get(port, "/history", server.token)[0] == 200)


def test_bad_limits_are_refused():
    from oracles.human.serving import make_label_server

    for bad in (0, -1.0, float("inf"), "5"):
        with pytest.raises(ValueError, match="read_timeout"):
            make_label_server("127.0.0.1", 0, None, token="t" * 20, read_timeout=bad)
    for bad in (0, 1.5, True):
        with pytest.raises(ValueError, match="max_connections"):
            make_label_server("127.0.0.1", 0, None, token="t" * 20, max_connections=bad)


def test_the_access_log_never_shows_the_token(store, caplog):
    with caplog.at_level(logging.INFO, logger="werkzeug"), serve(store, port=0) as server:
        port = server.server.server_port
        assert _get(port, f"/history?token={server.token}", server.token)[0] == 200
        assert _get(port, f"/api/next?labeller=a&token={server.token}&x=1", "wrong")[0] == 403
        s = socket.create_connection(("127.0.0.1", port), timeout=30)  # a malformed request line
        s.sendall(f"GET /?token={server.token} HTTP/1.1 junk\r\n\r\n".encode())
        s.recv(4096)
        s.close()
        assert _wait(lambda: sum("token=[redacted]" in r.getMessage()
                                 for r in caplog.records) >= 3)
    logged = "\n".join(r.getMessage() for r in caplog.records)
    assert server.token not in logged
    assert "GET /history?token=[redacted]" in logged and '" 200 ' in logged  # still useful
    assert "/api/next?labeller=a&token=[redacted]&x=1" in logged


def test_redact():
    from oracles.human.serving import redact

    assert redact("GET /?token=abc&b=1 HTTP/1.1", "abc") == "GET /?token=[redacted]&b=1 HTTP/1.1"
    assert redact("header said abc", "abc") == "header said [redacted]"
    assert json.loads(json.dumps(redact("Token=x", ""))) == "Token=[redacted]"
