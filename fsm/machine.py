"""The interaction controller: one thread, one queue, the machine of :mod:`fsm.table`.

Everything that happens reaches the controller as an input posted to its queue
(:meth:`Interaction.post`) — an utterance, a skeleton frame, robot joint states, a
finished motion, finished background work — and is handled on the controller's own
thread (:meth:`run`), or synchronously by :meth:`drain` in tests. Timeouts are kept in
a heap and fire from the same loop, so the machine is deterministic under a fake clock.

Skeleton frames do not go through ``transitions`` (that would cost more than the whole
per-frame budget): in the mirroring states they are retargeted and sent to the robot
directly; state changes use the ``transitions`` machine (queued, with
``on_exception``), and every real transition is published through
:meth:`Emitter.state_changed`.
"""

from __future__ import annotations

import contextlib
import heapq
import itertools
import logging
import math
import queue
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from transitions import EventData, Machine

from adapters.messages import STATES
from fsm.commands import Intent, normalise_name
from fsm.ports import Background, Classification, Demo, Emitter, Library, Options, Robot, Speech
from fsm.table import INTENT_TRIGGERS, TRANSITIONS
from models.body import frame_to_array
from models.nao import KINESTHETIC_JOINTS
from models.retarget import Retargeter

log = logging.getLogger(__name__)

#: States in which the robot mirrors the user's arms.
MIRRORING = frozenset({"imitate", "record", "listen", "record_demo"})
#: Joints a frame must hold to count as a tracked user.
_CORE = ("torso", "left_shoulder", "right_shoulder")
#: Longest sleep of the controller's thread between inputs, s (it wakes earlier for a
#: timer or a lost user; see :meth:`Interaction.run`).
_IDLE_WAIT = 0.5
#: Waking this long after the lost-user deadline makes the strict comparison in
#: ``_tick`` true at the first wake-up, s.
_LOST_SLACK = 1e-3


# --------------------------------------------------------------------------- inputs


@dataclass(frozen=True)
class Heard:
    text: str
    intent: Intent | None


@dataclass(frozen=True)
class Frame:
    """A skeleton frame: ``joints`` as in the contract, ``t`` the sender's clock."""

    t: float
    joints: Mapping[str, Sequence[float]]
    arrival: float


@dataclass(frozen=True)
class RobotAngles:
    angles: Mapping[str, float]
    arrival: float


@dataclass(frozen=True)
class MotionFinished:
    motion_id: str
    ok: bool
    reason: str | None = None


@dataclass(frozen=True)
class Latched:
    """The safety latch was set outside the queue (bus callback); follow it."""

    reason: str


@dataclass(frozen=True)
class ComponentChanged:
    """A part of the system (``robot``, ``skeleton``, …) appeared or disappeared."""

    component: str
    alive: bool


@dataclass(frozen=True)
class WorkDone:
    """Background work (``classify`` or ``learn``) finished."""

    token: int
    kind: str
    result: Any = None
    error: BaseException | None = None
    context: Any = None


@dataclass(frozen=True)
class Shutdown:
    pass


Input = (
    Heard | Frame | RobotAngles | MotionFinished | Latched | ComponentChanged | WorkDone | Shutdown
)


@dataclass(order=True)
class _Timer:
    deadline: float
    seq: int
    name: str = field(compare=False)
    entry: int = field(compare=False)


# --------------------------------------------------------------------------- controller


class Interaction:
    """The interaction state machine and its controller.

    ``state`` is one of :data:`adapters.messages.STATES`. Ports are the small interfaces
    of :mod:`fsm.ports`; ``clock`` is monotonic seconds (tests pass a fake one).
    """

    state: str
    trigger: Callable[..., bool]  # bound by transitions.Machine

    def __init__(
        self,
        *,
        options: Options,
        library: Library,
        robot: Robot,
        speech: Speech,
        emitter: Emitter,
        background: Background,
        clock: Callable[[], float] = time.monotonic,
        detector: Callable[[np.ndarray[Any, Any], float], bool] | None = None,
    ) -> None:
        self.options = options
        self.library = library
        self.robot = robot
        self.speech = speech
        self.emitter = emitter
        self.background = background
        self.clock = clock
        self._queue: queue.SimpleQueue[Input] = queue.SimpleQueue()
        self._timers: list[_Timer] = []
        self._seq = itertools.count()
        self._entry = 0  # incremented on every state entry (invalidates stale timers)
        self._retargeter = Retargeter(mirror=options.mirror)
        self._detector = detector
        # user tracking
        self.user_present = False
        self._last_seen = -1e18
        # recording buffers
        self._window_t: list[float] = []
        self._window: list[np.ndarray[Any, Any]] = []
        self._touch_t: list[float] = []
        self._touch: list[list[float]] = []
        self._touch_recording = False
        self._touch_last = -1e18
        self.demos: list[Demo] = []
        self._last_demo_ok = False
        # learning, naming, reproduction
        self._work_token = 0
        self._to_play: str | None = None
        self._play_line: tuple[str, dict[str, Any]] | None = None
        self._requested: str | None = None
        self._motion_id: str | None = None
        self._motion_seq = itertools.count(1)
        self._pending_name: str | None = None
        self._name_target: str | None = None
        self._name_deadline = -1e18
        self._asked_name = False
        self._stopping = False

        self.machine = Machine(
            model=self,
            states=list(STATES),
            transitions=[dict(t) for t in TRANSITIONS],
            initial="idle",
            auto_transitions=False,
            queued=True,
            send_event=True,
            before_state_change="_before_state_change",
            after_state_change="_after_state_change",
            on_exception="_on_exception",
            ignore_invalid_triggers=True,
        )

    # ------------------------------------------------------------------ loop

    def post(self, item: Input) -> None:
        """Hand an input to the controller (any thread; never blocks)."""
        self._queue.put(item)

    def run(self) -> None:
        """Process inputs until :class:`Shutdown` (the daemon's FSM thread).

        Between inputs the thread sleeps until the next thing :meth:`_tick` has to notice
        — the first timer, or the moment a tracked user counts as lost — instead of
        polling (at most :data:`_IDLE_WAIT` s, so that a clock other than the wall clock
        is still followed)."""
        while not self._stopping:
            timeout = self._next_wait()
            try:
                item = self._queue.get(timeout=timeout)
            except queue.Empty:
                item = None
            self._guarded(self._tick)
            if item is not None:
                self._guarded(lambda it=item: self.handle(it))  # type: ignore[misc]

    def _next_wait(self) -> float:
        """Seconds until :meth:`_tick` may have something to do (0 … _IDLE_WAIT)."""
        deadline = math.inf
        if self._timers:
            deadline = self._timers[0].deadline
        if self.user_present:
            lost = self._last_seen + self.options.wait(self.options.user_lost_seconds)
            deadline = min(deadline, lost + _LOST_SLACK)
        return min(_IDLE_WAIT, max(0.0, deadline - self.clock()))

    def drain(self) -> None:
        """Process every pending input and due timer now (tests, single-threaded)."""
        while True:
            self._guarded(self._tick)
            try:
                item = self._queue.get_nowait()
            except queue.Empty:
                return
            self._guarded(lambda it=item: self.handle(it))  # type: ignore[misc]

    def _guarded(self, fn: Callable[[], None]) -> None:
        try:
            fn()
        except Exception as err:  # a bug must never kill the machine: go to stopped
            log.exception("interaction controller failed")
            self._fault(err)

    def _fault(self, err: BaseException) -> None:
        self.emitter.event("error", reason=f"{type(err).__name__}: {err}")
        if self.state != "stopped":
            try:
                self.trigger("fault")
            except Exception:
                log.exception("could not reach the stopped state; forcing it")
                self._force_stopped()

    def _force_stopped(self) -> None:
        previous = self.state
        self.machine.set_state("stopped")
        self.robot.stop_motion()
        self.emitter.state_changed("stopped", previous, "fault")

    # ------------------------------------------------------------------ inputs

    def handle(self, item: Input) -> None:
        if isinstance(item, Frame):
            self._on_frame(item)
        elif isinstance(item, Heard):
            self._on_heard(item)
        elif isinstance(item, RobotAngles):
            self._on_robot_angles(item)
        elif isinstance(item, MotionFinished):
            if item.motion_id == self._motion_id:
                self._motion_id = None
                if self.state == "reproduce":
                    if self._to_play:
                        self.emitter.event("reproduced", movement=self._to_play, ok=item.ok)
                    self.trigger("motion_done")
        elif isinstance(item, Latched):
            if self.state != "stopped":
                self.trigger("freeze")
        elif isinstance(item, ComponentChanged):
            self._on_component(item)
        elif isinstance(item, WorkDone):
            self._on_work_done(item)
        elif isinstance(item, Shutdown):
            self._stopping = True

    def _on_frame(self, f: Frame) -> None:
        joints = f.joints
        for name in _CORE:  # plain Python: numpy's first call on cold caches costs more
            xyz = joints.get(name)
            if xyz is None or math.isnan(xyz[0]) or math.isnan(xyz[1]) or math.isnan(xyz[2]):
                return  # not a usable body: treated like no frame
        self._last_seen = f.arrival
        if not self.user_present:
            self.user_present = True
            self.emitter.event("user_found")
            if self.state == "idle" and not self.options.require_calibration:
                self.trigger("user_found")
        if (
            self.state == "idle"
            and self.options.require_calibration
            and self._detector
            and self._detector(frame_to_array(joints), f.arrival)
        ):
            self.trigger("calibrated")
        if self.state in MIRRORING:
            angles = self._retargeter.update(f.joints, f.t)
            if angles:
                self.robot.command(angles, self.options.imitation_speed)
        if self.state in {"record", "record_demo"}:
            self._window_t.append(f.t)
            self._window.append(frame_to_array(joints))

    def _on_component(self, c: ComponentChanged) -> None:
        self.emitter.event("adapter", component=c.component, alive=c.alive)
        if c.component == "robot" and not c.alive and self.state in ("reproduce", "kinesthetic"):
            # nothing can finish a motion or record the arms without the robot
            self.emitter.event("error", reason="the robot adapter went away")
            self.trigger("cancel")

    def _on_robot_angles(self, r: RobotAngles) -> None:
        if self.state != "kinesthetic" or not self._touch_recording:
            return
        if r.arrival - self._touch_last < 1.0 / self.options.kinesthetic_hz - 1e-3:
            return
        if not all(n in r.angles for n in KINESTHETIC_JOINTS):
            return
        self._touch_last = r.arrival
        self._touch_t.append(r.arrival)
        self._touch.append([float(r.angles[n]) for n in KINESTHETIC_JOINTS])

    def _on_heard(self, h: Heard) -> None:
        intent = h.intent
        now = self.clock()
        if intent is None:
            # A bare name, when one was asked for.
            if self._asked_name and (self.state == "learn" or now < self._name_deadline):
                with contextlib.suppress(ValueError):
                    self._give_name(normalise_name(h.text))
            return
        if intent.name == "name":
            if intent.argument:
                try:
                    self._give_name(normalise_name(intent.argument))
                except ValueError as err:
                    self.emitter.event("error", reason=f"bad name: {err}")
            return
        if intent.name in ("yes", "no"):
            if self.state == "listen" and intent.name == "no":
                self.trigger("cancel")
            elif self.state == "listen":
                self.say("teach_intro")
            return
        if intent.name == "show":
            self._requested = intent.argument
            if self.state in ("idle", "imitate") and not self.requested_known():
                self.say("show_unknown", movement=_display(intent.argument or ""))
                return
        if intent.name in INTENT_TRIGGERS and not self.trigger(intent.name):
            log.info("%r ignored in state %s", intent.name, self.state)

    def _give_name(self, name: str) -> None:
        if self.state in ("listen", "record_demo", "learn", "kinesthetic"):
            self._pending_name = name
            self.say("named", movement=_display(name))
            self.emitter.event("named", movement=name)
            return
        if self._name_target and self.clock() < self._name_deadline:
            old = self._name_target
            new = self.library.rename(old, name)
            self._name_target = new
            if self._to_play == old:  # playing it now: its reproduction gets the new name
                self._to_play = new
            self._asked_name = False
            self.say("named", movement=_display(new))
            self.emitter.event("named", movement=new, previous=old)

    def _on_work_done(self, w: WorkDone) -> None:
        if w.kind == "classify":
            if w.token != self._work_token or self.state != "classify":
                return  # cancelled or timed out meanwhile
            if w.error is not None:
                raise RuntimeError(f"classification failed: {w.error}") from w.error
            self._classified(w.result, w.context)
            return
        if w.error is not None:
            if w.token == self._work_token:
                self.emitter.event("error", reason=f"learning failed: {w.error}")
                if self.state == "learn":
                    self.trigger("learn_failed")
            return
        # The store has committed: announce it whatever state we are in now.
        name = str(w.result)
        demos = len(w.context or ())
        self.emitter.event("learned", movement=name, demos=demos)
        if w.token != self._work_token:
            return  # left ``learn`` meanwhile (stopped, cancelled): stored, not played
        self.demos = []
        if self._pending_name and self._pending_name != name:  # named while learning
            old, name = name, self.library.rename(name, self._pending_name)
            self.emitter.event("named", movement=name, previous=old)
            self._asked_name = False
        self._pending_name = None
        self._name_target = name
        self._name_deadline = self.clock() + self.options.wait(self.options.timeouts["name"])
        if self.state == "learn":
            self._to_play = name
            self._play_line = ("learned", {"movement": _display(name)})
            self.trigger("learned")

    # ------------------------------------------------------------------ timers

    def _arm(self, name: str, seconds: float) -> None:
        """Fire ``name`` after ``seconds`` (scaled by the time scale) in this visit."""
        self._arm_wall(name, self.options.wait(seconds))

    def _arm_wall(self, name: str, wall_seconds: float) -> None:
        heapq.heappush(
            self._timers, _Timer(self.clock() + wall_seconds, next(self._seq), name, self._entry)
        )

    def _tick(self) -> None:
        now = self.clock()
        if self.user_present and now - self._last_seen > self.options.wait(
            self.options.user_lost_seconds
        ):
            self.user_present = False
            self.emitter.event("user_lost")
            self.trigger("user_lost")
        while self._timers and self._timers[0].deadline <= now:
            timer = heapq.heappop(self._timers)
            if timer.entry != self._entry:
                continue  # armed in an earlier visit of a state
            if timer.name == "window":
                self.trigger("window_done")
            else:
                self.emitter.event("timeout", state=self.state)
                self.trigger("timeout")

    # ------------------------------------------------------------------ machine hooks

    def _before_state_change(self, event: EventData) -> None:
        if event.transition is not None and event.transition.dest is not None:
            self._entry += 1  # timers armed from now on belong to the new visit

    def _after_state_change(self, event: EventData) -> None:
        if event.transition is None or event.transition.dest is None:
            return  # internal transition: no state change to publish
        self.emitter.state_changed(
            self.state, event.transition.source, event.event.name if event.event else "?"
        )
        timeout = self.options.timeouts.get(self.state)
        if timeout is not None and self.state not in ("record", "reproduce"):
            self._arm("timeout", timeout)

    def _on_exception(self, event: EventData) -> None:
        err = event.error or RuntimeError("unknown error")
        log.error("error in the interaction machine: %s", err, exc_info=err)
        self._fault(err)

    # conditions -----------------------------------------------------------

    def calibration_required(self, event: EventData | None = None) -> bool:
        return self.options.require_calibration

    def requested_known(self, event: EventData | None = None) -> bool:
        return bool(self._requested) and self._requested in self.library.names()

    def has_demos(self, event: EventData | None = None) -> bool:
        return len(self.demos) > 0

    def has_demos_with_current(self, event: EventData | None = None) -> bool:
        return len(self.demos) + int(self._current_demo_ok()) > 0

    def demos_complete_with_current(self, event: EventData | None = None) -> bool:
        return len(self.demos) + int(self._current_demo_ok()) >= self.options.demos_to_learn

    def _current_demo_ok(self) -> bool:
        if self.state == "kinesthetic":
            if not self._touch_recording or len(self._touch_t) < 2:
                return False
            return self._touch_t[-1] - self._touch_t[0] >= self.options.min_demo_seconds
        if self.state == "record_demo":
            if len(self._window_t) < 2:
                return False
            return self._window_t[-1] - self._window_t[0] >= self.options.min_demo_seconds
        return False

    # state actions ---------------------------------------------------------

    def on_enter_idle(self, event: EventData) -> None:
        self._retargeter.reset()
        if event.transition and event.transition.source != "stopped":
            self.robot.safe_posture()

    def on_enter_imitate(self, event: EventData) -> None:
        self._retargeter.reset()

    def on_enter_record(self, event: EventData) -> None:
        self._window_t, self._window = [], []
        self.say("query_watch")
        self._arm("window", self.options.record_seconds)

    def on_enter_classify(self, event: EventData) -> None:
        frames, times = self._take_window()
        if frames is None:
            self.trigger("nothing_seen")
            return
        self._submit("classify", lambda: self.library.classify(frames, times), (frames, times))

    def _classified(self, result: Classification, window: tuple[Any, Any]) -> None:
        frames, times = window
        if result.movement is not None:
            self.emitter.event(
                "recognized", movement=result.movement, confidence=round(result.confidence, 4)
            )
            self._to_play = result.movement
            self._play_line = ("recognized", {"movement": _display(result.movement)})
            self.demos = []
            self.trigger("known")
        else:
            self.emitter.event("unknown", best=result.best, confidence=round(result.confidence, 4))
            self.demos = []
            self._pending_name = None
            if self.options.query_window_as_demo:
                self.demos.append(Demo("body", times, frames))
            self.trigger("unknown")

    def _submit(self, kind: str, work: Callable[[], Any], context: Any = None) -> None:
        """Run ``work`` in the background; its result comes back as :class:`WorkDone`."""
        self._work_token += 1
        token = self._work_token
        self.background.submit(
            work, lambda result, error: self.post(WorkDone(token, kind, result, error, context))
        )

    def _take_window(self) -> tuple[np.ndarray[Any, Any] | None, np.ndarray[Any, Any]]:
        frames, times = self._window, self._window_t
        self._window, self._window_t = [], []
        if len(frames) < self.options.min_window_frames:
            return None, np.zeros(0)
        t = np.asarray(times, dtype=np.float64)
        return np.stack(frames), t - t[0]

    def on_enter_reproduce(self, event: EventData) -> None:
        name = self._to_play
        if event.event and event.event.name == "show":
            name = self._to_play = self._requested
            self._play_line = ("show", {"movement": _display(name or "")})
        motion = self.library.motion(name) if name else None
        if motion is None:
            self.emitter.event("error", reason=f"no motion for movement {name!r}")
            self.say("show_unknown", movement=_display(name or ""))
            self.trigger("motion_done")
            return
        if self._play_line:
            self.say(self._play_line[0], **self._play_line[1])
            self._play_line = None
        self._motion_id = f"m{next(self._motion_seq)}"
        self.robot.play(self._motion_id, motion)
        # The robot plays in real time whatever the time scale: wait for the motion's own
        # duration plus the (scaled) reproduce timeout.
        self._arm_wall(
            "timeout", motion.duration + self.options.wait(self.options.timeouts["reproduce"])
        )

    def on_exit_reproduce(self, event: EventData) -> None:
        if self._motion_id:
            self.robot.stop_motion()
            self._motion_id = None
        self._retargeter.reset()

    def on_enter_listen(self, event: EventData) -> None:
        if event.event and event.event.name == "teach":
            self.demos = []
            self._pending_name = None

    def on_enter_record_demo(self, event: EventData) -> None:
        self._window_t, self._window = [], []
        self.say("demo_start")

    def on_exit_record_demo(self, event: EventData) -> None:
        trigger = event.event.name if event.event else ""
        frames, times = self._take_window_demo()
        self._last_demo_ok = False
        if trigger in ("stop", "done"):
            if frames is None:
                self.say("demo_too_short")
                return
            self.demos.append(Demo("body", times, frames))
            self._last_demo_ok = True
            self.emitter.event("demo_recorded", n=len(self.demos))

    def _take_window_demo(self) -> tuple[np.ndarray[Any, Any] | None, np.ndarray[Any, Any]]:
        ok = (
            len(self._window_t) >= 2
            and self._window_t[-1] - self._window_t[0] >= self.options.min_demo_seconds
        )
        frames, times = self._take_window()
        return (frames, times) if ok else (None, times)

    def on_enter_kinesthetic(self, event: EventData) -> None:
        if event.transition and event.transition.source != "listen":
            self.demos = []
            self._pending_name = None
        self.robot.set_arm_stiffness(0.0)
        self.say("kinesthetic_start")
        self.begin_touch_demo()

    def begin_touch_demo(self, event: EventData | None = None) -> None:
        self._touch_t, self._touch = [], []
        self._touch_recording = True
        self._touch_last = -1e18

    def end_touch_demo(self, event: EventData | None = None) -> None:
        if self._finish_touch_demo():
            self.say("kinesthetic_stop", n=len(self.demos))
        elif event is not None:
            self.say("demo_too_short")

    def _finish_touch_demo(self) -> bool:
        ok = self._current_demo_ok() if self.state == "kinesthetic" else False
        if ok:
            t = np.asarray(self._touch_t)
            self.demos.append(
                Demo("joint", t - t[0], np.asarray(self._touch), tuple(KINESTHETIC_JOINTS))
            )
            self.emitter.event("demo_recorded", n=len(self.demos))
        self._touch_t, self._touch = [], []
        self._touch_recording = False
        return ok

    def on_exit_kinesthetic(self, event: EventData) -> None:
        trigger = event.event.name if event.event else ""
        if trigger in ("stop", "done") and self._touch_recording:
            self._finish_touch_demo()
        self._touch_recording = False
        self.robot.set_arm_stiffness(1.0)

    def on_enter_learn(self, event: EventData) -> None:
        demos = list(self.demos)
        name = self._pending_name
        self._pending_name = None
        self.say("learning")
        self._asked_name = name is None
        if name is None:
            self.say("ask_name")
        self._submit("learn", lambda: self.library.learn(demos, name), demos)

    def on_exit_learn(self, event: EventData) -> None:
        if event.event and event.event.name != "learned":
            self._work_token += 1  # a late result is still announced, never played

    def on_exit_classify(self, event: EventData) -> None:
        self._work_token += 1  # a late classification is dropped

    def on_enter_stopped(self, event: EventData) -> None:
        self.robot.stop_motion()
        self._touch_recording = False
        self._window, self._window_t = [], []
        if event.event and event.event.name == "freeze":
            self.emitter.event("estop")
            self.say("estop")

    def on_exit_stopped(self, event: EventData) -> None:
        self.robot.set_arm_stiffness(1.0)
        self.emitter.event("resumed")
        self._retargeter.reset()

    # lines -------------------------------------------------------------------

    def say(self, line_id: str, **fields: Any) -> None:
        self.speech.say(line_id, **fields)

    def say_greet(self, event: EventData) -> None:
        self.say("greet")

    def say_user_lost(self, event: EventData) -> None:
        self.say("user_lost")

    def say_unknown(self, event: EventData) -> None:
        self.say("unknown")

    def say_nothing_seen(self, event: EventData) -> None:
        self.say("nothing_seen")

    def say_teach_intro(self, event: EventData) -> None:
        self.say("teach_intro")

    def say_demo_stop(self, event: EventData) -> None:
        if self._last_demo_ok:
            self.say("demo_stop", n=len(self.demos))

    def say_cancelled(self, event: EventData) -> None:
        self.demos = []
        self.emitter.event("cancelled")
        self.say("cancelled")

    def say_timeout(self, event: EventData) -> None:
        self.demos = []
        self.say("timeout")

    def say_error(self, event: EventData) -> None:
        self.say("error")

    def say_resumed(self, event: EventData) -> None:
        self.say("resumed")


def _display(name: str) -> str:
    """How a movement name is spoken: ``big_wave`` → ``big wave``."""
    return name.replace("_", " ")
