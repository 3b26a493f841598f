"""Many varied synthetic performances, for training classifiers."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from models.body import FloatArray
from models.human.body import Body
from models.human.performance import LeadIn, _as_rng, perform
from models.human.sensor import SensorProfile
from models.human.vocabulary import ALL_MOVEMENTS, LIBRARY_MOVEMENTS, Handedness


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
    lead_in: tuple[float, float] | None = None,
    tpose_s: tuple[float, float] = (0.02, 0.8),
    free_s: tuple[float, float] = (0.5, 1.5),
    sensor: SensorProfile | None = None,
    label: str | None = None,
) -> tuple[list[FloatArray], list[str]]:
    """Many varied performances for training a classifier: each of ``movements``
    ``n_per_movement`` times by a random person (:meth:`Body.random`) at a random
    speed, amplitude, handedness (``left_handed`` = share of left-handed), sensor
    jitter and dropout. Returns (windows (T_i, 15, 3), labels).

    ``lead_in = (p_tpose, p_free)``: with probability ``p_tpose`` a window starts with
    the arms held out in a T-pose for ``tpose_s`` seconds (the Kinder-Gator start
    signal; then the arms drop and the movement begins), with probability ``p_free``
    with ``free_s`` seconds of free arm motion (:func:`perform`'s ``lead_in``). The
    lead-in is part of the window's duration (drawn from ``duration_s``) and takes at
    most 40 % of it. None (default): no lead-in, the windows of earlier versions.

    ``sensor``: a :class:`~models.human.sensor.SensorProfile` whose draw is each
    window's whole sensor model (the ``jitter_m``, ``drift_m`` and ``dropout`` ranges
    are still drawn, so that the rest of the windows stay the same, but not used).
    ``label``: a format string for the labels, ``{}`` standing for the movement (e.g.
    ``"~{}"`` for background classes; default: the movement itself).
    """
    if n_per_movement < 1:
        raise ValueError(f"n_per_movement must be >= 1, got {n_per_movement}")
    if lead_in is not None:
        p_t, p_f = lead_in
        if not (0.0 <= p_t <= 1.0 and 0.0 <= p_f <= 1.0 and p_t + p_f <= 1.0 + 1e-12):
            raise ValueError(
                f"lead_in must be (p_tpose, p_free), probabilities summing to <= 1, got {lead_in}"
            )
        for name, (lo, hi) in (("tpose_s", tpose_s), ("free_s", free_s)):
            if not 0.0 < lo <= hi:
                raise ValueError(f"{name} must be (lo, hi) with 0 < lo <= hi, got {(lo, hi)}")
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
            # drawn in this order (windows of earlier versions stay the same)
            duration = float(g.uniform(*duration_s))
            sp = float(g.uniform(*speed))
            amp = float(g.uniform(*amplitude))
            hand: Handedness = "left" if g.random() < left_handed else "right"
            jit = float(g.uniform(*jitter_m))
            dri = float(g.uniform(*drift_m))
            drop = float(g.uniform(*dropout))
            lead: LeadIn | None = None
            lead_s = 1.0
            if lead_in is not None:
                r = g.random()
                if r < lead_in[0]:
                    lead, lead_s = "tpose", float(g.uniform(*tpose_s))
                elif r < lead_in[0] + lead_in[1]:
                    lead, lead_s = "random", float(g.uniform(*free_s))
                if lead is not None:
                    lead_s = min(lead_s, 0.4 * duration)
                    duration -= lead_s
            _, frames = perform(
                mv,
                body,
                duration_s=duration,
                rate_hz=rate_hz,
                speed=sp,
                amplitude=amp,
                handedness=hand,
                jitter_m=jit,
                drift_m=dri,
                dropout=drop,
                rng=g,
                lead_in=lead,
                lead_in_s=lead_s,
                noise=None if sensor is None else sensor.draw(g),
            )
            windows.append(frames)
            labels.append(mv if label is None else label.format(mv))
    return windows, labels
