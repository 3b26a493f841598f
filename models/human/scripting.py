"""Shared pieces of the background movement scripts: key-framed motion, scheduling of
repeated actions within a step, arm swings, whole-pose composition with a given timing."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from models.body import FloatArray
from models.human.kinematics import arm_ik_many
from models.human.signals import min_jerk
from models.human.steps import _arm_travel, _clip_arms, _Ctx, _phases, _ramps, _u
from models.human.vocabulary import _DEG, _P, ARM_LIMITS, ARM_OFFSET, Handedness


def _keys(t: FloatArray, times: Sequence[float] | FloatArray, keys: FloatArray) -> FloatArray:
    """Minimum-jerk motion through ``keys`` (K, D) reached at ``times`` (K,),
    non-decreasing: (T, D) at times ``t``; held before the first and after the last."""
    tk = np.asarray(times, dtype=np.float64)
    kv = np.asarray(keys, dtype=np.float64)
    if kv.ndim == 1:
        kv = kv[:, None]
    if len(tk) != len(kv) or len(tk) == 0:
        raise ValueError(f"times ({len(tk)}) and keys ({len(kv)}) must match and be non-empty")
    if len(tk) == 1:
        return np.repeat(kv[:1], len(t), axis=0)
    idx = np.clip(np.searchsorted(tk, t, side="right") - 1, 0, len(tk) - 2)
    t0, t1 = tk[idx], tk[idx + 1]
    s = min_jerk((t - t0) / np.maximum(t1 - t0, 1e-9))
    return np.asarray(kv[idx] + s[:, None] * (kv[idx + 1] - kv[idx]))


def _bump(t: FloatArray, start: float, rise: float, hold: float, fall: float) -> FloatArray:
    """0 → 1 over ``rise`` from ``start``, held ``hold``, back to 0 over ``fall`` (T,)."""
    up = min_jerk((t - start) / max(rise, 1e-6))
    down = min_jerk((t - start - rise - hold) / max(fall, 1e-6))
    return np.asarray(up * (1.0 - down))


def _schedule(
    c: _Ctx, span_s: tuple[float, float], n: int, rep: float, gap: tuple[float, float]
) -> tuple[list[float], float]:
    """Start times of ``n`` repetitions of an action lasting ``rep`` seconds, separated
    by gaps drawn from ``gap`` (s), fitted into ``span_s`` = (t0, t1); fewer
    repetitions when they do not fit, and (down to 0.55×) shorter ones. Returns
    (starts, time scale)."""
    t0, t1 = span_s
    span = max(t1 - t0, 0.0)
    gaps = [_u(c.rng, *gap) for _ in range(max(n - 1, 0))]
    while n > 1 and n * rep + sum(gaps[: n - 1]) > span:
        n -= 1
    scale = 1.0
    if rep > span:
        scale = max(span / rep, 0.55) if rep > 0 else 1.0
    used = n * rep * scale + sum(gaps[: n - 1]) * scale
    start = t0 + _u(c.rng, 0.0, 0.35) * max(span - used, 0.0)
    starts = []
    for i in range(n):
        starts.append(start)
        start += (rep + (gaps[i] if i < n - 1 else 0.0)) * scale
    return starts, scale


def _active_span(
    c: _Ctx, reach: float = 1.0, back: float = 1.0
) -> tuple[tuple[float, float, float, float], float, float]:
    """The step's phases (:func:`~models.human.steps._phases`) and the span (t0, t1)
    left for the movement itself between the reach and the return."""
    ph = _phases(c, reach, back)
    delay, rise, fall, tail = ph
    t0 = delay + 0.8 * rise
    t1 = c.step.duration_s - tail - (fall if c.step.settle else 0.0)
    return ph, t0, max(t1, t0 + 0.3)


def _finish(
    c: _Ctx,
    core: FloatArray,
    act: FloatArray | None,
    phases: tuple[float, float, float, float],
) -> FloatArray:
    """Blend start → ``core`` (T, N_POSE) → rest along ``phases``; ``act`` (T, N_POSE),
    the movement's own motion (zero outside its span), is added on top."""
    a_in, a_out, _ = _ramps(c, phases)
    q = c.start + a_in[:, None] * (core - c.start)
    if act is not None:
        q = q + act
    q = q + a_out[:, None] * (c.rest - q)
    for side in ("right", "left"):
        q[:, _P[f"{side}_leg_free"]] = np.clip(q[:, _P[f"{side}_leg_free"]], 0.0, 1.0)
    return _clip_arms(q)


def _drop(c: _Ctx) -> float:
    """The reach (rad, for :func:`_active_span`) of arms coming down from the step's
    start to rest: they fall faster than they rise (Kinder-Gator: arms held out drop
    in 0.1–1.1 s, median 0.3 s)."""
    return 0.7 * _arm_travel(c.rest, c.start)


def _amp(c: _Ctx, lo: float = 0.3, hi: float = 1.3) -> float:
    """The step's amplitude, bounded for movements that would look wrong beyond."""
    return min(max(c.step.amplitude, lo), hi)


def _swing(a: FloatArray, out: float | FloatArray) -> tuple[FloatArray, FloatArray]:
    """Arm elevation and plane (each (T,)) of an arm swung ``a`` (rad; + = forward,
    − = back) in front of/behind the body, held ``out`` (rad) away from it."""
    d_lat = np.sin(out) * np.ones_like(a)
    d_up = -np.cos(a) * np.cos(out)
    d_fwd = np.sin(a) * np.cos(out)
    elev = np.arccos(np.clip(-d_up, -1.0, 1.0))
    plane = np.clip(np.arctan2(d_fwd, d_lat), ARM_LIMITS[1][0], ARM_LIMITS[1][1])
    return elev, plane


def _set_arm(q: FloatArray, side: Handedness, angles: FloatArray) -> None:
    """Write arm angles (T, 4) or (4,) of ``side`` into poses q (T, N_POSE)."""
    o = ARM_OFFSET[side]
    q[:, o : o + 4] = angles


def _arm_path(
    c: _Ctx, side: Handedness, path: FloatArray, elbow_dir: Sequence[float]
) -> FloatArray:
    """Arm angles (T, 4) putting the hand of ``side`` on ``path`` (T, 3), given relative
    to that shoulder in arm-local coordinates (lateral, up, forward), m; the inverse
    kinematics runs on every 3rd frame, angles are interpolated in between."""
    b = c.body
    n = len(path)
    idx = np.unique(np.r_[np.arange(0, n, 3), n - 1])
    ang = arm_ik_many(path[idx], b.upper_arm, b.forearm, elbow_dir=elbow_dir)
    ang[:, 1:3] = np.unwrap(ang[:, 1:3], axis=0)
    frames = np.arange(n, dtype=np.float64)
    out = np.stack([np.interp(frames, idx, ang[:, k]) for k in range(4)], -1)
    return np.asarray(out)


def _side_sign(side: Handedness) -> float:
    """+1 for the right side (+x of body coordinates), −1 for the left."""
    return 1.0 if side == "right" else -1.0


def _freq(c: _Ctx, lo: float, hi: float, cap: float) -> float:
    """A tempo (Hz) drawn in [lo, hi], scaled by the step's speed, at most ``cap``."""
    return min(_u(c.rng, lo, hi) * c.step.speed, cap)


def _deg(lo: float, hi: float, c: _Ctx) -> float:
    """An angle (rad) drawn uniformly between ``lo`` and ``hi`` degrees."""
    return _u(c.rng, lo, hi) * _DEG


def _cycles(
    t: FloatArray, f: float, t0: float, t1: float, ramp: float
) -> tuple[FloatArray, FloatArray]:
    """Phase 2π·f·(t − t0) (T,) of a periodic movement and its envelope (T,), 0 → 1
    over ``ramp`` s from ``t0``, back to 0 over ``ramp`` s before ``t1``; the span is
    cut to a whole number of half cycles so the movement ends where it started."""
    half = 0.5 / f
    n_half = max(math.floor((t1 - t0) / half), 1)
    t_end = t0 + n_half * half
    env = min_jerk((t - t0) / ramp) * (1.0 - min_jerk((t - t_end + ramp) / ramp))
    return 2 * math.pi * f * (t - t0), np.asarray(env)
