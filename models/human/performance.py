"""Whole performances as arrays: several steps in a row, or one movement from rest."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Final, Literal

import numpy as np

from models.body import FloatArray
from models.human.body import Body
from models.human.performer import Performer
from models.human.sensor import SensorNoise
from models.human.steps import Step
from models.human.vocabulary import Handedness

#: What a window may start with before the movement (see :func:`perform`).
LeadIn = Literal["tpose", "random"]
#: Time (s) a person takes to raise the arms into the T-pose (reaction and reach of
#: the ``tpose`` script at speed 1 stay under this).
_TPOSE_REACH_S: Final[float] = 2.4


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
    lead_in: LeadIn | None = None,
    lead_in_s: float = 1.0,
) -> tuple[FloatArray, FloatArray]:
    """One person doing ``movement`` for ``duration_s``, as when asked to: starting from
    rest, a reaction delay, the movement, back to rest (``settle``).

    ``lead_in`` prepends ``lead_in_s`` seconds of something else (the window then lasts
    ``lead_in_s + duration_s``): ``"tpose"``, the arms held straight out to the sides
    from the first frame (the start signal of the Kinder-Gator recordings), dropped as
    the movement begins; ``"random"``, free arm motion from rest (whatever the child was
    doing before), the movement starting from where it ended.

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
    if lead_in is None:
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
    if lead_in not in ("tpose", "random"):
        raise ValueError(f"lead_in must be 'tpose', 'random' or None, got {lead_in!r}")
    if not (math.isfinite(lead_in_s) and 0.0 < lead_in_s <= 60.0):
        raise ValueError(f"lead_in_s must be in (0, 60] s, got {lead_in_s}")
    # the T-pose is reached before the window starts: cut the raising of the arms
    cut = _TPOSE_REACH_S if lead_in == "tpose" else 0.0
    first = Step(lead_in, duration_s=cut + lead_in_s, settle=False)
    times, frames = scenario(
        [first, step],
        body,
        rate_hz=rate_hz,
        jitter_m=jitter_m,
        drift_m=drift_m,
        dropout=dropout,
        lost_tracking=lost_tracking,
        rng=rng,
        noise=noise,
    )
    k = round(cut * rate_hz)
    return times[k:] - times[k], frames[k:]


