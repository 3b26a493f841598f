"""The daemon's session keeper: which child plays, and what is recorded of the session.

A *session* is the daemon's run for one child profile (or for nobody): it begins at
start-up (``naomi run --child ID``, ``sessions.child``) and again whenever the child
changes (``control/child``, ``naomi children use ID``, the web page). It holds, in the
store (:mod:`app.store`):

* the events (the machine's outcomes and every state change, logged as they happen by
  :class:`app.machine_outputs.BusEmitter`: committed before they are published);
* the skeleton stream at a reduced rate (:attr:`SessionSettings.skeleton_hz`, 10 Hz:
  enough to recompute the range of motion and the time moving; the sender's time
  decides the rate, so a replay at any speed keeps the same frames);
* the robot's measured joint states at :attr:`SessionSettings.robot_hz` (research
  export).

The streams are buffered and written every :attr:`SessionSettings.flush_seconds` by the
keeper's own thread, never on a Zenoh callback: a ``kill -9`` loses at most that last
second of them; an event that was published was committed first.

Control requests (choose a child, add a profile) arrive on Zenoh callbacks and are
queued to the same thread, so they are applied in order and after the frames that came
before them are written to the session they belong to. A bad request (an unknown or
invalid child, a profile that exists) is answered on ``errors`` (``InputRejected``) and
as an ``events`` ``error``; nothing changes.
"""

from __future__ import annotations

import logging
import queue
import threading
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from adapters.messages import SUFFIX_ADD_CHILD, SUFFIX_CHILD, AddChild, SetChild
from app.store import Store, StoreError
from models.body import INDEX

log = logging.getLogger(__name__)

#: How far back the sender's clock may jump before the stream counts as restarted (s).
_BACKWARDS_S = 1.0


@dataclass(frozen=True)
class _Stop:
    pass


class SessionKeeper:
    """Owns the current session and its child; records the streams.

    ``store`` (set up), ``emit(kind, **fields)`` (the daemon's event emitter, called
    from the keeper's thread), ``reject(suffix, reason)`` (answer a bad request on
    ``errors``), ``on_child(child)`` (the library is told the child), the rates and the
    flush period. Lifecycle: :meth:`begin` (at start, from the daemon's thread), the
    callbacks :meth:`frame`, :meth:`robot_state`, :meth:`request_child`,
    :meth:`request_add` (any thread, never block), :meth:`close`.
    """

    def __init__(
        self,
        store: Store,
        *,
        emit: Callable[..., None] | None = None,
        reject: Callable[[str, str], None] | None = None,
        on_child: Callable[[str | None], None] | None = None,
        skeleton_hz: float = 10.0,
        robot_hz: float = 10.0,
        flush_seconds: float = 1.0,
        info: Mapping[str, Any] | None = None,
        clock: Callable[[], float] = time.time,
    ) -> None:
        self.store = store
        self.emit = emit
        self.reject = reject
        self.on_child = on_child
        self.skeleton_period = 1.0 / skeleton_hz
        self.robot_period = 1.0 / robot_hz
        self.flush_seconds = flush_seconds
        self.info = dict(info or {})
        self.clock = clock
        self.child: str | None = None
        self.session: int | None = None
        self._lock = threading.Lock()
        self._frames: list[np.ndarray[Any, Any]] = []
        self._frame_t: list[float] = []
        self._frame_src: list[float] = []
        self._last_src: float | None = None
        self._robot_names: tuple[str, ...] = ()
        self._robot: list[list[float]] = []
        self._robot_t: list[float] = []
        self._last_robot = -1e18
        #: Robot chunks closed because the joint set changed, written next.
        self._robot_chunks: list[tuple[tuple[str, ...], list[float], list[list[float]]]] = []
        self._requests: queue.SimpleQueue[SetChild | AddChild | _Stop] = queue.SimpleQueue()
        self._thread: threading.Thread | None = None
        self._closed = False
        self.written_frames = 0

    # lifecycle ----------------------------------------------------------------

    def begin(self, child: str | None) -> int:
        """Begin the first session (for ``child``, which must have a profile) and start
        the writer thread. Raises :class:`app.store.ChildNotFoundError`."""
        self.session = self.store.begin_session(self.info, child=child)
        self.child = child
        if self.on_child is not None:
            self.on_child(child)
        self._thread = threading.Thread(target=self._run, name="naomi-session", daemon=True)
        self._thread.start()
        return self.session

    def close(self) -> None:
        """Write what is buffered and stop the thread (the store ends the session when
        it closes). Idempotent."""
        if self._closed:
            return
        self._closed = True
        if self._thread is not None:
            self._requests.put(_Stop())
            self._thread.join(timeout=10)
        else:
            self._flush()

    # callbacks (any thread; never block) ------------------------------------------

    def frame(self, t: float, joints: Mapping[str, Sequence[float]]) -> None:
        """A skeleton frame (``t``: the sender's clock): kept if it is
        :attr:`skeleton_period` after the last one kept (or the clock went back)."""
        last = self._last_src
        if last is not None and last - _BACKWARDS_S < t < last + self.skeleton_period - 1e-6:
            return
        arr = np.full((15, 3), np.nan, dtype=np.float32)
        for name, xyz in joints.items():
            arr[INDEX[name]] = xyz
        with self._lock:
            self._last_src = t
            self._frames.append(arr)
            self._frame_t.append(self.clock())
            self._frame_src.append(float(t))

    def robot_state(self, angles: Mapping[str, float]) -> None:
        """The robot's measured joint angles: kept at :attr:`robot_period`."""
        now = self.clock()
        if now - self._last_robot < self.robot_period - 1e-6:
            return
        names = tuple(angles)
        with self._lock:
            self._last_robot = now
            if names != self._robot_names and self._robot:
                # a different set of joints starts a new chunk
                self._robot_chunks.append((self._robot_names, self._robot_t, self._robot))
                self._robot_t, self._robot = [], []
            self._robot_names = names
            self._robot.append([float(angles[n]) for n in names])
            self._robot_t.append(now)

    def request_child(self, msg: SetChild) -> None:
        """``control/child``: begin a session for ``msg.child`` (queued)."""
        self._requests.put(msg)

    def request_add(self, msg: AddChild) -> None:
        """``control/child/add``: create a profile (queued)."""
        self._requests.put(msg)

    # the keeper's thread ----------------------------------------------------------

    def _run(self) -> None:
        next_flush = time.monotonic() + self.flush_seconds
        while True:
            timeout = max(0.0, next_flush - time.monotonic())
            try:
                item = self._requests.get(timeout=timeout)
            except queue.Empty:
                item = None
            if item is None or time.monotonic() >= next_flush:
                self._flush()
                next_flush = time.monotonic() + self.flush_seconds
            if item is None:
                continue
            if isinstance(item, _Stop):
                self._flush()
                return
            try:
                if isinstance(item, SetChild):
                    self._set_child(item.child)
                else:
                    self._add_child(item)
            except Exception:  # a request never stops the keeper
                log.exception("session request failed")

    def _set_child(self, child: str) -> None:
        self._flush()  # what came before belongs to the session that is ending
        try:
            session = self.store.switch_session(self.info, child=child)
        except (StoreError, ValueError) as err:
            self._refuse(SUFFIX_CHILD, str(err))
            return
        self.session, self.child = session, child
        if self.on_child is not None:
            self.on_child(child)
        log.info("session %d for child %r", session, child)
        if self.emit is not None:
            self.emit("child", child=child, session=session)

    def _add_child(self, msg: AddChild) -> None:
        try:
            self.store.add_child(
                msg.id, display_name=msg.display_name, birth_year=msg.birth_year,
                dominant_arm=msg.dominant_arm, notes=msg.notes,
            )
        except (StoreError, ValueError) as err:
            self._refuse(SUFFIX_ADD_CHILD, str(err))
            return
        log.info("child profile %r added", msg.id)
        if self.emit is not None:
            self.emit("child_added", child=msg.id)

    def _refuse(self, suffix: str, reason: str) -> None:
        log.warning("%s refused: %s", suffix, reason)
        if self.reject is not None:
            self.reject(suffix, reason)
        if self.emit is not None:
            self.emit("error", reason=reason)

    def _flush(self) -> None:
        """Write the buffered frames and joint states to the current session."""
        with self._lock:
            frames, times, src = self._frames, self._frame_t, self._frame_src
            self._frames, self._frame_t, self._frame_src = [], [], []
            chunks, self._robot_chunks = self._robot_chunks, []
            if self._robot:
                chunks.append((self._robot_names, self._robot_t, self._robot))
                self._robot_t, self._robot = [], []
        session = self.session
        if session is None:
            return
        try:
            if frames:
                self.store.append_skeleton(
                    session, np.asarray(times), np.asarray(src), np.stack(frames)
                )
                self.written_frames += len(frames)
            for names, t, rows in chunks:
                if names and rows:
                    self.store.append_robot_states(session, names, np.asarray(t),
                                                   np.asarray(rows))
        except (StoreError, ValueError) as err:
            log.error("could not record the session's streams: %s", err)
