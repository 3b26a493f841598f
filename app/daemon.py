"""The daemon: one Zenoh session, the store, the in-process adapters and the FSM thread.

Zenoh callbacks only validate and enqueue (``Interaction.post``); the e-stop key and a
spoken "freeze" latch the safety gate directly in the callback, before anything is
queued. One thread owns the interaction machine. SIGTERM/SIGINT shut down cleanly:
robot to a safe posture, adapters closed, store closed, session closed, exit status 0.
"""

from __future__ import annotations

import ctypes
import logging
import os
import signal
import sys
import threading
import time
from collections.abc import Callable
from types import FrameType
from typing import Any

from adapters.base import Adapter, NaomiError
from adapters.messages import (
    SUFFIX_ESTOP,
    SUFFIX_HEARD,
    SUFFIX_MOTION_DONE,
    SUFFIX_MOVEMENTS,
    SUFFIX_SKELETON,
    SUFFIX_STATE,
    SUFFIX_STATUS,
    AdapterStatus,
    EStop,
    JointState,
    MotionDone,
    SkeletonFrame,
    Status,
    Utterance,
)
from app.bus import Bus
from app.config import AppConfig
from app.cpu_latency import CpuLatencyRequest
from app.library import MovementLibrary
from app.ports import BusEmitter, BusRobot, BusSpeech, CommandGate
from app.store import Store
from app.wiring import adapter_context, build_adapter
from fsm import commands
from fsm.fakes import ThreadBackground
from fsm.lines import load_lines
from fsm.machine import (
    ComponentChanged,
    Frame,
    Heard,
    Interaction,
    Latched,
    MotionFinished,
    RobotAngles,
    Shutdown,
)
from fsm.ports import Options

log = logging.getLogger(__name__)


#: glibc's ``mallopt`` parameter number of ``M_MMAP_THRESHOLD``.
_M_MMAP_THRESHOLD = -3
#: Allocations of this many bytes or more get pages of their own (see tune_allocator).
MMAP_THRESHOLD = 1 << 20


def tune_allocator() -> bool:
    """Serve allocations of :data:`MMAP_THRESHOLD` bytes and more with their own
    ``mmap`` (glibc), so that freeing them gives the memory back to the system.

    By default glibc raises its mmap threshold (up to 32 MiB) after the first big block
    is freed; from then on the classifier's training matrices — a few tens of MB,
    reallocated a little larger for every learned movement — are carved out of the heap
    and leave holes no later, larger one fits: the daemon of ``bench/soak.py`` grew about
    25 MB per lesson (+136 MB in 4 minutes). With a fixed threshold it stays flat. Left
    alone when ``MALLOC_MMAP_THRESHOLD_`` is set or the C library is not glibc; returns
    whether the threshold was set."""
    if not sys.platform.startswith("linux") or "MALLOC_MMAP_THRESHOLD_" in os.environ:
        return False
    try:
        mallopt = ctypes.CDLL(None).mallopt
    except (OSError, AttributeError):
        return False
    mallopt.argtypes = [ctypes.c_int, ctypes.c_int]
    mallopt.restype = ctypes.c_int
    return bool(mallopt(_M_MMAP_THRESHOLD, MMAP_THRESHOLD))


def fsm_options(cfg: AppConfig) -> Options:
    f = cfg.fsm
    return Options(
        record_seconds=f.record_seconds,
        demos_to_learn=f.demos_to_learn,
        require_calibration=f.require_calibration,
        calibration_seconds=f.calibration_seconds,
        user_lost_seconds=f.user_lost_seconds,
        query_window_as_demo=f.query_window_as_demo,
        time_scale=f.time_scale,
        kinesthetic_hz=f.kinesthetic_hz,
        imitation_speed=cfg.imitation.speed,
        mirror=cfg.imitation.mirror,
        timeouts=f.timeouts.model_dump(),
    )


class Daemon:
    """``naomi run``: lifecycle ``__init__`` (config) → ``setup()`` → ``run()`` → ``close()``."""

    def __init__(self, cfg: AppConfig) -> None:
        self.cfg = cfg
        self.bus = Bus(cfg, role="daemon")
        self.store = Store(cfg.resolve(cfg.store.path))
        self.gate = CommandGate()
        self.adapters: dict[str, Adapter] = {}
        self.alive: dict[str, bool] = {}
        self._stop = threading.Event()
        self._fsm_thread: threading.Thread | None = None
        self._closed = False
        self.library: MovementLibrary | None = None
        self.machine: Interaction | None = None
        self.emitter: BusEmitter | None = None
        self.robot: BusRobot | None = None
        self.cpu_latency: CpuLatencyRequest | None = None

    # lifecycle ---------------------------------------------------------------

    def setup(self) -> None:
        cfg = self.cfg
        tune_allocator()
        self.bus.setup()
        if "daemon" in self.bus.alive(timeout=1.0):
            self.bus.close()
            raise NaomiError(
                f"another naomi daemon already runs for robot_id {cfg.robot_id!r} on this "
                "Zenoh network (two daemons would both drive the robot)"
            )
        if cfg.imitation.cpu_latency_us is not None:
            self.cpu_latency = CpuLatencyRequest(cfg.imitation.cpu_latency_us)
            self.cpu_latency.hold()
        self.store.setup()
        self.store.begin_session({"robot_id": cfg.robot_id, "pid": os.getpid()})
        self.library = MovementLibrary(cfg, self.store)
        self.library.setup()
        lines = load_lines(cfg.lang)
        self.robot = BusRobot(self.bus, self.gate)
        self.emitter = BusEmitter(self.bus, self.store, self.gate)
        self.machine = Interaction(
            options=fsm_options(cfg),
            library=self.library,
            robot=self.robot,
            speech=BusSpeech(self.bus, lines, cfg.lang),
            emitter=self.emitter,
            background=ThreadBackground(),
            detector=_calibration_detector(cfg),
        )
        self._subscribe()
        self.bus.serve(SUFFIX_STATUS, lambda _: self.status())
        self.bus.serve(SUFFIX_MOVEMENTS, lambda _: self.library.names() if self.library else [])
        self.bus.serve(f"{SUFFIX_MOVEMENTS}/*", self._movement_info)
        self.bus.watch_alive(self._on_alive)
        self._fsm_thread = threading.Thread(target=self.machine.run, name="naomi-fsm", daemon=True)
        self._fsm_thread.start()
        ctx = adapter_context(cfg, self.library.names())
        for section in ("robot", "speech_out", "skeleton", "speech_in"):
            try:
                adapter = build_adapter(section, cfg, self.bus, ctx)
                if adapter is None:
                    continue
                adapter.setup()
            except Exception as err:  # the daemon runs on without it, in a safe state
                kind = "" if isinstance(err, NaomiError) else f"{type(err).__name__}: "
                log.error("%s adapter could not start: %s%s", section, kind, err)
                self.emitter.event("error", reason=f"{section} adapter: {kind}{err}")
                continue
            self.adapters[section] = adapter
        self.bus.declare_alive("daemon")
        self._check_links()
        log.info(
            "naomi daemon up: robot_id=%s, adapters=%s, movements=%d",
            cfg.robot_id,
            sorted(self.adapters),
            len(self.library.names()),
        )

    def _subscribe(self) -> None:
        machine = self.machine
        robot = self.robot
        assert machine is not None and robot is not None
        languages = tuple(self.cfg.languages)
        clock = time.monotonic

        def on_skeleton(msg: SkeletonFrame) -> None:
            machine.post(Frame(msg.t, msg.joints, clock()))

        def on_heard(msg: Utterance) -> None:
            langs = (msg.lang,) if msg.lang in languages else languages
            intent = commands.parse(msg.text, langs)
            if intent is not None and intent.name == "freeze":
                self.latch("freeze (spoken)")
            machine.post(Heard(msg.text, intent))

        def on_estop(msg: EStop) -> None:
            self.gate.latch(msg.reason or "control/estop")
            machine.post(Latched(msg.reason or "control/estop"))

        def on_state(msg: JointState) -> None:
            angles = msg.as_dict()
            robot.on_state(angles)
            if machine.state == "kinesthetic":
                machine.post(RobotAngles(angles, clock()))

        def on_done(msg: MotionDone) -> None:
            machine.post(MotionFinished(msg.id, msg.ok, msg.reason))

        self.bus.subscribe(SUFFIX_SKELETON, SkeletonFrame, on_skeleton)
        self.bus.subscribe(SUFFIX_HEARD, Utterance, on_heard)
        self.bus.subscribe(SUFFIX_ESTOP, EStop, on_estop)
        self.bus.subscribe(SUFFIX_STATE, JointState, on_state)
        self.bus.subscribe(SUFFIX_MOTION_DONE, MotionDone, on_done)

    def _check_links(self) -> None:
        """Warn when the configuration connects somewhere but nothing answered."""
        if not self.cfg.zenoh.get("connect", {}).get("endpoints"):
            return
        info = self.bus.session.info
        if not list(info.routers_zid()) and not list(info.peers_zid()):
            log.warning(
                "zenoh: connected to no router or peer yet (endpoints %s); check the "
                "address and credentials — clients reach this daemon only through them",
                self.cfg.zenoh["connect"]["endpoints"],
            )

    def latch(self, reason: str) -> None:
        """Set the e-stop latch now (any thread) and tell the robot adapters."""
        self.gate.latch(reason)
        self.bus.publish_later(SUFFIX_ESTOP, EStop(t=time.time(), reason=reason))

    def run(self, stop: threading.Event | None = None) -> None:
        """Block until ``stop`` is set or SIGTERM/SIGINT arrives."""
        event = stop or self._stop
        if threading.current_thread() is threading.main_thread():

            def handler(signum: int, frame: FrameType | None) -> None:
                log.info("signal %d: shutting down", signum)
                event.set()

            signal.signal(signal.SIGTERM, handler)
            signal.signal(signal.SIGINT, handler)
        while not event.wait(0.5):
            if self._fsm_thread is not None and not self._fsm_thread.is_alive():
                log.error("the FSM thread died; shutting down")
                break

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        if self.robot is not None and not self.gate.latched:
            try:
                self.robot.safe_posture()
            except Exception:
                log.exception("could not send the safe posture")
        if self.machine is not None:
            self.machine.post(Shutdown())
        if self._fsm_thread is not None:
            self._fsm_thread.join(timeout=10)
        for name, adapter in reversed(list(self.adapters.items())):
            try:
                adapter.close()
            except Exception:
                log.exception("adapter %s did not close cleanly", name)
        self.bus.close()
        self.store.close()
        if self.cpu_latency is not None:
            self.cpu_latency.release()
        log.info("naomi daemon stopped")

    # queries -----------------------------------------------------------------

    def _on_alive(self, component: str, alive: bool) -> None:
        was = self.alive.get(component)
        self.alive[component] = alive
        if self.machine is not None and was is not None and was != alive:
            self.machine.post(ComponentChanged(component, alive))

    def status(self) -> Status:
        state = self.machine.state if self.machine else "idle"
        return Status(
            state=state,
            robot_id=self.cfg.robot_id,
            adapters=self._adapter_status(),
            movements=self.library.names() if self.library else [],
            estop=self.gate.latched,
        )

    def _adapter_status(self) -> dict[str, AdapterStatus]:
        """Liveliness of every component; an adapter in its own process (app.supervisor)
        is listed from the start, with its process in ``detail``."""
        out = {name: AdapterStatus(alive=alive) for name, alive in self.alive.items()}
        for name, adapter in self.adapters.items():
            detail = getattr(adapter, "status_detail", None)
            if isinstance(detail, str):
                out[name] = AdapterStatus(alive=self.alive.get(name, False), detail=detail)
        return dict(sorted(out.items()))

    def _movement_info(self, suffix: str) -> Any:
        name = suffix.rsplit("/", 1)[-1]
        if self.library is None:
            return None
        info = self.library.info(name)
        return info if info is not None else {"error": f"no movement named {name!r}"}


def _calibration_detector(cfg: AppConfig) -> Callable[[Any, float], bool] | None:
    if not cfg.fsm.require_calibration:
        return None
    from models.tracking import CalibrationDetector

    det = CalibrationDetector(hold_s=cfg.fsm.calibration_seconds * cfg.fsm.time_scale)
    return det.update
