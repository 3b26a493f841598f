"""The copy-me game's scorer: the daemon's :class:`fsm.interfaces.Scorer`.

The game shows movements of the library that were taught with a skeleton (built-in or
demonstrated; a movement taught by moving the robot's arms has no body to copy) — all of
them, or the ones listed in ``game.movements`` — and scores each copy against the
movement's body-space signature with :func:`models.copying.copy_score` (the measure, its
plain-words meaning and how its praise thresholds were chosen are in that module and in
``docs/therapist-measures.md``).
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from app.store import Store
from fsm.interfaces import CopyScore
from models import copying
from models.body import N_JOINTS

log = logging.getLogger(__name__)


class SignatureScorer:
    """Scores copies against stored signatures. ``names()`` lists the library's
    movements (the daemon passes :meth:`app.library.MovementLibrary.names`);
    ``only``: the movements the game may show (empty: every body-space one)."""

    def __init__(
        self, store: Store, names: Callable[[], list[str]], only: Sequence[str] = ()
    ) -> None:
        self.store = store
        self.names = names
        self.only = tuple(only)
        self._lock = threading.Lock()
        #: movement → (created, arm directions of its signature)
        self._refs: dict[str, tuple[float, NDArray[np.float64]]] = {}

    def playable(self) -> list[str]:
        """Body-space movements of the library (in ``only`` when it is given)."""
        known = self.names()
        wanted = [n for n in (self.only or known) if n in known]
        if not wanted:
            return []
        spaces = {s.name: s.space for s in self.store.summaries()}
        return [n for n in wanted if spaces.get(n) == "body"]

    def reference(self, movement: str) -> NDArray[np.float64]:
        """The signature of ``movement`` as skeleton frames (T, 15, 3), torso at the
        origin. Raises ``ValueError`` for a movement without a body-space signature."""
        stored = self.store.get(movement)
        if stored is None:
            raise ValueError(f"no movement named {movement!r}")
        if stored.space != "body":
            raise ValueError(f"movement {movement!r} was taught by touch: no body to copy")
        traj = np.asarray(stored.signature["trajectory"], dtype=np.float64)
        return traj.reshape(len(traj), N_JOINTS, 3)

    def _directions(self, movement: str) -> NDArray[np.float64]:
        summary = next((s for s in self.store.summaries() if s.name == movement), None)
        created = summary.created if summary is not None else -1.0
        with self._lock:
            cached = self._refs.get(movement)
        if cached is not None and cached[0] == created:
            return cached[1]
        feats = copying.arm_directions(self.reference(movement))
        with self._lock:
            self._refs[movement] = (created, feats)
        return feats

    def score(
        self, movement: str, frames: NDArray[np.float64], times: NDArray[np.float64]
    ) -> CopyScore:
        """Score the copy ``frames`` (T, 15, 3) of ``movement`` (see the module)."""
        ref = self._directions(movement)
        result = score_against(frames, ref)
        log.info("copy of %r: score %.1f (d = %.2f%s)", movement, result.score,
                 result.dissimilarity, ", mirrored" if result.mirrored else "")
        return CopyScore(result.score, copying.praise(result.score), result.mirrored)


def score_against(frames: Any, reference_directions: NDArray[np.float64]) -> copying.CopyResult:
    """:func:`models.copying.copy_score` with the reference's features precomputed."""
    x = copying.arm_directions(np.asarray(frames, dtype=np.float64))
    d = copying.direction_dissimilarity(x, reference_directions)
    d_m = copying.direction_dissimilarity(copying.mirror_directions(x), reference_directions)
    if d_m < d:
        return copying.CopyResult(copying.score_of(d_m), d_m, True)
    return copying.CopyResult(copying.score_of(d), d, False)
