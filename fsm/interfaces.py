"""What the interaction machine needs from the rest of the system, and the values it
exchanges with it.

The machine never touches Zenoh, a robot SDK or a concrete adapter. It is handed
objects satisfying these Protocols: in the daemon, :mod:`app.machine_outputs` (robot
commands, robot lines, state changes and events, all published as contract messages
on the bus), :class:`app.library.MovementLibrary` (the store and the models) and
:class:`fsm.worker.Worker` (slow work off the machine's thread); in tests, the public
fakes of :mod:`fsm.fakes`. Nothing here is an adapter: adapters only see the bus.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal, Protocol, get_args

import numpy as np
from numpy.typing import NDArray

Space = Literal["body", "joint"]
#: What a classification answers: sure (``known``), plausible (``ask``: "Is it …?"),
#: or not one of the known movements (``unknown``).
Decision = Literal["known", "ask", "unknown"]
DECISIONS: tuple[str, ...] = get_args(Decision)


@dataclass(frozen=True)
class Demo:
    """One demonstration: ``values`` (T, 15, 3) skeleton frames (``space="body"``) or
    (T, len(columns)) joint angles (``space="joint"``), sampled at ``times`` (T,)."""

    space: Space
    times: NDArray[np.float64]
    values: NDArray[np.float64]
    columns: tuple[str, ...] = ()

    @property
    def duration(self) -> float:
        return float(self.times[-1] - self.times[0]) if len(self.times) > 1 else 0.0


@dataclass(frozen=True)
class Classification:
    """The answer for one window.

    ``movement``: the movement recognised (None when not sure of one); ``best``: the
    closest known movement anyway; ``confidence`` ∈ [0, 1]; ``decision``: ``known``
    (say it and reproduce it), ``ask`` (ask whether it is :attr:`candidate`) or
    ``unknown`` (ask to be taught). Without ``decision``, it follows ``movement``
    (``known`` when there is one, else ``unknown``), so two-way answers stay valid.
    Raises ``ValueError`` for a decision that contradicts the names (``known`` without
    ``movement``, ``ask`` without a candidate, ``unknown`` with ``movement``).
    """

    movement: str | None
    best: str | None
    confidence: float
    decision: Decision | None = None

    def __post_init__(self) -> None:
        decision = self.decision
        if decision is None:
            object.__setattr__(self, "decision", "known" if self.movement else "unknown")
        elif decision not in DECISIONS:
            raise ValueError(f"decision must be one of {list(DECISIONS)}, got {decision!r}")
        elif decision == "known" and not self.movement:
            raise ValueError("decision 'known' needs the movement recognised")
        elif decision == "ask" and not (self.movement or self.best):
            raise ValueError("decision 'ask' needs a movement to ask about (movement or best)")
        elif decision == "unknown" and self.movement:
            raise ValueError(f"decision 'unknown' contradicts movement {self.movement!r}")

    @property
    def candidate(self) -> str | None:
        """The movement to say or ask about: ``movement``, else ``best``."""
        return self.movement or self.best


@dataclass(frozen=True)
class Motion:
    """A reproduction for the robot: ``angles`` (T, len(names)) at ``times`` (T,)."""

    names: tuple[str, ...]
    times: tuple[float, ...]
    angles: tuple[tuple[float, ...], ...]

    @property
    def duration(self) -> float:
        return self.times[-1] if self.times else 0.0


class Library(Protocol):
    """Known movements: recognition, learning, reproduction (store + models)."""

    def names(self) -> list[str]: ...

    def classify(self, frames: NDArray[np.float64], times: NDArray[np.float64]) -> Classification:
        """Classify one window (T, 15, 3)."""

    def learn(self, demos: Sequence[Demo], name: str | None) -> str:
        """Generalise ``demos`` into a signature, store it (committed before returning)
        under ``name`` (or a default name), make it recognisable; return the name.
        Runs on a worker thread; raises on failure. Making it recognisable may go on
        after the return (the movement can be reproduced meanwhile); :meth:`classify`
        and :meth:`rename` then wait for it."""

    def rename(self, old: str, new: str) -> str:
        """Rename a movement (store and classifier); return the normalised new name."""

    def motion(self, name: str) -> Motion | None:
        """The robot trajectory reproducing ``name`` (None if unknown)."""

    def adapt(self, name: str, frames: NDArray[np.float64], times: NDArray[np.float64]) -> None:
        """The window ``frames`` (T, 15, 3) at ``times`` (T,) was confirmed to be
        ``name`` by the person performing it: adapt recognition to them. Runs on a
        worker thread; raises on failure (the answer stands, nothing else changes)."""


class Robot(Protocol):
    """Commands to the robot (every one goes through the safety governor)."""

    def command(self, angles: Mapping[str, float], speed: float) -> None:
        """Stream a target pose (imitation)."""

    def play(self, motion_id: str, motion: Motion) -> None:
        """Start a timed trajectory; completion comes back as ``motion_done``."""

    def stop_motion(self) -> None:
        """Cut the current trajectory and hold the pose."""

    def set_arm_stiffness(self, stiffness: float) -> None:
        """0 = arms free to be moved by hand (kinesthetic teaching), 1 = held."""

    def safe_posture(self) -> None:
        """Go (slowly) to the neutral standing posture."""


class Speech(Protocol):
    def say(self, line_id: str, **fields: Any) -> str:
        """Speak the robot line ``line_id`` (text from the per-language files); return
        the text said."""


Praise = Literal["great", "good", "try"]


@dataclass(frozen=True)
class CopyScore:
    """How well a copy followed a movement: ``score`` 0–100 (higher is closer), what
    to say (``praise``: ``great``, ``good`` or ``try``) and whether the copy matched
    as a mirror image (``mirrored``: the child used the other arm)."""

    score: float
    praise: Praise
    mirrored: bool = False


class Scorer(Protocol):
    """Scores copies for the copy-me game (:mod:`models.copying` in the daemon)."""

    def playable(self) -> list[str]:
        """The movements the game may show (known, reproducible and scorable)."""

    def score(
        self, movement: str, frames: NDArray[np.float64], times: NDArray[np.float64]
    ) -> CopyScore:
        """Score the copy ``frames`` (T, 15, 3) at ``times`` (T,) of ``movement``.
        Runs on a worker thread; raises ``ValueError`` for a copy it cannot score."""


class Emitter(Protocol):
    """What the machine reports to the world (``fsm/state`` and ``events``)."""

    def state_changed(self, state: str, previous: str, trigger: str) -> None: ...

    def event(self, kind: str, **fields: Any) -> None: ...


class Job(Protocol):
    """One piece of submitted work."""

    def cancel(self) -> bool:
        """Make sure the work never starts; False if it has started (or finished)."""


class Background(Protocol):
    """Runs slow work (classification, learning, adaptation) off the machine's thread.

    ``done(result, error)`` is called once the work has run, with its result or the
    exception it raised, on the worker's thread (the machine posts it back to its own
    queue); never for a job cancelled before it started.
    """

    def submit(
        self, work: Callable[[], Any], done: Callable[[Any, BaseException | None], None]
    ) -> Job: ...


@dataclass(frozen=True)
class Options:
    """The machine's settings (built by the app from the ``fsm:`` config section)."""

    record_seconds: float = 5.0
    demos_to_learn: int = 3
    require_calibration: bool = False
    calibration_seconds: float = 1.0
    user_lost_seconds: float = 1.5
    query_window_as_demo: bool = False
    time_scale: float = 1.0
    kinesthetic_hz: float = 10.0
    imitation_speed: float = 0.3
    mirror: bool = True
    min_demo_seconds: float = 0.5
    min_window_frames: int = 10
    #: Compare each demonstration with the lesson's earlier ones and ask for another
    #: when it shows a different movement (:mod:`models.agreement`).
    check_agreement: bool = True
    #: The copy-me game: movements per round, seconds the child has to copy each one.
    game_movements: int = 5
    game_copy_seconds: float = 6.0
    timeouts: Mapping[str, float] = field(
        default_factory=lambda: {
            "listen": 30.0,
            "record_demo": 20.0,
            "kinesthetic": 60.0,
            "classify": 10.0,
            "learn": 30.0,
            "reproduce": 60.0,
            "confirm": 15.0,
            "name": 8.0,
            "game_score": 10.0,
        }
    )

    def wait(self, seconds: float) -> float:
        """Wall-clock seconds of a wait of ``seconds`` under the time scale."""
        return seconds * self.time_scale
