"""Movement scripts outside the library: movements a child may do that the robot was
never taught, and free arm motion."""

from __future__ import annotations

import math

import numpy as np

from models.body import FloatArray
from models.human.kinematics import arm_ik
from models.human.signals import _ramp, min_jerk
from models.human.steps import (
    _base,
    _clip_arms,
    _compose,
    _Ctx,
    _envelope,
    _hold_arm,
    _phases,
    _ramps,
    _u,
)
from models.human.vocabulary import _DEG, _P, ARM_OFFSET


def _mv_punch(c: _Ctx) -> FloatArray:
    """Forward punches, the arms taking turns from a guard in front of the chest."""
    g, b, amp, sp = c.rng, c.body, c.step.amplitude, c.step.speed
    h = b.height_m
    q = _base(c, 0.7)
    osc = np.zeros_like(q)
    f = min(_u(g, 0.6, 1.3) * sp, 2.5)  # punches per second, per arm
    snap = _u(g, 2.0, 4.0)
    for i, side in enumerate((c.dom, c.other)):
        o = ARM_OFFSET[side]
        guard = arm_ik(
            [-_u(g, 0.1, 0.3) * b.shoulder_width, -_u(g, 0.05, 0.14) * h, _u(g, 0.08, 0.14) * h],
            b.upper_arm,
            b.forearm,
            elbow_dir=[0.5, -1.0, 0.0],
        )
        hit = np.array(
            [
                _u(g, 75, 100) * _DEG,
                _u(g, 70, 100) * _DEG,
                _u(g, -20, 20) * _DEG,
                _u(g, 3, 20) * _DEG,
            ]
        )
        _hold_arm(c, q, side, guard, 1.5)
        pulse = ((1 + np.sin(2 * math.pi * f * c.t + i * math.pi)) / 2) ** snap
        osc[:, o : o + 4] = min(max(amp, 0.3), 1.2) * (hit - guard)[None] * pulse[:, None]
        osc[:, _P["twist_left"]] += (1 if side == "right" else -1) * _u(g, 3, 12) * _DEG * pulse
    return _compose(c, q, osc)


def _mv_arm_circles(c: _Ctx) -> FloatArray:
    """Both arms out to the sides drawing circles."""
    g, amp, sp = c.rng, c.step.amplitude, c.step.speed
    q = _base(c, 0.6)
    osc = np.zeros_like(q)
    f = min(_u(g, 0.5, 1.2) * sp, 2.0)
    radius = _u(g, 15, 35) * _DEG * min(max(amp, 0.3), 1.3)
    direction = g.choice([-1.0, 1.0])
    ph = 2 * math.pi * f * c.t
    for side in ("right", "left"):
        o = ARM_OFFSET[side]
        arm = np.array(
            [_u(g, 80, 100) * _DEG, _u(g, 0, 20) * _DEG, _u(g, -20, 10) * _DEG, _u(g, 0, 15) * _DEG]
        )
        _hold_arm(c, q, side, arm, 1.5)
        osc[:, o] = radius * np.sin(ph)
        osc[:, o + 1] = direction * radius * np.cos(ph)
    return _compose(c, q, osc)


def _mv_swim(c: _Ctx) -> FloatArray:
    """Front-crawl strokes: each arm circles up in front, over the top and down the
    side, in turn.

    The raising plane switches between forward (going up) and side-behind (coming
    down) only where it does not matter — arm straight down or straight up — and the
    strokes start and end with the arms hanging, so no blend crosses a switch."""
    g, sp = c.rng, c.step.speed
    q = _base(c, 0.7)
    phases = _phases(c, 0.4, 0.4)
    delay, rise, fall, tail = phases
    t_start, t_end = delay + rise, c.step.duration_s - tail - fall
    f = min(_u(g, 0.3, 0.7) * sp, 0.9)  # strokes per second, per arm
    bend = _u(g, 10, 40) * _DEG
    rot = _u(g, -10, 20) * _DEG
    tilt = _u(g, -10, 10) * _DEG
    back = _u(g, -40, -10) * _DEG  # coming down the side, a little behind (not up the back)
    for i, side in enumerate((c.dom, c.other)):
        o = ARM_OFFSET[side]
        lag = i / (2 * f)  # the other arm half a stroke later
        strokes = max(math.floor((t_end - t_start - lag) * f), 0)
        alpha = 2 * math.pi * f * np.clip(c.t - t_start - lag, 0.0, strokes / f)
        stroke = np.zeros((len(c.t), 4))
        stroke[:, 0] = np.arccos(np.cos(alpha))
        stroke[:, 1] = np.where(np.sin(alpha) >= 0, 90.0 * _DEG + tilt, back)
        stroke[:, 2] = rot
        # the arm straightens as it passes overhead, where the plane switches
        stroke[:, 3] = bend * np.clip(2.0 * np.sin(stroke[:, 0]), 0.0, 1.0)
        # from the hanging arm into the first stroke and back after the last one
        w = _ramp(c.t, t_start - 0.3, 0.3) * (1.0 - _ramp(c.t, t_start + lag + strokes / f, 0.3))
        q[:, o : o + 4] += w[:, None] * (stroke - c.rest[o : o + 4])
    q[:, _P["twist_left"]] += _u(g, 3, 10) * _DEG * np.sin(2 * math.pi * f * c.t)
    a_in, a_out, _ = _ramps(c, phases)
    q = c.start + a_in[:, None] * (q - c.start)
    q = q + a_out[:, None] * (c.rest - q)
    return _clip_arms(q)


def _random_arm_key(g: np.random.Generator) -> FloatArray:
    """A random comfortable arm configuration."""
    return np.array(
        [
            g.uniform(0, 125) * _DEG,
            g.uniform(-20, 110) * _DEG,
            g.uniform(-50, 70) * _DEG,
            g.uniform(0, 125) * _DEG,
        ]
    )


def _mv_random(c: _Ctx) -> FloatArray:
    """Free arm motion: each arm moves between random configurations (0.6–2 s apart,
    pausing now and then, one arm often resting), joint-space minimum-jerk segments."""
    g, sp = c.rng, c.step.speed
    q = _base(c)
    dur = c.step.duration_s
    for side in ("right", "left"):
        o = ARM_OFFSET[side]
        active = g.random() < 0.85
        times = [0.0]
        keys = [c.start[o : o + 4].copy()]
        while times[-1] < dur:
            r = g.random()
            if not active or r < 0.2:
                key = c.rest[o : o + 4] + g.normal(0, 3, 4) * _DEG
            elif r < 0.35:
                key = keys[-1].copy()  # pause
            else:
                key = _random_arm_key(g)
            # bigger moves take longer, as in a reach (peak hand speed ~2–3 m/s)
            travel = float(np.max(np.abs(key - keys[-1])))
            times.append(times[-1] + max(0.4 + 0.35 * travel, 0.6) * g.uniform(0.9, 1.8) / sp)
            keys.append(key)
        arm = np.zeros((len(c.t), 4))
        for (t0, k0), (t1, k1) in zip(
            zip(times, keys, strict=True), zip(times[1:], keys[1:], strict=True), strict=False
        ):
            sel = (c.t >= t0) & (c.t < t1)
            arm[sel] = k0 + min_jerk((c.t[sel] - t0) / (t1 - t0))[:, None] * (k1 - k0)
        arm[c.t >= times[-1]] = keys[-1]
        q[:, o : o + 4] = arm + (q[:, o : o + 4] - c.rest[o : o + 4])  # keep the sway
    q = _clip_arms(q)
    if c.step.settle:
        _, a_out, _ = _envelope(c)
        q = q + a_out[:, None] * (c.rest - q)
    return _clip_arms(q)


