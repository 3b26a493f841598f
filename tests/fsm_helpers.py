"""Helpers for driving the interaction machine on its public fakes."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from fsm.commands import parse
from fsm.fakes import (
    InlineBackground,
    RecordingEmitter,
    RecordingRobot,
    RecordingSpeech,
    ScriptedLibrary,
)
from fsm.interfaces import Classification, Decision, Options
from fsm.machine import Frame, Heard, Interaction, RobotAngles
from models.nao import KINESTHETIC_JOINTS
from tests import transitions_seen


class ManualClock:
    def __init__(self) -> None:
        self.now = 100.0

    def __call__(self) -> float:
        return self.now


def standing(phase: float = 0.0, z: float = 2.2) -> dict[str, tuple[float, float, float]]:
    """A standing adult facing the sensor (contract space: x to the sensor's left = the
    user's right, y up, z toward the user); the right hand waves with ``phase``."""
    wave = 0.15 * math.sin(phase)
    j = {
        "head": (0.0, 0.65, z),
        "neck": (0.0, 0.45, z),
        "torso": (0.0, 0.2, z),
        "left_shoulder": (-0.18, 0.42, z),
        "left_elbow": (-0.22, 0.15, z),
        "left_hand": (-0.24, -0.1, z),
        "right_shoulder": (0.18, 0.42, z),
        "right_elbow": (0.35, 0.55, z),
        "right_hand": (0.35 + wave, 0.85, z - 0.05),
        "left_hip": (-0.1, -0.05, z),
        "left_knee": (-0.1, -0.5, z),
        "left_foot": (-0.1, -0.95, z),
        "right_hip": (0.1, -0.05, z),
        "right_knee": (0.1, -0.5, z),
        "right_foot": (0.1, -0.95, z),
    }
    return j


@dataclass
class Rig:
    machine: Interaction
    robot: RecordingRobot
    speech: RecordingSpeech
    emitter: RecordingEmitter
    library: ScriptedLibrary
    clock: ManualClock
    t: float = 0.0
    sent: int = 0
    log: list[str] = field(default_factory=list)

    @property
    def state(self) -> str:
        return self.machine.state

    def frames(self, seconds: float, rate: float = 30.0) -> None:
        """Feed ``seconds`` of a waving user at ``rate`` (clock advances with them)."""
        n = max(1, round(seconds * rate))
        for _ in range(n):
            self.t += 1.0 / rate
            self.clock.now += 1.0 / rate
            self.machine.post(Frame(self.t, standing(self.t * 6.0), self.clock.now))
            self.machine.drain()
            self.sent += 1

    def wait(self, seconds: float, step: float = 0.05) -> None:
        """Let wall time pass without frames."""
        end = self.clock.now + seconds
        while self.clock.now < end:
            self.clock.now = min(end, self.clock.now + step)
            self.machine.drain()

    def hear(self, text: str) -> None:
        self.machine.post(Heard(text, parse(text)))
        self.machine.drain()

    def robot_angles(self, seconds: float, rate: float = 50.0) -> None:
        n = max(1, round(seconds * rate))
        for i in range(n):
            self.clock.now += 1.0 / rate
            angles = {name: 0.1 * math.sin(i / 10.0) for name in KINESTHETIC_JOINTS}
            angles["LElbowRoll"] = -0.5
            angles["RElbowRoll"] = 0.5
            self.machine.post(RobotAngles(angles, self.clock.now))
            self.machine.drain()


def rig(scorer: Any = None, **options: Any) -> Rig:
    """The machine on its fakes with ``options`` (and a copy-me ``scorer``, e.g.
    :class:`fsm.fakes.ScriptedScorer`). The agreement check of demonstrations is off
    unless asked for (``check_agreement=True``): this user waves one hand in a pure
    sine, and the check has its own tests with synthetic people."""
    import random

    options.setdefault("check_agreement", False)
    clock = ManualClock()
    robot = RecordingRobot()
    speech = RecordingSpeech()
    emitter = RecordingEmitter()
    library = ScriptedLibrary()
    opts = Options(**options)
    machine = Interaction(
        options=opts,
        library=library,
        robot=robot,
        speech=speech,
        emitter=emitter,
        background=InlineBackground(),
        clock=clock,
        scorer=scorer,
        rng=random.Random(0),
    )
    transitions_seen.register(emitter, lambda e: [(p, t, s) for s, p, t in e.states])
    return Rig(machine, robot, speech, emitter, library, clock)


def answer(
    movement: str | None,
    best: str | None = None,
    confidence: float = 0.9,
    decision: Decision | None = None,
) -> Any:
    """A scripted classification (``decision`` defaults from ``movement``)."""

    def decide(frames: np.ndarray[Any, Any]) -> Classification:
        return Classification(movement, best or movement, confidence, decision)

    return decide
