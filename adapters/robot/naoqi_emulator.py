"""A NAOqi emulator: ALMotion, ALRobotPosture, ALTextToSpeech and ALMemory over the real
qi protocol, backed by the pybullet NAO (:class:`adapters.robot.sim.SimNao`).

It exists so the NAOqi adapter (``adapters/robot/naoqi.py``) can be tried and tested
without a robot: ``naomi naoqi-emulator --port 9559`` and then ``robot: {adapter: naoqi,
url: "tcp://127.0.0.1:9559"}``. Only the subset of the NAOqi API that naomi uses is
served, with NAOqi's documented semantics (``../shared/design/nao_facts.md`` §5):

* a 50 Hz motion cycle (ALMotion runs at 50 Hz); every call is a *motion task* on its
  joints and a newer task on a joint takes that joint from the older one (a blocking
  call whose joints were all taken returns);
* ``setAngles``/``changeAngles`` are non-blocking and re-target smoothly at
  ``fractionMaxSpeed`` × the joint's maximum speed; ``angleInterpolation`` (a monotone
  cubic through the keyframes, from the current command), ``angleInterpolationWithSpeed``,
  ``stiffnessInterpolation``, ``wakeUp``, ``rest``, ``ALRobotPosture.goToPosture`` and
  ``ALTextToSpeech.say`` block until done; ``killTasksUsingResources`` ends the tasks on
  those joints, which then hold;
* targets are clamped to the side-specific joint limits, and no command moves a joint
  faster than its maximum speed; an unknown joint or chain name, a NaN, a speed outside
  (0, 1], non-increasing times or mismatched list lengths raise an error (the caller gets
  a ``RuntimeError`` naming it through qi, as with NAOqi);
* the robot boots crouched with stiffness 0 (the simulated arms and legs then hang under
  gravity): commands are accepted but nothing moves until ``wakeUp``/stiffness;
  ``rest`` goes to Crouch, then ramps the stiffness to 0;
* ``getAngles(names, useSensors)``: sensors → the simulated joint positions, otherwise the
  commanded (actuator) values; ALMemory serves the matching
  ``Device/SubDeviceList/<Joint>/{Position/Sensor,Position/Actuator,Hardness/Actuator}/Value``
  keys, the ``ALTextToSpeech/TextStarted|TextDone|CurrentSentence`` keys and whatever a
  client inserts;
* ``say`` blocks ``len(text) / chars_per_second`` s (at least 0.2 s), one sentence at a time.

Choices where NAOqi's behaviour is not in the fact sheet (the harder case for a client
where it matters): a joint at stiffness 0 keeps its last *actuator* value while it is
moved by hand, so raising the stiffness again pulls it back unless the client first
commands the measured angle; ``goToPosture`` stiffens a resting robot first;
``wakeUp`` goes to StandInit unless the robot already stands.

A fifth service, ``NaomiEmulator``, is the test hook (not NAOqi): a person's hands on the
robot (``drag``/``push``/``release`` a link), ``linkPosition``, what was said
(``spoken``), how often each NAOqi method was called (``callCounts``), the boot id.

:class:`MotionCore` is plain Python over a :class:`Body` (SimNao, or any object with the
same methods); :class:`NaoqiEmulator` serves it with qi.
"""

# The service classes use NAOqi's method names (setAngles, getAngles, …) on purpose.
# ruff: noqa: N802

from __future__ import annotations

import itertools
import logging
import math
import threading
import time
import uuid
from collections import Counter
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Final, Protocol

import numpy as np
from scipy.interpolate import PchipInterpolator

from adapters.base import FatalAdapterError, import_optional
from adapters.robot.naoqi import QI_PLATFORMS, quiet_qi
from models.nao import JOINT_NAMES, JOINTS
from models.nao import POSTURES as NAO_POSTURES

log = logging.getLogger(__name__)

#: ALMotion's cycle (nao_facts.md §5: "ALMotion runs at 50Hz").
MOTION_HZ: Final = 50.0

#: Chain names NAOqi accepts wherever a joint name is accepted.
CHAINS: Final[dict[str, tuple[str, ...]]] = {
    "Head": ("HeadYaw", "HeadPitch"),
    "LArm": ("LShoulderPitch", "LShoulderRoll", "LElbowYaw", "LElbowRoll", "LWristYaw", "LHand"),
    "RArm": ("RShoulderPitch", "RShoulderRoll", "RElbowYaw", "RElbowRoll", "RWristYaw", "RHand"),
    "LLeg": ("LHipYawPitch", "LHipRoll", "LHipPitch", "LKneePitch", "LAnklePitch", "LAnkleRoll"),
    "RLeg": ("RHipYawPitch", "RHipRoll", "RHipPitch", "RKneePitch", "RAnklePitch", "RAnkleRoll"),
    "Body": JOINT_NAMES,
    "BodyJoints": JOINT_NAMES,
    "Joints": JOINT_NAMES,
    "JointActuators": JOINT_NAMES,
    "Actuators": JOINT_NAMES,
}

_LEGS: Final = CHAINS["LLeg"] + CHAINS["RLeg"]

# Full-body predefined postures, radians, from qibullet's robot_posture.py (NaoPosture).
# Arms and head of StandInit and Stand are models.nao.POSTURES (one source); the legs,
# and Crouch and StandZero, which models/nao.py does not define, are here.
_LEG_VALUES: Final[dict[str, dict[str, float]]] = {
    "StandInit": {
        "LHipYawPitch": 0.0, "LHipRoll": 0.0, "LHipPitch": -0.45, "LKneePitch": 0.70,
        "LAnklePitch": -0.35, "LAnkleRoll": 0.0,
        "RHipYawPitch": 0.0, "RHipRoll": 0.0, "RHipPitch": -0.45, "RKneePitch": 0.70,
        "RAnklePitch": -0.35, "RAnkleRoll": 0.0,
    },
    "Stand": {
        "LHipYawPitch": -0.17, "LHipRoll": 0.1191, "LHipPitch": 0.1274, "LKneePitch": -0.0923,
        "LAnklePitch": 0.0874, "LAnkleRoll": -0.1108,
        "RHipYawPitch": -0.17, "RHipRoll": -0.1191, "RHipPitch": 0.1274, "RKneePitch": -0.0923,
        "RAnklePitch": 0.0874, "RAnkleRoll": 0.1108,
    },
}
_POSTURE_VALUES: Final[dict[str, dict[str, float]]] = {
    **{name: {**NAO_POSTURES[name], **legs} for name, legs in _LEG_VALUES.items()},
    "StandZero": {
        **{name: 0.0 for name in JOINT_NAMES},
        "LShoulderRoll": 0.0087, "LElbowRoll": -0.0349,
        "RShoulderRoll": -0.0087, "RElbowRoll": 0.0349,
    },
    "Crouch": {
        "HeadYaw": 0.0, "HeadPitch": 0.10,
        "LShoulderPitch": 1.3969, "LShoulderRoll": 0.1596, "LElbowYaw": -0.7917,
        "LElbowRoll": -1.0737, "LWristYaw": 0.15, "LHand": 0.0,
        "RShoulderPitch": 1.3969, "RShoulderRoll": -0.1596, "RElbowYaw": 0.7917,
        "RElbowRoll": 1.0737, "RWristYaw": -0.15, "RHand": 0.0,
        "LHipYawPitch": -0.25, "LHipRoll": -0.08, "LHipPitch": -0.70, "LKneePitch": 2.11,
        "LAnklePitch": -1.18, "LAnkleRoll": 0.077,
        "RHipYawPitch": -0.25, "RHipRoll": 0.08, "RHipPitch": -0.70, "RKneePitch": 2.11,
        "RAnklePitch": -1.18, "RAnkleRoll": -0.077,
    },
}
#: Every posture over all 26 joints (JOINT_NAMES), clamped to the joints' limits.
POSTURES: Final[dict[str, dict[str, float]]] = {
    name: {j: JOINTS[j].clamp(values[j]) for j in JOINT_NAMES}
    for name, values in _POSTURE_VALUES.items()
}

#: ``ALTextToSpeech`` languages the emulator accepts (NAOqi's names).
LANGUAGES: Final[tuple[str, ...]] = ("English", "Portuguese", "Brazilian", "French", "Spanish")


class NaoqiCallError(ValueError):
    """Bad arguments to an emulated NAOqi call (qi turns it into the caller's RuntimeError)."""


# --------------------------------------------------------------------------- the body


Vec3 = tuple[float, float, float]


class Body(Protocol):
    """The simulated robot the emulator drives: the subset of
    :class:`adapters.robot.sim.SimNao` it uses (SimNao satisfies it as is).

    ``set_targets`` are position targets the body tracks at most at max velocity ×
    ``speed`` (ALMotion has already limited the speed, the emulator sends 1.0);
    ``set_stiffness`` 0 = free (the joint gives way to gravity and hands), 1 = full torque.
    """

    def set_targets(self, angles: Mapping[str, float], speed: float = 1.0) -> None: ...

    def get_angles(self) -> dict[str, float]: ...

    def set_stiffness(self, stiffness: Mapping[str, float]) -> None: ...

    def push(self, link: str, force: Vec3, duration: float) -> None:
        """Push ``link`` with ``force`` (N, torso-frame axes) for ``duration`` s."""

    def drag(self, link: str, target: Vec3, duration: float) -> None:
        """Pull ``link`` towards ``target`` (torso frame, m) for ``duration`` s, as a hand."""

    def release(self) -> None: ...

    def link_position(self, link: str, timeout: float = 2.0) -> Vec3: ...

    def stop(self) -> None: ...


# --------------------------------------------------------------------------- argument checks


def expand_names(call: str, names: object) -> list[str]:
    """Joint or chain name(s) → joint names, in order (NAOqi accepts both and mixes)."""
    items: Sequence[object]
    if isinstance(names, str):
        items = [names]
    elif isinstance(names, list | tuple):
        items = names
    else:
        raise NaoqiCallError(f"{call}: names must be a joint/chain name or a list of them")
    out: list[str] = []
    for item in items:
        if not isinstance(item, str):
            raise NaoqiCallError(f"{call}: joint name {item!r} is not a string")
        if item in JOINTS:
            out.append(item)
        elif item in CHAINS:
            out.extend(CHAINS[item])
        else:
            raise NaoqiCallError(f"{call}: unknown joint or chain name {item!r}")
    if not out:
        raise NaoqiCallError(f"{call}: no joint names given")
    return out


def _number(call: str, what: str, value: object) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise NaoqiCallError(f"{call}: {what} must be a number, got {value!r}")
    x = float(value)
    if not math.isfinite(x):
        raise NaoqiCallError(f"{call}: {what} is not finite ({x})")
    return x


def per_joint(call: str, what: str, joints: Sequence[str], values: object) -> list[float]:
    """One number per joint: a list as long as ``joints`` or a single number for all."""
    if isinstance(values, list | tuple):
        if len(values) != len(joints):
            raise NaoqiCallError(
                f"{call}: {len(values)} {what} for {len(joints)} joints {list(joints)}"
            )
        return [_number(call, what, v) for v in values]
    x = _number(call, what, values)
    return [x] * len(joints)


def fraction(call: str, value: object) -> float:
    x = _number(call, "fractionMaxSpeed", value)
    if not 0.0 < x <= 1.0:
        raise NaoqiCallError(f"{call}: fractionMaxSpeed must be in (0, 1], got {x}")
    return x


def keyframes(
    call: str, joints: Sequence[str], values: object, times: object, what: str
) -> list[tuple[list[float], list[float]]]:
    """``angleLists``/``timeLists`` (or stiffness lists) → per joint (times, values).

    NAOqi accepts for one joint a number or a list, for several joints a list of those;
    one time list may be shared by every joint.
    """

    def as_list(v: object) -> list[object]:
        return list(v) if isinstance(v, list | tuple) else [v]

    def unwrap(v: object) -> object:  # one joint given as [[...]]
        if isinstance(v, list | tuple) and len(v) == 1 and isinstance(v[0], list | tuple):
            return v[0]
        return v

    if len(joints) == 1:
        value_rows = [as_list(unwrap(values))]
        time_rows = [as_list(unwrap(times))]
    else:
        if not isinstance(values, list | tuple) or len(values) != len(joints):
            raise NaoqiCallError(f"{call}: need one {what} list per joint ({len(joints)})")
        value_rows = [as_list(v) for v in values]
        if not isinstance(times, list | tuple):  # one time for every joint
            time_rows = [[times]] * len(joints)
        elif all(not isinstance(t, list | tuple) for t in times):
            if all(len(row) == len(times) for row in value_rows):  # shared keyframe times
                time_rows = [list(times)] * len(joints)
            elif len(times) == len(joints):  # one keyframe per joint
                time_rows = [[t] for t in times]
            else:
                raise NaoqiCallError(
                    f"{call}: {len(times)} times fit neither the {len(joints)} joints nor "
                    f"their {what} lists"
                )
        elif len(times) == len(joints):
            time_rows = [as_list(t) for t in times]
        else:
            raise NaoqiCallError(f"{call}: need one time list per joint ({len(joints)})")
    out: list[tuple[list[float], list[float]]] = []
    for joint, vals, ts in zip(joints, value_rows, time_rows, strict=True):
        if len(vals) != len(ts) or not vals:
            raise NaoqiCallError(
                f"{call}: {joint} has {len(vals)} {what} for {len(ts)} times"
            )
        tf = [_number(call, "time", t) for t in ts]
        if tf[0] <= 0.0 or any(b <= a for a, b in itertools.pairwise(tf)):
            raise NaoqiCallError(f"{call}: {joint} times must be > 0 and increasing, got {tf}")
        out.append((tf, [_number(call, what, v) for v in vals]))
    return out


# --------------------------------------------------------------------------- motion tasks


@dataclass(eq=False)
class _Task:
    """A motion task: owns some joints until done, killed, or taken by a newer task."""

    joints: set[str]
    done: threading.Event = field(default_factory=threading.Event)
    killed: bool = False

    def targets(self, now: float, cmd: Mapping[str, float]) -> dict[str, float]:
        raise NotImplementedError

    def finished(self, now: float, cmd: Mapping[str, float]) -> bool:
        raise NotImplementedError

    def speed_limit(self, joint: str) -> float:
        return JOINTS[joint].max_velocity


@dataclass(eq=False)
class _ReachTask(_Task):
    """setAngles / angleInterpolationWithSpeed / postures: go to a target at a speed."""

    goal: dict[str, float] = field(default_factory=dict)
    speed: float = 1.0

    def targets(self, now: float, cmd: Mapping[str, float]) -> dict[str, float]:
        return {j: self.goal[j] for j in self.joints}

    def finished(self, now: float, cmd: Mapping[str, float]) -> bool:
        return all(abs(cmd[j] - self.goal[j]) < 1e-6 for j in self.joints)

    def speed_limit(self, joint: str) -> float:
        return JOINTS[joint].max_velocity * self.speed


@dataclass(eq=False)
class _CurveTask(_Task):
    """angleInterpolation: a smooth (monotone cubic) curve per joint from the current value."""

    start: float = 0.0
    curves: dict[str, Callable[[float], float]] = field(default_factory=dict)
    ends: dict[str, float] = field(default_factory=dict)

    def targets(self, now: float, cmd: Mapping[str, float]) -> dict[str, float]:
        t = now - self.start
        return {j: float(self.curves[j](min(t, self.ends[j]))) for j in self.joints}

    def finished(self, now: float, cmd: Mapping[str, float]) -> bool:
        t = now - self.start
        return all(t >= self.ends[j] for j in self.joints)


@dataclass(eq=False)
class _StiffnessTask(_Task):
    """stiffnessInterpolation: linear ramps per joint between keyframes."""

    start: float = 0.0
    frames: dict[str, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)

    def values(self, now: float) -> dict[str, float]:
        t = now - self.start
        return {j: float(np.interp(t, *self.frames[j])) for j in self.joints}

    def over(self, now: float) -> bool:
        t = now - self.start
        return all(t >= self.frames[j][0][-1] for j in self.joints)


# --------------------------------------------------------------------------- ALMotion core


class MotionCore:
    """ALMotion and ALRobotPosture semantics over a :class:`Body`, in a 50 Hz cycle.

    Thread-safe: every public method may be called from any qi thread. Blocking calls
    wait on their task; :meth:`close` releases them.
    """

    def __init__(self, body: Body, *, rate_hz: float = MOTION_HZ) -> None:
        self._body = body
        self._dt = 1.0 / rate_hz
        self._lock = threading.Lock()
        self._cmd: dict[str, float] = dict(POSTURES["Crouch"])
        self._stiff: dict[str, float] = dict.fromkeys(JOINT_NAMES, 0.0)
        self._owner: dict[str, _Task] = {}
        self._stiff_owner: dict[str, _StiffnessTask] = {}
        self._tasks: list[_Task] = []
        self._stiff_tasks: list[_StiffnessTask] = []
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._last: float | None = None
        self.cycles = 0

    # ----------------------------------------------------------------- lifecycle

    def start(self) -> None:
        self._body.set_stiffness(self._stiff)
        self._body.set_targets(self._cmd, 1.0)
        self._thread = threading.Thread(target=self._run, name="naoqi-emulator-motion", daemon=True)
        self._thread.start()

    def close(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
            self._thread = None
        with self._lock:
            for task in [*self._tasks, *self._stiff_tasks]:
                task.killed = True
                task.done.set()

    def _run(self) -> None:
        next_t = time.monotonic()
        while not self._stop.is_set():
            try:
                self._cycle(time.monotonic())
            except Exception:  # a bug in one cycle must not kill the motion loop
                log.exception("motion cycle failed")
            next_t += self._dt
            delay = next_t - time.monotonic()
            if delay < -self._dt:  # fell behind (busy machine): skip, don't burst
                next_t = time.monotonic()
            self._stop.wait(max(delay, 0.0))

    def _cycle(self, now: float) -> None:
        # speeds hold in real time even when a cycle comes late (at most 3 cycles' worth)
        dt = self._dt if self._last is None else min(max(now - self._last, 0.0), 3 * self._dt)
        self._last = now
        with self._lock:
            for task in list(self._tasks):
                goal = task.targets(now, self._cmd)
                for joint, target in goal.items():
                    limit = task.speed_limit(joint) * dt
                    current = self._cmd[joint]
                    step = min(max(target - current, -limit), limit)
                    self._cmd[joint] = JOINTS[joint].clamp(current + step)
                if task.finished(now, self._cmd):
                    self._end(task)
            self._cmd["RHipYawPitch"] = self._cmd["LHipYawPitch"]  # one motor (AL-BP6)
            stiff_changed = False
            for stask in list(self._stiff_tasks):
                for joint, value in stask.values(now).items():
                    self._stiff[joint] = min(max(value, 0.0), 1.0)
                    stiff_changed = True
                if stask.over(now):
                    self._end_stiffness(stask)
            cmd = dict(self._cmd)
            stiff = dict(self._stiff) if stiff_changed else None
            self.cycles += 1
        if stiff is not None:
            self._body.set_stiffness(stiff)
        self._body.set_targets(cmd, 1.0)

    # ----------------------------------------------------------------- tasks

    def _add(self, task: _Task) -> None:
        """Give ``task`` its joints, taking them from older tasks (lock held)."""
        for joint in task.joints:
            old = self._owner.get(joint)
            if old is not None:
                old.joints.discard(joint)
                if not old.joints:
                    self._end(old, killed=True)
            self._owner[joint] = task
        self._tasks.append(task)

    def _end(self, task: _Task, *, killed: bool = False) -> None:
        for joint in task.joints:
            if self._owner.get(joint) is task:
                del self._owner[joint]
        if task in self._tasks:
            self._tasks.remove(task)
        task.killed = task.killed or killed
        task.done.set()

    def _add_stiffness(self, task: _StiffnessTask) -> None:
        for joint in task.joints:
            old = self._stiff_owner.get(joint)
            if old is not None:
                old.joints.discard(joint)
                old.frames.pop(joint, None)
                if not old.joints:
                    self._end_stiffness(old, killed=True)
            self._stiff_owner[joint] = task
        self._stiff_tasks.append(task)

    def _end_stiffness(self, task: _StiffnessTask, *, killed: bool = False) -> None:
        for joint in task.joints:
            if self._stiff_owner.get(joint) is task:
                del self._stiff_owner[joint]
        if task in self._stiff_tasks:
            self._stiff_tasks.remove(task)
        task.killed = task.killed or killed
        task.done.set()

    def _wait(self, task: _Task) -> bool:
        """Block until ``task`` ends; True when it completed (not killed)."""
        while not task.done.wait(0.1):
            if self._stop.is_set():
                return False
        return not task.killed

    # ----------------------------------------------------------------- ALMotion: angles

    def set_angles(self, names: object, angles: object, speed: object, *, call: str = "setAngles",
                   relative: bool = False) -> None:
        joints = expand_names(call, names)
        values = per_joint(call, "angles", joints, angles)
        frac = fraction(call, speed)
        with self._lock:
            base = {j: self._cmd[j] for j in joints}
            goal = {
                j: JOINTS[j].clamp(base[j] + v if relative else v)
                for j, v in zip(joints, values, strict=True)
            }
            task = _ReachTask(joints=set(goal), goal=goal, speed=frac)
            self._add(task)

    def angle_interpolation(self, names: object, angle_lists: object, time_lists: object,
                            is_absolute: object) -> None:
        call = "angleInterpolation"
        joints = expand_names(call, names)
        if len(set(joints)) != len(joints):
            raise NaoqiCallError(f"{call}: joint names repeat in {joints}")
        frames = keyframes(call, joints, angle_lists, time_lists, "angles")
        absolute = bool(is_absolute)
        with self._lock:
            curves: dict[str, Callable[[float], float]] = {}
            ends: dict[str, float] = {}
            for joint, (ts, vals) in zip(joints, frames, strict=True):
                start = self._cmd[joint]
                targets = [JOINTS[joint].clamp(v if absolute else start + v) for v in vals]
                curve = PchipInterpolator([0.0, *ts], [start, *targets])
                curves[joint] = curve
                ends[joint] = ts[-1]
            task = _CurveTask(
                joints=set(joints), start=time.monotonic(), curves=curves, ends=ends
            )
            self._add(task)
        self._wait(task)

    def angle_interpolation_with_speed(self, names: object, targets: object,
                                       speed: object) -> None:
        call = "angleInterpolationWithSpeed"
        joints = expand_names(call, names)
        values = per_joint(call, "angles", joints, targets)
        frac = fraction(call, speed)
        goal = {j: JOINTS[j].clamp(v) for j, v in zip(joints, values, strict=True)}
        self._wait(self._reach(goal, frac))

    def _reach(self, goal: Mapping[str, float], speed: float) -> _Task:
        with self._lock:
            task = _ReachTask(joints=set(goal), goal=dict(goal), speed=speed)
            self._add(task)
        return task

    def get_angles(self, names: object, use_sensors: object) -> list[float]:
        joints = expand_names("getAngles", names)
        if use_sensors:
            measured = self._body.get_angles()
            return [float(measured[j]) for j in joints]
        with self._lock:
            return [self._cmd[j] for j in joints]

    def kill_tasks_using_resources(self, names: object) -> None:
        joints = set(expand_names("killTasksUsingResources", names))
        with self._lock:
            for task in list(self._tasks):
                if task.joints & joints:
                    self._end(task, killed=True)

    def kill_all(self) -> None:
        with self._lock:
            for task in list(self._tasks):
                self._end(task, killed=True)

    # ----------------------------------------------------------------- ALMotion: stiffness

    def set_stiffnesses(self, names: object, values: object) -> None:
        call = "setStiffnesses"
        joints = expand_names(call, names)
        vals = per_joint(call, "stiffnesses", joints, values)
        with self._lock:
            for joint, value in zip(joints, vals, strict=True):
                old = self._stiff_owner.get(joint)
                if old is not None:  # an immediate command wins over a running ramp
                    old.joints.discard(joint)
                    old.frames.pop(joint, None)
                    del self._stiff_owner[joint]
                    if not old.joints:
                        self._end_stiffness(old, killed=True)
                self._stiff[joint] = min(max(value, 0.0), 1.0)
            stiff = dict(self._stiff)
        self._body.set_stiffness(stiff)

    def stiffness_interpolation(self, names: object, stiffness_lists: object,
                                time_lists: object) -> None:
        call = "stiffnessInterpolation"
        joints = expand_names(call, names)
        if len(set(joints)) != len(joints):
            raise NaoqiCallError(f"{call}: joint names repeat in {joints}")
        if len(joints) > 1 and not isinstance(stiffness_lists, list | tuple):
            stiffness_lists = [stiffness_lists] * len(joints)
        if (
            len(joints) > 1
            and isinstance(stiffness_lists, list | tuple)
            and len(stiffness_lists) != len(joints)
        ):
            # one ramp for every joint ("Body", [0.0], [1.0]) as NAOqi allows
            stiffness_lists = [stiffness_lists] * len(joints)
        frames = keyframes(call, joints, stiffness_lists, time_lists, "stiffnesses")
        with self._lock:
            task_frames = {}
            for joint, (ts, vals) in zip(joints, frames, strict=True):
                clipped = [min(max(v, 0.0), 1.0) for v in vals]
                task_frames[joint] = (
                    np.asarray([0.0, *ts]),
                    np.asarray([self._stiff[joint], *clipped]),
                )
            task = _StiffnessTask(joints=set(joints), start=time.monotonic(), frames=task_frames)
            self._add_stiffness(task)
        self._wait(task)

    def get_stiffnesses(self, names: object) -> list[float]:
        joints = expand_names("getStiffnesses", names)
        with self._lock:
            return [self._stiff[j] for j in joints]

    # ----------------------------------------------------------------- whole body

    def robot_is_wake_up(self) -> bool:
        with self._lock:
            return all(self._stiff[j] > 0.5 for j in _LEGS)

    def wake_up(self) -> None:
        """Stiffness on, then StandInit unless the robot already stands."""
        self.stiffness_interpolation("Body", 1.0, 0.5)
        if self.posture() not in ("Stand", "StandInit", "StandZero"):
            self.go_to_posture("StandInit", 0.5)

    def rest(self) -> None:
        """Crouch, then stiffness off (never relaxes a standing robot)."""
        if self.robot_is_wake_up():
            self._wait(self._reach(POSTURES["Crouch"], 0.3))
        self.stiffness_interpolation("Body", 0.0, 0.5)

    def go_to_posture(self, name: object, speed: object) -> bool:
        call = "goToPosture"
        if not isinstance(name, str) or name not in POSTURES:
            raise NaoqiCallError(f"{call}: unknown posture {name!r}; known: {sorted(POSTURES)}")
        frac = fraction(call, speed)
        if not self.robot_is_wake_up():
            self.stiffness_interpolation("Body", 1.0, 0.5)
        if not self._wait(self._reach(POSTURES[name], frac)):
            return False
        deadline = time.monotonic() + 3.0  # let the body settle on the commanded posture
        while time.monotonic() < deadline:
            if self.posture() == name:
                return True
            time.sleep(0.05)
        return False

    def posture(self, tolerance: float = 0.15) -> str:
        """The predefined posture the measured joints are within ``tolerance`` rad of."""
        measured = self._body.get_angles()
        best, best_err = "Unknown", math.inf
        for name, values in POSTURES.items():
            err = max(abs(measured[j] - v) for j, v in values.items() if not j.endswith("Hand"))
            if err < best_err:
                best, best_err = name, err
        return best if best_err <= tolerance else "Unknown"


# --------------------------------------------------------------------------- speech


class Speech:
    """ALTextToSpeech's timing: ``say`` blocks ``len(text) / chars_per_second`` seconds."""

    def __init__(self, chars_per_second: float = 15.0, on_say: Callable[[str], None] | None = None,
                 memory: dict[str, Any] | None = None, memory_lock: threading.Lock | None = None
                 ) -> None:
        if not chars_per_second > 0:
            raise ValueError(f"chars_per_second must be > 0, got {chars_per_second}")
        self.cps = chars_per_second
        self.language = "English"
        self.spoken: list[tuple[str, str]] = []
        self._lock = threading.Lock()
        self._voice = threading.Lock()  # one sentence at a time; later calls wait their turn
        self._stop = threading.Event()
        self._on_say = on_say
        self._memory = memory if memory is not None else {}
        self._memory_lock = memory_lock or threading.Lock()

    def duration(self, text: str) -> float:
        return max(0.2, len(text) / self.cps)

    def say(self, text: object, language: object = None) -> None:
        if not isinstance(text, str):
            raise NaoqiCallError(f"say: text must be a string, got {text!r}")
        lang = self.language if language is None else language
        if lang not in LANGUAGES:
            raise NaoqiCallError(f"say: unknown language {lang!r}; available: {list(LANGUAGES)}")
        with self._voice:
            with self._memory_lock:
                self._memory["ALTextToSpeech/CurrentSentence"] = text
                self._memory["ALTextToSpeech/TextStarted"] = 1
                self._memory["ALTextToSpeech/TextDone"] = 0
            self._stop.clear()
            self._stop.wait(self.duration(text))
            with self._lock:
                self.spoken.append((str(lang), text))
            with self._memory_lock:
                self._memory["ALTextToSpeech/TextStarted"] = 0
                self._memory["ALTextToSpeech/TextDone"] = 1
        if self._on_say is not None:
            self._on_say(text)

    def set_language(self, language: object) -> None:
        if language not in LANGUAGES:
            raise NaoqiCallError(
                f"setLanguage: unknown language {language!r}; available: {list(LANGUAGES)}"
            )
        self.language = str(language)

    def stop_all(self) -> None:
        self._stop.set()


# --------------------------------------------------------------------------- qi services

#: Calls received over qi, per NAOqi method name (NaomiEmulator.callCounts()).
CALLS: Counter[str] = Counter()
_CALLS_LOCK = threading.Lock()


def _tally(method: str) -> None:
    with _CALLS_LOCK:
        CALLS[method] += 1

#
# Every method of these classes is exposed over qi (qi binds underscore methods too), so
# they hold nothing but the NAOqi API; the work is in MotionCore / Speech.


class ALMotionService:
    def __init__(self, core: MotionCore) -> None:
        self.core = core

    def setAngles(self, names: object, angles: object, fractionMaxSpeed: object) -> None:
        _tally("setAngles")
        self.core.set_angles(names, angles, fractionMaxSpeed)

    def changeAngles(self, names: object, changes: object, fractionMaxSpeed: object) -> None:
        _tally("changeAngles")
        self.core.set_angles(names, changes, fractionMaxSpeed, call="changeAngles",
                             relative=True)

    def angleInterpolation(self, names: object, angleLists: object, timeLists: object,
                           isAbsolute: object) -> None:
        _tally("angleInterpolation")
        self.core.angle_interpolation(names, angleLists, timeLists, isAbsolute)

    def angleInterpolationWithSpeed(self, names: object, targetAngles: object,
                                    maxSpeedFraction: object) -> None:
        _tally("angleInterpolationWithSpeed")
        self.core.angle_interpolation_with_speed(names, targetAngles, maxSpeedFraction)

    def getAngles(self, names: object, useSensors: object) -> list[float]:
        _tally("getAngles")
        return self.core.get_angles(names, useSensors)

    def setStiffnesses(self, names: object, stiffnesses: object) -> None:
        _tally("setStiffnesses")
        self.core.set_stiffnesses(names, stiffnesses)

    def stiffnessInterpolation(self, names: object, stiffnessLists: object,
                               timeLists: object) -> None:
        _tally("stiffnessInterpolation")
        self.core.stiffness_interpolation(names, stiffnessLists, timeLists)

    def getStiffnesses(self, names: object) -> list[float]:
        _tally("getStiffnesses")
        return self.core.get_stiffnesses(names)

    def wakeUp(self) -> None:
        _tally("wakeUp")
        self.core.wake_up()

    def rest(self) -> None:
        _tally("rest")
        self.core.rest()

    def robotIsWakeUp(self) -> bool:
        _tally("robotIsWakeUp")
        return self.core.robot_is_wake_up()

    def killTasksUsingResources(self, resourceNames: object) -> None:
        _tally("killTasksUsingResources")
        self.core.kill_tasks_using_resources(resourceNames)

    def killAll(self) -> None:
        _tally("killAll")
        self.core.kill_all()

    def getBodyNames(self, name: object) -> list[str]:
        _tally("getBodyNames")
        return expand_names("getBodyNames", name)

    def getLimits(self, name: object) -> list[list[float]]:
        """Per joint ``[minAngle, maxAngle, maxVelocity, maxTorque]``."""
        _tally("getLimits")
        return [
            [JOINTS[j].lower, JOINTS[j].upper, JOINTS[j].max_velocity, JOINTS[j].effort]
            for j in expand_names("getLimits", name)
        ]

    def getRobotConfig(self) -> list[list[str]]:
        _tally("getRobotConfig")
        return [["Model Type", "Body Version"], ["naoH25", "VERSION_50"]]


class ALRobotPostureService:
    def __init__(self, core: MotionCore) -> None:
        self.core = core

    def goToPosture(self, postureName: object, maxSpeedFraction: object) -> bool:
        _tally("goToPosture")
        return self.core.go_to_posture(postureName, maxSpeedFraction)

    def getPosture(self) -> str:
        _tally("getPosture")
        return self.core.posture()

    def getPostureList(self) -> list[str]:
        _tally("getPostureList")
        return sorted(POSTURES)

    def stopMove(self) -> None:
        _tally("stopMove")
        self.core.kill_all()


class ALTextToSpeechService:
    def __init__(self, speech: Speech) -> None:
        self.speech = speech

    def say1(self, stringToSay: object) -> None:  # bound as "say" (overload)
        self.speech.say(stringToSay)

    def say2(self, stringToSay: object, language: object) -> None:  # bound as "say"
        self.speech.say(stringToSay, language)

    def setLanguage(self, language: object) -> None:
        _tally("say")
        self.speech.set_language(language)

    def getLanguage(self) -> str:
        _tally("getLanguage")
        return self.speech.language

    def getAvailableLanguages(self) -> list[str]:
        _tally("getAvailableLanguages")
        return list(LANGUAGES)

    def stopAll(self) -> None:
        _tally("stopAll")
        self.speech.stop_all()


class ALMemoryService:
    """A key/value store with the device keys of the joints computed on demand."""

    def __init__(self, core: MotionCore, data: dict[str, Any], lock: threading.Lock) -> None:
        self.core = core
        self.data = data
        self.lock = lock

    def getData(self, key: object) -> Any:
        if not isinstance(key, str):
            raise NaoqiCallError(f"getData: key must be a string, got {key!r}")
        device = _device_value(self.core, key)
        if device is not None:
            return device
        with self.lock:
            if key not in self.data:
                raise NaoqiCallError(f"getData: data {key!r} not found")
            return self.data[key]

    def insertData(self, key: object, value: object) -> None:
        if not isinstance(key, str):
            raise NaoqiCallError(f"insertData: key must be a string, got {key!r}")
        with self.lock:
            self.data[key] = value

    def removeData(self, key: object) -> None:
        with self.lock:
            self.data.pop(str(key), None)

    def getDataListName(self) -> list[str]:
        with self.lock:
            return sorted(self.data)


def _device_value(core: MotionCore, key: str) -> float | None:
    """``Device/SubDeviceList/<Joint>/{Position/Sensor,Position/Actuator,Hardness/Actuator}/Value``."""
    parts = key.split("/")
    if len(parts) != 6 or parts[:2] != ["Device", "SubDeviceList"] or parts[5] != "Value":
        return None
    joint, kind = parts[2], "/".join(parts[3:5])
    if joint not in JOINTS:
        return None
    if kind == "Position/Sensor":
        return core.get_angles(joint, True)[0]
    if kind == "Position/Actuator":
        return core.get_angles(joint, False)[0]
    if kind == "Hardness/Actuator":
        return core.get_stiffnesses(joint)[0]
    return None


def _vec(call: str, what: str, value: object) -> Vec3:
    if not isinstance(value, list | tuple) or len(value) != 3:
        raise NaoqiCallError(f"{call}: {what} must be [x, y, z], got {value!r}")
    x, y, z = (_number(call, what, v) for v in value)
    return (x, y, z)


class NaomiEmulatorService:
    """Test hooks (not NAOqi): a person's hands on the robot, what was said, the boot id."""

    def __init__(self, core: MotionCore, body: Body, speech: Speech, boot_id: str) -> None:
        self.core = core
        self.body = body
        self.speech = speech
        self.boot_id = boot_id

    def drag(self, link: object, target: object, duration: object) -> None:
        """Pull ``link`` towards ``target`` (torso frame, m) for ``duration`` s."""
        self.body.drag(str(link), _vec("drag", "target", target),
                       _number("drag", "duration", duration))

    def push(self, link: object, force: object, duration: object) -> None:
        self.body.push(str(link), _vec("push", "force", force),
                       _number("push", "duration", duration))

    def release(self) -> None:
        self.body.release()

    def linkPosition(self, link: object) -> list[float]:
        return list(self.body.link_position(str(link)))

    def spoken(self) -> list[list[str]]:
        """``[language, text]`` of every finished ``say``, oldest first."""
        return [[lang, text] for lang, text in self.speech.spoken]

    def callCounts(self) -> dict[str, int]:
        """How many times each NAOqi method was called over qi."""
        with _CALLS_LOCK:
            return dict(CALLS)

    def bootId(self) -> str:
        return self.boot_id

    def posture(self) -> str:
        return self.core.posture()


# --------------------------------------------------------------------------- the server


SERVICES: Final[tuple[str, ...]] = (
    "ALMotion", "ALRobotPosture", "ALTextToSpeech", "ALMemory", "NaomiEmulator",
)


class NaoqiEmulator:
    """Serve the emulated services on ``tcp://host:port`` (``port`` 0: any free port).

    ``body_factory`` builds the simulated robot (default: the pybullet NAO).
    """

    def __init__(
        self,
        *,
        host: str = "127.0.0.1",
        port: int = 9559,
        body_factory: Callable[[], Body] | None = None,
        gui: bool = False,
        speech_cps: float = 15.0,
    ) -> None:
        if not 0 <= port <= 65535:
            raise ValueError(f"port must be in 0..65535, got {port}")
        self.host = host
        self.port = port
        self._body_factory = body_factory or (lambda: default_body(gui))
        self._speech_cps = speech_cps
        self._session: Any = None
        self._body: Body | None = None
        self.core: MotionCore | None = None
        self.speech: Speech | None = None
        self.boot_id = uuid.uuid4().hex
        self.url = ""

    def start(self) -> str:
        """Build the body, start the motion cycle, listen and register; returns the URL."""
        qi: Any = import_optional("qi", "naoqi", QI_PLATFORMS)
        quiet_qi(qi)
        self._body = self._body_factory()
        self.core = MotionCore(self._body)
        self.core.start()
        memory: dict[str, Any] = {"RobotConfig/Body/Type": "NAO", "robot/bootId": self.boot_id}
        memory_lock = threading.Lock()
        self.speech = Speech(self._speech_cps, memory=memory, memory_lock=memory_lock)
        services: dict[str, object] = {
            "ALMotion": ALMotionService(self.core),
            "ALRobotPosture": ALRobotPostureService(self.core),
            "ALTextToSpeech": ALTextToSpeechService(self.speech),
            "ALMemory": ALMemoryService(self.core, memory, memory_lock),
            "NaomiEmulator": NaomiEmulatorService(self.core, self._body, self.speech,
                                                  self.boot_id),
        }
        _qi_bind(qi)
        url = f"tcp://{self.host}:{self.port}"
        session = qi.Session()
        try:
            session.listenStandalone(url)
            for name, obj in services.items():
                session.registerService(name, obj)
        except RuntimeError as err:
            session.close()
            self.close()
            raise FatalAdapterError(f"naoqi-emulator cannot serve on {url}: {err}") from err
        self._session = session
        endpoints = [e for e in session.endpoints() if e.startswith("tcp://")]
        self.url = endpoints[0] if endpoints else url
        return self.url

    def close(self) -> None:
        if self._session is not None:
            try:
                self._session.close()
            except RuntimeError as err:
                log.debug("closing the qi session: %s", err)
            self._session = None
        if self.speech is not None:
            self.speech.stop_all()
        if self.core is not None:
            self.core.close()
        if self._body is not None:
            self._body.stop()
            self._body = None


_BOUND: set[str] = set()


def _qi_bind(qi: Any) -> None:
    """Apply qi's decorators once: every service may be called concurrently (a blocking
    angleInterpolation must not stall getAngles), ``say`` has two overloads."""
    if _BOUND:
        return
    for cls in (ALMotionService, ALRobotPostureService, ALTextToSpeechService,
                ALMemoryService, NaomiEmulatorService):
        qi.multiThreaded()(cls)
    qi.bind(qi.Void, [qi.String], methodName="say")(ALTextToSpeechService.say1)
    qi.bind(qi.Void, [qi.String, qi.String], methodName="say")(ALTextToSpeechService.say2)
    _BOUND.add("done")


def default_body(gui: bool = False) -> Body:
    """The pybullet NAO of :mod:`adapters.robot.sim`, crouched (where a NAO boots)."""
    from adapters.robot.sim import SimNao

    sim = SimNao(gui=gui, start_posture=POSTURES["Crouch"])
    sim.start()
    return sim
