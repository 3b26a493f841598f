"""A real NAO through NAOqi (libqi's Python package ``qi``).

:class:`NaoqiBackend` is the NAOqi driver behind :class:`adapters.robot.common.RobotAdapter`
(which owns the bus, the safety governor, motion playback, ``robot/state``, the e-stop
and the reconnection back-off); :class:`NaoqiRobot` is that adapter with this backend.

What the backend does on the robot (NAOqi semantics: ``../shared/design/nao_facts.md`` §5):

* ``setup()`` connects a ``qi.Session`` to ``settings.url`` (default port 9559), checks
  that ALMotion, ALRobotPosture, ALTextToSpeech and ALMemory are there and that the body
  is a NAO, wakes the robot (``wakeUp``) and goes to StandInit
  (``ALRobotPosture.goToPosture``). Called again after a lost connection it only
  re-creates the proxies when NAOqi kept running (a marker in ALMemory tells), and wakes
  the robot again when NAOqi was restarted (it boots with stiffness 0).
* Streaming: ``send_setpoints`` → ``ALMotion.setAngles`` (non-blocking, fraction of max
  speed), at most ``stream_hz`` calls/s and at most one call in flight (latest wins).
* Trajectories: ``play`` → ``ALMotion.angleInterpolation`` (blocking on the robot; run by
  the adapter's worker thread after the governor's plan); ``halt``
  (``killTasksUsingResources`` on the head, arms and hands) stops it where it is and
  ``play`` raises :class:`MotionHaltedError`.
* Joint states: a poller thread reads ``getAngles(names, useSensors=True)`` and
  ``getStiffnesses`` (one round trip, both calls in flight) at ``state_hz`` (default 20 Hz,
  at least the 10 Hz of kinesthetic recording); ``read_state`` returns the latest reading
  without a network round trip, so the 50 Hz control tick never waits for the robot.
* Stiffness (kinesthetic teaching): ``stiffnessInterpolation`` ramps on a worker thread;
  before a relaxed joint is stiffened again its command is set to its measured angle, so
  the arm stays where the person left it. ``set_stiffness`` never lowers a leg's
  stiffness (a standing robot would fall); only ``rest`` relaxes the legs, once crouched.
* Speech: ``ALTextToSpeech.say(text, language)`` (blocking).
* ``close()`` rests the robot (``ALMotion.rest``: crouch, then stiffness off — never the
  stiffness alone while standing) and closes the session.

Errors: an unreachable robot, a timeout or a dropped connection is
:class:`~adapters.base.NotReady` (the adapter retries with back-off); services missing
at the first connection or a body that is not a NAO is
:class:`~adapters.base.FatalAdapterError`.
"""

from __future__ import annotations

import contextlib
import logging
import math
import queue
import threading
import time
import uuid
from collections.abc import Mapping, Sequence
from typing import Any, Final, Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator

from adapters.base import (
    AdapterContext,
    AdapterError,
    BusPort,
    FatalAdapterError,
    NotReady,
    import_optional,
)
from adapters.robot.common import RELAXED_AT, ControlSettings, JointReading, RobotAdapter
from models.nao import HEAD, JOINT_NAMES, JOINTS, LEFT_ARM, RIGHT_ARM

log = logging.getLogger(__name__)

#: The services the adapter uses.
REQUIRED_SERVICES: Final[tuple[str, ...]] = (
    "ALMotion", "ALRobotPosture", "ALTextToSpeech", "ALMemory",
)

#: Leg joints: their stiffness is never lowered while the robot is awake.
LEGS: Final[tuple[str, ...]] = tuple(n for n in JOINT_NAMES if "Hip" in n or "Knee" in n
                                     or "Ankle" in n)

#: What naomi moves: ``halt`` kills the motion tasks on these joints.
DRIVEN: Final[tuple[str, ...]] = (*HEAD, *LEFT_ARM, "LHand", *RIGHT_ARM, "RHand")

#: Where ``qi`` has wheels (the ``naoqi`` extra's environment marker in pyproject.toml).
QI_PLATFORMS: Final = "Linux x86_64 with CPython 3.11-3.12"

#: ALMemory key holding this adapter's marker: gone after a NAOqi restart.
MARKER_KEY: Final = "naomi/adapter/session"


class NaoqiSettings(BaseModel):
    """``robot: {adapter: naoqi, url: "tcp://HOST:9559"}``."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    adapter: Literal["naoqi"] = "naoqi"
    url: str = "tcp://127.0.0.1:9559"
    max_speed: float = Field(default=0.2, gt=0.0, le=1.0, description="fraction of max speed")
    stream_hz: float = Field(default=50.0, gt=0.0, le=50.0)
    state_hz: float = Field(
        default=20.0, ge=10.0, le=50.0,
        description="how often the joint sensors are read (getAngles(useSensors=True))",
    )
    connect_timeout: float = Field(default=5.0, gt=0.0, le=60.0, description="s")
    call_timeout: float = Field(
        default=2.0, gt=0.0, le=30.0, description="s an immediate NAOqi call may take"
    )
    service_wait: float = Field(
        default=10.0, ge=0.0, le=120.0, description="s to wait for the NAOqi services"
    )
    posture: Literal["StandInit", "Stand"] = "StandInit"
    posture_speed: float = Field(default=0.3, gt=0.0, le=1.0)
    stiffness_ramp: float = Field(default=0.5, gt=0.0, le=5.0, description="s")
    rest_on_close: bool = True
    voices: dict[str, str] = Field(
        default_factory=lambda: {"en": "English", "pt": "Portuguese"},
        description="naomi language → NAOqi ALTextToSpeech language",
    )
    reconnect_min: float = Field(default=0.5, gt=0.0, le=60.0)
    reconnect_max: float = Field(default=8.0, gt=0.0, le=300.0)

    @field_validator("url")
    @classmethod
    def _tcp_url(cls, value: str) -> str:
        if not value.startswith(("tcp://", "tcps://")):
            raise ValueError(f"url must look like tcp://HOST:9559, got {value!r}")
        return value

    def control(self) -> ControlSettings:
        """The :class:`RobotAdapter` settings these imply."""
        return ControlSettings(
            rate_hz=self.stream_hz,
            max_speed=self.max_speed,
            reconnect_min=self.reconnect_min,
            reconnect_max=max(self.reconnect_max, self.reconnect_min),
        )


class MotionHaltedError(AdapterError):
    """``play`` was interrupted by ``halt`` (the trajectory did not reach its end)."""


class NaoqiRemoteError(AdapterError):
    """NAOqi answered a call with an error (bad arguments, a refused command)."""


def quiet_qi(qi: Any) -> None:
    """libqi logs every connection to stderr at Info level: keep its warnings only
    (everything when this module logs at DEBUG)."""
    levels = qi.logging.LogLevel
    debug = logging.getLogger(__name__).isEnabledFor(logging.DEBUG)
    qi.logging.setLevel(levels.Debug if debug else levels.Warning)


def _first_line(err: object) -> str:
    text = str(err).strip()
    return text.splitlines()[0] if text else "unknown error"


# --------------------------------------------------------------------------- one connection


class _Link:
    """One qi session to the robot and the threads that live as long as it does."""

    def __init__(self, backend: NaoqiBackend, session: Any, services: dict[str, Any]) -> None:
        self.backend = backend
        self.settings = backend.settings
        self.session = session
        self.motion = services["ALMotion"]
        self.posture = services["ALRobotPosture"]
        self.tts = services["ALTextToSpeech"]
        self.memory = services["ALMemory"]
        self.names: tuple[str, ...] = JOINT_NAMES
        self._lost: str | None = None
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._reading: JointReading | None = None
        self._reading_at = 0.0
        self._inflight: Any = None
        self._last_send = 0.0
        self._stiffness_jobs: queue.Queue[tuple[list[str], list[float]] | None] = queue.Queue()
        self._threads: list[threading.Thread] = []
        self._signal_id: Any = None
        self.play_cancel = threading.Event()
        self.playing: set[str] = set()

    # ----------------------------------------------------------------- calls

    @property
    def lost(self) -> str | None:
        return self._lost

    def mark_lost(self, reason: str) -> None:
        with self._lock:
            if self._lost is None:
                self._lost = reason
                log.warning("NAOqi connection lost: %s", reason)
        self.play_cancel.set()

    def check(self) -> None:
        if self._lost is not None:
            raise NotReady(f"NAO at {self.settings.url}: {self._lost}")

    def finish(self, fut: Any, what: str, timeout: float | None) -> Any:
        """Wait for a qi future; translate timeouts/disconnections/remote errors."""
        if timeout is None:
            while not fut.isFinished():
                fut.wait(100)
                if self._lost is not None:
                    raise NotReady(f"{what}: {self._lost}")
        else:
            fut.wait(max(1, int(timeout * 1000)))
        if not fut.isFinished():
            self.mark_lost(f"{what} got no answer within {timeout:.1f} s")
            raise NotReady(f"NAO at {self.settings.url}: {what} timed out")
        if fut.hasError():
            err = fut.error()
            if not self.session.isConnected():
                self.mark_lost(f"disconnected ({_first_line(err)})")
                raise NotReady(f"NAO at {self.settings.url}: {what}: {_first_line(err)}")
            raise NaoqiRemoteError(f"NAOqi {what} failed: {_first_line(err)}")
        return fut.value()

    def call(self, obj: Any, method: str, *args: Any, timeout: float | None = -1.0) -> Any:
        """``obj.method(*args)`` through qi; ``timeout`` -1: ``call_timeout``, None: none."""
        self.check()
        wait = self.settings.call_timeout if timeout == -1.0 else timeout
        try:
            fut = getattr(obj, method)(*args, _async=True)
        except RuntimeError as err:  # the socket is already gone
            self.mark_lost(f"disconnected ({_first_line(err)})")
            raise NotReady(f"NAO at {self.settings.url}: {method}: {_first_line(err)}") from err
        return self.finish(fut, method, wait)

    # ----------------------------------------------------------------- lifecycle

    def start(self) -> None:
        def on_disconnected(reason: object) -> None:
            self.mark_lost(f"disconnected ({reason})")

        self._signal_id = self.session.disconnected.connect(on_disconnected)
        self.read_now()
        for target, name in ((self._poll_loop, "naoqi-state"),
                             (self._stiffness_loop, "naoqi-stiffness")):
            thread = threading.Thread(target=target, name=name, daemon=True)
            thread.start()
            self._threads.append(thread)

    def close(self) -> None:
        self._stop.set()
        self.play_cancel.set()
        self._stiffness_jobs.put(None)
        for thread in self._threads:
            if thread is not threading.current_thread():
                thread.join(timeout=self.settings.call_timeout + self.settings.stiffness_ramp + 2)
        self._threads.clear()
        if self._signal_id is not None:
            with contextlib.suppress(RuntimeError):
                self.session.disconnected.disconnect(self._signal_id)
            self._signal_id = None
        try:
            self.session.close()
        except RuntimeError as err:
            log.debug("closing the qi session: %s", err)

    # ----------------------------------------------------------------- state

    def read_now(self) -> JointReading:
        names = list(self.names)
        self.check()
        try:
            fa = self.motion.getAngles(names, True, _async=True)
            fs = self.motion.getStiffnesses(names, _async=True)
        except RuntimeError as err:
            self.mark_lost(f"disconnected ({_first_line(err)})")
            raise NotReady(f"NAO at {self.settings.url}: {_first_line(err)}") from err
        angles = self.finish(fa, "getAngles", self.settings.call_timeout)
        stiffness = self.finish(fs, "getStiffnesses", self.settings.call_timeout)
        if len(angles) != len(names) or len(stiffness) != len(names):
            raise NaoqiRemoteError(
                f"getAngles/getStiffnesses returned {len(angles)}/{len(stiffness)} values "
                f"for {len(names)} joints"
            )
        reading = JointReading(
            names=tuple(names),
            angles=tuple(float(a) for a in angles),
            stiffness=tuple(min(max(float(s), 0.0), 1.0) for s in stiffness),
        )
        with self._lock:
            self._reading = reading
            self._reading_at = time.monotonic()
        return reading

    def latest(self) -> JointReading:
        self.check()
        with self._lock:
            reading, at = self._reading, self._reading_at
        stale = max(1.0, 3.0 / self.settings.state_hz) + self.settings.call_timeout
        if reading is None or time.monotonic() - at > stale:
            raise NotReady(f"NAO at {self.settings.url}: no joint reading for {stale:.1f} s")
        return reading

    def _poll_loop(self) -> None:
        period = 1.0 / self.settings.state_hz
        next_t = time.monotonic()
        while not self._stop.is_set() and self._lost is None:
            try:
                self.read_now()
            except NotReady:
                return
            except Exception as err:  # keep polling; a lasting failure shows as a stale reading
                log.error("reading the joints failed: %s", err)
            next_t += period
            delay = next_t - time.monotonic()
            if delay < -period:
                next_t = time.monotonic()
            self._stop.wait(max(delay, 0.0))

    # ----------------------------------------------------------------- streaming

    def send(self, angles: Mapping[str, float], speed: float) -> None:
        self.check()
        now = time.monotonic()
        fut = self._inflight
        if fut is not None:
            if not fut.isFinished():
                if now - self._last_send > self.settings.call_timeout:
                    self.mark_lost(f"setAngles got no answer within {self.settings.call_timeout} s")
                    self.check()
                return  # one call in flight at most: the next tick sends the newer target
            self._inflight = None
            if fut.hasError():
                if not self.session.isConnected():
                    self.mark_lost(f"disconnected ({_first_line(fut.error())})")
                    self.check()
                log.error("NAOqi setAngles failed: %s", _first_line(fut.error()))
        if now - self._last_send < 0.9 / self.settings.stream_hz:
            return
        names = [n for n in angles if n in JOINTS]
        values = [float(angles[n]) for n in names]
        if not names or not all(math.isfinite(v) for v in values):
            return
        frac = min(max(float(speed), 1e-3), 1.0)
        try:
            self._inflight = self.motion.setAngles(names, values, frac, _async=True)
        except RuntimeError as err:
            self.mark_lost(f"disconnected ({_first_line(err)})")
            self.check()
        self._last_send = now

    # ----------------------------------------------------------------- stiffness

    def queue_stiffness(self, names: list[str], values: list[float]) -> None:
        self.check()
        self._stiffness_jobs.put((names, values))

    def _stiffness_loop(self) -> None:
        while True:
            job = self._stiffness_jobs.get()
            if job is None or self._stop.is_set():
                return
            try:
                self._apply_stiffness(*job)
            except NotReady:
                return
            except Exception as err:  # keep the worker for the next request
                log.error("setting stiffness failed: %s", err)

    def _apply_stiffness(self, names: list[str], values: list[float]) -> None:
        reading = self.read_now()
        current = reading.stiffness_dict()
        measured = reading.as_dict()
        raise_names = [n for n, v in zip(names, values, strict=True)
                       if current.get(n, 1.0) <= RELAXED_AT < v]
        if raise_names:
            # the joint was moved by hand: command where it is before it gets torque
            self.call(self.motion, "setAngles", raise_names,
                      [measured[n] for n in raise_names], 1.0)
            deadline = time.monotonic() + 1.0
            while time.monotonic() < deadline:
                commanded = self.call(self.motion, "getAngles", raise_names, False)
                if all(abs(c - measured[n]) < 0.02
                       for n, c in zip(raise_names, commanded, strict=True)):
                    break
                time.sleep(0.02)
        ramp = self.settings.stiffness_ramp
        self.call(
            self.motion, "stiffnessInterpolation", list(names),
            [[float(v)] for v in values], [[ramp]] * len(names),
            timeout=ramp + self.settings.call_timeout,
        )
        self.read_now()


# --------------------------------------------------------------------------- backend


class NaoqiBackend:
    """The :class:`~adapters.robot.common.RobotBackend` of a NAO over NAOqi (see the module
    docstring). Also a ``TrajectoryPlayer`` (``play``) and a ``Speaker`` (``say``)."""

    def __init__(self, settings: NaoqiSettings) -> None:
        self.settings = settings
        self._link: _Link | None = None
        self._marker = uuid.uuid4().hex
        self._lock = threading.Lock()
        self._ever_connected = False
        #: Successful ``setup`` calls, and those that found NAOqi restarted (robot woken again).
        self.connects = 0
        self.restarts = 0

    # ----------------------------------------------------------------- lifecycle

    def setup(self) -> None:
        qi: Any = import_optional("qi", "naoqi", QI_PLATFORMS)
        quiet_qi(qi)
        old, self._link = self._link, None
        if old is not None:
            old.close()
        url = self.settings.url
        session = qi.Session()
        try:
            fut = session.connect(url, _async=True)
        except RuntimeError as err:
            session.close()
            raise NotReady(f"NAO at {url} unreachable: {_first_line(err)}") from err
        fut.wait(int(self.settings.connect_timeout * 1000))
        if not fut.isFinished() or fut.hasError():
            reason = (
                _first_line(fut.error()) if fut.isFinished()
                else f"no answer within {self.settings.connect_timeout:.1f} s"
            )
            session.close()
            raise NotReady(f"NAO at {url} unreachable: {reason}")
        try:
            services = self._services(session)
            link = _Link(self, session, services)
            self._verify_nao(link)
            restarted = self._wake(link)
            link.start()
        except BaseException:
            session.close()
            raise
        self._link = link
        self.connects += 1
        self.restarts += int(restarted)
        self._ever_connected = True
        log.info("connected to NAO at %s%s", url, " (NAOqi had restarted)" if restarted else "")

    def _services(self, session: Any) -> dict[str, Any]:
        deadline = time.monotonic() + self.settings.service_wait
        services: dict[str, Any] = {}
        while True:
            missing = []
            for name in REQUIRED_SERVICES:
                if name in services:
                    continue
                fut = session.service(name, _async=True)
                fut.wait(int(self.settings.call_timeout * 1000))
                if fut.isFinished() and fut.hasValue():
                    services[name] = fut.value()
                elif not session.isConnected():
                    raise NotReady(f"NAO at {self.settings.url}: disconnected while connecting")
                else:
                    missing.append(name)
            if not missing:
                return services
            if time.monotonic() >= deadline:
                break
            time.sleep(0.2)
        present = sorted(str(s.get("name")) for s in session.services())
        message = (
            f"{self.settings.url} serves qi but not {missing} (present: {present}); "
            "is it a NAO running NAOqi 2.x?"
        )
        if self._ever_connected:  # it was a NAO a moment ago: NAOqi is still starting
            raise NotReady(message)
        raise FatalAdapterError(message)

    def _verify_nao(self, link: _Link) -> None:
        body = link.call(link.motion, "getBodyNames", "Body")
        missing = [n for n in DRIVEN if n not in body]
        if missing:
            raise FatalAdapterError(
                f"the robot at {self.settings.url} is not a NAO: its body lacks {missing} "
                f"(it has {list(body)})"
            )
        link.names = tuple(n for n in JOINT_NAMES if n in body)

    def _wake(self, link: _Link) -> bool:
        """Wake and stand the robot when needed; True when NAOqi had been restarted."""
        try:
            marker = link.call(link.memory, "getData", MARKER_KEY)
        except NaoqiRemoteError:
            marker = None
        restarted = self._ever_connected and marker != self._marker
        fresh = marker != self._marker
        awake = bool(link.call(link.motion, "robotIsWakeUp"))
        if fresh or not awake:
            if restarted:
                log.warning("NAOqi restarted since the last connection: waking the robot again")
            slow = 30.0 + self.settings.call_timeout
            if not awake:
                link.call(link.motion, "wakeUp", timeout=slow)
            reached = link.call(
                link.posture, "goToPosture", self.settings.posture, self.settings.posture_speed,
                timeout=slow,
            )
            if not reached:
                log.warning("the robot did not reach %s (held, or not on its feet?)",
                            self.settings.posture)
            link.call(link.memory, "insertData", MARKER_KEY, self._marker)
        return restarted

    def close(self) -> None:
        with self._lock:
            link, self._link = self._link, None
        if link is None:
            return
        try:
            if self.settings.rest_on_close and link.lost is None:
                link.call(link.motion, "killTasksUsingResources", list(DRIVEN))
                # rest(): crouch first, then stiffness off — never drop it while standing
                link.call(link.motion, "rest", timeout=30.0)
                log.info("NAO is resting")
        except AdapterError as err:
            log.warning("could not rest the robot: %s", err)
        finally:
            link.close()

    # ----------------------------------------------------------------- RobotBackend

    def _require(self) -> _Link:
        link = self._link
        if link is None:
            raise NotReady(f"NAO at {self.settings.url}: not connected")
        link.check()
        return link

    def read_state(self) -> JointReading:
        return self._require().latest()

    def send_setpoints(self, angles: Mapping[str, float], speed: float) -> None:
        self._require().send(angles, speed)

    def set_stiffness(self, names: Sequence[str], values: Sequence[float]) -> None:
        link = self._require()
        if len(names) != len(values):
            raise ValueError(f"{len(values)} stiffness values for {len(names)} names")
        keep_names: list[str] = []
        keep_values: list[float] = []
        current = link.latest().stiffness_dict()
        for name, value in zip(names, values, strict=True):
            if name not in JOINTS:
                raise ValueError(f"unknown NAO joint {name!r}")
            v = min(max(float(value), 0.0), 1.0)
            if name in LEGS and v < current.get(name, 0.0):
                log.error("refusing to lower the stiffness of %s while the robot stands", name)
                continue
            keep_names.append(name)
            keep_values.append(v)
        if keep_names:
            link.queue_stiffness(keep_names, keep_values)

    def halt(self) -> None:
        link = self._link
        if link is None:
            return
        link.play_cancel.set()
        try:
            link.call(link.motion, "killTasksUsingResources",
                      sorted(set(DRIVEN) | link.playing))
        except AdapterError as err:
            log.error("halt: %s", err)

    # ----------------------------------------------------------------- TrajectoryPlayer

    def play(
        self, names: Sequence[str], times: Sequence[float], angles: Sequence[Sequence[float]]
    ) -> None:
        link = self._require()
        if not times:
            return
        names = list(names)
        angle_lists = [[float(row[j]) for row in angles] for j in range(len(names))]
        time_lists = [[float(t) for t in times] for _ in names]
        link.play_cancel.clear()
        link.playing = set(names)
        try:
            fut = link.motion.angleInterpolation(names, angle_lists, time_lists, True,
                                                 _async=True)
        except RuntimeError as err:
            link.mark_lost(f"disconnected ({_first_line(err)})")
            raise NotReady(f"NAO at {self.settings.url}: {_first_line(err)}") from err
        deadline = time.monotonic() + float(times[-1]) + 5.0 + self.settings.call_timeout
        try:
            while not fut.isFinished():
                fut.wait(50)
                if link.play_cancel.is_set():
                    link.check()  # a lost connection says so
                    fut.wait(int(self.settings.call_timeout * 1000))
                    raise MotionHaltedError("trajectory halted before its end")
                if time.monotonic() > deadline:
                    link.call(link.motion, "killTasksUsingResources", names)
                    raise NaoqiRemoteError(
                        f"angleInterpolation did not finish {times[-1]:.1f} s trajectory"
                    )
            link.finish(fut, "angleInterpolation", 0.0)
            link.read_now()  # the adapter resumes from the measured end posture
        finally:
            link.playing = set()

    # ----------------------------------------------------------------- Speaker

    def say(self, text: str, lang: str) -> None:
        link = self._require()
        language = self.settings.voices.get(lang)
        if language is None:
            log.warning("no NAOqi voice configured for %r; using the robot's current one", lang)
            link.call(link.tts, "say", text, timeout=None)
        else:
            link.call(link.tts, "say", text, language, timeout=None)


class NaoqiRobot(RobotAdapter):
    """The robot adapter of a real NAO: ``RobotAdapter`` over :class:`NaoqiBackend`."""

    def __init__(self, settings: NaoqiSettings, bus: BusPort, ctx: AdapterContext) -> None:
        self.naoqi = NaoqiBackend(settings)
        super().__init__(settings.control(), bus, ctx, self.naoqi)
