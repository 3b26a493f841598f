"""``naomi web``: the therapist's page, served by naomi itself.

One page (``static/index.html`` with its script and style, no build step) and a small
JSON API behind it, on Starlette and uvicorn. The server is a client of the daemon's
bus like any other program (:class:`app.web.link.WireLink`): it subscribes to the
contract's keys and queries the daemon, so it works against a daemon on another
machine too. What the browsers see comes over one websocket (``/ws``) from the shared
:class:`app.web.hub.Hub`: every browser sees the same state.

API (JSON; every change is a POST with the page's ``X-Naomi-Token``, see
:mod:`app.web.security`; a bad request gets a 4xx with ``{"error": …}`` and changes
nothing; 503 while no daemon can be reached, 504 when it did not answer in time):

=========================================  ===============================================
``POST /api/estop``                        ``control/estop`` (the big stop button)
``POST /api/say {intent, argument?}``      the command's phrase on ``speech/heard``
``GET  /api/info``                         robot id, the command buttons, bones to draw
``GET  /api/movements/<name>/preview.gif`` animated preview (202 while it is rendered)
``POST /api/movements/rename {old, new}``  ``control/movement/rename`` → named / error
``POST /api/movements/delete {name}``      ``control/movement/delete`` → deleted / error
``GET  /api/movements/<name>/export``      the exchange file (``movements/<name>/file``)
``POST /api/movements/import?name=&replace=`` body: an exchange file
``GET  /api/children``                     ``children`` (``available: false`` without)
``POST /api/children/select {child}``      ``control/child``
``POST /api/children/add {id, …}``         ``control/child/add``
``GET  /api/sessions[?child=ID]``          ``sessions``; ``/api/sessions/<id>``
``GET  /report/<child>``                   the progress report (sandboxed HTML)
=========================================  ===============================================
"""

from __future__ import annotations

import asyncio
import contextlib
import html
import json
import logging
import secrets
import socket
import threading
import time
from collections.abc import AsyncIterator, Awaitable, Callable
from importlib import resources
from pathlib import Path
from typing import Any, Final

from pydantic import ValidationError
from starlette.applications import Starlette
from starlette.exceptions import HTTPException
from starlette.requests import Request
from starlette.responses import FileResponse, HTMLResponse, JSONResponse, Response
from starlette.routing import Mount, Route, WebSocketRoute
from starlette.staticfiles import StaticFiles
from starlette.websockets import WebSocket, WebSocketDisconnect

from adapters.base import NaomiError
from adapters.messages import (
    MOVEMENT_FILE,
    SUFFIX_ESTOP,
    SUFFIX_HEARD,
    SUFFIX_MOVEMENT_DELETE,
    SUFFIX_MOVEMENT_IMPORT,
    SUFFIX_MOVEMENT_RENAME,
    SUFFIX_MOVEMENTS,
    DeleteMovement,
    EStop,
    RenameMovement,
    Utterance,
)
from app.config import AppConfig
from app.web import contract, words
from app.web.hub import Hub, scrub
from app.web.link import Link, Offline, Reply, WireLink
from app.web.poses import BONES
from app.web.previews import Previews
from app.web.security import COOKIE, Guard, load_or_create_token, same
from fsm.commands import normalise_name

log = logging.getLogger(__name__)

STATIC: Final = Path(str(resources.files("app.web") / "static"))
#: Largest JSON body, and largest imported file, bytes.
MAX_JSON: Final = 64 * 1024
MAX_FILE: Final = 16 * 1024 * 1024
#: Seconds to wait for the daemon's answer to a library change / a query / a report.
ANSWER_S: Final = 10.0
QUERY_S: Final = 3.0
REPORT_S: Final = 60.0
NO_SESSIONS: Final = "not available from this daemon (it does not keep children and sessions)"


class WebApp:
    """The routes, over a :class:`~app.web.link.Link` (the real wire or a test's fake).

    ``secret``: what state-changing requests must carry in ``X-Naomi-Token`` (the
    access token when ``token_required``)."""

    def __init__(self, cfg: AppConfig, link: Link, *, secret: str, token_required: bool,
                 previews: Previews | None) -> None:
        from fsm.table import triggers_by_state

        self.cfg = cfg
        self.link = link
        self.secret = secret
        self.token_required = token_required
        self.previews = previews
        self.lang = cfg.lang if cfg.lang in cfg.languages else cfg.languages[0]
        self.commands = {c.intent: c for c in words.available_commands(self.lang)}
        by_state = triggers_by_state()
        intents = [*self.commands, words.RESUME]
        self.suggest: Callable[[str], list[str]] = (
            lambda state: words.suggested(state, by_state, intents))
        self.hub: Hub | None = None
        self._login_html = (STATIC / "login.html").read_bytes()

    # plumbing ------------------------------------------------------------------

    def starlette(self) -> Starlette:
        routes = [
            Route("/", self.index),
            Route("/login", self.login, methods=["GET", "POST"]),
            Route("/api/info", self.info),
            Route("/api/estop", self.estop, methods=["POST"]),
            Route("/api/say", self.say, methods=["POST"]),
            Route("/api/movements", self.movements),
            Route("/api/movements/rename", self.rename, methods=["POST"]),
            Route("/api/movements/delete", self.delete, methods=["POST"]),
            Route("/api/movements/import", self.import_file, methods=["POST"]),
            Route("/api/movements/{name}/preview.gif", self.preview),
            Route("/api/movements/{name}/export", self.export),
            Route("/api/children", self.children),
            Route("/api/children/select", self.select_child, methods=["POST"]),
            Route("/api/children/add", self.add_child, methods=["POST"]),
            Route("/api/sessions", self.sessions),
            Route("/api/sessions/{id:int}", self.session),
            Route("/report/{child}", self.report),
            WebSocketRoute("/ws", self.websocket),
            Mount("/static", StaticFiles(directory=STATIC), name="static"),
        ]
        app = Starlette(routes=routes, lifespan=self.lifespan, exception_handlers={
            HTTPException: _http_error, Exception: _internal_error})
        return app

    @contextlib.asynccontextmanager
    async def lifespan(self, app: Starlette) -> AsyncIterator[None]:
        loop = asyncio.get_running_loop()
        self.hub = Hub(loop, pose_hz=self.cfg.web.pose_hz, mirror=self.cfg.imitation.mirror,
                       suggestions=self.suggest)
        self.hub.start()
        self.link.start(self.hub)
        try:
            yield
        finally:
            await asyncio.to_thread(self.link.close)
            await self.hub.stop()
            if self.previews is not None:
                await asyncio.to_thread(self.previews.close)

    def _hub(self) -> Hub:
        if self.hub is None:
            raise HTTPException(503, "the page is starting")
        return self.hub

    async def _publish(self, suffix: str, message: Any) -> None:
        try:
            self.link.publish(suffix, message)
        except Offline as err:
            raise HTTPException(503, f"robot offline: {err}") from None

    async def _query(self, suffix: str, *, timeout: float = QUERY_S,
                     payload: bytes | None = None,
                     parameters: dict[str, str] | None = None) -> list[Reply]:
        try:
            return await asyncio.to_thread(self.link.query, suffix, timeout=timeout,
                                           payload=payload, parameters=parameters)
        except Offline as err:
            raise HTTPException(503, f"robot offline: {err}") from None

    async def _answer(self, predicate: Callable[[dict[str, Any]], bool],
                      send: Callable[[], Awaitable[None]]) -> dict[str, Any]:
        """Publish (``send``) and wait for the first event satisfying ``predicate``."""
        fut = self._hub().wait_event(predicate)
        try:
            await send()
            return await asyncio.wait_for(fut, ANSWER_S)
        except TimeoutError:
            raise HTTPException(504, "the robot did not answer in time") from None
        finally:
            fut.cancel()

    # the page ----------------------------------------------------------------------

    async def index(self, request: Request) -> Response:
        page = (STATIC / "index.html").read_text(encoding="utf-8")
        page = page.replace("__NAOMI_SECRET__", html.escape(self.secret, quote=True))
        return HTMLResponse(page, headers=_PAGE_HEADERS)

    async def login(self, request: Request) -> Response:
        if request.method == "GET":
            return HTMLResponse(self._login_html, headers=_PAGE_HEADERS)
        body = await _body(request, MAX_JSON)
        token: Any = None
        ctype = _content_type(request)
        if ctype == "application/json":
            with contextlib.suppress(ValueError, AttributeError):
                token = (json.loads(body) or {}).get("token")
        elif ctype == "application/x-www-form-urlencoded":
            from urllib.parse import parse_qs

            found = parse_qs(body.decode("utf-8", "replace")).get("token")
            token = found[0] if found else None
        if not self.token_required:
            return JSONResponse({"ok": True})
        if not isinstance(token, str) or not same(token.strip(), self.secret):
            await asyncio.sleep(0.5)  # guessing is slow
            raise HTTPException(401, "wrong access token")
        response = JSONResponse({"ok": True})
        response.set_cookie(COOKIE, self.secret, httponly=True, samesite="strict", path="/",
                            secure=bool(self.cfg.web.tls_cert))
        return response

    async def info(self, request: Request) -> Response:
        return JSONResponse({
            "robot_id": self.cfg.robot_id,
            "lang": self.lang,
            "commands": [{"intent": c.intent, "label": c.label, "needs": c.needs}
                         for c in self.commands.values()],
            "bones": BONES,
            "mirror": self.cfg.imitation.mirror,
            "previews": self.previews is not None,
            "token_required": self.token_required,
        })

    async def websocket(self, ws: WebSocket) -> None:
        hub = self._hub()
        await ws.accept()
        client = hub.join()

        async def drain() -> None:
            with contextlib.suppress(WebSocketDisconnect):
                while True:
                    await ws.receive_text()

        reader = asyncio.create_task(drain())
        try:
            while not reader.done():
                waker = asyncio.create_task(client.wake.wait())
                await asyncio.wait({waker, reader}, return_when=asyncio.FIRST_COMPLETED)
                waker.cancel()
                client.wake.clear()
                live, client.live = client.live, None
                pose, client.pose = client.pose, None
                if live is not None:
                    await ws.send_text(json.dumps(live))
                if pose is not None:
                    await ws.send_text(json.dumps(pose))
                    client.sent_poses += 1
        except (WebSocketDisconnect, RuntimeError):
            pass  # the browser went away
        finally:
            reader.cancel()
            hub.leave(client)

    # commands ------------------------------------------------------------------------

    async def estop(self, request: Request) -> Response:
        await _body(request, MAX_JSON)
        await self._publish(SUFFIX_ESTOP, EStop(t=time.time(), reason="stop button (web page)"))
        return JSONResponse({"ok": True})

    async def say(self, request: Request) -> Response:
        data = await _json(request)
        intent = data.get("intent")
        if intent == words.RESUME:
            needs = None
        elif isinstance(intent, str) and intent in self.commands:
            needs = self.commands[intent].needs
        else:
            raise HTTPException(400, f"unknown command {str(intent)[:40]!r}; expected one "
                                f"of {[*self.commands, words.RESUME]}")
        argument = None
        if needs is not None:
            argument = _name(data.get("argument"), "argument")
            if needs == "movement" and argument not in self._hub().live["movements"]:
                raise HTTPException(404, f"no movement named {argument!r}")
        text = words.utterance(str(intent), self.lang, argument)
        await self._publish(SUFFIX_HEARD, Utterance(text=text, lang=self.lang, source="web"))
        return JSONResponse({"ok": True, "text": text})

    # the library -------------------------------------------------------------------

    async def movements(self, request: Request) -> Response:
        return JSONResponse({"movements": self._hub().live["movements"]})

    def _known(self, name: str) -> None:
        if name not in self._hub().live["movements"]:
            raise HTTPException(404, f"no movement named {name!r}")

    async def rename(self, request: Request) -> Response:
        data = await _json(request)
        old, new = _name(data.get("old"), "old"), _name(data.get("new"), "new")
        self._known(old)
        if new != old and new in self._hub().live["movements"]:
            raise HTTPException(409, f"a movement named {new!r} already exists")

        def answer(e: dict[str, Any]) -> bool:
            return ((e.get("kind") == "named" and e.get("previous") == old)
                    or (e.get("kind") == "error" and e.get("request") == "rename"
                        and e.get("movement") == old))

        result = await self._answer(answer, lambda: self._publish(
            SUFFIX_MOVEMENT_RENAME, RenameMovement(t=time.time(), old=old, new=new)))
        if result.get("kind") == "error":
            raise HTTPException(_refusal(result), scrub(str(result.get("reason", ""))))
        self._wanted_movements(add=str(result.get("movement")), remove=old)
        return JSONResponse({"movement": result.get("movement"), "previous": old})

    async def delete(self, request: Request) -> Response:
        data = await _json(request)
        name = _name(data.get("name"), "name")
        self._known(name)

        def answer(e: dict[str, Any]) -> bool:
            return e.get("movement") == name and (
                e.get("kind") == "deleted"
                or (e.get("kind") == "error" and e.get("request") == "delete"))

        result = await self._answer(answer, lambda: self._publish(
            SUFFIX_MOVEMENT_DELETE, DeleteMovement(t=time.time(), name=name)))
        if result.get("kind") == "error":
            raise HTTPException(_refusal(result), scrub(str(result.get("reason", ""))))
        self._wanted_movements(remove=name)
        return JSONResponse({"deleted": name})

    def _wanted_movements(self, add: str | None = None, remove: str | None = None) -> None:
        """Show a change at once (the next ``status`` confirms it)."""
        hub = self._hub()
        names = set(hub.live["movements"])
        names.discard(remove or "")
        if add:
            names.add(add)
        hub.live["movements"] = sorted(names)
        hub._live_version += 1

    async def import_file(self, request: Request) -> Response:
        data = await _body(request, MAX_FILE)
        if not data:
            raise HTTPException(400, "no file: send the exchange file as the request body")
        params: dict[str, str] = {}
        if request.query_params.get("name"):
            params["name"] = _name(request.query_params.get("name"), "name")
        if request.query_params.get("replace") in ("1", "true", "yes"):
            params["replace"] = "true"
        replies = await self._query(SUFFIX_MOVEMENT_IMPORT, timeout=ANSWER_S * 3,
                                    payload=data, parameters=params or None)
        if not replies:
            raise HTTPException(504, "the robot did not answer the import")
        reply = replies[0]
        answer = _json_of(reply)
        if not reply.ok:
            raise HTTPException(400, scrub(str(answer.get("error", "the import failed"))))
        name = str(answer.get("imported"))
        self._wanted_movements(add=name)
        return JSONResponse({"imported": name})

    async def export(self, request: Request) -> Response:
        name = _name(request.path_params["name"], "name")
        replies = await self._query(f"{SUFFIX_MOVEMENTS}/{name}/{MOVEMENT_FILE}",
                                    timeout=ANSWER_S)
        if not replies:
            raise HTTPException(504, "the robot did not answer")
        reply = replies[0]
        if not reply.ok:
            raise HTTPException(404, scrub(str(_json_of(reply).get("error", "no such file"))))
        return Response(reply.payload, media_type="application/zip", headers={
            "Content-Disposition": f'attachment; filename="{_ascii(name)}.naomi.zip"',
            "Cache-Control": "no-store"})

    async def preview(self, request: Request) -> Response:
        if self.previews is None:
            raise HTTPException(404, "previews are turned off (web.previews)")
        name = _name(request.path_params["name"], "name")
        replies = await self._query(f"{SUFFIX_MOVEMENTS}/{name}", timeout=ANSWER_S)
        info = _json_of(replies[0]) if replies and replies[0].ok else {}
        if "error" in info or not info:
            raise HTTPException(404, scrub(str(info.get("error", f"no movement named {name!r}"))))
        key, path = self.previews.lookup(info)
        if path is not None:
            return FileResponse(path, media_type="image/gif", headers={
                "Cache-Control": "private, max-age=60", "ETag": f'"{key}"'})
        failed = self.previews.failed(key)
        if failed:
            raise HTTPException(503, f"no preview: {scrub(failed)}")
        return JSONResponse({"rendering": True}, status_code=202,
                            headers={"Retry-After": "2", "Cache-Control": "no-store"})

    # children, sessions, reports --------------------------------------------------------

    async def children(self, request: Request) -> Response:
        replies = await self._query(contract.SUFFIX_CHILDREN)
        if not replies:
            return JSONResponse({"available": False, "reason": NO_SESSIONS})
        try:
            listing = contract.ChildList.model_validate(_json_of(replies[0]))
        except ValidationError:
            return JSONResponse({"available": False, "reason": "the robot's answer about "
                                 "children was not understood"})
        return JSONResponse({"available": True,
                             "children": [c.model_dump() for c in listing.children]})

    async def select_child(self, request: Request) -> Response:
        data = await _json(request)
        try:
            msg = contract.SetChild(t=time.time(), child=_child_id(str(data.get("child", ""))))
        except ValidationError as err:
            raise HTTPException(400, _describe(err)) from None

        def answer(e: dict[str, Any]) -> bool:  # the new session, or why not
            return ((e.get("kind") == "child" and e.get("child") == msg.child)
                    or (e.get("kind") == "error" and _mentions(e.get("reason"), msg.child)))

        result = await self._answer(answer, lambda: self._publish(
            contract.SUFFIX_SET_CHILD, msg))
        if result.get("kind") == "error":
            raise HTTPException(409, scrub(str(result.get("reason", ""))))
        return JSONResponse({"child": msg.child, "session": result.get("session")})

    async def add_child(self, request: Request) -> Response:
        data = await _json(request)
        fields = {k: v for k, v in data.items() if v not in (None, "")}
        try:
            msg = contract.AddChild(t=time.time(), **fields)
        except (ValidationError, TypeError) as err:
            raise HTTPException(400, _describe(err)) from None

        def answer(e: dict[str, Any]) -> bool:  # added, or why not
            return ((e.get("kind") == "child_added" and e.get("child") == msg.id)
                    or (e.get("kind") == "error" and _mentions(e.get("reason"), msg.id)))

        fut = self._hub().wait_event(answer)
        try:
            await self._publish(contract.SUFFIX_ADD_CHILD, msg)
            deadline = time.monotonic() + ANSWER_S
            while time.monotonic() < deadline:
                with contextlib.suppress(TimeoutError):
                    result = await asyncio.wait_for(asyncio.shield(fut), 0.5)
                    if result.get("kind") == "child_added":
                        return JSONResponse({"added": msg.id})
                    raise HTTPException(409, scrub(str(result.get("reason"))))
                replies = await self._query(contract.SUFFIX_CHILDREN, timeout=1.0)
                if not replies:
                    raise HTTPException(503, NO_SESSIONS)
                with contextlib.suppress(ValidationError):
                    listing = contract.ChildList.model_validate(_json_of(replies[0]))
                    if any(c.id == msg.id for c in listing.children):
                        return JSONResponse({"added": msg.id})
        finally:
            fut.cancel()
        raise HTTPException(504, "the robot did not confirm the new child")

    async def sessions(self, request: Request) -> Response:
        child = request.query_params.get("child")
        params = None
        if child:
            _child_id(child)
            params = {"child": child}
        replies = await self._query(contract.SUFFIX_SESSIONS, parameters=params)
        if not replies:
            return JSONResponse({"available": False, "reason": NO_SESSIONS})
        try:
            listing = contract.SessionList.model_validate(_json_of(replies[0]))
        except ValidationError:
            return JSONResponse({"available": False, "reason": "the robot's answer about "
                                 "sessions was not understood"})
        return JSONResponse({"available": True,
                             "sessions": [s.model_dump() for s in listing.sessions]})

    async def session(self, request: Request) -> Response:
        sid = int(request.path_params["id"])
        replies = await self._query(f"{contract.SUFFIX_SESSIONS}/{sid}")
        if not replies:
            raise HTTPException(503, NO_SESSIONS)
        answer = _json_of(replies[0])
        if "error" in answer:
            raise HTTPException(404, scrub(str(answer["error"])))
        try:
            detail = contract.SessionDetail.model_validate(answer)
        except ValidationError:
            raise HTTPException(502, "the robot's answer about the session was not "
                                "understood") from None
        return JSONResponse(detail.model_dump())

    async def report(self, request: Request) -> Response:
        child = _child_id(request.path_params["child"])
        replies = await self._query(f"{contract.SUFFIX_REPORT}/{child}", timeout=REPORT_S)
        if not replies:
            return _message_page(503, "No report", "This robot's daemon does not keep "
                                 "children and sessions, so it has no progress report.")
        answer = _json_of(replies[0])
        if "error" in answer or not replies[0].ok:
            return _message_page(404, "No report", scrub(str(answer.get("error", "?"))))
        try:
            report = contract.Report.model_validate(answer)
        except ValidationError:
            return _message_page(502, "No report", "The robot's report was not understood.")
        # the report is the daemon's HTML: shown sandboxed (no scripts, nothing fetched)
        return HTMLResponse(report.html, headers={
            "Content-Security-Policy": "sandbox; default-src 'none'; img-src data:; "
                                       "style-src 'unsafe-inline'; font-src data:",
            "Cache-Control": "no-store", "X-Content-Type-Options": "nosniff"})


_PAGE_HEADERS: Final = {
    "Cache-Control": "no-store",
    "X-Frame-Options": "DENY",
    "X-Content-Type-Options": "nosniff",
    "Referrer-Policy": "no-referrer",
    "Content-Security-Policy": "default-src 'self'; img-src 'self' data: blob:; "
                               "connect-src 'self'; frame-ancestors 'none'",
}


# --------------------------------------------------------------------------- helpers


def _content_type(request: Request) -> str:
    return request.headers.get("content-type", "").split(";")[0].strip().lower()


async def _body(request: Request, limit: int) -> bytes:
    declared = request.headers.get("content-length", "")
    if declared.isdigit() and int(declared) > limit:
        raise HTTPException(413, f"the body is over {limit // 1024} KiB")
    chunks: list[bytes] = []
    size = 0
    async for chunk in request.stream():
        size += len(chunk)
        if size > limit:
            raise HTTPException(413, f"the body is over {limit // 1024} KiB")
        chunks.append(chunk)
    return b"".join(chunks)


async def _json(request: Request) -> dict[str, Any]:
    if _content_type(request) != "application/json":
        raise HTTPException(415, "send JSON (Content-Type: application/json)")
    body = await _body(request, MAX_JSON)
    try:
        data = json.loads(body)
    except ValueError:
        raise HTTPException(400, "the body is not valid JSON") from None
    if not isinstance(data, dict):
        raise HTTPException(400, "the body must be a JSON object")
    return data


def _name(value: Any, what: str) -> str:
    if not isinstance(value, str) or not value.strip():
        raise HTTPException(400, f"{what}: expected a movement name")
    try:
        return normalise_name(value)
    except ValueError as err:
        raise HTTPException(400, f"{what}: {err}") from None


def _child_id(value: str) -> str:
    try:
        return contract.child_id(value)
    except ValueError as err:
        raise HTTPException(400, f"child: {err}") from None


def _mentions(reason: Any, ident: str) -> bool:
    """Whether an error's reason names ``ident`` as a whole word (``'a'`` is not
    mentioned by "the robot is busy")."""
    import re

    return re.search(rf"(?<![\w-]){re.escape(ident)}(?![\w-])", str(reason or "")) is not None


def _json_of(reply: Reply) -> dict[str, Any]:
    try:
        data = reply.json()
    except ValueError:
        return {"error": "the answer is not JSON"}
    return data if isinstance(data, dict) else {"value": data}


def _refusal(event: dict[str, Any]) -> int:
    return 404 if "no movement" in str(event.get("reason", "")) else 409


def _ascii(name: str) -> str:
    return "".join(c if c.isascii() and (c.isalnum() or c == "_") else "_" for c in name)


def _describe(err: Exception) -> str:
    if isinstance(err, ValidationError):
        e = err.errors()[0]
        where = ".".join(str(x) for x in e["loc"])
        return f"{where}: {e['msg']}" if where else str(e["msg"])
    return str(err)


def _message_page(status: int, title: str, text: str) -> HTMLResponse:
    body = (f"<!doctype html><meta charset=utf-8><title>{html.escape(title)}</title>"
            "<body style=\"font:20px/1.5 system-ui,'DejaVu Sans',sans-serif;max-width:40em;"
            f"margin:3em auto;color:#1a2330\"><h1>{html.escape(title)}</h1>"
            f"<p>{html.escape(text)}</p>")
    return HTMLResponse(body, status_code=status, headers=_PAGE_HEADERS)


async def _http_error(request: Request, exc: Exception) -> Response:
    assert isinstance(exc, HTTPException)
    return JSONResponse({"error": exc.detail}, status_code=exc.status_code,
                        headers={"Cache-Control": "no-store"})


async def _internal_error(request: Request, exc: Exception) -> Response:
    log.exception("web: %s %s failed", request.method, request.url.path)
    return JSONResponse({"error": "internal error (see the server's log)"}, status_code=500)


# --------------------------------------------------------------------------- the server


class WebServer:
    """The page's server: ``WebServer(cfg).start()`` serves it on a thread of its own
    (``naomi run`` with ``web.enabled``), :meth:`run` in the calling thread (``naomi
    web``). The socket is bound at construction, so a busy port fails at once
    (NaomiError)."""

    def __init__(self, cfg: AppConfig, link: Link | None = None) -> None:
        import uvicorn

        settings = cfg.web
        self.cfg = cfg
        self.token_required = not settings.loopback
        self.token_created = False
        if self.token_required:
            if settings.token:
                self.secret = settings.token
            else:
                self.secret, self.token_created = load_or_create_token(
                    cfg.resolve(settings.token_file))
        else:
            self.secret = secrets.token_urlsafe(24)
        previews = (Previews(cfg.resolve(settings.preview_cache), mirror=cfg.imitation.mirror)
                    if settings.previews else None)
        self.webapp = WebApp(cfg, link or WireLink(cfg), secret=self.secret,
                             token_required=self.token_required, previews=previews)
        app = Guard(self.webapp.starlette(), secret=self.secret,
                    token_required=self.token_required, loopback=settings.loopback,
                    login_page=lambda: self.webapp._login_html)
        self.sock = _bind(settings.host, settings.port)
        self.port = int(self.sock.getsockname()[1])
        self.server = uvicorn.Server(uvicorn.Config(
            app, log_level="warning", ws="websockets-sansio", lifespan="on", proxy_headers=False,
            server_header=False, ssl_certfile=_path(cfg, settings.tls_cert),
            ssl_keyfile=_path(cfg, settings.tls_key), timeout_graceful_shutdown=3,
        ))
        self._thread: threading.Thread | None = None

    @property
    def url(self) -> str:
        host = self.cfg.web.host
        if host in ("0.0.0.0", "::"):
            host = socket.gethostname()
        elif ":" in host:
            host = f"[{host}]"
        scheme = "https" if self.cfg.web.tls_cert else "http"
        return f"{scheme}://{host}:{self.port}/"

    def announce(self) -> list[str]:
        """What to tell the person who started it."""
        lines = [f"naomi web: the therapist's page is at {self.url}"]
        if self.token_required:
            if self.token_created:
                lines.append(f"naomi web: access token (kept in {self.cfg.web.token_file}): "
                             f"{self.secret}")
                lines.append(f"naomi web: or open {self.url}#token={self.secret}")
            else:
                where = "web.token" if self.cfg.web.token else self.cfg.web.token_file
                lines.append(f"naomi web: the page asks for the access token ({where})")
            if not self.cfg.web.tls_cert:
                lines.append("naomi web: plain HTTP: the token crosses the network "
                             "unencrypted; use a trusted network or set web.tls_cert/tls_key")
        return lines

    def start(self, timeout: float = 15.0, *, announce: bool = True) -> None:
        self._thread = threading.Thread(target=self.run, name="naomi-web", daemon=True)
        self._thread.start()
        deadline = time.monotonic() + timeout
        while not self.server.started:
            if not self._thread.is_alive() or time.monotonic() > deadline:
                raise NaomiError(f"the web page could not start on {self.url}")
            time.sleep(0.02)
        for line in self.announce() if announce else ():
            log.info("%s", line)

    def run(self) -> None:
        """Serve in the calling thread until :meth:`stop` (uvicorn's own signal
        handling applies only in the main thread: use :meth:`serve_until_signal`)."""
        self.server.run(sockets=[self.sock])

    def serve_until_signal(self) -> None:
        """``naomi web``: serve on a thread until SIGTERM or SIGINT, then stop cleanly."""
        import signal

        stop = threading.Event()
        for signum in (signal.SIGTERM, signal.SIGINT):
            signal.signal(signum, lambda *_: stop.set())
        self.start(announce=False)
        while not stop.wait(0.5):
            if self._thread is None or not self._thread.is_alive():
                raise NaomiError("the web server stopped on its own (see the log)")
        self.stop()

    def stop(self) -> None:
        self.server.should_exit = True
        if self._thread is not None:
            self._thread.join(timeout=15)
            self._thread = None
        with contextlib.suppress(OSError):
            self.sock.close()


def _path(cfg: AppConfig, value: str | None) -> str | None:
    return str(cfg.resolve(value)) if value else None


def _bind(host: str, port: int) -> socket.socket:
    try:
        family, kind, proto, _, address = socket.getaddrinfo(
            host, port, type=socket.SOCK_STREAM, flags=socket.AI_PASSIVE)[0]
        sock = socket.socket(family, kind, proto)
    except (OSError, UnicodeError) as err:
        raise NaomiError(f"web.host {host!r}: not an address of this machine ({err})") from None
    try:
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        sock.bind(address)
        sock.listen(128)  # taken from now on (a second server fails here, not later)
    except OSError as err:
        sock.close()
        raise NaomiError(f"web: cannot listen on {host}:{port} ({err.strerror}); is another "
                         "naomi web running? Choose another port with web.port") from None
    sock.set_inheritable(True)
    return sock
