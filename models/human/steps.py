"""A step (one thing a user does), its context and the shared pieces of movement
scripts: rest pose, timing envelope, postural sway, held arms."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from models.body import FloatArray
from models.human.body import Body
from models.human.signals import _drift, _ramp
from models.human.vocabulary import (
    _DEG,
    _P,
    ALL_MOVEMENTS,
    ARM_LIMITS,
    ARM_OFFSET,
    N_POSE,
    Handedness,
)


@dataclass(frozen=True)
class Step:
    """One thing the user does: ``movement`` for ``duration_s`` seconds.

    ``speed`` scales the tempo (1 = typical), ``amplitude`` the size of the motion (1 =
    typical; contact poses — hands on hips, crossed arms, clapping contact — keep their
    contacts), ``handedness`` picks the arm of one-armed movements. ``height_m`` (if
    set) swaps in a new person of that height (tracking is lost for a moment and the
    user id changes). ``settle``: return to the rest pose at the end (else the next
    step starts from the last pose). ``style``: a seed for the movement's style
    (None: drawn from the stream's generator). ``tracked=False``: the sensor loses the
    user for the whole step (no body in the frames; the user id changes after it).
    """

    movement: str
    duration_s: float = 5.0
    speed: float = 1.0
    amplitude: float = 1.0
    handedness: Handedness = "right"
    height_m: float | None = None
    settle: bool = True
    style: int | None = None
    tracked: bool = True

    def __post_init__(self) -> None:
        if self.movement not in ALL_MOVEMENTS:
            raise ValueError(
                f"movement must be one of {list(ALL_MOVEMENTS)}, got {self.movement!r}"
            )
        if not (math.isfinite(self.duration_s) and 0.0 < self.duration_s <= 3600.0):
            raise ValueError(f"duration_s must be in (0, 3600] s, got {self.duration_s}")
        if not (math.isfinite(self.speed) and 0.2 <= self.speed <= 5.0):
            raise ValueError(f"speed must be in [0.2, 5], got {self.speed}")
        if not (math.isfinite(self.amplitude) and 0.0 <= self.amplitude <= 2.0):
            raise ValueError(f"amplitude must be in [0, 2], got {self.amplitude}")
        if self.handedness not in ("right", "left"):
            raise ValueError(f"handedness must be 'right' or 'left', got {self.handedness!r}")
        if self.height_m is not None and not 0.9 <= self.height_m <= 2.1:
            raise ValueError(f"height_m must be in [0.9, 2.1] m, got {self.height_m}")


@dataclass
class _Ctx:
    body: Body
    rest: FloatArray  # (N_POSE,) this person's rest pose
    start: FloatArray  # (N_POSE,) the pose the step starts from
    step: Step
    rng: np.random.Generator
    t: FloatArray  # (T,) seconds from the step's start

    @property
    def dom(self) -> Handedness:
        return self.step.handedness

    @property
    def other(self) -> Handedness:
        return "left" if self.step.handedness == "right" else "right"


def rest_pose(rng: np.random.Generator | None = None) -> FloatArray:
    """A relaxed standing pose (N_POSE,): arms hanging slightly away from the body,
    elbows a little bent. With ``rng``, a person-specific variant."""
    q = np.zeros(N_POSE)
    g = rng
    if g is not None:  # how this person holds themselves
        q[_P["head_pitch"]] = g.uniform(-12, 12) * _DEG
        q[_P["head_roll"]] = g.uniform(-6, 6) * _DEG
        q[_P["lean_forward"]] = g.uniform(-4, 5) * _DEG
        q[_P["lean_right"]] = g.uniform(-3, 3) * _DEG
        q[_P["knee_right"]] = g.uniform(0, 12) * _DEG
        q[_P["knee_left"]] = g.uniform(0, 12) * _DEG
    for side in ("right", "left"):
        o = ARM_OFFSET[side]
        if g is None:
            q[o : o + 4] = [9 * _DEG, 10 * _DEG, 20 * _DEG, 15 * _DEG]
        else:
            q[o : o + 4] = [
                g.uniform(3, 12) * _DEG,
                g.uniform(-15, 20) * _DEG,
                g.uniform(0, 40) * _DEG,
                g.uniform(6, 25) * _DEG,
            ]
    return q


def _u(rng: np.random.Generator, lo: float, hi: float) -> float:
    return float(rng.uniform(lo, hi))


def _scaled(rest: FloatArray, target: FloatArray, amplitude: float) -> FloatArray:
    """A key pose made smaller (amplitude < 1) or larger (> 1) about the rest pose;
    poses change less than oscillations do (a factor 0.8–1.1 for amplitudes 0.5–1.25)."""
    a = min(max(1.0 + 0.4 * (amplitude - 1.0), 0.8), 1.1)
    return rest + a * (target - rest)


def _clip_arms(q: FloatArray) -> FloatArray:
    for side in ("right", "left"):
        o = ARM_OFFSET[side]
        for k, (lo, hi) in enumerate(ARM_LIMITS):
            q[..., o + k] = np.clip(q[..., o + k], lo, hi)
    return q


def _arm_travel(a: FloatArray, b: FloatArray) -> float:
    """Largest arm-angle change (rad) between two poses (N_POSE,)."""
    idx = [ARM_OFFSET[s] + k for s in ("right", "left") for k in range(4)]
    return float(np.max(np.abs(a[idx] - b[idx])))


def _phases(c: _Ctx, reach: float = 1.0, back: float = 1.0) -> tuple[float, float, float, float]:
    """(delay, rise, fall, tail) in seconds of a step: reaction delay, reach, the
    movement, return to rest, a short still tail. ``reach``/``back``: how far the arms
    travel (rad) in and out; bigger motions take longer (a child raises both arms
    overhead in about a second), so peak hand speeds stay human (~2–3 m/s). From a
    held pose with both arms up (the T-pose start signal) the reaction is quicker."""
    sp = c.step.speed
    dur = c.step.duration_s
    delay = _u(c.rng, 0.1, 0.9) / sp
    if min(c.start[ARM_OFFSET["right"]], c.start[ARM_OFFSET["left"]]) > 60 * _DEG:
        # both arms held up (the T-pose start signal): the person is ready, the arms
        # come down as the movement begins
        delay *= 0.15
    rise = (0.4 + 0.35 * reach) * _u(c.rng, 0.9, 1.25) / sp
    fall = (0.3 + 0.3 * back) * _u(c.rng, 0.85, 1.2) / sp if c.step.settle else 0.0
    tail = _u(c.rng, 0.0, 0.6) if c.step.settle else 0.0
    hold = 0.8  # at least this much of the movement itself
    if delay + rise + fall + tail + hold > dur:  # a short step: wait less first
        spare = max(dur - rise - fall - hold, 0.0)
        k = min(spare / max(delay + tail, 1e-9), 1.0)
        delay, tail = delay * k, tail * k
    if delay + rise + fall + tail + hold > dur:  # still too short: move faster
        k = max(dur - delay - tail - hold, 0.3 * (rise + fall)) / (rise + fall)
        rise, fall = rise * k, fall * k
        if delay + rise + fall + tail > dur:
            k = dur / (delay + rise + fall + tail)
            delay, rise, fall, tail = delay * k, rise * k, fall * k, tail * k
    return delay, rise, fall, tail


def _ramps(
    c: _Ctx, phases: tuple[float, float, float, float]
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Reach-in and return ramps (each (T,), 0→1) for :func:`_phases`; the third ramp
    fades a periodic part (the wave, the claps) in once the arm has nearly arrived."""
    delay, rise, fall, tail = phases
    dur = c.step.duration_s
    a_in = _ramp(c.t, delay, rise)
    a_out = _ramp(c.t, dur - tail - fall, fall) if c.step.settle else np.zeros_like(c.t)
    a_osc = _ramp(c.t, delay + 0.6 * rise, 0.6 * rise) * (1.0 - a_out)
    return a_in, a_out, a_osc


def _envelope(
    c: _Ctx, reach: float = 1.0, back: float = 1.0
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The ramps of a step (see :func:`_phases`, :func:`_ramps`)."""
    return _ramps(c, _phases(c, reach, back))


def _compose(c: _Ctx, core: FloatArray, osc: FloatArray | None = None) -> FloatArray:
    """Blend start → core (T, N_POSE) → rest along the step's envelope; ``osc``
    (T, N_POSE), the periodic part, is added once the reach is nearly done."""
    n = len(core)
    a_in, a_out, a_osc = _envelope(
        c, _arm_travel(core[min(n - 1, n // 3)], c.start), _arm_travel(core[-1], c.rest)
    )
    q = c.start + a_in[:, None] * (core - c.start)
    if osc is not None:
        q = q + a_osc[:, None] * osc
    q = q + a_out[:, None] * (c.rest - q)
    return _clip_arms(q)


def _base(c: _Ctx, sway: float = 1.0) -> FloatArray:
    """The rest pose over time with natural postural sway (T, N_POSE)."""
    T = len(c.t)
    q = np.repeat(c.rest[None], T, axis=0)
    g, t = c.rng, c.t
    size = c.body.height_m / 1.4
    # weight shifts from foot to foot: the pelvis moves over one leg, the other knee bends
    weight = _drift(t, g, 1.0, 0.05, 0.35)
    q[:, _P["shift_right"]] += 0.012 * sway * size * weight
    q[:, _P["knee_right"]] += np.maximum(-weight, 0.0) * _u(g, 0, 6) * _DEG * sway
    q[:, _P["knee_left"]] += np.maximum(weight, 0.0) * _u(g, 0, 6) * _DEG * sway
    q[:, _P["shift_forward"]] += _drift(t, g, 0.008 * sway * size)
    q[:, _P["walk_right"]] += _drift(t, g, 0.008 * sway * size, 0.03, 0.2)
    q[:, _P["walk_forward"]] += _drift(t, g, 0.008 * sway * size, 0.03, 0.2)
    q[:, _P["turn_left"]] += _drift(t, g, 2.0 * _DEG * sway, 0.03, 0.2)
    q[:, _P["lean_forward"]] += _drift(t, g, 0.8 * _DEG * sway, 0.05, 0.4)
    q[:, _P["lean_right"]] += _drift(t, g, 0.8 * _DEG * sway, 0.05, 0.4)
    q[:, _P["twist_left"]] += _drift(t, g, 1.5 * _DEG * sway, 0.05, 0.4)
    q[:, _P["head_pitch"]] += _drift(t, g, 2.0 * _DEG * sway, 0.05, 0.4)
    q[:, _P["head_roll"]] += _drift(t, g, 1.5 * _DEG * sway, 0.05, 0.4)
    for side in ("right", "left"):
        o = ARM_OFFSET[side]
        for k, a in enumerate((2.0, 4.0, 4.0, 3.0)):
            q[:, o + k] += _drift(t, g, a * _DEG * sway, 0.1, 0.8)
    return q


def _hold_arm(
    c: _Ctx, q: FloatArray, side: Handedness, angles: FloatArray, drift_deg: float = 3.0
) -> None:
    """Hold an arm at ``angles`` with a small drift."""
    o = ARM_OFFSET[side]
    for k in range(4):
        q[:, o + k] = angles[k] + _drift(c.t, c.rng, drift_deg * _DEG, 0.1, 0.7)


