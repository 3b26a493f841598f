"""Public fakes of the machine's interfaces (:mod:`fsm.interfaces`), for tests: real,
small implementations that record what they were asked to do. The daemon never uses
them (its collaborators are :mod:`app.machine_outputs`, :class:`app.library.MovementLibrary`
and :class:`fsm.worker.Worker`)."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from fsm.interfaces import Classification, CopyScore, Demo, Motion, Praise


class RecordingRobot:
    """A robot that records every call (``calls``: list of (method, args))."""

    def __init__(self) -> None:
        self.calls: list[tuple[str, tuple[Any, ...]]] = []
        self.commands: list[dict[str, float]] = []
        self.playing: str | None = None
        self.stiffness = 1.0

    def command(self, angles: Mapping[str, float], speed: float) -> None:
        self.commands.append(dict(angles))

    def play(self, motion_id: str, motion: Motion) -> None:
        self.calls.append(("play", (motion_id, motion)))
        self.playing = motion_id

    def stop_motion(self) -> None:
        self.calls.append(("stop_motion", ()))
        self.playing = None

    def set_arm_stiffness(self, stiffness: float) -> None:
        self.calls.append(("set_arm_stiffness", (stiffness,)))
        self.stiffness = stiffness

    def safe_posture(self) -> None:
        self.calls.append(("safe_posture", ()))

    def methods(self) -> list[str]:
        return [c[0] for c in self.calls]


class RecordingSpeech:
    """Records the line ids (and fields) the robot was asked to say."""

    def __init__(self) -> None:
        self.lines: list[tuple[str, dict[str, Any]]] = []

    def say(self, line_id: str, **fields: Any) -> str:
        self.lines.append((line_id, fields))
        return line_id

    def ids(self) -> list[str]:
        return [i for i, _ in self.lines]


class RecordingEmitter:
    """Records published state changes and events."""

    def __init__(self) -> None:
        self.states: list[tuple[str, str, str]] = []
        self.events: list[dict[str, Any]] = []

    def state_changed(self, state: str, previous: str, trigger: str) -> None:
        self.states.append((state, previous, trigger))

    def event(self, kind: str, **fields: Any) -> None:
        self.events.append({"kind": kind, **fields})

    def kinds(self) -> list[str]:
        return [e["kind"] for e in self.events]

    def path(self) -> list[str]:
        return [s for s, _, _ in self.states]


class FinishedJob:
    """A job that has already run (it cannot be cancelled any more)."""

    def cancel(self) -> bool:
        return False


class HeldJob:
    """A job of :class:`HeldBackground`, waiting until the test runs it."""

    def __init__(
        self, work: Callable[[], Any], done: Callable[[Any, BaseException | None], None]
    ) -> None:
        self.work = work
        self.done = done
        self.cancelled = False
        self.ran = False

    def cancel(self) -> bool:
        if not self.ran:
            self.cancelled = True
        return self.cancelled

    def run(self) -> None:
        if self.cancelled or self.ran:
            return
        self.ran = True
        try:
            result = self.work()
        except Exception as err:
            self.done(None, err)
        else:
            self.done(result, None)


class InlineBackground:
    """Runs work at once on the caller's thread (deterministic tests)."""

    def submit(
        self, work: Callable[[], Any], done: Callable[[Any, BaseException | None], None]
    ) -> FinishedJob:
        try:
            result = work()
        except Exception as err:
            done(None, err)
        else:
            done(result, None)
        return FinishedJob()


class HeldBackground:
    """Holds every job until the test runs it (:meth:`run_all`): slow or hung work."""

    def __init__(self) -> None:
        self.jobs: list[HeldJob] = []

    def submit(
        self, work: Callable[[], Any], done: Callable[[Any, BaseException | None], None]
    ) -> HeldJob:
        job = HeldJob(work, done)
        self.jobs.append(job)
        return job

    @property
    def pending(self) -> list[HeldJob]:
        return [j for j in self.jobs if not (j.ran or j.cancelled)]

    def run_all(self) -> None:
        for job in self.pending:
            job.run()


@dataclass
class ScriptedLibrary:
    """A library whose answers are scripted: ``answer`` decides each classification."""

    known: dict[str, Motion] = field(default_factory=dict)
    answer: Callable[[NDArray[np.float64]], Classification] | None = None
    learned: list[tuple[str, list[Demo]]] = field(default_factory=list)
    adapted: list[tuple[str, int]] = field(default_factory=list)
    fail_learning: bool = False

    def names(self) -> list[str]:
        return sorted(self.known)

    def classify(self, frames: NDArray[np.float64], times: NDArray[np.float64]) -> Classification:
        if self.answer is not None:
            return self.answer(frames)
        return Classification(None, None, 0.0)

    def learn(self, demos: Sequence[Demo], name: str | None) -> str:
        if self.fail_learning:
            raise RuntimeError("scripted learning failure")
        final = name or f"movement_{len(self.known) + 1}"
        self.known[final] = simple_motion()
        self.learned.append((final, list(demos)))
        return final

    def rename(self, old: str, new: str) -> str:
        self.known[new] = self.known.pop(old)
        return new

    def motion(self, name: str) -> Motion | None:
        return self.known.get(name)

    def adapt(self, name: str, frames: NDArray[np.float64], times: NDArray[np.float64]) -> None:
        """Records (name, number of frames)."""
        if len(frames) != len(times):
            raise ValueError(f"frames ({len(frames)}) and times ({len(times)}) differ")
        self.adapted.append((name, len(frames)))


def simple_motion(duration: float = 1.0) -> Motion:
    """A one-joint trajectory of ``duration`` seconds."""
    times = tuple(float(t) for t in np.linspace(duration / 10, duration, 10))
    return Motion(("RShoulderPitch",), times, tuple((1.0 - 0.5 * t / duration,) for t in times))


@dataclass
class ScriptedScorer:
    """A copy-me scorer whose scores are scripted: ``scores`` are handed out in turn
    (the last one repeats); ``scored`` records (movement, number of frames)."""

    movements: list[str] = field(default_factory=lambda: ["airplane", "goodbye"])
    scores: list[float] = field(default_factory=lambda: [80.0])
    scored: list[tuple[str, int]] = field(default_factory=list)
    fail: bool = False

    def playable(self) -> list[str]:
        return list(self.movements)

    def score(
        self, movement: str, frames: NDArray[np.float64], times: NDArray[np.float64]
    ) -> CopyScore:
        if self.fail:
            raise ValueError("scripted scoring failure")
        value = self.scores[min(len(self.scored), len(self.scores) - 1)]
        self.scored.append((movement, len(frames)))
        praise: Praise = "great" if value >= 59 else "good" if value >= 46 else "try"
        return CopyScore(value, praise)
