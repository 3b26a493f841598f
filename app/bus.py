"""The Zenoh bus: one session, the contract's keys, validation of every incoming payload.

:class:`Bus` implements :class:`adapters.base.BusPort` over a real Zenoh session opened
from the ``zenoh:`` section of the configuration (handed to ``zenoh.Config`` unchanged).
The daemon (``role="daemon"``) listens on the configured endpoints; CLI commands and
stand-alone adapters (``role="client"``) connect to those endpoints and never listen.

Incoming payloads are validated against the contract model of their key; a payload that
is too large, not JSON, fails the schema, holds NaN/inf or names an unknown joint is
rejected with an :class:`InputRejected` on ``errors`` (published from the bus's own
outbox thread — Zenoh callbacks never call Zenoh) and never reaches the subscriber.
"""

from __future__ import annotations

import copy
import json
import logging
import queue
import re
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any, Final, Literal, TypeVar

import zenoh
from pydantic import ValidationError

from adapters.base import ConfigError, NaomiError, NotReady
from adapters.messages import (
    PAYLOADS,
    SUFFIX_ALIVE,
    SUFFIX_COMMAND,
    SUFFIX_ERRORS,
    SUFFIX_HEARD,
    SUFFIX_SKELETON,
    SUFFIX_STATE,
    InputRejected,
    Message,
    Utterance,
    key,
    max_payload,
)
from app.config import AppConfig

log = logging.getLogger(__name__)

M = TypeVar("M", bound=Message)
JSON = "application/json"
TEXT = "text/plain"


# --------------------------------------------------------------------------- validation


def describe(err: ValidationError) -> str:
    """A validation error in words: ``field joints.head.1: Input should be …``."""
    parts = []
    for e in err.errors()[:5]:
        where = ".".join(str(x) for x in e["loc"])
        msg = e["msg"]
        if e["type"] == "json_invalid":
            parts.append(f"not valid JSON ({e.get('ctx', {}).get('error', msg)})")
        elif e["type"] == "finite_number":
            parts.append(f"field {where}: NaN or infinity is not allowed")
        elif e["type"] == "extra_forbidden":
            parts.append(f"field {where}: unknown field")
        elif e["type"] == "model_type":
            parts.append("payload must be a JSON object")
        elif where:
            parts.append(f"field {where}: {msg}")
        else:
            parts.append(msg)
    more = len(err.errors()) - 5
    if more > 0:
        parts.append(f"and {more} more problem(s)")
    return "; ".join(parts)


def decode(suffix: str, payload: bytes, encoding: str = JSON) -> Message:
    """Validate one payload for ``suffix``; raise ValueError with a readable reason."""
    model = PAYLOADS.get(suffix)
    if model is None:
        raise ValueError(f"no payload is defined for key suffix {suffix!r}")
    limit = max_payload(suffix)
    if len(payload) > limit:
        raise ValueError(f"payload of {len(payload)} bytes is over the {limit // 1024} KiB limit")
    if suffix == SUFFIX_HEARD and (
        encoding.startswith(TEXT) or not payload.lstrip().startswith(b"{")
    ):
        try:
            text = payload.decode("utf-8")
        except UnicodeDecodeError as err:
            raise ValueError(f"plain-text utterance is not UTF-8 ({err.reason})") from err
        try:
            return Utterance(text=text.strip())
        except ValidationError as err:
            raise ValueError(describe(err)) from err
    try:
        return model.model_validate_json(payload)
    except ValidationError as err:
        raise ValueError(describe(err)) from err


# --------------------------------------------------------------------------- config


def zenoh_config(cfg: AppConfig, role: Literal["daemon", "client"]) -> dict[str, Any]:
    """The Zenoh configuration for ``role``: the ``zenoh:`` section as configured, read
    safely — a missing ``listen`` listens nowhere (Zenoh's own default listens on every
    interface), a relative ``transport.auth.usrpwd.dictionary_file`` is relative to the
    configuration file, and a ``user``/``password`` that is not a string is refused
    without quoting it. A client's connects (in Zenoh client mode) to the daemon's
    connect endpoints (a router) and listen endpoints, and never listens."""
    data = copy.deepcopy(cfg.zenoh)
    listen_section = data.setdefault("listen", {})
    if isinstance(listen_section, dict):
        listen_section.setdefault("endpoints", [])
    usrpwd: Any = data
    for part in ("transport", "auth", "usrpwd"):
        usrpwd = usrpwd.get(part) if isinstance(usrpwd, dict) else None
    if isinstance(usrpwd, dict):
        for field in ("user", "password"):  # Zenoh's own error would quote the value
            if usrpwd.get(field) is not None and not isinstance(usrpwd[field], str):
                raise ConfigError(
                    f"zenoh.transport.auth.usrpwd.{field}: expected a quoted string "
                    f"(got a {type(usrpwd[field]).__name__})"
                )
        if isinstance(usrpwd.get("dictionary_file"), str):
            usrpwd["dictionary_file"] = str(cfg.resolve(usrpwd["dictionary_file"]))
    if role == "client":
        listen = data.get("listen", {}).get("endpoints", [])
        if isinstance(listen, dict):  # per-mode endpoints: {router: [...], peer: [...]}
            listen = [e for eps in listen.values() for e in eps]
        connect = data.setdefault("connect", {})
        endpoints = list(connect.get("endpoints", []))
        for listened in listen:
            ep = str(listened).replace("0.0.0.0", "127.0.0.1").replace("[::]", "[::1]")
            if ep not in endpoints:
                endpoints.append(ep)
        connect["endpoints"] = endpoints
        data["listen"] = {"endpoints": []}
        # A client, not a peer: the daemon's session (peer or router) then routes
        # between it and the other clients (two peers connected only to a third peer
        # do not see each other's publications).
        data["mode"] = "client"
    return data


#: Where Zenoh's errors say which Rust source line raised them (`` at /…/x.rs:86.``).
_RUST_SOURCE = re.compile(r"\s+at\s+(?:[A-Za-z]:)?[^\s]*\.rs:\d+(?::\d+)?\.?")
#: A JSON5 error wrapped in its Rust debug form.
_JSON5_ERR = re.compile(r'Json5Err\(Message \{ msg: "(.*?)", location: .*\}\)')


def zenoh_message(err: BaseException) -> str:
    """Zenoh's error text for a person: without Rust source paths and debug wrappers."""
    text = _JSON5_ERR.sub(lambda m: m.group(1), str(err))
    return _RUST_SOURCE.sub("", text).strip()


def open_session(conf: dict[str, Any]) -> zenoh.Session:
    try:
        zconf = zenoh.Config.from_json5(json.dumps(conf))
    except Exception as err:  # zenoh raises its own error type for bad configs
        raise ConfigError(
            f"zenoh: the configuration is not accepted by Zenoh: {zenoh_message(err)}"
        ) from err
    try:
        return zenoh.open(zconf)
    except Exception as err:
        raise NotReady(f"cannot open the Zenoh session ({zenoh_message(err)})") from err


# --------------------------------------------------------------------------- bus


#: Streams of fresh data at 30–60 Hz: under congestion Zenoh may drop a message of
#: these (the next one supersedes it). Every other key carries a state change (a
#: transition, an event, a line, a motion and its end, an e-stop), which must not be
#: lost.
STREAM_SUFFIXES: Final[frozenset[str]] = frozenset({SUFFIX_SKELETON, SUFFIX_COMMAND, SUFFIX_STATE})


def congestion_control(suffix: str) -> zenoh.CongestionControl:
    """Zenoh's congestion control for ``suffix``: DROP (its default) for the streams of
    :data:`STREAM_SUFFIXES`, BLOCK for the rest. Zenoh drops a DROP message when its
    send queue has no free batch within about a millisecond — reliability then no
    longer holds — which a loaded machine that briefly starves the sending task can
    cause; BLOCK waits instead."""
    if suffix in STREAM_SUFFIXES:
        return zenoh.CongestionControl.DROP
    return zenoh.CongestionControl.BLOCK


class Bus:
    """A :class:`~adapters.base.BusPort` over one Zenoh session."""

    def __init__(self, cfg: AppConfig, *, role: Literal["daemon", "client"] = "daemon") -> None:
        self.cfg = cfg
        self.role = role
        self.prefix = cfg.prefix
        self.robot_id = cfg.robot_id
        self._session: zenoh.Session | None = None
        self._publishers: dict[str, zenoh.Publisher] = {}
        self._resources: list[Any] = []
        self._tokens: dict[str, zenoh.LivelinessToken] = {}
        self._lock = threading.Lock()
        #: set by close(): publishing ends; ``_publishing`` counts the puts under way
        self._closed = False
        self._publishing = 0
        self._quiet = threading.Condition(self._lock)
        self._outbox: queue.SimpleQueue[tuple[str, Message] | None] = queue.SimpleQueue()
        self._outbox_thread: threading.Thread | None = None
        self._jobs: queue.SimpleQueue[Callable[[], None] | None] = queue.SimpleQueue()
        self._worker: threading.Thread | None = None
        self.rejected = 0

    # lifecycle ---------------------------------------------------------------

    def setup(self) -> None:
        self._session = open_session(zenoh_config(self.cfg, self.role))
        self._closed = False
        self._outbox_thread = threading.Thread(
            target=self._drain_outbox, name="naomi-bus-outbox", daemon=True
        )
        self._outbox_thread.start()

    def close(self) -> None:
        if self._session is None:
            return
        self._outbox.put(None)
        if self._outbox_thread is not None:
            self._outbox_thread.join(timeout=5)
        if self._worker is not None:
            self._jobs.put(None)
            self._worker.join(timeout=30)
            self._worker = None
        with self._lock:
            self._closed = True  # no publish starts from now on; the ones under way end
            self._quiet.wait_for(lambda: self._publishing == 0, timeout=5.0)
            resources = (
                list(self._tokens.values()) + self._resources + list(self._publishers.values())
            )
            self._tokens.clear()
            self._resources.clear()
            self._publishers.clear()
        for r in resources:
            try:
                r.undeclare()
            except Exception:  # already gone with a dead peer
                log.debug("undeclare failed", exc_info=True)
        session, self._session = self._session, None
        session.close()

    def __enter__(self) -> Bus:
        self.setup()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    @property
    def session(self) -> zenoh.Session:
        if self._session is None:
            raise RuntimeError("Bus.setup() has not been called")
        return self._session

    def key(self, suffix: str) -> str:
        return key(self.prefix, self.robot_id, suffix)

    # publishing --------------------------------------------------------------

    def publish(self, suffix: str, message: Message) -> None:
        """Publish ``message`` on ``suffix`` (JSON). Safe from any non-callback thread.

        Once :meth:`close` has begun nothing is published (a thread that is still
        running at shutdown has no one left to tell): ``message`` is dropped."""
        expected = PAYLOADS.get(suffix)
        if expected is not None and not isinstance(message, expected):
            raise TypeError(f"{suffix} carries {expected.__name__}, not {type(message).__name__}")
        with self._lock:
            if self._closed:
                log.debug("bus closed: %s not published", suffix)
                return
            self._publishing += 1
        try:
            pub = self._publishers.get(suffix)
            if pub is None:
                with self._lock:
                    pub = self._publishers.get(suffix)
                    if pub is None:
                        pub = self.session.declare_publisher(
                            self.key(suffix),
                            encoding=zenoh.Encoding(JSON),
                            express=True,
                            congestion_control=congestion_control(suffix),
                        )
                        self._publishers[suffix] = pub
            pub.put(message.model_dump_json(exclude_none=True))
        finally:
            with self._lock:
                self._publishing -= 1
                if not self._publishing:
                    self._quiet.notify_all()

    def publish_later(self, suffix: str, message: Message) -> None:
        """Publish from the outbox thread: what a Zenoh callback may do."""
        self._outbox.put((suffix, message))

    def _drain_outbox(self) -> None:
        while True:
            item = self._outbox.get()
            if item is None:
                return
            try:
                self.publish(*item)
            except Exception:
                log.exception("could not publish %s", item[0])

    def reject(self, suffix: str, reason: str) -> None:
        self.rejected += 1
        log.warning("rejected %s: %s", suffix, reason)
        self.publish_later(
            SUFFIX_ERRORS, InputRejected(t=time.time(), key=self.key(suffix), reason=reason)
        )

    # subscribing -------------------------------------------------------------

    def subscribe(self, suffix: str, model: type[M], callback: Callable[[M], None]) -> None:
        """Validate every payload on ``suffix`` and hand valid ones to ``callback``."""
        expected = PAYLOADS.get(suffix)
        if expected is not None and model is not expected:
            raise TypeError(f"{suffix} carries {expected.__name__}, not {model.__name__}")

        def handler(sample: zenoh.Sample) -> None:
            try:
                msg = decode(suffix, sample.payload.to_bytes(), str(sample.encoding))
            except ValueError as err:
                self.reject(suffix, str(err))
                return
            try:
                callback(msg)  # type: ignore[arg-type]
            except Exception:
                log.exception("subscriber of %s failed", suffix)

        sub = self.session.declare_subscriber(self.key(suffix), handler)
        with self._lock:
            self._resources.append(sub)

    def subscribe_raw(self, key_expr: str, callback: Callable[[zenoh.Sample], None]) -> None:
        """Subscribe to any key expression without validation (tools, recording)."""
        sub = self.session.declare_subscriber(key_expr, callback)
        with self._lock:
            self._resources.append(sub)

    # queryables --------------------------------------------------------------

    def serve(self, suffix: str, answer: Callable[[str], Any]) -> None:
        """Answer ``get`` on ``suffix`` (``*`` allowed for one chunk, e.g.
        ``movements/*``) with ``answer(concrete_suffix)`` serialised as JSON (None → no
        reply). Replies carry this robot's own concrete key, so a wildcard query over
        several robots (``naomi/*/status``) gets one reply per robot; a pattern
        queryable does not answer a wildcard query (it would need every name)."""
        self.serve_query(suffix, lambda rel, _params: answer(rel))

    def serve_query(
        self,
        suffix: str,
        answer: Callable[[str, dict[str, str]], Any],
        *,
        background: bool = False,
    ) -> None:
        """Like :meth:`serve`, with the selector's parameters (``sessions?child=ana``
        → ``{"child": "ana"}``) handed to ``answer``. ``background``: the answer is
        worked out and sent from the bus's worker thread (slow answers, e.g. a report
        with figures), not on Zenoh's callback thread."""
        base = self.key("")
        pattern = "*" in suffix

        def respond(query: zenoh.Query, rel: str, params: dict[str, str]) -> None:
            try:
                try:
                    value = answer(rel, params)
                except Exception as err:
                    log.exception("queryable %s failed", suffix)
                    query.reply_err(json.dumps({"error": str(err)}))
                    return
                if value is None:
                    return
                text = (
                    value.model_dump_json() if isinstance(value, Message) else json.dumps(value)
                )
                query.reply(self.key(rel), text, encoding=zenoh.Encoding(JSON))
            finally:
                if background:
                    # the query ends (the asker stops waiting) when it is dropped; off
                    # Zenoh's callback nothing else drops it in time
                    query.drop()

        def handler(query: zenoh.Query) -> None:
            requested = str(query.key_expr)
            rel = requested[len(base) :] if requested.startswith(base) else None
            if rel is None or "*" in rel or "$" in rel:
                if pattern:
                    return
                rel = suffix
            try:
                params = {str(k): str(v) for k, v in query.parameters}  # type: ignore[attr-defined]
            except Exception:
                params = {}
            if background:
                self._worker_queue().put(lambda: respond(query, rel, params))
            else:
                respond(query, rel, params)

        q = self.session.declare_queryable(self.key(suffix), handler)
        with self._lock:
            self._resources.append(q)

    def _worker_queue(self) -> queue.SimpleQueue[Callable[[], None] | None]:
        """The queue of the bus's worker thread (started on first use)."""
        with self._lock:
            if self._worker is None:
                self._worker = threading.Thread(
                    target=self._work, name="naomi-bus-worker", daemon=True
                )
                self._worker.start()
        return self._jobs

    def _work(self) -> None:
        while True:
            job = self._jobs.get()
            if job is None:
                return
            try:
                job()
            except Exception:
                log.exception("a background answer failed")
            del job  # (it holds the query until the next one otherwise)

    def get(self, suffix: str, timeout: float = 5.0) -> list[Any]:
        """Query ``suffix`` and return the decoded JSON replies."""
        out: list[Any] = []
        for reply in self.session.get(self.key(suffix), timeout=timeout):
            if reply.ok is not None:
                out.append(json.loads(reply.ok.payload.to_bytes()))
            elif reply.err is not None:
                out.append({"error": reply.err.payload.to_string()})
        return out

    # liveliness --------------------------------------------------------------

    def declare_alive(self, component: str) -> None:
        token = self.session.liveliness().declare_token(self.key(f"{SUFFIX_ALIVE}/{component}"))
        with self._lock:
            old = self._tokens.pop(component, None)
            self._tokens[component] = token
        if old is not None:
            old.undeclare()

    def withdraw_alive(self, component: str) -> None:
        with self._lock:
            token = self._tokens.pop(component, None)
        if token is not None:
            token.undeclare()

    def watch_alive(self, callback: Callable[[str, bool], None]) -> None:
        """Call ``callback(component, alive)`` for every liveliness change (and for the
        tokens already alive when called)."""
        base = self.key(f"{SUFFIX_ALIVE}/")

        def handler(sample: zenoh.Sample) -> None:
            name = str(sample.key_expr)[len(base) :]
            callback(name, sample.kind == zenoh.SampleKind.PUT)

        sub = self.session.liveliness().declare_subscriber(
            self.key(f"{SUFFIX_ALIVE}/**"), handler, history=True
        )
        with self._lock:
            self._resources.append(sub)

    def alive(self, timeout: float = 2.0) -> set[str]:
        """Components whose liveliness token is alive now."""
        base = self.key(f"{SUFFIX_ALIVE}/")
        names = set()
        for reply in self.session.liveliness().get(self.key(f"{SUFFIX_ALIVE}/**"), timeout=timeout):
            if reply.ok is not None:
                names.add(str(reply.ok.key_expr)[len(base) :])
        return names


@contextmanager
def client(cfg: AppConfig) -> Iterator[Bus]:
    """A client bus for the duration of a ``with`` block (a CLI command)."""
    bus = Bus(cfg, role="client")
    try:
        bus.setup()
    except NotReady as err:
        endpoints = zenoh_config(cfg, "client").get("connect", {}).get("endpoints", [])
        raise NaomiError(
            f"no naomi daemon answers for robot_id {cfg.robot_id!r} at {endpoints} "
            f"(is `naomi run` running with this config?): {err}"
        ) from err
    try:
        yield bus
    finally:
        bus.close()
