"""Whether the robot is speaking, so that the recogniser does not hear itself."""

from __future__ import annotations

import logging
import math
import threading
import time
from collections.abc import Callable
from typing import Final, Literal

from adapters.messages import Speaking

log = logging.getLogger(__name__)

GuardState = Literal["open", "tail", "speaking"]
OPEN: Final = "open"
TAIL: Final = "tail"
SPEAKING: Final = "speaking"


class SpeakingGuard:
    """The robot's speech as the recogniser must treat it, from ``speech/speaking``.

    :meth:`state` is ``"speaking"`` while a ``Speaking(active=True)`` has no matching
    stop (the audio is dropped), ``"tail"`` for ``tail_s`` after the last stop (the
    audio is kept as pre-roll but opens no utterance: the robot's voice may still
    echo), ``"open"`` otherwise. A start without a stop ends after ``max_s``.
    Thread-safe: :meth:`on_speaking` runs on a bus thread.
    """

    def __init__(self, tail_s: float, max_s: float, clock: Callable[[], float] = time.monotonic):
        self.tail_s = tail_s
        self.max_s = max_s
        self.clock = clock
        self._lock = threading.Lock()
        self._active: dict[str, float] = {}
        self._until = -math.inf

    def on_speaking(self, msg: Speaking) -> None:
        now = self.clock()
        with self._lock:
            if msg.active:
                self._active[msg.id] = now
            else:
                self._active.pop(msg.id, None)
                self._until = max(self._until, now + self.tail_s)

    def state(self) -> GuardState:
        now = self.clock()
        with self._lock:
            for sid, started in list(self._active.items()):
                if now - started > self.max_s:
                    log.warning("speech %r began %.0f s ago, never ended", sid, now - started)
                    del self._active[sid]
                    self._until = max(self._until, now + self.tail_s)
            if self._active:
                return SPEAKING
            return TAIL if now < self._until else OPEN

    def muted(self) -> bool:
        """Whether the audio must not open an utterance now (speaking or its tail)."""
        return self.state() != OPEN
