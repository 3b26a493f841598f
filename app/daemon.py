"""The daemon: one Zenoh session, the store, the in-process adapters and the FSM thread.

Start-up (:meth:`Daemon.setup`): the bus comes up first and answers ``status`` at once,
with the state ``starting`` and what it is doing while the movement library is built or
its classifier trained (progress is logged too); then the machine, its worker and the
adapters. A stop requested meanwhile (SIGTERM/SIGINT) ends start-up there and the
daemon shuts down cleanly. An adapter that is not ready (a robot unreachable) is retried
with back-off; the robot's link (its joint states arriving) is watched and reported in
``status``, and the machine waits in a safe state while the robot is gone.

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
import socket
import sys
import threading
import time
from collections.abc import Callable
from types import FrameType
from typing import Any

from adapters.base import Adapter, NaomiError, NotReady
from adapters.messages import (
    SUFFIX_ADD_CHILD,
    SUFFIX_CHILD,
    SUFFIX_CHILDREN,
    SUFFIX_ESTOP,
    SUFFIX_HEARD,
    SUFFIX_MOTION_DONE,
    SUFFIX_MOVEMENTS,
    SUFFIX_REPORT,
    SUFFIX_SESSIONS,
    SUFFIX_SKELETON,
    SUFFIX_STATE,
    SUFFIX_STATUS,
    AdapterStatus,
    AddChild,
    EStop,
    JointState,
    MotionDone,
    SetChild,
    SkeletonFrame,
    Status,
    Utterance,
)
from app.bus import Bus
from app.config import AppConfig
from app.cpu_latency import CpuLatencyRequest
from app.game import SignatureScorer
from app.library import MovementLibrary
from app.library_control import LibraryControl
from app.machine_outputs import BusEmitter, BusRobot, BusSpeech, CommandGate
from app.sessions import SessionKeeper
from app.store import ChildNotFoundError, Store
from app.wiring import adapter_context, build_adapter
from fsm import commands
from fsm.interfaces import Options
from fsm.lines import load_lines
from fsm.machine import (
    ComponentChanged,
    Frame,
    Heard,
    Interaction,
    Latched,
    MotionFinished,
    RobotAngles,
    RobotLink,
)
from fsm.worker import Worker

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
        check_agreement=f.check_agreement,
        game_movements=cfg.game.movements_per_round,
        game_copy_seconds=cfg.game.copy_seconds,
    )


#: Seconds without ``robot/state`` after which the robot's link counts as down (the
#: adapters publish it at 50 Hz or more; a loaded machine may pause a few hundred ms).
ROBOT_STALE_S = 2.0
#: Back-off of an adapter that was not ready at start: first and longest wait, s.
RETRY_MIN_S = 1.0
RETRY_MAX_S = 8.0
#: How often start-up progress is logged while the library is set up, s.
PROGRESS_EVERY_S = 10.0


def install_stop_handlers(stop: threading.Event) -> None:
    """SIGTERM and SIGINT set ``stop`` (main thread only; elsewhere nothing changes)."""
    if threading.current_thread() is not threading.main_thread():
        return

    def handler(signum: int, frame: FrameType | None) -> None:
        log.info("signal %d: shutting down", signum)
        stop.set()

    signal.signal(signal.SIGTERM, handler)
    signal.signal(signal.SIGINT, handler)


class RobotLinkWatch:
    """Whether the robot can be commanded: its liveliness token is there and its joint
    states arrive (``robot/state`` within :data:`ROBOT_STALE_S`). Thread-safe."""

    def __init__(self, clock: Callable[[], float] = time.monotonic) -> None:
        self._clock = clock
        self._lock = threading.Lock()
        self.alive = False
        self.last_state = -1e18
        self.problem: str | None = None  # why the adapter is not there (start-up retry)
        self.up = False

    def state_seen(self) -> None:
        with self._lock:
            self.last_state = self._clock()

    def check(self) -> tuple[bool, str] | None:
        """(up, detail) when the link changed since the last check, else None."""
        with self._lock:
            silent = self._clock() - self.last_state
            up = self.alive and silent < ROBOT_STALE_S
            if up == self.up:
                return None
            self.up = up
            if up:
                return True, ""
            if self.problem:
                return False, self.problem
            if not self.alive:
                return False, "no robot adapter on the bus"
            return False, f"no joint states from the robot for {silent:.1f} s"

    def detail(self) -> str | None:
        with self._lock:
            if self.up:
                return None
            if self.problem:
                return self.problem
            if self.alive:
                return "the robot adapter runs but the robot does not answer"
            return None


class Daemon:
    """``naomi run``: lifecycle ``__init__`` (config) → ``setup()`` → ``run()`` → ``close()``."""

    def __init__(self, cfg: AppConfig) -> None:
        self.cfg = cfg
        self.bus = Bus(cfg, role="daemon")
        self.store = Store(cfg.resolve(cfg.store.path))
        self.gate = CommandGate()
        self.adapters: dict[str, Adapter] = {}
        self.alive: dict[str, bool] = {}
        self.link = RobotLinkWatch()
        self._problems: dict[str, str] = {}  # adapters not started yet: why
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._closing = threading.Event()
        self._threads: list[threading.Thread] = []
        self._fsm_thread: threading.Thread | None = None
        self._library_thread: threading.Thread | None = None
        self._closed = False
        self.doing = "starting"
        self.started = False
        self.library: MovementLibrary | None = None
        self.machine: Interaction | None = None
        self.worker: Worker | None = None
        self.emitter: BusEmitter | None = None
        self.robot: BusRobot | None = None
        self.cpu_latency: CpuLatencyRequest | None = None
        self.keeper: SessionKeeper | None = None
        self.library_control: LibraryControl | None = None
        self.web: Any = None  # app.web.server.WebServer when web.enabled

    # lifecycle ---------------------------------------------------------------

    def setup(self, stop: threading.Event | None = None) -> bool:
        """Start everything; False if ``stop`` was set before start-up finished (then
        only :meth:`close` is left to do). Raises :class:`NaomiError` when the daemon
        cannot run (another daemon for this robot, a store it cannot open)."""
        cfg = self.cfg
        stop = stop or self._stop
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
        self.keeper = SessionKeeper(
            self.store,
            emit=self._emit,
            reject=self.bus.reject,
            on_child=self._on_child,
            skeleton_hz=cfg.sessions.skeleton_hz,
            robot_hz=cfg.sessions.robot_hz,
            flush_seconds=cfg.sessions.flush_seconds,
            info={"robot_id": cfg.robot_id, "pid": os.getpid(), "host": socket.gethostname()},
        )
        try:
            self.keeper.begin(cfg.sessions.child)
        except ChildNotFoundError as err:
            self.bus.close()
            self.store.close()
            raise NaomiError(str(err)) from err
        self.library = MovementLibrary(cfg, self.store)
        self._on_child(self.keeper.child)
        # the bus answers from now on: ``status`` says "starting" and what it does
        self.bus.serve(SUFFIX_STATUS, lambda _: self.status())
        self.bus.serve(
            SUFFIX_MOVEMENTS,
            lambda _: self.library.names() if self.started and self.library else [],
        )
        self.bus.serve(f"{SUFFIX_MOVEMENTS}/*", self._movement_info)
        self._serve_therapy()
        self.bus.watch_alive(self._on_alive)
        self.bus.declare_alive("daemon")
        if not self._setup_library(stop):
            return False
        lines = load_lines(cfg.lang)
        self.robot = BusRobot(self.bus, self.gate)
        self.emitter = BusEmitter(self.bus, self.store, self.gate)
        self.worker = Worker()
        self.machine = Interaction(
            options=fsm_options(cfg),
            library=self.library,
            robot=self.robot,
            speech=BusSpeech(self.bus, lines, cfg.lang),
            emitter=self.emitter,
            background=self.worker,
            detector=_calibration_detector(cfg),
            robot_ready=not cfg.fsm.require_robot,
            scorer=SignatureScorer(self.store, self.library.names, cfg.game.movements),
        )
        self._subscribe()
        machine = self.machine
        self.library_control = LibraryControl(
            self.bus, self.library, self.emitter.event, lambda: str(machine.state)
        )
        self.library_control.setup()
        self._fsm_thread = threading.Thread(target=self.machine.run, name="naomi-fsm", daemon=True)
        self._fsm_thread.start()
        self.doing = "starting the adapters"
        ctx = adapter_context(cfg, self.library.names())
        self._start_adapter("robot", ctx)
        if "robot" in self.adapters:  # in this process: let its link come up first, so
            self._await_link(2.0)  # the child is not told the robot is missing
        self._spawn("naomi-robot-link", self._watch_link)
        for section in ("speech_out", "skeleton", "speech_in"):
            self._start_adapter(section, ctx)
        self._check_links()
        self.started = True
        self.doing = "running"
        if cfg.web.enabled:  # the therapist's page, a client of this daemon's bus
            try:
                from app.web.server import WebServer

                web = WebServer(cfg)
                web.start()
                self.web = web
            except (NaomiError, ImportError) as err:  # the robot works without its page
                hint = " (pip install 'naomi[web]')" if isinstance(err, ImportError) else ""
                log.error("the web page did not start: %s%s", err, hint)
        log.info(
            "naomi daemon up: robot_id=%s, adapters=%s, movements=%d",
            cfg.robot_id,
            sorted(self.adapters),
            len(self.library.names()),
        )
        return True

    def _setup_library(self, stop: threading.Event) -> bool:
        """Build/load the movement library on a thread of its own, logging progress,
        until done (True) or ``stop`` is set (False). Its errors are raised here."""
        library = self.library
        assert library is not None
        failure: list[BaseException] = []

        def work() -> None:
            try:
                library.setup()
            except BaseException as err:  # handed to the main thread
                failure.append(err)

        t0 = time.monotonic()
        self.doing = "setting up the movement library"
        thread = threading.Thread(target=work, name="naomi-library-setup", daemon=True)
        self._library_thread = thread
        thread.start()
        next_log = t0 + PROGRESS_EVERY_S
        while thread.is_alive():
            if stop.wait(0.2):
                log.info("stopped while starting (%s)", library.doing)
                return False
            if time.monotonic() >= next_log:
                next_log += PROGRESS_EVERY_S
                log.info("starting: %s (%.0f s so far)", library.doing, time.monotonic() - t0)
        if failure:
            raise failure[0]
        log.info("movement library ready in %.1f s", time.monotonic() - t0)
        return True

    def _spawn(self, name: str, target: Callable[[], None]) -> None:
        thread = threading.Thread(target=target, name=name, daemon=True)
        self._threads.append(thread)
        thread.start()

    def _start_adapter(self, section: str, ctx: Any) -> None:
        """Build and set up one in-process adapter; one that is not ready yet (a robot
        unreachable) is retried with back-off on a thread of its own."""
        if not self._try_adapter(section, ctx, first=True):
            self._spawn(f"naomi-retry-{section}", lambda: self._retry_adapter(section, ctx))

    def _try_adapter(self, section: str, ctx: Any, *, first: bool, wait: float = 0.0) -> bool:
        """True when done (started, not configured, or failed for good)."""
        adapter: Adapter | None = None
        try:
            adapter = build_adapter(section, self.cfg, self.bus, ctx)
            if adapter is None:
                return True
            adapter.setup()
        except NotReady as err:
            if adapter is not None:
                _close_quietly(adapter)
            retry = RETRY_MIN_S if first else min(2 * wait, RETRY_MAX_S)
            problem = f"{err} (retrying in {retry:.0f} s)"
            with self._lock:
                self._problems[section] = problem
                if section == "robot":
                    self.link.problem = problem
            (log.warning if first else log.info)("%s adapter not ready: %s", section, problem)
            if first and self.emitter is not None:
                self.emitter.event("error", reason=f"{section} adapter: {err}")
            return False
        except Exception as err:  # the daemon runs on without it, in a safe state
            kind = "" if isinstance(err, NaomiError) else f"{type(err).__name__}: "
            log.error("%s adapter could not start: %s%s", section, kind, err)
            with self._lock:
                self._problems[section] = f"{kind}{err}"
            if self.emitter is not None:
                self.emitter.event("error", reason=f"{section} adapter: {kind}{err}")
            return True
        with self._lock:
            self.adapters[section] = adapter
            self._problems.pop(section, None)
            if section == "robot":
                self.link.problem = None
        if not first:
            log.info("%s adapter ready", section)
        return True

    def _retry_adapter(self, section: str, ctx: Any) -> None:
        wait = RETRY_MIN_S
        while not self._closing.wait(wait):
            if self._try_adapter(section, ctx, first=False, wait=wait):
                return
            wait = min(2 * wait, RETRY_MAX_S)

    def _watch_link(self) -> None:
        """Tell the machine when the robot's link goes down or comes back."""
        while not self._closing.wait(0.25):
            self._check_link()

    def _check_link(self) -> bool:
        """Report a change of the robot's link (log, machine); whether it is up."""
        change = self.link.check()
        if change is not None:
            up, detail = change
            if up:
                log.info("robot link up")
            else:
                log.warning("robot link down: %s", detail)
            if self.machine is not None and self.cfg.fsm.require_robot:
                self.machine.post(RobotLink(up, detail))
        return self.link.up

    def _await_link(self, timeout: float) -> None:
        deadline = time.monotonic() + timeout
        while not self._check_link() and time.monotonic() < deadline:
            time.sleep(0.02)

    def _subscribe(self) -> None:
        machine = self.machine
        robot = self.robot
        assert machine is not None and robot is not None
        languages = tuple(self.cfg.languages)
        clock = time.monotonic
        link = self.link
        keeper = self.keeper
        assert keeper is not None

        def on_skeleton(msg: SkeletonFrame) -> None:
            machine.post(Frame(msg.t, msg.joints, clock()))
            keeper.frame(msg.t, msg.joints)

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
            link.state_seen()
            angles = msg.as_dict()
            robot.on_state(angles)
            keeper.robot_state(angles)
            if machine.wants_robot_angles:
                machine.post(RobotAngles(angles, clock()))

        def on_done(msg: MotionDone) -> None:
            machine.post(MotionFinished(msg.id, msg.ok, msg.reason))

        self.bus.subscribe(SUFFIX_SKELETON, SkeletonFrame, on_skeleton)
        self.bus.subscribe(SUFFIX_HEARD, Utterance, on_heard)
        self.bus.subscribe(SUFFIX_ESTOP, EStop, on_estop)
        self.bus.subscribe(SUFFIX_STATE, JointState, on_state)
        self.bus.subscribe(SUFFIX_MOTION_DONE, MotionDone, on_done)
        self.bus.subscribe(SUFFIX_CHILD, SetChild, keeper.request_child)
        self.bus.subscribe(SUFFIX_ADD_CHILD, AddChild, keeper.request_add)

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
        install_stop_handlers(event)
        while not event.wait(0.5):
            if self._fsm_thread is not None and not self._fsm_thread.is_alive():
                log.error("the FSM thread died; shutting down")
                break

    @property
    def setup_running(self) -> bool:
        """Whether the library's start-up work is still running (stopped while starting)."""
        return self._library_thread is not None and self._library_thread.is_alive()

    def close(self) -> None:
        """Shut down in order: safe posture, machine, worker, adapters, bus, store.

        Stopped during start-up, the library's start-up thread may still run (Python
        cannot interrupt it): the store is then left open for it (SQLite keeps a
        half-done write out) and ends with the process."""
        if self._closed:
            return
        self._closed = True
        self._closing.set()
        if self.web is not None:
            self.web.stop()
        if self.robot is not None and not self.gate.latched:
            try:
                self.robot.safe_posture()
            except Exception:
                log.exception("could not send the safe posture")
        if self.machine is not None:
            self.machine.shutdown()  # before the inputs still queued, however many
        if self._fsm_thread is not None:
            self._fsm_thread.join(timeout=10)
            if self._fsm_thread.is_alive():  # stuck in one input: the bus drops its output
                log.warning("the interaction machine did not stop within 10 s")
        if self.worker is not None and not self.worker.close(timeout=10):
            log.warning("background work still running at shutdown")
        for thread in self._threads:
            thread.join(timeout=10)
        with self._lock:
            adapters = list(self.adapters.items())
        for name, adapter in reversed(adapters):
            try:
                adapter.close()
            except Exception:
                log.exception("adapter %s did not close cleanly", name)
        if self.keeper is not None:
            self.keeper.close()
        if self.library_control is not None:
            self.library_control.close()
        self.bus.close()
        if self.setup_running:
            try:
                self.store.end_session()
            except Exception:
                log.exception("could not end the session")
        else:
            self.store.close()
        if self.cpu_latency is not None:
            self.cpu_latency.release()
        log.info("naomi daemon stopped")

    # queries -----------------------------------------------------------------

    def _on_alive(self, component: str, alive: bool) -> None:
        was = self.alive.get(component)
        self.alive[component] = alive
        if component == "robot":
            self.link.alive = alive
        if self.machine is not None and was is not None and was != alive:
            self.machine.post(ComponentChanged(component, alive))

    def status(self) -> Status:
        with self._lock:
            problems = dict(self._problems)
        adapters = self._adapter_status()
        for name, problem in problems.items():
            known = adapters.get(name)
            adapters[name] = (
                known.model_copy(update={"detail": problem})
                if known is not None
                else AdapterStatus(alive=False, detail=problem)
            )
        if "robot" in adapters or self.cfg.fsm.require_robot:
            robot = adapters.get("robot", AdapterStatus(alive=False))
            adapters["robot"] = robot.model_copy(
                update={"connected": self.link.up, "detail": robot.detail or self.link.detail()}
            )
        if self.started and self.machine is not None:
            state, doing = self.machine.state, None
        else:
            library = self.library.doing if self.library is not None else ""
            state = "starting"
            doing = library if self.doing == "setting up the movement library" else self.doing
        return Status(
            state=state,
            robot_id=self.cfg.robot_id,
            adapters=dict(sorted(adapters.items())),
            movements=self.library.names() if self.started and self.library else [],
            estop=self.gate.latched,
            doing=doing,
            child=self.keeper.child if self.keeper is not None else None,
            session=self.keeper.session if self.keeper is not None else None,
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

    # children, sessions, reports ------------------------------------------------

    def _emit(self, kind: str, **fields: Any) -> None:
        if self.emitter is not None:
            self.emitter.event(kind, **fields)

    def _on_child(self, child: str | None) -> None:
        """The child changed: the library is told (its per-child adaptation)."""
        if self.library is not None:
            self.library.set_child(child)

    def _serve_therapy(self) -> None:
        """The queryables of the contract for children, sessions and reports
        (``/work/notes/contract_15_16.md``; README "For therapists")."""
        from app import therapy

        store = self.store
        self.bus.serve_query(SUFFIX_CHILDREN, lambda _r, _p: therapy.child_list(store))
        self.bus.serve_query(
            f"{SUFFIX_CHILDREN}/*",
            lambda rel, _p: therapy.child_detail(store, rel.rsplit("/", 1)[-1]),
        )
        self.bus.serve_query(
            SUFFIX_SESSIONS, lambda _r, p: therapy.session_list(store, p.get("child")),
        )
        self.bus.serve_query(
            f"{SUFFIX_SESSIONS}/*",
            lambda rel, _p: therapy.session_detail(store, rel.rsplit("/", 1)[-1]),
            background=True,
        )
        self.bus.serve_query(
            f"{SUFFIX_REPORT}/*",
            lambda rel, p: therapy.report(store, rel.rsplit("/", 1)[-1], p.get("from")),
            background=True,
        )

    def _movement_info(self, suffix: str) -> Any:
        name = suffix.rsplit("/", 1)[-1]
        if self.library is None:
            return None
        info = self.library.info(name)
        return info if info is not None else {"error": f"no movement named {name!r}"}


def _close_quietly(adapter: Adapter) -> None:
    try:
        adapter.close()
    except Exception:
        log.debug("closing an adapter that did not start failed", exc_info=True)


def _calibration_detector(cfg: AppConfig) -> Callable[[Any, float], bool] | None:
    if not cfg.fsm.require_calibration:
        return None
    from models.tracking import CalibrationDetector

    det = CalibrationDetector(hold_s=cfg.fsm.calibration_seconds * cfg.fsm.time_scale)
    return det.update
