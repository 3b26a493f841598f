"""Whole performances as arrays: several steps in a row, or one movement from rest."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from models.body import FloatArray
from models.human.body import Body
from models.human.performer import Performer
from models.human.sensor import SensorNoise
from models.human.steps import Step
from models.human.vocabulary import Handedness


def _as_rng(rng: np.random.Generator | int | None) -> np.random.Generator:
    return np.random.default_rng(rng)


def scenario(
    steps: Sequence[Step],
    body: Body | None = None,
    *,
    rate_hz: float = 30.0,
    jitter_m: float = 0.005,
    drift_m: float = 0.012,
    dropout: float = 0.0,
    lost_tracking: float = 0.0,
    rng: np.random.Generator | int | None = 0,
    noise: SensorNoise | None = None,
) -> tuple[FloatArray, FloatArray]:
    """Several steps one after the other, smoothly joined.

    Returns ``(times (T,), frames (T, 15, 3))`` float64, T = Σ round(duration·rate);
    NaN for dropped joints and during lost tracking. ``body`` defaults to a 1.2 m child
    2.2 m in front of the sensor. ``noise``, when given, is the whole sensor model
    (then ``jitter_m``, ``drift_m``, ``dropout`` and ``lost_tracking`` are ignored).
    """
    if not steps:
        raise ValueError("steps is empty (expected at least one Step)")
    b = body if body is not None else Body.from_height(1.2)
    p = Performer(
        b,
        rate_hz=rate_hz,
        noise=noise
        if noise is not None
        else SensorNoise(
            jitter_m=jitter_m, drift_m=drift_m, dropout=dropout, lost_tracking=lost_tracking
        ),
        rng=_as_rng(rng),
    )
    p.set_steps(steps)
    n = sum(max(1, round(s.duration_s * rate_hz)) for s in steps)
    chunk = p.next(n)
    return chunk.times, chunk.frames


def perform(
    movement: str,
    body: Body | None = None,
    *,
    duration_s: float = 5.0,
    rate_hz: float = 30.0,
    speed: float = 1.0,
    amplitude: float = 1.0,
    handedness: Handedness = "right",
    settle: bool = True,
    style: int | None = None,
    jitter_m: float = 0.005,
    drift_m: float = 0.012,
    dropout: float = 0.0,
    lost_tracking: float = 0.0,
    rng: np.random.Generator | int | None = 0,
    noise: SensorNoise | None = None,
) -> tuple[FloatArray, FloatArray]:
    """One person doing ``movement`` for ``duration_s``, as when asked to: starting from
    rest, a reaction delay, the movement, back to rest (``settle``).

    Returns ``(times (T,), frames (T, 15, 3))`` float64 (T = round(duration·rate)), NaN
    for dropped joints. ``jitter_m``/``drift_m``/``dropout``/``lost_tracking``: see
    :class:`SensorNoise` (all 0: the noise-free motion), or ``noise`` the whole sensor
    model. ``rng`` (Generator or seed)
    makes it reproducible; the style (how high, how fast, which variant, the timing)
    is drawn from it unless ``style`` (a seed) fixes it — the same person repeating a
    movement: same style, give each repetition its own ``rng`` (sensor noise) and a
    slightly different ``speed``/``amplitude``.
    """
    step = Step(
        movement,
        duration_s=duration_s,
        speed=speed,
        amplitude=amplitude,
        handedness=handedness,
        settle=settle,
        style=style,
    )
    return scenario(
        [step],
        body,
        rate_hz=rate_hz,
        jitter_m=jitter_m,
        drift_m=drift_m,
        dropout=dropout,
        lost_tracking=lost_tracking,
        rng=rng,
        noise=noise,
    )


