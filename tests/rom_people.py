"""Synthetic people with known arm angles, for validating :mod:`models.rom`.

A person (:meth:`models.human.Body.random`: 1.0–1.85 m, placed and turned at random in
front of the sensor, with the Kinect fit's habits: shoulders that rise and a torso that
stretches as an arm goes overhead) goes through a therapist's range-of-motion routine
with each arm — raise it in front, raise it to the side, bend and straighten the elbow —
to angles drawn at random (one arm often more limited than the other, as in
hemiplegia), holding each end position for about a second, while the trunk leans and
twists a little. Poses are interpolated in joint space with minimum-jerk timing and
turned into joint positions by :func:`models.human.kinematics.pose_to_frames`; a
Kinect-v1-like sensor model (the ranges of :data:`models.human.KINECT_V1`: correlated
jitter growing with a limb's speed, slow skeleton-fit drift, brief glitches) is added.

The truth is the generator's own angles: the elevation and plane of each upper arm and
the elbow flexion, in the trunk frame — the quantities :mod:`models.rom` estimates.
Used by ``tests/test_rom.py`` and ``bench/rom.py``.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from models.body import FloatArray
from models.human import Body
from models.human.kinematics import pose_to_frames
from models.human.sensor import KINECT_V1
from models.human.signals import min_jerk
from models.human.vocabulary import ARM_OFFSET, N_POSE, POSE_FIELDS
from models.rom import SIDES, ArmAngles, Side

_P = {n: i for i, n in enumerate(POSE_FIELDS)}
RATE_HZ = 30.0


@dataclass(frozen=True)
class SyntheticSession:
    """``frames`` (T, 15, 3) with sensor noise at ``times`` (T,), the person's true
    angles per arm (degrees), and the targets the routine aimed at."""

    times: FloatArray
    frames: FloatArray
    truth: dict[str, ArmAngles]
    targets: dict[str, dict[str, float]]
    height_m: float


def _keys_for_arm(rng: np.random.Generator, limited: bool,
                  limit: float | None = None) -> tuple[list[FloatArray], dict[str, float]]:
    """Key poses (elev, plane, rot, elbow) in radians of one arm's routine; a limited
    arm reaches a share ``limit`` (0.45–0.8 at random when None) of the full range."""
    drawn = rng.uniform(0.45, 0.8)
    scale = (drawn if limit is None else limit) if limited else 1.0
    flex = math.radians(rng.uniform(70, 175) * scale + (1 - scale) * 40)
    flex_plane = math.radians(rng.uniform(65, 115))
    abd = math.radians(rng.uniform(60, 170) * scale + (1 - scale) * 35)
    abd_plane = math.radians(rng.uniform(-15, 30))
    elbow_max = math.radians(rng.uniform(90, 145) * (0.7 + 0.3 * scale))
    elbow_min = math.radians(rng.uniform(0, 8) if not limited else rng.uniform(5, 35))
    rest = np.array([math.radians(rng.uniform(5, 12)), math.radians(20), 0.0,
                     math.radians(rng.uniform(8, 20))])
    straight = max(elbow_min, math.radians(rng.uniform(3, 12)))
    bend_elev = math.radians(rng.uniform(20, 50))
    bend_plane = math.radians(rng.uniform(60, 100))
    rot = math.radians(rng.uniform(-20, 40))
    keys = [
        rest,
        np.array([flex, flex_plane, rot, straight]),
        rest,
        np.array([abd, abd_plane, rot, straight]),
        rest,
        np.array([bend_elev, bend_plane, rot, elbow_max]),
        np.array([bend_elev, bend_plane, rot, elbow_min]),
        rest,
    ]
    targets = {
        "shoulder_flexion": math.degrees(flex),
        "shoulder_abduction": math.degrees(abd),
        "elbow_flexion": math.degrees(elbow_max),
        "elbow_extension": math.degrees(elbow_min),
    }
    return keys, targets


def _path(keys: list[FloatArray], rng: np.random.Generator) -> FloatArray:
    """Min-jerk moves between ``keys`` (1.0–2.0 s each), each key held 0.8–1.5 s."""
    rows = []
    for a, b in itertools.pairwise(keys):
        n_move = int(rng.uniform(1.0, 2.0) * RATE_HZ)
        s = min_jerk(np.linspace(0.0, 1.0, n_move))[:, None]
        rows.append(a + (b - a) * s)
        n_hold = int(rng.uniform(0.8, 1.5) * RATE_HZ)
        rows.append(np.repeat(b[None], n_hold, axis=0))
    return np.concatenate(rows)


def _noise(frames: FloatArray, rng: np.random.Generator) -> FloatArray:
    """A Kinect-v1-like sensor model (see the module docstring)."""
    nz = KINECT_V1.draw(rng)
    out = frames.copy()
    w = nz.jitter_weights()
    t_len = len(frames)
    rho = 0.5  # jitter correlated over a few frames
    rho_d = math.exp(-1.0 / RATE_HZ)  # drift: ~1 s time constant
    jitter = np.zeros((15, 3))
    drift = nz.drift_m * rng.standard_normal((15, 3))
    speed = np.zeros(15)
    glitch = np.zeros((15, 3))
    left = np.zeros(15)
    for i in range(t_len):
        if i:
            speed = np.linalg.norm(frames[i] - frames[i - 1], axis=1) * RATE_HZ
        sd = (nz.jitter_m * w + nz.speed_jitter * speed)[:, None] * math.sqrt(1 - rho**2)
        jitter = rho * jitter + sd * rng.standard_normal((15, 3))
        drift = rho_d * drift + nz.drift_m * math.sqrt(1 - rho_d**2) * rng.standard_normal(
            (15, 3)
        )
        start = (left <= 0) & (rng.random(15) < nz.glitch_rate * w / RATE_HZ)
        glitch[start] = nz.glitch_m * rng.standard_normal((int(start.sum()), 3))
        left[start] = rng.geometric(0.5, int(start.sum()))
        on = left > 0
        out[i] += jitter + drift
        out[i][on] += glitch[on]
        left[on] -= 1
    return out


def synthetic_session(
    seed: int,
    *,
    noise: bool = True,
    body: Body | None = None,
    limited_side: str | None = None,
    limit: float | None = None,
) -> SyntheticSession:
    """One person's routine (about 25 s at 30 Hz); see the module docstring. ``body``,
    ``limited_side`` (``left``, ``right`` or ``none``) and ``limit`` (the share of the
    full range the limited arm reaches) are drawn from ``seed`` when None (the same
    child over several sessions: one body, a limit that grows)."""
    rng = np.random.default_rng(seed)
    drawn_body = Body.random(rng, (1.0, 1.85))
    body = drawn_body if body is None else body
    drawn_side = str(rng.choice(["left", "right", "none"]))
    limited_side = drawn_side if limited_side is None else limited_side
    paths: dict[str, FloatArray] = {}
    targets: dict[str, dict[str, float]] = {}
    for side in SIDES:
        keys, tg = _keys_for_arm(rng, limited=(side == limited_side), limit=limit)
        paths[side] = _path(keys, rng)
        targets[side] = tg
    t_len = max(len(p) for p in paths.values())
    poses = np.zeros((t_len, N_POSE))
    for side in SIDES:
        p = paths[side]
        p = np.concatenate([p, np.repeat(p[-1:], t_len - len(p), axis=0)])
        poses[:, ARM_OFFSET[side] : ARM_OFFSET[side] + 4] = p
    tt = np.arange(t_len) / RATE_HZ
    for name, amp in (("lean_forward", 8.0), ("lean_right", 6.0), ("twist_left", 12.0)):
        phase, period = rng.uniform(0, 2 * math.pi), rng.uniform(6.0, 14.0)
        poses[:, _P[name]] = math.radians(rng.uniform(-amp, amp)) + math.radians(
            0.4 * amp
        ) * np.sin(2 * math.pi * tt / period + phase)
    frames = pose_to_frames(body, poses)
    if noise:
        frames = _noise(frames, rng)
    truth: dict[str, ArmAngles] = {}
    for side in SIDES:
        q = poses[:, ARM_OFFSET[side] : ARM_OFFSET[side] + 4]
        truth[side] = ArmAngles(
            elevation=np.degrees(q[:, 0]),
            plane=np.degrees(q[:, 1]),
            elbow=np.degrees(q[:, 3]),
            upper_arm=np.full(t_len, body.upper_arm),
            forearm=np.full(t_len, body.forearm),
        )
    return SyntheticSession(tt, frames, truth, targets, body.height_m)


def true_rom(session: SyntheticSession, side: Side, times: FloatArray,
             index: np.ndarray[tuple[int], np.dtype[np.int64]]) -> dict[str, float]:
    """The true range of motion of one arm, by the same definitions as
    :func:`models.rom.arm_rom` (sectors, sustained extremes) on the true angles of the
    frames ``index`` (the ones the estimate sees) at ``times``."""
    from models.rom import sustained

    a = session.truth[side]
    sub = ArmAngles(a.elevation[index], a.plane[index], a.elbow[index], a.upper_arm[index],
                    a.forearm[index])
    return {
        "shoulder_flexion": sustained(sub.flexion, times),
        "shoulder_abduction": sustained(sub.abduction, times),
        "elbow_flexion": sustained(sub.elbow, times),
        "elbow_extension": sustained(sub.elbow, times, largest=False),
    }
