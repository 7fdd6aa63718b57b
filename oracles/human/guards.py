"""Who may use the labelling page: the checks every request passes before its route runs.

The rules are those of :mod:`oracles.human.app` ("Security"): the ``Host`` must be an address
of this server (no DNS rebinding), every request but the static scripts carries the secret
token, and a write also sends it in the :data:`TOKEN_HEADER` header, comes from the page's own
origin and is JSON. A refusal raises :class:`Rejected`, which the page turns into
``{"error": message}`` with its status. Each check takes what it checks against as arguments;
:mod:`oracles.human.routes` passes in the app's settings.
"""

from __future__ import annotations

import hmac
import ipaddress
import socket
from urllib.parse import urlsplit

from flask import Response, request

from oracles.serialization import short_repr

__all__ = [
    "TOKEN_HEADER",
    "Rejected",
    "allowed_host_names",
    "check_request",
    "exposure_warning",
    "harden",
    "is_loopback",
]

TOKEN_HEADER = "X-Prefenvs-Token"
"""Request header that carries the server's secret token (the page's script sets it)."""
_LOOPBACK_NAMES = frozenset({"localhost", "127.0.0.1", "::1"})
_WILDCARD = frozenset({"", "0.0.0.0", "::"})


class Rejected(Exception):
    """A request the page refuses: answered ``{"error": message}`` with ``status``."""

    def __init__(self, status: int, message: str):
        super().__init__(message)
        self.status = status
        """The HTTP status code (403, 404, 408, 409, 415, 422, ...)."""
        self.message = message
        """What the page is told (never the store's path)."""


def is_loopback(host: str) -> bool:
    """Whether binding ``host`` keeps a server on this machine (127.0.0.0/8, ::1, localhost)."""
    name = host.strip("[]").lower()
    if name == "localhost":
        return True
    try:
        return ipaddress.ip_address(name).is_loopback
    except ValueError:
        return False


def exposure_warning(host: str) -> str | None:
    """The warning for serving the page on ``host`` off loopback, or None on loopback."""
    if is_loopback(host):
        return None
    return (
        f"serving the labelling page on {host!r}, not on loopback: anyone who can reach this "
        "machine can open it, so only the secret token in the printed URL keeps strangers "
        "from reading the queries and answering them; the traffic is plain HTTP (not "
        "encrypted). Share the URL only with your labellers, or use --host 127.0.0.1 with an "
        "SSH tunnel (ssh -L)."
    )


def allowed_host_names(host: str) -> frozenset[str] | None:
    """Host-header names this server answers to; None: any IP literal and this machine's names."""
    name = host.strip("[]").lower()
    if is_loopback(name):
        return _LOOPBACK_NAMES | {name}
    if name in _WILDCARD:
        return None
    return frozenset({name, socket.gethostname().lower(), socket.getfqdn().lower()})


def _is_ip(name: str) -> bool:
    try:
        ipaddress.ip_address(name)
    except ValueError:
        return False
    return True


def _check_host(allowed_hosts: frozenset[str] | None, port: int | None) -> None:
    """Refuse a Host header that is not this server's address (DNS rebinding)."""
    header = request.host
    try:
        parts = urlsplit(f"//{header}")
        name, got_port = (parts.hostname or "").lower(), parts.port
    except ValueError:
        name, got_port = "", None
    ok = bool(name) and (
        name in allowed_hosts
        if allowed_hosts is not None
        else _is_ip(name) or name in {"localhost", socket.gethostname().lower(),
                                      socket.getfqdn().lower()}
    )
    if ok and port is not None:
        ok = (got_port if got_port is not None else 80) == port
    if not ok:
        raise Rejected(
            403,
            f"Host {short_repr(header)} is not this labelling server's address; open the "
            "URL the server printed (this refuses DNS-rebinding pages)",
        )


def _check_origin() -> None:
    """Refuse a write that a page of another origin sent (cross-site request forgery)."""
    origin = request.headers.get("Origin")
    if origin is not None and origin != f"{request.scheme}://{request.host}":
        raise Rejected(
            403,
            f"cross-origin request from {short_repr(origin)} refused: answers are only "
            "taken from the labelling page itself",
        )
    site = request.headers.get("Sec-Fetch-Site")
    if site is not None and site not in ("same-origin", "none"):
        raise Rejected(403, f"request from a {short_repr(site)} page refused")


def _check_token(token: str, *, header_only: bool) -> None:
    given = request.headers.get(TOKEN_HEADER)
    if given is None and not header_only:
        given = request.args.get("token")
    if given is None or not hmac.compare_digest(given.encode(), token.encode()):
        where = f"the {TOKEN_HEADER} header" if header_only else "?token=... or a header"
        raise Rejected(
            403,
            f"missing or wrong token (in {where}): open the URL the labelling server "
            "printed, which ends in ?token=...",
        )


def check_request(
    token: str, allowed_hosts: frozenset[str] | None, port: int | None, *, public: bool
) -> None:
    """Refuse the current request unless it may reach its route (run before every request).

    Args:
        token: the server's secret.
        allowed_hosts: Host names accepted (:func:`allowed_host_names`); None for any IP
            literal and this machine's names.
        port: the port served; None accepts any port in ``Host``.
        public: whether the route is served without the token (the static scripts); the
            Host check applies all the same.

    Raises:
        Rejected: 403 for a wrong Host, origin or token, 415 for a write that is not JSON
            (to a route that takes the method: one that does not gets its 405).
    """
    _check_host(allowed_hosts, port)
    if public:
        return
    write = request.method not in ("GET", "HEAD", "OPTIONS")
    if write:
        _check_origin()
    _check_token(token, header_only=write)
    if request.routing_exception is not None:  # 404, or 405 for a method the route lacks
        return
    if write and request.mimetype != "application/json":
        raise Rejected(
            415,
            "request body must be sent as Content-Type: application/json, got "
            f"{short_repr(request.content_type or 'none')}",
        )


def harden(response: Response) -> Response:
    """Add the headers that keep the page out of frames and its token out of referrers."""
    response.headers["X-Frame-Options"] = "DENY"  # no clickjacking from a framing page
    response.headers["Content-Security-Policy"] = "frame-ancestors 'none'"
    response.headers["Referrer-Policy"] = "no-referrer"  # the token stays in this page
    response.headers["X-Content-Type-Options"] = "nosniff"
    return response
