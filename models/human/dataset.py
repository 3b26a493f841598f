"""Many varied synthetic performances, for training classifiers."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from models.body import FloatArray
from models.human.body import Body
from models.human.performance import _as_rng, perform
from models.human.vocabulary import ALL_MOVEMENTS, LIBRARY_MOVEMENTS


def synthetic_dataset(
    movements: Sequence[str] = LIBRARY_MOVEMENTS,
    n_per_movement: int = 30,
    *,
    rng: np.random.Generator | int = 0,
    height_range: tuple[float, float] = (1.05, 1.85),
    duration_s: tuple[float, float] = (4.0, 6.5),
    speed: tuple[float, float] = (0.7, 1.4),
    amplitude: tuple[float, float] = (0.75, 1.15),
    left_handed: float = 0.25,
    jitter_m: tuple[float, float] = (0.002, 0.012),
    drift_m: tuple[float, float] = (0.004, 0.02),
    dropout: tuple[float, float] = (0.0, 0.02),
    rate_hz: float = 30.0,
    placement: bool = True,
) -> tuple[list[FloatArray], list[str]]:
    """Many varied performances for training a classifier: each of ``movements``
    ``n_per_movement`` times by a random person (:meth:`Body.random`) at a random
    speed, amplitude, handedness (``left_handed`` = share of left-handed), sensor
    jitter and dropout. Returns (windows (T_i, 15, 3), labels)."""
    if n_per_movement < 1:
        raise ValueError(f"n_per_movement must be >= 1, got {n_per_movement}")
    g = _as_rng(rng)
    windows: list[FloatArray] = []
    labels: list[str] = []
    for mv in movements:
        if mv not in ALL_MOVEMENTS:
            raise ValueError(
                f"movements has unknown movement {mv!r}; expected names from {list(ALL_MOVEMENTS)}"
            )
        for _ in range(n_per_movement):
            body = Body.random(g, height_range, placement=placement)
            _, frames = perform(
                mv,
                body,
                duration_s=float(g.uniform(*duration_s)),
                rate_hz=rate_hz,
                speed=float(g.uniform(*speed)),
                amplitude=float(g.uniform(*amplitude)),
                handedness="left" if g.random() < left_handed else "right",
                jitter_m=float(g.uniform(*jitter_m)),
                drift_m=float(g.uniform(*drift_m)),
                dropout=float(g.uniform(*dropout)),
                rng=g,
            )
            windows.append(frames)
            labels.append(mv)
    return windows, labels
