"""The interaction controller: one thread, one queue, the machine of :mod:`fsm.table`.

Everything that happens reaches the controller as an input posted to its queue
(:meth:`Interaction.post`) — an utterance, a skeleton frame, robot joint states, a
finished motion, the robot's link going down or up, finished background work — and is
handled on the controller's own thread (:meth:`run`), or synchronously by
:meth:`drain` in tests. Timeouts are kept in a heap and fire from the same loop, so the
machine is deterministic under a fake clock.

The controller decides nothing by looking at its state: it turns each input into a
trigger of the table (with the input's data as keyword arguments) and the table
decides, through its conditions, what happens; the methods below are those conditions
and the callbacks the table names. What it does per skeleton frame (mirroring,
recording, the calibration trigger) is looked up in the table's per-state sets:
frames do not go through ``transitions`` (that would cost more than the whole
per-frame budget). A command that no transition takes is answered with the table's
spoken hint (:func:`fsm.table.hint`); every utterance is reported by a ``heard`` event
(what was understood, whether anything took it). Every real transition
is published through :meth:`Emitter.state_changed`.
"""

from __future__ import annotations

import heapq
import itertools
import logging
import math
import queue
import random
import threading
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from transitions import EventData, Machine

from adapters.messages import STATES
from fsm.commands import Intent, display_name, normalise_name
from fsm.interfaces import (
    Background,
    Classification,
    CopyScore,
    Demo,
    Emitter,
    Job,
    Library,
    Options,
    Robot,
    Scorer,
    Speech,
)
from fsm.table import (
    FRAME_TRIGGERS,
    MIRRORING,
    RECORDING,
    ROBOT_HINT,
    ROBOT_INTENTS,
    TIMED,
    expanded,
    hint,
    triggers_by_state,
)
from models import agreement
from models.body import frame_to_array
from models.nao import KINESTHETIC_JOINTS
from models.retarget import Retargeter

log = logging.getLogger(__name__)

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
class RobotLink:
    """The robot can (``up``) or cannot be commanded; ``detail`` says why."""

    up: bool
    detail: str = ""


@dataclass(frozen=True)
class WorkDone:
    """Background work (``classify``, ``learn`` or ``adapt``) finished."""

    token: int
    kind: str
    result: Any = None
    error: BaseException | None = None
    context: Any = None


@dataclass(frozen=True)
class Shutdown:
    """Stop :meth:`Interaction.run` once the inputs posted before it are handled (to
    stop at once, whatever is queued, call :meth:`Interaction.shutdown`)."""


Input = (
    Heard
    | Frame
    | RobotAngles
    | MotionFinished
    | Latched
    | ComponentChanged
    | RobotLink
    | WorkDone
    | Shutdown
)


@dataclass(order=True)
class _Timer:
    deadline: float
    seq: int
    name: str = field(compare=False)
    entry: int = field(compare=False)


@dataclass(frozen=True)
class _Answer:
    """The last classification and the window it was made on."""

    result: Classification
    frames: np.ndarray[Any, Any]
    times: np.ndarray[Any, Any]


@dataclass
class _Game:
    """A round of the copy-me game: the movements to show, in order, and the scores."""

    movements: list[str]
    index: int = 0
    scores: list[float] = field(default_factory=list)

    @property
    def current(self) -> str:
        return self.movements[self.index]


#: Timer names → the trigger they fire.
_TIMER_TRIGGERS = {"window": "window_done", "name": "name_timeout", "timeout": "timeout"}


# --------------------------------------------------------------------------- controller


class Interaction:
    """The interaction state machine and its controller.

    ``state`` is one of :data:`adapters.messages.STATES`. The collaborators are the
    interfaces of :mod:`fsm.interfaces`; ``clock`` is monotonic seconds (tests pass a
    fake one); ``robot_ready`` whether the robot can be commanded at start (the daemon
    starts with False and posts :class:`RobotLink` as the link comes and goes);
    ``scorer`` scores copies for the copy-me game (without one the game is not
    offered).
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
        robot_ready: bool = True,
        scorer: Scorer | None = None,
        rng: random.Random | None = None,
    ) -> None:
        self.options = options
        self.scorer = scorer
        self._rng = rng or random.Random()
        self._game: _Game | None = None
        self.library = library
        self.robot = robot
        self.speech = speech
        self.emitter = emitter
        self.background = background
        self.clock = clock
        #: (the controller's clock when it was posted, input), in the order posted
        self._queue: queue.SimpleQueue[tuple[float, Input]] = queue.SimpleQueue()
        #: The time the controller is at while it handles an input or fires a timer:
        #: when the input was posted, or the timer's deadline (None between inputs).
        self._now: float | None = None
        self._stop = threading.Event()
        self._timers: list[_Timer] = []
        self._seq = itertools.count()
        self._entry = 0  # incremented on every state entry (invalidates stale timers)
        self._retargeter = Retargeter(mirror=options.mirror)
        self._detector = detector
        self._triggers = triggers_by_state()
        self._frame_triggers = {
            s: tuple(t for t in FRAME_TRIGGERS if t in self._triggers[s]) for s in STATES
        }
        #: Whether the robot can be commanded (its link is up).
        self.robot_ready = robot_ready
        self._robot_announced_lost = False
        # user tracking
        self.user_present = False
        self._last_seen = -1e18
        # recording buffers
        self._window_t: list[float] = []
        self._window: list[np.ndarray[Any, Any]] = []
        self._window_opened = math.inf  # when the recording window opened (clock)
        self._touch_t: list[float] = []
        self._touch: list[list[float]] = []
        self._touch_recording = False
        self._touch_last = -1e18
        self.demos: list[Demo] = []
        self._last_demo_ok = False
        self._odd: int | None = None  # set by _agrees
        # the last trigger's agreement: (its event, agrees, _odd); see _agrees_once
        self._agreement: tuple[EventData, bool, int | None] | None = None
        self._odd_number = 0  # the odd one's number, as said
        self._aside: Demo | None = None  # the last demonstration left out
        # classification, learning, naming, reproduction
        self._work_token = 0
        self._job: Job | None = None
        self._answer: _Answer | None = None
        self._to_play: str | None = None
        self._play_line: tuple[str, dict[str, Any]] | None = None
        self._motion_id: str | None = None
        self._motion_seq = itertools.count(1)
        self._pending_name: str | None = None
        self._learn_named = False  # learn() was given a name
        self._learned: str | None = None  # what learn() stored, this lesson
        self._name_target: str | None = None
        self._name_deadline = -1e18
        self._asked_name = False
        self._taken = False  # set by every transition taken (see _fire)

        self.machine = Machine(
            model=self,
            states=list(STATES),
            transitions=expanded(),
            initial="idle",
            auto_transitions=False,
            queued=True,
            send_event=True,
            before_state_change="_before_state_change",
            after_state_change="_after_state_change",
            on_exception="_on_exception",
            ignore_invalid_triggers=True,
        )

    @property
    def wants_robot_angles(self) -> bool:
        """Whether robot joint states are being recorded (kinesthetic teaching)."""
        return self._touch_recording

    # ------------------------------------------------------------------ loop

    def post(self, item: Input) -> None:
        """Hand an input to the controller (any thread; never blocks)."""
        self._queue.put((self.clock(), item))

    def shutdown(self) -> None:
        """Make :meth:`run` return (any thread; never blocks): after the input being
        handled, if any, and before any input still queued, however many there are."""
        self._stop.set()
        self._queue.put((self.clock(), Shutdown()))  # wakes run() if it waits

    def run(self) -> None:
        """Process inputs until :meth:`shutdown` (or a :class:`Shutdown` input): the daemon's
        FSM thread.

        Inputs are handled in the order they were posted, each judged by the time it was
        posted: the timers (and the moment a tracked user counts as lost) due before an
        input was posted fire before it, later ones after it. Deadlines count from when
        the machine acts (the clock when it arms them: a recording window opens when the
        robot says it watches). So a controller that falls behind its inputs (a busy
        CPU) still judges them as it would have on time: a recording window holds the
        frames that arrived while it was open — not those that arrived before it opened
        and were reached after, nor is one that arrived in time left out because the
        controller reached it late — and a child whose frames wait in the queue is not
        lost.
        Between inputs the thread sleeps until the next thing :meth:`_tick` has to notice
        instead of polling (at most :data:`_IDLE_WAIT` s, so that a clock other than the
        wall clock is still followed)."""
        while not self._stop.is_set():
            try:
                posted, item = self._queue.get(timeout=self._next_wait())
            except queue.Empty:
                self._guarded(self._tick)
                continue
            if self._stop.is_set():
                return
            self._step(posted, item)

    def _step(self, posted: float, item: Input) -> None:
        """Fire what was due before ``item`` was posted (at ``posted``), then handle it."""
        self._now = posted
        try:
            self._guarded(self._tick)
            self._guarded(lambda: self.handle(item))
        finally:
            self._now = None

    def _time(self) -> float:
        """The controller's present: the input's or timer's time, else the clock."""
        return self.clock() if self._now is None else self._now

    def _next_wait(self) -> float:
        """Seconds until :meth:`_tick` may have something to do (0 … _IDLE_WAIT)."""
        deadline = math.inf
        if self._timers:
            deadline = self._timers[0].deadline
        if self.user_present:
            deadline = min(deadline, self._lost_at() + _LOST_SLACK)
        return min(_IDLE_WAIT, max(0.0, deadline - self.clock()))

    def _lost_at(self) -> float:
        """When the tracked user counts as lost if no frame comes before."""
        return self._last_seen + self.options.wait(self.options.user_lost_seconds)

    def drain(self) -> None:
        """Process every pending input and due timer now (tests, single-threaded)."""
        while True:
            try:
                posted, item = self._queue.get_nowait()
            except queue.Empty:
                self._guarded(self._tick)
                return
            self._step(posted, item)

    def _guarded(self, fn: Callable[[], None]) -> None:
        try:
            fn()
        except Exception as err:  # a bug must never kill the machine: go to stopped
            log.exception("interaction controller failed")
            self._fault(err)

    def _fault(self, err: BaseException) -> None:
        self.emitter.event("error", reason=f"{type(err).__name__}: {err}")
        try:
            self._fire("fault")
        except Exception:
            log.exception("could not reach the stopped state; forcing it")
            self._force_stopped()

    def _force_stopped(self) -> None:
        previous = self.state
        self.machine.set_state("stopped")
        self.robot.stop_motion()
        self.emitter.state_changed("stopped", previous, "fault")

    def _fire(self, trigger: str, **data: Any) -> bool:
        """Fire ``trigger`` with ``data`` if the current state has a transition for it.

        Returns whether a transition (internal ones included) was taken; inside a
        callback the trigger is queued and runs after the current transition (False)."""
        if trigger not in self._triggers[self.state]:
            return False
        self._taken = False
        self.trigger(trigger, **data)  # a queued machine's trigger() is always True
        return self._taken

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
                self._fire(
                    "motion_done", movement=self._to_play, ok=item.ok, reason=item.reason
                )
        elif isinstance(item, Latched):
            self._fire("freeze")
        elif isinstance(item, ComponentChanged):
            self.emitter.event("adapter", component=item.component, alive=item.alive)
        elif isinstance(item, RobotLink):
            self._on_robot_link(item)
        elif isinstance(item, WorkDone):
            self._on_work_done(item)
        elif isinstance(item, Shutdown):
            self._stop.set()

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
            self._fire("user_found")
        for trigger in self._frame_triggers[self.state]:
            self._fire(trigger, joints=joints, arrival=f.arrival)
        state = self.state
        if state in MIRRORING:
            angles = self._retargeter.update(f.joints, f.t)
            if angles:
                self.robot.command(angles, self.options.imitation_speed)
        if state in RECORDING and self._time() >= self._window_opened:
            self._window_t.append(f.t)
            self._window.append(frame_to_array(joints))

    def _on_robot_link(self, link: RobotLink) -> None:
        if link.up == self.robot_ready:
            return
        self.robot_ready = link.up
        self.emitter.event("robot_link", up=link.up, reason=link.detail or None)
        if link.up:
            log.info("the robot is back%s", f" ({link.detail})" if link.detail else "")
            self._fire("robot_back")
        else:
            log.warning("the robot is gone%s: waiting for it",
                        f" ({link.detail})" if link.detail else "")
            self._fire("robot_lost")

    def _on_robot_angles(self, r: RobotAngles) -> None:
        if not self._touch_recording:
            return
        if r.arrival - self._touch_last < 1.0 / self.options.kinesthetic_hz - 1e-3:
            return
        if not all(n in r.angles for n in KINESTHETIC_JOINTS):
            return
        self._touch_last = r.arrival
        self._touch_t.append(r.arrival)
        self._touch.append([float(r.angles[n]) for n in KINESTHETIC_JOINTS])

    def _on_heard(self, h: Heard) -> None:
        """An utterance: its intent fires its trigger (a bare name ``bare_name``); the
        ``heard`` event then says what was understood and whether anything took it
        (published after the state changes it caused)."""
        intent = h.intent
        state = self.state
        handled = self._heard(h)
        fields: dict[str, Any] = {"text": h.text[:200], "intent": None, "handled": handled,
                                  "state": state}
        if intent is not None:
            fields["intent"] = intent.name
            if intent.argument:
                fields["argument"] = intent.argument
        self.emitter.event("heard", **fields)

    def _heard(self, h: Heard) -> bool:
        intent = h.intent
        if intent is None:  # no command: perhaps a bare name, when one was asked for
            try:
                name = normalise_name(h.text)
            except ValueError:
                return False
            return self._fire("bare_name", name=name)
        data: dict[str, Any] = {}
        if intent.name == "name":
            try:
                data["name"] = normalise_name(intent.argument or "")
            except ValueError as err:
                self.emitter.event("error", reason=f"bad name: {err}")
                log.info("naomi: %s", err)
                self.say("bad_name")
                return False
        elif intent.name == "show":
            text = intent.argument or ""
            try:
                data["movement"] = normalise_name(text)
            except ValueError:
                data["movement"] = text
            data["spoken"] = text
        if self._fire(intent.name, **data):
            return True
        self._ignored(intent.name)
        return False

    def _ignored(self, intent: str) -> None:
        """A command no transition took: say the table's hint and log it."""
        state = self.state
        needs_robot = intent in ROBOT_INTENTS and not self.robot_ready
        line = ROBOT_HINT if needs_robot and state != "stopped" else hint(intent, state)
        log.info("naomi: %r does nothing in state %s%s", intent, state,
                 f" (hint {line!r})" if line else "")
        if line:
            candidate = self._answer.result.candidate if self._answer else None
            self.say(line, movement=_display(candidate or ""))

    def _on_work_done(self, w: WorkDone) -> None:
        if w.kind == "adapt":
            if w.error is not None:
                log.warning("adapting recognition to %r failed: %s", w.context, w.error)
                self.emitter.event("error", reason=f"adapting to {w.context!r} failed: "
                                   f"{w.error}")
            return
        if w.kind == "score":
            if w.token != self._work_token:
                return  # the game was stopped meanwhile
            if w.error is not None:
                log.warning("scoring a copy of %r failed: %s", w.context, w.error)
                self.emitter.event("error", reason=f"scoring the copy failed: {w.error}")
                self._fire("nothing_seen")
                return
            self._fire("scored", result=w.result)
            return
        if w.kind == "classify":
            if w.token != self._work_token:
                return  # cancelled or timed out meanwhile
            if w.error is not None:
                raise RuntimeError(f"classification failed: {w.error}") from w.error
            frames, times = w.context
            self._answer = _Answer(w.result, frames, times)
            self._fire(self._answer.result.decision or "unknown")
            return
        if w.error is not None:
            if w.token == self._work_token:
                self.emitter.event("error", reason=f"learning failed: {w.error}")
                self._fire("learn_failed")
            return
        # The store has committed: announce it whatever state we are in now.
        name = str(w.result)
        self.emitter.event("learned", movement=name, demos=len(w.context or ()))
        if w.token != self._work_token:
            return  # left ``learn`` meanwhile (stopped, cancelled): stored, not played
        self._learned = name
        self._fire("learned")

    # ------------------------------------------------------------------ timers

    def _arm(self, name: str, seconds: float) -> None:
        """Fire ``name`` after ``seconds`` (scaled by the time scale) in this visit."""
        self._arm_wall(name, self.options.wait(seconds))

    def _arm_wall(self, name: str, wall_seconds: float) -> None:
        heapq.heappush(
            self._timers, _Timer(self.clock() + wall_seconds, next(self._seq), name, self._entry)
        )

    def _tick(self) -> None:
        """Fire, in time order, the timers due by now (:meth:`_time`) and the loss of a
        tracked user whose last frame is too old; each fires at its own time."""
        now = self._time()
        outer = self._now
        try:
            while True:
                lost = self._lost_at() if self.user_present else math.inf
                due = self._timers[0].deadline if self._timers else math.inf
                if not lost < now and not due <= now:
                    return
                if lost < now and lost <= due:
                    self._now = lost
                    self.user_present = False
                    self.emitter.event("user_lost")
                    self._fire("user_lost")
                    continue
                timer = heapq.heappop(self._timers)
                if timer.entry != self._entry:
                    continue  # armed in an earlier visit of a state
                self._now = timer.deadline
                trigger = _TIMER_TRIGGERS[timer.name]
                if trigger == "timeout":
                    self.emitter.event("timeout", state=self.state)
                self._fire(trigger)
        finally:
            self._now = outer

    def _submit(self, kind: str, work: Callable[[], Any], context: Any = None) -> None:
        """Run ``work`` in the background; its result comes back as :class:`WorkDone`."""
        self._work_token += 1
        token = self._work_token
        self._job = self.background.submit(
            work, lambda result, error: self.post(WorkDone(token, kind, result, error, context))
        )

    def _drop_work(self) -> None:
        """Forget the work asked for in the state being left: a job not started yet
        never runs, a late result is dropped."""
        self._work_token += 1
        if self._job is not None:
            self._job.cancel()
            self._job = None

    # ------------------------------------------------------------------ machine hooks

    def _before_state_change(self, event: EventData) -> None:
        self._taken = True  # every transition that passed its conditions comes here
        if event.transition is not None and event.transition.dest is not None:
            self._entry += 1  # timers armed from now on belong to the new visit

    def _after_state_change(self, event: EventData) -> None:
        if event.transition is None or event.transition.dest is None:
            return  # internal transition: no state change to publish
        self.emitter.state_changed(
            self.state, event.transition.source, event.event.name if event.event else "?"
        )
        timeout = self.options.timeouts.get(self.state)
        if timeout is not None and self.state in TIMED:
            self._arm("timeout", timeout)

    def _on_exception(self, event: EventData) -> None:
        err = event.error or RuntimeError("unknown error")
        log.error("error in the interaction machine: %s", err, exc_info=err)
        self._fault(err)

    # conditions -----------------------------------------------------------

    def calibration_required(self, event: EventData | None = None) -> bool:
        return self.options.require_calibration

    def calibration_pose_held(self, event: EventData) -> bool:
        """The detector (fed every frame while it is asked) sees the calibration pose."""
        if self._detector is None:
            return False
        return self._detector(frame_to_array(event.kwargs["joints"]), event.kwargs["arrival"])

    def requested_known(self, event: EventData) -> bool:
        name = event.kwargs.get("movement")
        return bool(name) and name in self.library.names()

    def has_demos(self, event: EventData | None = None) -> bool:
        return len(self.demos) > 0

    def has_demos_with_window(self, event: EventData | None = None) -> bool:
        return len(self.demos) + int(self._window_demo_ok()) > 0

    def demos_complete_with_window(self, event: EventData | None = None) -> bool:
        return len(self.demos) + int(self._window_demo_ok()) >= self.options.demos_to_learn

    def has_demos_with_touch(self, event: EventData | None = None) -> bool:
        return len(self.demos) + int(self._touch_demo_ok()) > 0

    def demos_complete_with_touch(self, event: EventData | None = None) -> bool:
        return len(self.demos) + int(self._touch_demo_ok()) >= self.options.demos_to_learn

    def window_demo_agrees(self, event: EventData | None = None) -> bool:
        """The demonstration being recorded shows the lesson's movement (or there is
        nothing to compare it with); see :meth:`_agrees`."""
        if not self._window_demo_ok():
            return True
        return self._agrees_once(event, lambda: np.stack(self._window), None)

    def touch_demo_agrees(self, event: EventData | None = None) -> bool:
        if not self._touch_demo_ok():
            return True
        return self._agrees_once(
            event, lambda: np.asarray(self._touch, dtype=np.float64), KINESTHETIC_JOINTS
        )

    def window_demo_odd_left_out_completes(self, event: EventData | None = None) -> bool:
        """The demonstration being recorded disagrees because a kept one is the odd one,
        and without that one there are enough to learn from."""
        return not self.window_demo_agrees(event) and self._odd_left_out_completes()

    def touch_demo_odd_left_out_completes(self, event: EventData | None = None) -> bool:
        return not self.touch_demo_agrees(event) and self._odd_left_out_completes()

    def _odd_left_out_completes(self) -> bool:
        # leaving out kept demonstration _odd keeps the others, the one left out before
        # (if any) and the new one
        if self._odd is None or self._odd < 0:
            return False
        kept = len(self.demos) + int(self._aside is not None)
        return kept >= self.options.demos_to_learn

    def _agrees_once(
        self,
        event: EventData | None,
        candidate: Callable[[], np.ndarray[Any, Any]],
        columns: Sequence[str] | None,
    ) -> bool:
        """:meth:`_agrees`, computed once per trigger: the table's transitions of one
        trigger all ask (the same ``event``), and the comparison takes milliseconds."""
        memo = self._agreement
        if event is not None and memo is not None and memo[0] is event:
            self._odd = memo[2]
            return memo[1]
        agrees = self._agrees(candidate(), columns)
        self._agreement = (event, agrees, self._odd) if event is not None else None
        return agrees

    def _agrees(self, candidate: np.ndarray[Any, Any], columns: Sequence[str] | None) -> bool:
        """Compare the new demonstration with the kept ones and the last one left out
        (:func:`models.agreement.outlier`: from three on, the odd one must also stand
        out from how the others differ). Of two that disagree the newer is left out but
        kept aside: if the next one agrees with it, the kept one was the odd one. Sets
        ``_odd``: None (they agree), -1 (the new one is odd) or the index of the kept
        demonstration that is odd."""
        self._odd = None
        if not self.options.check_agreement or not self.demos:
            return True
        values = [d.values for d in self.demos]
        if self._aside is not None:
            values.append(self._aside.values)
        values.append(candidate)
        try:
            odd = agreement.outlier(values, columns=columns)
        except ValueError as err:  # e.g. shoulders never seen: let learning judge it
            log.info("demonstrations not compared: %s", err)
            return True
        if odd is None or (self._aside is not None and odd == len(self.demos)):
            return True  # (the one left out before is then forgotten)
        self._odd = -1 if odd == len(values) - 1 else odd
        return False

    def has_name(self, event: EventData | None = None) -> bool:
        return self._learn_named or self._pending_name is not None

    def learning_done(self, event: EventData | None = None) -> bool:
        return self._learned is not None

    def name_asked(self, event: EventData | None = None) -> bool:
        return self._asked_name

    def naming_open(self, event: EventData | None = None) -> bool:
        return self._name_target is not None and self._time() < self._name_deadline

    def motion_ok(self, event: EventData) -> bool:
        return bool(event.kwargs.get("ok", True))

    def _playable(self) -> list[str]:
        if self.scorer is None:
            return []
        known = set(self.library.names())
        return [m for m in self.scorer.playable() if m in known]

    def game_possible(self, event: EventData | None = None) -> bool:
        """A copy-me round can start: a scorer and a movement it can play."""
        return bool(self._playable())

    def game_has_next(self, event: EventData | None = None) -> bool:
        game = self._game
        return game is not None and game.index + 1 < len(game.movements)

    def _window_demo_ok(self) -> bool:
        return (
            len(self._window_t) >= 2
            and self._window_t[-1] - self._window_t[0] >= self.options.min_demo_seconds
        )

    def _touch_demo_ok(self) -> bool:
        return (
            self._touch_recording
            and len(self._touch_t) >= 2
            and self._touch_t[-1] - self._touch_t[0] >= self.options.min_demo_seconds
        )

    # state actions ---------------------------------------------------------

    def on_enter_idle(self, event: EventData) -> None:
        self._retargeter.reset()

    def on_enter_imitate(self, event: EventData) -> None:
        self._retargeter.reset()

    def _open_window(self) -> None:
        """Start an empty recording window now: frames that arrived before are not in it."""
        self._window_t, self._window = [], []
        self._window_opened = self.clock()

    def on_enter_record(self, event: EventData) -> None:
        self._open_window()
        self.say("query_watch")
        self._arm("window", self.options.record_seconds)

    def on_enter_classify(self, event: EventData) -> None:
        frames, times = self._take_window()
        if frames is None:
            self._fire("nothing_seen")
            return
        self._submit("classify", lambda: self.library.classify(frames, times), (frames, times))

    def on_exit_classify(self, event: EventData) -> None:
        self._drop_work()  # a late classification is dropped

    def _take_window(self) -> tuple[np.ndarray[Any, Any] | None, np.ndarray[Any, Any]]:
        frames, times = self._window, self._window_t
        self._window, self._window_t = [], []
        if len(frames) < self.options.min_window_frames:
            return None, np.zeros(0)
        t = np.asarray(times, dtype=np.float64)
        return np.stack(frames), t - t[0]

    def on_enter_reproduce(self, event: EventData) -> None:
        name = self._to_play
        motion = self.library.motion(name) if name else None
        if motion is None:
            self.emitter.event("error", reason=f"no motion for movement {name!r}")
            self.say("show_unknown", movement=_display(name or ""))
            self._play_line = None
            self._fire("motion_done")
            return
        if self._play_line:
            self.say(self._play_line[0], **self._play_line[1])
            self._play_line = None
        self._start_motion(motion)

    def _start_motion(self, motion: Any) -> None:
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

    # the copy-me game ------------------------------------------------------

    def on_enter_game_show(self, event: EventData) -> None:
        game = self._game
        name = game.current if game is not None else ""
        self._to_play = name
        motion = self.library.motion(name) if name else None
        if motion is None:
            self.emitter.event("error", reason=f"no motion for movement {name!r}")
            self._fire("motion_done", ok=False, reason=f"no motion for {name!r}")
            return
        self.say("game_watch", movement=_display(name))
        self._start_motion(motion)

    def on_exit_game_show(self, event: EventData) -> None:
        if self._motion_id:
            self.robot.stop_motion()
            self._motion_id = None
        self._retargeter.reset()

    def on_enter_game_copy(self, event: EventData) -> None:
        self._open_window()
        self.say("game_your_turn")
        self._arm("window", self.options.game_copy_seconds)

    def on_enter_game_score(self, event: EventData) -> None:
        frames, times = self._take_window()
        game, scorer = self._game, self.scorer
        if frames is None or game is None or scorer is None:
            self._fire("nothing_seen")
            return
        name = game.current
        self._submit("score", lambda: scorer.score(name, frames, times), name)

    def on_exit_game_score(self, event: EventData) -> None:
        self._drop_work()  # a late score is dropped

    def on_enter_record_demo(self, event: EventData) -> None:
        self._open_window()
        self.say("demo_start")

    def on_exit_record_demo(self, event: EventData) -> None:
        self._window_t, self._window = [], []  # kept by keep_window_demo if it counts

    def on_enter_kinesthetic(self, event: EventData) -> None:
        self.robot.set_arm_stiffness(0.0)
        self.say("kinesthetic_start")
        self.begin_touch_demo()

    def on_exit_kinesthetic(self, event: EventData) -> None:
        self._touch_recording = False
        self.robot.set_arm_stiffness(1.0)

    def on_enter_learn(self, event: EventData) -> None:
        demos = list(self.demos)
        name = self._pending_name
        self._pending_name = None
        self._learn_named = name is not None
        self._learned = None
        self.say("learning")
        self._asked_name = name is None
        if name is None:
            self.say("ask_name")
        self._submit("learn", lambda: self.library.learn(demos, name), demos)

    def on_exit_learn(self, event: EventData) -> None:
        # a result still to come is announced (``learned``), never played
        self._drop_work()

    def on_enter_stopped(self, event: EventData) -> None:
        self.robot.stop_motion()
        self._touch_recording = False
        self._window, self._window_t = [], []

    def on_exit_stopped(self, event: EventData) -> None:
        self.robot.set_arm_stiffness(1.0)
        self.emitter.event("resumed")
        self._retargeter.reset()

    # transition callbacks: answers -------------------------------------------

    def play_recognized(self, event: EventData) -> None:
        assert self._answer is not None
        result = self._answer.result
        self.emitter.event(
            "recognized", movement=result.movement, confidence=round(result.confidence, 4)
        )
        self.demos = []
        self._play(result.movement or "", "recognized")

    def ask_confirmation(self, event: EventData) -> None:
        assert self._answer is not None
        result = self._answer.result
        candidate = result.candidate or ""
        self.emitter.event("confirm", movement=candidate, confidence=round(result.confidence, 4))
        self.say("confirm", movement=_display(candidate))

    def play_confirmed(self, event: EventData) -> None:
        """"Yes, it is": recognised; the window adapts recognition to this person."""
        assert self._answer is not None
        answer = self._answer
        name = answer.result.candidate or ""
        self.emitter.event(
            "recognized", movement=name, confidence=round(answer.result.confidence, 4),
            confirmed=True,
        )
        self.demos = []
        self.background.submit(
            lambda: self.library.adapt(name, answer.frames, answer.times),
            lambda result, error: self.post(WorkDone(0, "adapt", result, error, name)),
        )
        self._play(name, "confirmed")

    def begin_lesson_from_query(self, event: EventData) -> None:
        """The answer is "I don't know it" (or "no, it is not"): a new lesson begins,
        with the query window as its first demonstration if so configured."""
        assert self._answer is not None
        answer = self._answer
        self.emitter.event(
            "unknown", best=answer.result.candidate,
            confidence=round(answer.result.confidence, 4),
        )
        self.forget_lesson()
        if self.options.query_window_as_demo:
            self.demos.append(Demo("body", answer.times, answer.frames))

    def play_requested(self, event: EventData) -> None:
        """ "show me <name>"."""
        self._play(str(event.kwargs["movement"]), "show")

    def _play(self, name: str, line: str) -> None:
        self._to_play = name
        self._play_line = (line, {"movement": _display(name)})

    def report_reproduced(self, event: EventData) -> None:
        movement = event.kwargs.get("movement")
        if movement:
            self.emitter.event("reproduced", movement=movement, ok=bool(event.kwargs["ok"]))

    def say_motion_failed(self, event: EventData) -> None:
        reason = event.kwargs.get("reason") or "no reason given"
        log.warning("naomi: the robot could not play %r: %s", self._to_play, reason)
        self.say("motion_failed", movement=_display(self._to_play or ""))

    # transition callbacks: the copy-me game --------------------------------

    def begin_game(self, event: EventData) -> None:
        """A new round: :attr:`Options.game_movements` movements of the scorer's
        playable ones, shuffled (all of them before any comes again)."""
        playable = self._playable()
        n = max(1, self.options.game_movements)
        order: list[str] = []
        while len(order) < n:
            batch = list(playable)
            self._rng.shuffle(batch)
            if order and len(batch) > 1 and batch[0] == order[-1]:
                batch.append(batch.pop(0))  # never the same one twice in a row
            order.extend(batch)
        self._game = _Game(order[:n])
        self.emitter.event("game_started", movements=list(self._game.movements))
        self.say("game_intro")

    def report_score(self, event: EventData) -> None:
        """The copy was scored: say the praise and report ``game_score``."""
        result: CopyScore = event.kwargs["result"]
        game = self._game
        movement = game.current if game is not None else (self._to_play or "")
        if game is not None:
            game.scores.append(float(result.score))
        words = self.say(f"game_{result.praise}")
        self.emitter.event(
            "game_score", movement=movement, score=round(float(result.score), 1),
            words=words, praise=result.praise, mirrored=bool(result.mirrored),
        )

    def next_game_movement(self, event: EventData) -> None:
        if self._game is not None:
            self._game.index += 1

    def finish_game(self, event: EventData) -> None:
        """The round is over: say how many were played; ``game_ended``."""
        played = len(self._game.scores) if self._game is not None else 0
        self.end_game(event)
        self.say("game_over", n=played)

    def end_game(self, event: EventData | None = None) -> None:
        """End the round (if one is on): ``game_ended {played, mean_score}``."""
        game, self._game = self._game, None
        if game is None:
            return
        scores = game.scores
        mean = round(float(np.mean(scores)), 1) if scores else None
        self.emitter.event("game_ended", played=len(scores), mean_score=mean)

    def say_copy_not_seen(self, event: EventData) -> None:
        self.say("game_not_seen")

    def say_game_stopped(self, event: EventData) -> None:
        self.say("game_stopped")

    def say_game_unavailable(self, event: EventData) -> None:
        self.say("game_unavailable")

    # transition callbacks: lessons -------------------------------------------

    def forget_lesson(self, event: EventData | None = None) -> None:
        self.forget_demos()
        self._pending_name = None

    def forget_demos(self, event: EventData | None = None) -> None:
        self.demos = []
        self._aside = None

    def keep_window_demo(self, event: EventData | None = None) -> None:
        ok = self._window_demo_ok()
        frames, times = self._take_window()
        self._last_demo_ok = False
        if not ok or frames is None:
            self.say("demo_too_short")
            return
        self.demos.append(Demo("body", times, frames))
        self._aside = None
        self._last_demo_ok = True
        self.emitter.event("demo_recorded", n=len(self.demos))

    def drop_disagreeing_demo(self, event: EventData | None = None) -> None:
        """Leave out the odd demonstration :meth:`_agrees` found: the new one (kept
        aside), or a kept one (then the one left out before and the new one stay)."""
        new = self._new_demo()
        if self._odd is None or self._odd < 0:
            self._aside = new
            self._odd_number = len(self.demos) + 1
        else:
            self.demos.pop(self._odd)
            self._odd_number = self._odd + 1
            if self._aside is not None:
                self.demos.append(self._aside)
            if new is not None:
                self.demos.append(new)
            self._aside = None
        self.emitter.event("demo_rejected", n=self._odd_number)
        if self._odd is not None and self._odd >= 0 and new is not None:
            # the new one stays (and the one left out before): the count shown and
            # measured follows the demonstrations kept
            self.emitter.event("demo_recorded", n=len(self.demos))

    def _new_demo(self) -> Demo | None:
        """The demonstration being recorded (taken out of its buffer), if it counts."""
        if self._touch_recording:
            ok = self._touch_demo_ok()
            t = np.asarray(self._touch_t)
            demo = Demo("joint", t - t[0], np.asarray(self._touch), tuple(KINESTHETIC_JOINTS))
            self._touch_t, self._touch, self._touch_recording = [], [], False
            return demo if ok else None
        ok = self._window_demo_ok()
        frames, times = self._take_window()
        return Demo("body", times, frames) if ok and frames is not None else None

    def begin_touch_demo(self, event: EventData | None = None) -> None:
        self._touch_t, self._touch = [], []
        self._touch_recording = True
        self._touch_last = -1e18

    def end_touch_demo(self, event: EventData | None = None) -> None:
        if self._finish_touch_demo():
            self.say("kinesthetic_stop", n=len(self.demos))
        elif event is not None:
            self.say("demo_too_short")

    def keep_touch_demo(self, event: EventData | None = None) -> None:
        self._finish_touch_demo()

    def _finish_touch_demo(self) -> bool:
        ok = self._touch_demo_ok()
        if ok:
            t = np.asarray(self._touch_t)
            self.demos.append(
                Demo("joint", t - t[0], np.asarray(self._touch), tuple(KINESTHETIC_JOINTS))
            )
            self._aside = None
            self.emitter.event("demo_recorded", n=len(self.demos))
        self._touch_t, self._touch = [], []
        self._touch_recording = False
        return ok

    # transition callbacks: names ---------------------------------------------

    def keep_name(self, event: EventData) -> None:
        """A name for the movement being taught (applied when it is learned)."""
        name = str(event.kwargs["name"])
        self._pending_name = name
        self.say("named", movement=_display(name))
        self.emitter.event("named", movement=name)

    def await_name(self, event: EventData) -> None:
        """Learned before the name came: wait for it (the ``name`` timeout), not for
        learning any more."""
        self._entry += 1  # the learn timeout no longer applies
        self._arm("name", self.options.timeouts["name"])

    def play_learned(self, event: EventData | None = None) -> None:
        """Announce the movement just learned, under the name it was given (renaming
        the stored one if the name came while learning), and reproduce it."""
        name = self._learned or ""
        if self._pending_name and self._pending_name != name:
            old, name = name, self.library.rename(name, self._pending_name)
            self.emitter.event("named", movement=name, previous=old)
        if self._pending_name or self._learn_named:
            self._asked_name = False  # answered; else a bare name may still rename it
        self._pending_name = None
        self.demos = []
        self._name_target = name
        self._name_deadline = self.clock() + self.options.wait(self.options.timeouts["name"])
        self._play(name, "learned")

    def rename_learned(self, event: EventData) -> None:
        """A name shortly after learning: rename the movement just learned."""
        old = self._name_target or ""
        new = self.library.rename(old, str(event.kwargs["name"]))
        self._name_target = new
        if self._to_play == old:  # playing it now: its reproduction gets the new name
            self._to_play = new
        self._asked_name = False
        self.say("named", movement=_display(new))
        self.emitter.event("named", movement=new, previous=old)

    # transition callbacks: the robot and safety ------------------------------

    def go_safe_posture(self, event: EventData | None = None) -> None:
        self.robot.safe_posture()

    def report_estop(self, event: EventData) -> None:
        self.emitter.event("estop")
        self.say("estop")

    def say_robot_missing(self, event: EventData | None = None) -> None:
        if not self._robot_announced_lost:
            self._robot_announced_lost = True
            self.say("robot_missing")

    def say_robot_lost(self, event: EventData | None = None) -> None:
        if not self._robot_announced_lost:
            self._robot_announced_lost = True
            self.say("robot_lost")

    def say_robot_back(self, event: EventData) -> None:
        """Back after a loss that was announced: say so; the first connection with a
        user in view greets them."""
        if self._robot_announced_lost:
            self._robot_announced_lost = False
            self.say("robot_back")
        elif event.transition is not None and event.transition.dest == "imitate":
            self.say("greet")

    # lines -------------------------------------------------------------------

    def say(self, line_id: str, **fields: Any) -> str:
        """Say line ``line_id``; the text said."""
        return self.speech.say(line_id, **fields)

    def say_greet(self, event: EventData) -> None:
        self.say("greet")

    def say_user_lost(self, event: EventData) -> None:
        self.say("user_lost")

    def say_unknown(self, event: EventData) -> None:
        self.say("unknown")

    def say_confirm_no(self, event: EventData) -> None:
        self.say("confirm_no")

    def say_nothing_seen(self, event: EventData) -> None:
        self.say("nothing_seen")

    def say_teach_intro(self, event: EventData) -> None:
        self.say("teach_intro")

    def say_demo_stop(self, event: EventData) -> None:
        if self._last_demo_ok:
            self.say("demo_stop", n=len(self.demos))

    def say_demo_disagrees(self, event: EventData) -> None:
        self.say("demo_disagrees", n=self._odd_number)

    def say_demo_left_out(self, event: EventData) -> None:
        self.say("demo_left_out", n=self._odd_number)

    def say_show_unknown(self, event: EventData) -> None:
        self.say("show_unknown", movement=_display(str(event.kwargs.get("spoken") or "")))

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
    return display_name(name)
