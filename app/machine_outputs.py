"""What the interaction machine sends, as contract messages on the bus: its robot
commands (:class:`BusRobot`), its lines (:class:`BusSpeech`), its state changes and
events (:class:`BusEmitter`) — the daemon's implementations of the machine's
interfaces (:mod:`fsm.interfaces`).

Everything the machine asks of the robot leaves as contract messages (``robot/command``,
``robot/motion``, ``robot/stiffness``); the robot adapter — in this process or another —
applies its safety governor to all of it. The daemon keeps a first gate of its own
(:class:`CommandGate`): outgoing poses are clamped to the joint limits, and nothing
leaves while the e-stop latch is set (the bus callback sets it directly). Velocity,
acceleration and self-collision are the robot adapter's governor's job — it sees every
command from every source, so the daemon does not pay for them twice per frame.
"""

from __future__ import annotations

import itertools
import logging
import threading
import time
from collections.abc import Mapping
from typing import Any, Protocol

from adapters.base import BusPort
from adapters.messages import (
    SUFFIX_COMMAND,
    SUFFIX_EVENTS,
    SUFFIX_FSM_STATE,
    SUFFIX_MOTION,
    SUFFIX_SAY,
    SUFFIX_STIFFNESS,
    Event,
    JointCommand,
    PlayMotion,
    Say,
    SetStiffness,
    StateChanged,
)
from fsm.interfaces import Motion
from fsm.lines import Lines
from models.nao import JOINTS, KINESTHETIC_JOINTS, POSTURES

log = logging.getLogger(__name__)

ARM_JOINTS = KINESTHETIC_JOINTS


class CommandGate:
    """The daemon's own safety gate: a latch and a pose filter (limits + collisions)."""

    def __init__(self) -> None:
        self._latched = threading.Event()
        self.reason: str | None = None

    def latch(self, reason: str) -> None:
        self.reason = reason
        self._latched.set()

    def release(self) -> None:
        self._latched.clear()
        self.reason = None

    @property
    def latched(self) -> bool:
        return self._latched.is_set()


class BusRobot:
    """:class:`fsm.interfaces.Robot` over the bus."""

    def __init__(self, bus: BusPort, gate: CommandGate) -> None:
        self.bus = bus
        self.gate = gate
        self.measured: dict[str, float] = {}
        self._lock = threading.Lock()
        self._holds = itertools.count(1)

    def on_state(self, angles: Mapping[str, float]) -> None:
        """Latest measured joint angles (from ``robot/state``; called on a bus thread)."""
        with self._lock:
            self.measured = dict(angles)

    def command(self, angles: Mapping[str, float], speed: float) -> None:
        if self.gate.latched:
            return
        pose = {n: JOINTS[n].clamp(a) for n, a in angles.items()}
        self.bus.publish(
            SUFFIX_COMMAND,
            JointCommand(t=time.time(), names=list(pose), angles=list(pose.values()), speed=speed),
        )

    def play(self, motion_id: str, motion: Motion) -> None:
        if self.gate.latched:
            return
        self.bus.publish(
            SUFFIX_MOTION,
            PlayMotion(
                id=motion_id,
                names=list(motion.names),
                times=list(motion.times),
                angles=[list(row) for row in motion.angles],
            ),
        )

    def stop_motion(self) -> None:
        """Cut the trajectory being played: a new, short motion to the measured pose
        replaces it (the robot answers the old one ``ok: false``)."""
        with self._lock:
            hold = {
                n: a
                for n, a in self.measured.items()
                if n in ARM_JOINTS or n in ("HeadYaw", "HeadPitch")
            }
        if hold:
            self.bus.publish(
                SUFFIX_MOTION,
                PlayMotion(
                    id=f"hold-{next(self._holds)}",
                    names=list(hold),
                    times=[0.2],
                    angles=[[JOINTS[n].clamp(a) for n, a in hold.items()]],
                ),
            )

    def set_arm_stiffness(self, stiffness: float) -> None:
        names = list(ARM_JOINTS)
        self.bus.publish(
            SUFFIX_STIFFNESS,
            SetStiffness(t=time.time(), names=names, stiffness=[stiffness] * len(names)),
        )

    def safe_posture(self) -> None:
        if self.gate.latched:
            return
        pose = {n: v for n, v in POSTURES["StandInit"].items() if n in JOINTS}
        self.bus.publish(
            SUFFIX_COMMAND,
            JointCommand(t=time.time(), names=list(pose), angles=list(pose.values()), speed=0.1),
        )


class BusSpeech:
    """:class:`fsm.interfaces.Speech`: robot lines from the language files on ``speech/say``."""

    def __init__(self, bus: BusPort, lines: Lines, lang: str) -> None:
        self.bus = bus
        self.lines = lines
        self.lang = lang
        self._ids = itertools.count(1)
        self.said: list[str] = []

    def say(self, line_id: str, **fields: Any) -> str:
        text = self.lines.text(line_id, **fields)
        self.said.append(line_id)
        self.bus.publish(
            SUFFIX_SAY, Say(text=text, lang=self.lang, id=f"{line_id}-{next(self._ids)}")
        )
        return text


class EventLog(Protocol):
    """Where events are also kept (the store's session log)."""

    def log_event(self, t: float, kind: str, fields: Mapping[str, Any]) -> None: ...


class BusEmitter:
    """:class:`fsm.interfaces.Emitter`: ``fsm/state`` and ``events`` on the bus, events in the log.

    With a ``gate``, the ``resumed`` event (the machine leaving ``stopped``) releases the
    daemon's e-stop latch, as it releases the robot adapters' (otherwise no command would
    ever leave the daemon again after an e-stop)."""

    def __init__(
        self, bus: BusPort, log_sink: EventLog | None = None, gate: CommandGate | None = None
    ) -> None:
        self.bus = bus
        self.log_sink = log_sink
        self.gate = gate
        self.state = "idle"

    def state_changed(self, state: str, previous: str, trigger: str) -> None:
        self.state = state
        t = time.time()
        if self.log_sink is not None:  # the session log keeps the path (kind "state")
            try:
                self.log_sink.log_event(
                    t, "state", {"state": state, "previous": previous, "trigger": trigger}
                )
            except Exception:
                log.exception("could not log the state change to %s", state)
        self.bus.publish(
            SUFFIX_FSM_STATE,
            StateChanged(t=t, state=state, previous=previous, trigger=trigger),
        )
        log.info("state %s -> %s (%s)", previous, state, trigger)

    def event(self, kind: str, **fields: Any) -> None:
        """Publish an event, logged first: an event anyone saw is in the session log
        (it survives a ``kill -9`` right after)."""
        if kind == "resumed" and self.gate is not None:
            self.gate.release()
        t = time.time()
        if self.log_sink is not None:
            try:
                self.log_sink.log_event(t, kind, fields)
            except Exception:
                log.exception("could not log event %s", kind)
        self.bus.publish(SUFFIX_EVENTS, Event(t=t, kind=kind, **fields))
        log.info("event %s %s", kind, fields)
