"""The page's live state, shared by every browser: what the wire said, in words.

:class:`Hub` is the :class:`app.web.link.Sink` of the link. Zenoh's threads hand it
messages; it keeps one snapshot (``live``: online, state in words, what the robot said
and heard, the last recognition, the child and session, the log of events) and the
latest skeleton and robot pose. On the server's event loop a ticker sends, at
``pose_hz``, the snapshot to every connected browser when it changed and the two 2D
figures (:mod:`app.web.poses`) when new data came. A slow browser skips frames
instead of queueing them. Everyone sees the same snapshot.

Requests that wait for the daemon's answer (a rename → ``named`` or ``error``)
register a predicate with :meth:`Hub.wait_event` before they publish.
"""

from __future__ import annotations

import asyncio
import contextlib
import re
import threading
import time
from collections import deque
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any, Final

from app.web import words
from app.web.poses import child_figure, robot_figure

#: Seconds after which the last skeleton / robot pose counts as gone.
STALE_S = 1.0
#: Lines kept in the page's log.
LOG_LINES = 12
#: Events that are no news for the log (they update the snapshot only).
QUIET_EVENTS = frozenset({"heard", "adapter"})

Predicate = Callable[[dict[str, Any]], bool]


#: What the page says while no daemon answers (the stop button cannot reach the robot).
OFFLINE_HINT: Final = (
    "This page cannot reach the robot, so its STOP button cannot stop it now. "
    "Reconnecting by itself…")


@dataclass(eq=False)
class Client:
    """One browser: the latest messages to send it and a wake-up."""

    live: dict[str, Any] | None = None
    pose: dict[str, Any] | None = None
    wake: asyncio.Event = field(default_factory=asyncio.Event)
    sent_poses: int = 0


class Hub:
    """The shared live state (see the module docstring). ``loop`` is the server's event
    loop, ``suggestions(state)`` the intents that act in a state, ``mirror`` how the
    child is drawn."""

    def __init__(self, loop: asyncio.AbstractEventLoop, *, pose_hz: float, mirror: bool,
                 suggestions: Callable[[str], list[str]]) -> None:
        self.loop = loop
        self.period = 1.0 / pose_hz
        self.mirror = mirror
        self.suggestions = suggestions
        self.clients: set[Client] = set()
        self._lock = threading.Lock()
        self._skeleton: tuple[Mapping[str, Any], float] | None = None
        self._robot: tuple[dict[str, float], float] | None = None
        self._pose_news = False
        self._pose_seq = 0
        self._had = (False, False)
        self._demos = 0
        self._asking: str | None = None
        self._last_transition = -1e9  # monotonic time of the last fsm/state
        self._waiters: list[tuple[Predicate, asyncio.Future[dict[str, Any]]]] = []
        self._log: deque[dict[str, Any]] = deque(maxlen=LOG_LINES)
        self.live: dict[str, Any] = {
            "type": "live", "online": False, "state": "offline", "title": "Robot offline",
            "hint": OFFLINE_HINT, "estop": False, "said": None,
            "heard": None, "recognition": None, "game": None, "child": None,
            "session": None, "movements": [], "suggested": [], "log": [], "robot": None,
            "camera": None, "since": None,
        }
        self._live_version = 1
        self._sent_version = 0
        self._task: asyncio.Task[None] | None = None

    # the link's side (any thread) ---------------------------------------------

    def on_online(self, online: bool, status: dict[str, Any] | None) -> None:
        self._call(self._apply_status, online, status)

    def on_message(self, suffix: str, data: dict[str, Any]) -> None:
        now = time.monotonic()
        if suffix == "skeleton":
            joints = data.get("joints")
            if isinstance(joints, dict):
                with self._lock:
                    self._skeleton = (joints, now)
                    self._pose_news = True
            return
        if suffix == "robot/state":
            names, angles = data.get("names"), data.get("angles")
            if isinstance(names, list) and isinstance(angles, list):
                pose = {str(n): float(a) for n, a in zip(names, angles, strict=False)
                        if isinstance(a, int | float)}
                with self._lock:
                    self._robot = (pose, now)
                    self._pose_news = True
            return
        self._call(self._apply_message, suffix, data)

    def _call(self, fn: Callable[..., None], *args: Any) -> None:
        with contextlib.suppress(RuntimeError):  # the loop is closing
            self.loop.call_soon_threadsafe(fn, *args)

    # the loop's side ------------------------------------------------------------

    def _changed(self, **fields: Any) -> None:
        for k, v in fields.items():
            if self.live.get(k) != v:
                self.live[k] = v
                self._live_version += 1

    def _set_state(self, state: str) -> None:
        title, hint = words.describe_state(state, demos=self._demos, asking=self._asking)
        if state == "stopped" or self.live.get("estop"):
            title, hint = words.describe_state("stopped")
        self._changed(state=state, title=title, hint=hint,
                      suggested=self.suggestions(state))

    def _apply_status(self, online: bool, status: dict[str, Any] | None) -> None:
        if not online or status is None:
            self._changed(online=False, state="offline", title="Robot offline",
                          hint=OFFLINE_HINT,
                          suggested=[], robot=None, camera=None)
            return
        adapters = status.get("adapters") if isinstance(status.get("adapters"), dict) else {}
        robot = adapters.get("robot") if isinstance(adapters, dict) else None
        camera = adapters.get("skeleton") if isinstance(adapters, dict) else None
        movements = status.get("movements")
        self._changed(
            online=True,
            estop=bool(status.get("estop")),
            child=status.get("child") if isinstance(status.get("child"), str) else None,
            session=status.get("session") if isinstance(status.get("session"), int) else None,
            movements=sorted(str(m) for m in movements) if isinstance(movements, list) else [],
            robot=_part(robot, connected=True),
            camera=_part(camera),
        )
        state = str(status.get("state", "starting"))
        # a transition seen just now is newer than a status answer that may cross it
        fresh = time.monotonic() - self._last_transition < 2 * STALE_S
        if state != self.live.get("state") and (not fresh or self.live["state"] == "offline"):
            self._set_state(state)

    def _apply_message(self, suffix: str, data: dict[str, Any]) -> None:
        sent = data.get("t")
        t = float(sent) if isinstance(sent, int | float) else time.time()
        if suffix == "fsm/state":
            state, previous = str(data.get("state", "")), str(data.get("previous", ""))
            self._last_transition = time.monotonic()
            if state == "listen" and previous not in ("record_demo", "listen", "learn"):
                self._demos = 0
            if state != "confirm":
                self._asking = None
            self._changed(since=t)
            if state == "stopped":
                self._changed(estop=True)
            elif previous == "stopped":
                self._changed(estop=False)
            self._set_state(state)
        elif suffix == "speech/say":
            self._changed(said={"text": str(data.get("text", ""))[:500], "t": t})
        elif suffix == "events":
            self._apply_event(str(data.get("kind", "")), data, t)
        self._resolve(suffix, data)

    def _apply_event(self, kind: str, data: dict[str, Any], t: float) -> None:
        fields = {k: v for k, v in data.items() if k not in ("t", "kind")}
        if kind == "demo_recorded" and isinstance(fields.get("n"), int):
            self._demos = fields["n"]
        elif kind == "learned":
            self._demos = 0
        elif kind == "confirm":
            self._asking = str(fields.get("movement") or "") or None
        elif kind == "estop":
            self._changed(estop=True)
        elif kind == "resumed":
            self._changed(estop=False)
        elif kind == "child":
            self._changed(child=fields.get("child") if isinstance(fields.get("child"), str)
                          else None)
        elif kind == "heard":
            self._changed(heard={"text": str(fields.get("text", ""))[:200],
                                 "intent": fields.get("intent"),
                                 "handled": bool(fields.get("handled")), "t": t})
        recognition = words.describe_recognition(kind, fields)
        if recognition is not None:
            self._changed(recognition={"text": recognition, "kind": kind, "t": t,
                                       "movement": fields.get("movement") or fields.get("best"),
                                       "confidence": fields.get("confidence")})
        if kind.startswith("game_"):
            self._changed(game={"text": words.describe_event(kind, fields), "t": t})
        if kind not in QUIET_EVENTS:
            text = words.describe_event(kind, fields)
            if text is not None:
                self._log.appendleft({"t": t, "kind": kind, "text": scrub(text)})
                self._changed(log=list(self._log))
        state = self.live.get("state")
        if isinstance(state, str) and state != "offline":
            self._set_state(state)  # the words may depend on the event (demos, asking)

    # waiting for answers --------------------------------------------------------

    def wait_event(self, predicate: Predicate) -> asyncio.Future[dict[str, Any]]:
        """A future resolved with the first ``events`` message satisfying ``predicate``
        (register it before publishing the request)."""
        fut: asyncio.Future[dict[str, Any]] = self.loop.create_future()
        self._waiters.append((predicate, fut))
        return fut

    def _resolve(self, suffix: str, data: dict[str, Any]) -> None:
        if suffix != "events" or not self._waiters:
            return
        keep = []
        for predicate, fut in self._waiters:
            if fut.done():
                continue
            try:
                hit = predicate(data)
            except Exception:
                hit = False
            if hit:
                fut.set_result(data)
            else:
                keep.append((predicate, fut))
        self._waiters = keep

    # browsers ---------------------------------------------------------------------

    def join(self) -> Client:
        client = Client(live=dict(self.live))
        client.wake.set()
        self.clients.add(client)
        return client

    def leave(self, client: Client) -> None:
        self.clients.discard(client)

    def start(self) -> None:
        self._task = self.loop.create_task(self._tick())

    async def stop(self) -> None:
        if self._task is not None:
            self._task.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await self._task

    async def _tick(self) -> None:
        while True:
            await asyncio.sleep(self.period)
            self.tick()

    def tick(self) -> None:
        """Hand every browser what changed since the last tick."""
        if self._live_version != self._sent_version:
            self._sent_version = self._live_version
            live = dict(self.live)
            for c in self.clients:
                c.live = live
                c.wake.set()
        pose = self._pose()
        if pose is not None:
            for c in self.clients:
                c.pose = pose
                c.wake.set()

    def _pose(self) -> dict[str, Any] | None:
        now = time.monotonic()
        with self._lock:
            news, self._pose_news = self._pose_news, False
            skeleton, robot = self._skeleton, self._robot
        has = (skeleton is not None and now - skeleton[1] < STALE_S,
               robot is not None and now - robot[1] < STALE_S)
        if not news and has == self._had:
            return None
        self._had = has
        self._pose_seq += 1
        child = child_figure(skeleton[0], mirror=self.mirror) if skeleton and has[0] else None
        bot = robot_figure(robot[0]) if robot and has[1] else None
        return {"type": "pose", "seq": self._pose_seq, "child": child, "robot": bot}


def _part(status: Any, *, connected: bool = False) -> dict[str, Any] | None:
    """An adapter's status for the page: alive (and connected) only — its detail may
    hold addresses and paths, which the page never shows."""
    if not isinstance(status, dict):
        return None
    out: dict[str, Any] = {"alive": bool(status.get("alive"))}
    if connected and status.get("connected") is not None:
        out["connected"] = bool(status.get("connected"))
    return out


def scrub(text: str) -> str:
    """``text`` without file paths: ``/var/naomi/x.db: …`` → ``x.db: …``."""
    return _PATH.sub(r"\1", text)


#: An absolute path of two or more parts (POSIX or Windows); group 1 is its last part.
_PATH = re.compile(r"(?<![\w.])(?:[A-Za-z]:)?[\\/](?:[^\s\\/:'\"]+[\\/])+([^\s\\/:'\"]+)")
