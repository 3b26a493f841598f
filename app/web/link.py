"""The page's side of the wire: a Zenoh client of the daemon, like any outside program.

:class:`WireLink` opens a client session from the configuration's ``zenoh:`` section
(:func:`app.bus.zenoh_config`, role ``client``), retrying every second while no daemon
listens (Zenoh refuses to open a client session then; once open it reconnects by
itself when the daemon restarts). It subscribes to ``fsm/state``, ``events``,
``speech/say``, ``skeleton`` and ``robot/state``, watches the daemon's liveliness
token, asks ``status`` every second, and hands everything to a :class:`Sink` — from
Zenoh's threads, so a sink only stores and schedules. Payloads are read leniently (a
monitor shows what it gets; validation is the daemon's job): anything that is not a
JSON object is dropped.

Requests go out as contract messages: ``control/estop``, ``speech/heard``, the library
and children controls, and queries (``get``) with an optional payload and parameters.
"""

from __future__ import annotations

import json
import logging
import threading
import time
from dataclasses import dataclass
from typing import Any, Protocol

import zenoh

from adapters.base import NaomiError
from adapters.messages import (
    PAYLOADS,
    SUFFIX_ESTOP,
    SUFFIX_EVENTS,
    SUFFIX_FSM_STATE,
    SUFFIX_HEARD,
    SUFFIX_SAY,
    SUFFIX_SKELETON,
    SUFFIX_STATE,
    SUFFIX_STATUS,
    EStop,
    Message,
    Utterance,
)
from app.bus import Bus
from app.config import AppConfig

log = logging.getLogger(__name__)

#: Seconds between two ``status`` queries, and how long one waits for the answer.
STATUS_EVERY_S = 1.0
STATUS_TIMEOUT_S = 1.0
#: Status queries in a row without an answer after which the robot counts as offline.
MISSES_OFFLINE = 2
#: Seconds between attempts to open the session while no daemon listens.
RETRY_S = 1.0


class Sink(Protocol):
    """Where the link delivers what it hears (called on Zenoh's and the link's threads)."""

    def on_online(self, online: bool, status: dict[str, Any] | None) -> None: ...

    def on_message(self, suffix: str, data: dict[str, Any]) -> None: ...


@dataclass(frozen=True)
class Reply:
    """One answer to a query: ``ok`` (else an error reply), its bytes and encoding."""

    ok: bool
    payload: bytes
    encoding: str

    def json(self) -> Any:
        """The payload as JSON (ValueError if it is not)."""
        return json.loads(self.payload)


class Link(Protocol):
    """What the web server needs from the wire (:class:`WireLink`; tests use fakes)."""

    def start(self, sink: Sink) -> None: ...

    def close(self) -> None: ...

    def publish(self, suffix: str, message: Message) -> None: ...

    def query(
        self, suffix: str, *, timeout: float = 5.0, payload: bytes | None = None,
        parameters: dict[str, str] | None = None,
    ) -> list[Reply]: ...


class Offline(NaomiError):
    """The daemon cannot be reached now (no session, or it did not answer)."""


#: The feeds the page shows.
FEEDS = (SUFFIX_FSM_STATE, SUFFIX_EVENTS, SUFFIX_SAY, SUFFIX_SKELETON, SUFFIX_STATE)


class WireLink:
    """:class:`Link` over a Zenoh client session (see the module docstring)."""

    def __init__(self, cfg: AppConfig) -> None:
        self.cfg = cfg
        self._bus: Bus | None = None
        self._sink: Sink | None = None
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._poke = threading.Event()
        self._thread: threading.Thread | None = None
        self.online = False

    # lifecycle ---------------------------------------------------------------

    def start(self, sink: Sink) -> None:
        self._sink = sink
        self._thread = threading.Thread(target=self._run, name="naomi-web-link", daemon=True)
        self._thread.start()

    def close(self) -> None:
        self._stop.set()
        self._poke.set()
        if self._thread is not None:
            self._thread.join(timeout=10)
            self._thread = None
        with self._lock:
            bus, self._bus = self._bus, None
        if bus is not None:
            bus.close()

    def _run(self) -> None:
        """Open the session (retrying), then ask ``status`` every second."""
        misses = 0
        while not self._stop.is_set():
            bus = self._bus
            if bus is None:
                bus = self._open()
                if bus is None:
                    self._stop.wait(RETRY_S)
                    continue
            status = self._status(bus)
            if status is None:
                misses += 1
                if self.online and misses >= MISSES_OFFLINE:
                    self._set_online(False, None)
            else:
                misses = 0
                self._set_online(True, status)
            self._poke.wait(STATUS_EVERY_S)
            self._poke.clear()

    def _open(self) -> Bus | None:
        bus = Bus(self.cfg, role="client")
        try:
            bus.setup()
        except NaomiError as err:  # nothing listens yet: the daemon is not running
            log.debug("web link: %s", err)
            return None
        sink = self._sink
        assert sink is not None
        for suffix in FEEDS:
            bus.subscribe_raw(bus.key(suffix), _deliver(sink, suffix))
        bus.watch_alive(self._on_alive)
        with self._lock:
            self._bus = bus
        log.info("web link: connected to the Zenoh network")
        return bus

    def _on_alive(self, component: str, alive: bool) -> None:
        if component != "daemon":
            return
        if alive:
            self._poke.set()  # ask for its status at once
        elif self.online:
            self._set_online(False, None)

    def _status(self, bus: Bus) -> dict[str, Any] | None:
        try:
            for reply in bus.session.get(bus.key(SUFFIX_STATUS), timeout=STATUS_TIMEOUT_S):
                if reply.ok is not None:
                    data = json.loads(reply.ok.payload.to_bytes())
                    if isinstance(data, dict) and "state" in data:
                        return data
        except Exception as err:  # a closing session, a bad answer
            log.debug("web link: status failed: %s", err)
        return None

    def _set_online(self, online: bool, status: dict[str, Any] | None) -> None:
        changed = online != self.online
        self.online = online
        if changed:
            log.info("web link: the daemon is %s", "online" if online else "offline")
        if self._sink is not None:
            self._sink.on_online(online, status)

    # requests ----------------------------------------------------------------

    def _require(self) -> Bus:
        bus = self._bus
        if bus is None:
            raise Offline("no naomi daemon can be reached now")
        return bus

    def publish(self, suffix: str, message: Message) -> None:
        """Publish ``message``; for a key the contract gives a model of its own (e.g.
        ``control/child`` once the daemon's side exists), the message is validated as
        that model first."""
        bus = self._require()
        expected = PAYLOADS.get(suffix)
        if expected is not None and not isinstance(message, expected):
            message = expected.model_validate(message.model_dump(exclude_none=True))
        bus.publish(suffix, message)

    def query(
        self, suffix: str, *, timeout: float = 5.0, payload: bytes | None = None,
        parameters: dict[str, str] | None = None,
    ) -> list[Reply]:
        bus = self._require()
        selector: Any = bus.key(suffix)
        if parameters:
            selector = zenoh.Selector(selector, parameters)
        out: list[Reply] = []
        for reply in bus.session.get(selector, timeout=timeout, payload=payload):
            sample = reply.ok if reply.ok is not None else reply.err
            if sample is None:
                continue
            out.append(Reply(reply.ok is not None, sample.payload.to_bytes(),
                             str(sample.encoding)))
        return out

    # convenience -------------------------------------------------------------

    def estop(self, reason: str) -> None:
        self.publish(SUFFIX_ESTOP, EStop(t=time.time(), reason=reason))

    def say(self, text: str, lang: str) -> None:
        self.publish(SUFFIX_HEARD, Utterance(text=text, lang=lang, source="web"))


def _deliver(sink: Sink, suffix: str) -> Any:
    def handler(sample: zenoh.Sample) -> None:
        try:
            data = json.loads(sample.payload.to_bytes())
        except ValueError:
            return
        if isinstance(data, dict):
            sink.on_message(suffix, data)

    return handler
