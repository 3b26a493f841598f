"""Who may use the page: the access token, same-origin requests, the Host header.

* **Token.** On a loopback address the page is open to this machine's users. On any
  other address every HTTP request and every websocket needs the access token: the
  cookie set by the login page (``HttpOnly``, ``SameSite=Strict``), or an
  ``Authorization: Bearer`` / ``X-Naomi-Token`` header. Without it the page answers 401
  (the login page for ``/``) and a websocket is refused.
* **No cross-site requests.** Every request that changes something is a POST carrying
  the header ``X-Naomi-Token`` with the page's secret (the access token, or on loopback
  a random value made at start), which a page of another site can neither read nor
  send; a POST whose ``Origin`` is another site is refused (403), and so is a
  websocket opened from another site.
* **Host.** On loopback, a request whose ``Host`` is not a loopback name is refused
  (400): a web page of another site cannot reach the robot through DNS rebinding.

The token is compared in constant time. A generated token is kept in
``web.token_file`` (created with mode 0600).
"""

from __future__ import annotations

import hmac
import json
import os
import secrets
from collections.abc import Awaitable, Callable, MutableMapping
from http.cookies import SimpleCookie
from pathlib import Path
from typing import Any, Final
from urllib.parse import urlsplit

from adapters.base import ConfigError

Scope = MutableMapping[str, Any]
Message = MutableMapping[str, Any]
Receive = Callable[[], Awaitable[Message]]
Send = Callable[[Message], Awaitable[None]]
ASGIApp = Callable[[Scope, Receive, Send], Awaitable[None]]

COOKIE: Final = "naomi_token"
HEADER: Final = "x-naomi-token"
#: Paths anyone may reach (the login page posts the token to /login).
PUBLIC: Final = frozenset({"/login", "/static/login.js", "/static/app.css"})
LOOPBACK_NAMES: Final = frozenset({"localhost", "127.0.0.1", "::1", "[::1]"})


def load_or_create_token(path: Path) -> tuple[str, bool]:
    """The token kept in ``path``, or a new random one written there (0600); returns
    (token, created)."""
    try:
        token = path.read_text(encoding="utf-8").strip()
    except FileNotFoundError:
        token = ""
    except OSError as err:
        raise ConfigError(f"web.token_file: cannot read it ({err.strerror})") from err
    if len(token) >= 16:
        return token, False
    token = secrets.token_urlsafe(24)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(token + "\n")
    except OSError as err:
        raise ConfigError(f"web.token_file: cannot write it ({err.strerror})") from err
    return token, True


def same(a: str | None, b: str) -> bool:
    """Constant-time comparison of a presented token with the real one."""
    return a is not None and hmac.compare_digest(a.encode(), b.encode())


def _headers(scope: Scope) -> dict[str, str]:
    return {k.decode("latin-1").lower(): v.decode("latin-1") for k, v in scope["headers"]}


def presented_token(headers: dict[str, str]) -> str | None:
    """The token a request carries: the header, a bearer token or the cookie."""
    if HEADER in headers:
        return headers[HEADER]
    auth = headers.get("authorization", "")
    if auth.lower().startswith("bearer "):
        return auth[7:].strip()
    cookie = SimpleCookie()
    try:
        cookie.load(headers.get("cookie", ""))
    except Exception:  # a malformed cookie header is no token
        return None
    morsel = cookie.get(COOKIE)
    return morsel.value if morsel is not None else None


def host_name(host: str) -> str:
    """``127.0.0.1:8080`` → ``127.0.0.1``; ``[::1]:80`` → ``::1``."""
    if host.startswith("["):
        return host[1:].split("]", 1)[0]
    return host.rsplit(":", 1)[0] if host.count(":") == 1 else host


class Guard:
    """ASGI middleware enforcing the rules of the module docstring.

    ``secret``: what ``X-Naomi-Token`` must carry on a POST (and, with
    ``token_required``, what every request must present); ``loopback``: the page
    listens on loopback only (the Host header is checked); ``login_page``: the HTML
    answered with 401 for ``GET /`` without a token."""

    def __init__(self, app: ASGIApp, *, secret: str, token_required: bool, loopback: bool,
                 login_page: Callable[[], bytes]) -> None:
        self.app = app
        self.secret = secret
        self.token_required = token_required
        self.loopback = loopback
        self.login_page = login_page

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        kind = scope["type"]
        if kind not in ("http", "websocket"):
            await self.app(scope, receive, send)
            return
        headers = _headers(scope)
        host = headers.get("host", "")
        problem = self._check(scope, headers, host)
        if problem is None:
            await self.app(scope, receive, send)
            return
        status, reason = problem
        if kind == "websocket":
            await send({"type": "websocket.close", "code": 4000 + status, "reason": reason})
            return
        if status == 401 and scope["method"] in ("GET", "HEAD") and scope["path"] == "/":
            await _respond(send, 401, self.login_page(), "text/html; charset=utf-8")
            return
        await _respond(send, status, json.dumps({"error": reason}).encode(), "application/json")

    def _check(self, scope: Scope, headers: dict[str, str], host: str) -> tuple[int, str] | None:
        if self.loopback and host_name(host).lower() not in LOOPBACK_NAMES:
            return 400, "this page answers on its loopback address only"
        path = scope["path"]
        if (self.token_required and path not in PUBLIC
                and not same(presented_token(headers), self.secret)):
            return 401, "the access token is missing or wrong"
        origin = headers.get("origin")
        if origin is not None and not _same_origin(origin, host):
            return 403, "requests from another site are refused"
        changes = scope["type"] == "http" and scope["method"] not in ("GET", "HEAD", "OPTIONS")
        if changes and path != "/login" and not same(headers.get(HEADER), self.secret):
            return 403, "a change needs the page's X-Naomi-Token header"
        return None


def _same_origin(origin: str, host: str) -> bool:
    try:
        parts = urlsplit(origin)
    except ValueError:
        return False
    return bool(parts.netloc) and parts.netloc.lower() == host.lower()


async def _respond(send: Send, status: int, body: bytes, content_type: str) -> None:
    await send({
        "type": "http.response.start",
        "status": status,
        "headers": [
            (b"content-type", content_type.encode()),
            (b"content-length", str(len(body)).encode()),
            (b"cache-control", b"no-store"),
        ],
    })
    await send({"type": "http.response.body", "body": body})
