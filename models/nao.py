"""NAO H25 V4+/V5: joint table, link lengths, arm forward kinematics, body primitives.

Sources: ``../shared/design/nao_facts.md`` §1 (link lengths, AL-L33 = V4/V5 URDF), §2.1
(side-specific limits, velocity, effort; Aldebaran docs, equal to the V4/V5 URDF
radians), §3 (zero posture and signs). Angles in radians; ``LHand``/``RHand`` are an
opening fraction 0 (closed) … 1. Positions are metres in NAO's torso frame (x forward,
y left, z up), which is also the base frame of the URDF. This module is pure: it imports
nothing of the project.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Final, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray


@dataclass(frozen=True)
class Joint:
    name: str
    lower: float
    upper: float
    max_velocity: float  # rad/s (hands: fraction per second)
    effort: float  # N·m (URDF)

    def clamp(self, value: float) -> float:
        return min(max(value, self.lower), self.upper)


_TABLE: Final[tuple[Joint, ...]] = (
    Joint("HeadYaw", -2.08567, 2.08567, 8.26797, 1.547),
    Joint("HeadPitch", -0.671952, 0.514872, 7.19407, 1.532),
    Joint("LShoulderPitch", -2.08567, 2.08567, 8.26797, 1.329),
    Joint("LShoulderRoll", -0.314159, 1.32645, 7.19407, 1.7835),
    Joint("LElbowYaw", -2.08567, 2.08567, 8.26797, 1.547),
    Joint("LElbowRoll", -1.54462, -0.0349066, 7.19407, 1.532),
    Joint("LWristYaw", -1.82387, 1.82387, 24.6229, 0.4075),
    Joint("LHand", 0.0, 1.0, 8.33, 0.292),
    Joint("RShoulderPitch", -2.08567, 2.08567, 8.26797, 1.329),
    Joint("RShoulderRoll", -1.32645, 0.314159, 7.19407, 1.783),
    Joint("RElbowYaw", -2.08567, 2.08567, 8.26797, 1.547),
    Joint("RElbowRoll", 0.0349066, 1.54462, 7.19407, 1.532),
    Joint("RWristYaw", -1.82387, 1.82387, 24.6229, 0.4075),
    Joint("RHand", 0.0, 1.0, 8.33, 0.292),
    Joint("LHipYawPitch", -1.14529, 0.740718, 4.16174, 3.348),
    Joint("LHipRoll", -0.379435, 0.79046, 4.16174, 3.348),
    Joint("LHipPitch", -1.53589, 0.48398, 6.40239, 3.023),
    Joint("LKneePitch", -0.0923279, 2.11255, 6.40239, 3.023),
    Joint("LAnklePitch", -1.18944, 0.922581, 6.40239, 3.023),
    Joint("LAnkleRoll", -0.397761, 0.768992, 4.16174, 3.348),
    Joint("RHipYawPitch", -1.14529, 0.740718, 4.16174, 3.348),
    Joint("RHipRoll", -0.79046, 0.379435, 4.16174, 3.348),
    Joint("RHipPitch", -1.53589, 0.48398, 6.40239, 3.0226),
    Joint("RKneePitch", -0.0923279, 2.11255, 6.40239, 3.0226),
    Joint("RAnklePitch", -1.1863, 0.932006, 6.40239, 3.0226),
    Joint("RAnkleRoll", -0.768992, 0.397761, 4.16174, 3.348),
)

#: Every joint by name.
JOINTS: Final[dict[str, Joint]] = {j.name: j for j in _TABLE}
JOINT_NAMES: Final[tuple[str, ...]] = tuple(j.name for j in _TABLE)

LEFT_ARM: Final[tuple[str, ...]] = (
    "LShoulderPitch", "LShoulderRoll", "LElbowYaw", "LElbowRoll", "LWristYaw",
)
RIGHT_ARM: Final[tuple[str, ...]] = (
    "RShoulderPitch", "RShoulderRoll", "RElbowYaw", "RElbowRoll", "RWristYaw",
)
HEAD: Final[tuple[str, ...]] = ("HeadYaw", "HeadPitch")
HANDS: Final[tuple[str, ...]] = ("LHand", "RHand")

#: What imitation drives (the 8 arm angles of the original system plus the head pitch).
IMITATION_JOINTS: Final[tuple[str, ...]] = (
    "LShoulderPitch", "LShoulderRoll", "LElbowYaw", "LElbowRoll",
    "RShoulderPitch", "RShoulderRoll", "RElbowYaw", "RElbowRoll",
    "HeadPitch",
)

#: What kinesthetic teaching records: both arms' 10 angles and the two hand openings.
KINESTHETIC_JOINTS: Final[tuple[str, ...]] = (*LEFT_ARM, *RIGHT_ARM, "LHand", "RHand")

#: Reference postures (nao_facts.md §3, qibullet robot_posture.py NaoPosture), arms and
#: head. qibullet's ``Stand`` has both WristYaw at +0.10 (not mirrored) and HeadPitch -0.17.
POSTURES: Final[dict[str, dict[str, float]]] = {
    "StandInit": {
        "HeadYaw": 0.0, "HeadPitch": 0.0,
        "LShoulderPitch": 1.40, "LShoulderRoll": 0.30, "LElbowYaw": -1.39,
        "LElbowRoll": -1.01, "LWristYaw": 0.0, "LHand": 0.25,
        "RShoulderPitch": 1.40, "RShoulderRoll": -0.30, "RElbowYaw": 1.39,
        "RElbowRoll": 1.01, "RWristYaw": 0.0, "RHand": 0.25,
    },
    "Stand": {
        "HeadYaw": 0.0, "HeadPitch": -0.17,
        "LShoulderPitch": 1.4426, "LShoulderRoll": 0.2245, "LElbowYaw": -1.2023,
        "LElbowRoll": -0.4173, "LWristYaw": 0.10, "LHand": 0.30,
        "RShoulderPitch": 1.4426, "RShoulderRoll": -0.2245, "RElbowYaw": 1.2023,
        "RElbowRoll": 0.4173, "RWristYaw": 0.10, "RHand": 0.30,
    },
}


def clamp(name: str, value: float) -> float:
    """Clamp ``value`` to the side-specific limits of joint ``name`` (KeyError if unknown)."""
    return JOINTS[name].clamp(value)


# --------------------------------------------------------------------------- link lengths
# nao_facts.md §1.1 / §1.2 (AL-L33 = V4/V5/V6 URDF joint origins), metres.

NECK_OFFSET_Z: Final[float] = 0.1265
SHOULDER_OFFSET_Y: Final[float] = 0.098
SHOULDER_OFFSET_Z: Final[float] = 0.100
ELBOW_OFFSET_Y: Final[float] = 0.015
UPPER_ARM_LENGTH: Final[float] = 0.105
LOWER_ARM_LENGTH: Final[float] = 0.05595
HAND_OFFSET_X: Final[float] = 0.05775
#: Both sides use the doc value; the URDFs' right hand says 12.13 mm (a digit swap, §1.1).
HAND_OFFSET_Z: Final[float] = 0.01231
HIP_OFFSET_Y: Final[float] = 0.050
HIP_OFFSET_Z: Final[float] = 0.085
THIGH_LENGTH: Final[float] = 0.100
TIBIA_LENGTH: Final[float] = 0.1029
#: The URDFs' value (V3.2 number); the V3.3+ docs say 45.19 mm (§1.1).
FOOT_HEIGHT: Final[float] = 0.04511

Side = Literal["L", "R"]
#: Order of the arm angles in the batched functions (prefix "L"/"R" for the joint name).
ARM_ANGLES: Final[tuple[str, ...]] = (
    "ShoulderPitch",
    "ShoulderRoll",
    "ElbowYaw",
    "ElbowRoll",
    "WristYaw",
)
#: The points :func:`arm_points` returns, proximal to distal.
ARM_POINTS: Final[tuple[str, ...]] = ("shoulder", "elbow", "wrist", "hand")


def _side(side: str) -> Side:
    s = side.strip().lower()
    if s in ("l", "left"):
        return "L"
    if s in ("r", "right"):
        return "R"
    raise ValueError(f"side must be 'L' or 'R' (or 'left'/'right'), got {side!r}")


def arm_joint_names(side: str) -> tuple[str, ...]:
    """The five arm joint names of ``side`` in :data:`ARM_ANGLES` order."""
    s = _side(side)
    return tuple(s + a for a in ARM_ANGLES)


# --------------------------------------------------------------------------- forward kinematics


def arm_points_batch(q: ArrayLike, side: str) -> NDArray[np.float64]:
    """Forward kinematics of one arm for many poses.

    ``q``: (N, 5) or (5,) angles in :data:`ARM_ANGLES` order (ShoulderPitch,
    ShoulderRoll, ElbowYaw, ElbowRoll, WristYaw), radians. Returns (N, 4, 3) (or (4, 3)
    for a single pose): shoulder, elbow, wrist and hand-effector positions in the torso
    frame, metres. Angles are not clamped (the caller decides).
    """
    s = _side(side)
    arr = np.asarray(q, dtype=np.float64)
    single = arr.ndim == 1
    if single:
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] != 5:
        raise ValueError(f"q must have shape (N, 5) or (5,), got {np.shape(q)}")
    sign = 1.0 if s == "L" else -1.0
    c1, s1 = np.cos(arr[:, 0]), np.sin(arr[:, 0])  # ShoulderPitch about y
    c2, s2 = np.cos(arr[:, 1]), np.sin(arr[:, 1])  # ShoulderRoll about z
    c3, s3 = np.cos(arr[:, 2]), np.sin(arr[:, 2])  # ElbowYaw about x
    c4, s4 = np.cos(arr[:, 3]), np.sin(arr[:, 3])  # ElbowRoll about z
    c5, s5 = np.cos(arr[:, 4]), np.sin(arr[:, 4])  # WristYaw about x
    n = arr.shape[0]
    zero = np.zeros(n)
    # R1 = Ry(SP) Rz(SR), columns a1 (upper-arm axis), b1, e1.
    a1 = np.stack([c1 * c2, s2, -s1 * c2], axis=1)
    b1 = np.stack([-c1 * s2, c2, s1 * s2], axis=1)
    e1 = np.stack([s1, zero, c1], axis=1)
    # R2 = R1 Rx(EY): x column unchanged, y' = c3 y + s3 z, z' = -s3 y + c3 z.
    b2 = c3[:, None] * b1 + s3[:, None] * e1
    e2 = -s3[:, None] * b1 + c3[:, None] * e1
    # R3 = R2 Rz(ER): forearm axis and its y column.
    a3 = c4[:, None] * a1 + s4[:, None] * b2
    b3 = -s4[:, None] * a1 + c4[:, None] * b2
    # R4 = R3 Rx(WY): z column for the hand's z offset.
    e4 = -s5[:, None] * b3 + c5[:, None] * e2
    out = np.empty((n, 4, 3))
    out[:, 0] = (0.0, sign * SHOULDER_OFFSET_Y, SHOULDER_OFFSET_Z)
    out[:, 1] = out[:, 0] + UPPER_ARM_LENGTH * a1 + (sign * ELBOW_OFFSET_Y) * b1
    out[:, 2] = out[:, 1] + LOWER_ARM_LENGTH * a3
    out[:, 3] = out[:, 2] + HAND_OFFSET_X * a3 - HAND_OFFSET_Z * e4
    return out[0] if single else out


def arm_angles(angles: Mapping[str, float], side: str) -> tuple[float, ...]:
    """The five arm angles of ``side`` from a joint mapping (missing → 0, the zero pose)."""
    return tuple(float(angles.get(name, 0.0)) for name in arm_joint_names(side))


def arm_points(angles: Mapping[str, float], side: str) -> dict[str, NDArray[np.float64]]:
    """Shoulder, elbow, wrist and hand-effector positions (3,) of one arm, torso frame, m.

    ``angles`` maps NAO joint names to radians; the arm joints of ``side`` ("L"/"R")
    that are missing count as 0 (the zero posture: arm forward, horizontal).
    """
    pts = arm_points_batch(arm_angles(angles, side), side)
    return {name: pts[i] for i, name in enumerate(ARM_POINTS)}


# --------------------------------------------------------------------------- body primitives
# Simple shapes for the self-collision check (and for the URDF's primitive collisions).
# nao_facts.md has no shell dimensions, so these are estimates from the kinematics and
# the overall size (574 mm tall, ~275 mm wide with the arms hanging): the hanging arm's
# axis is 113 mm from the midline, so the chest shell must stay inside ±65 mm; the
# shoulder joints sit on top of the chest at z = 100 mm, the hip joints 85 mm below the
# torso point; the head sits on the neck joint (z = 126.5 mm), its top ~241 mm above the
# torso point (574 − 333 mm standing sole depth). They are chosen to clear every
# reference posture and hanging straight arms, and to flag forearms folded into the
# chest and hands inside the head.

#: Torso (chest + pelvis) axis-aligned box in the torso frame: centre and half extents, m.
TORSO_BOX_CENTER: Final[tuple[float, float, float]] = (0.0, 0.0, 0.005)
TORSO_BOX_HALF: Final[tuple[float, float, float]] = (0.055, 0.065, 0.115)
#: Head sphere (covers every HeadYaw/HeadPitch), centre and radius, m.
HEAD_CENTER: Final[tuple[float, float, float]] = (0.0, 0.0, NECK_OFFSET_Z + 0.050)
HEAD_RADIUS: Final[float] = 0.070
#: Capsule radii of the forearm (elbow → wrist) and the hand (wrist → effector), m.
FOREARM_RADIUS: Final[float] = 0.025
HAND_RADIUS: Final[float] = 0.030
#: Extra clearance demanded on top of the shapes, m.
COLLISION_MARGIN: Final[float] = 0.010

_SEGMENT_SAMPLES: Final[int] = 9  # points per capsule axis for the box distance
_T = np.linspace(0.0, 1.0, _SEGMENT_SAMPLES)
_RADII = np.array([FOREARM_RADIUS, HAND_RADIUS])
_BOX_C = np.asarray(TORSO_BOX_CENTER)
_BOX_H = np.asarray(TORSO_BOX_HALF)
_HEAD_C = np.asarray(HEAD_CENTER)


def arm_clearance_batch(q: ArrayLike, side: str) -> NDArray[np.float64]:
    """Self-collision clearance of one arm for many poses, metres.

    ``q``: (N, 5) or (5,) in :data:`ARM_ANGLES` order. Returns (N,) (or a 0-d array):
    the smallest distance from the forearm capsule (elbow → wrist, radius
    :data:`FOREARM_RADIUS`) and the hand capsule (wrist → effector, :data:`HAND_RADIUS`)
    to the torso box and the head sphere, minus :data:`COLLISION_MARGIN`; ``>= 0``
    means collision-free.

    Box: its signed distance is 1-Lipschitz, so the minimum over a capsule axis is at
    least the minimum over :data:`_SEGMENT_SAMPLES` evenly spaced points minus half
    their spacing — the value used (conservative by at most 3.6 mm). Head: exact
    distance from the sphere centre to the closest point of each axis.
    """
    pts = arm_points_batch(q, side)
    single = pts.ndim == 2
    if single:
        pts = pts[None]
    a = pts[:, 1:3]  # (N, 2, 3) segment starts: elbow, wrist
    ab = pts[:, 2:4] - a  # (N, 2, 3)
    samples = a[:, :, None, :] + _T[None, None, :, None] * ab[:, :, None, :]
    d = np.abs(samples - _BOX_C) - _BOX_H
    outside = np.sqrt((np.maximum(d, 0.0) ** 2).sum(axis=-1))
    sdf = outside + np.minimum(d.max(axis=-1), 0.0)
    length2 = (ab * ab).sum(axis=-1)
    box = sdf.min(axis=-1) - (0.5 / (_SEGMENT_SAMPLES - 1)) * np.sqrt(length2)
    t = np.clip(((_HEAD_C - a) * ab).sum(axis=-1) / np.maximum(length2, 1e-12), 0.0, 1.0)
    gap = a + t[..., None] * ab - _HEAD_C
    head = np.sqrt((gap * gap).sum(axis=-1)) - HEAD_RADIUS
    out = (np.minimum(box, head) - _RADII).min(axis=-1) - COLLISION_MARGIN
    return np.asarray(out[0] if single else out, dtype=np.float64)


def _arm_points_scalar(q: tuple[float, ...], left: bool) -> tuple[tuple[float, float, float], ...]:
    """Pure-Python :func:`arm_points_batch` for one pose (faster for a single pose; the
    same arithmetic, written out)."""
    sp, sr, ey, er, wy = q
    c1, s1 = math.cos(sp), math.sin(sp)
    c2, s2 = math.cos(sr), math.sin(sr)
    c3, s3 = math.cos(ey), math.sin(ey)
    c4, s4 = math.cos(er), math.sin(er)
    c5, s5 = math.cos(wy), math.sin(wy)
    # a1, b1, e1: columns of Ry(SP) Rz(SR)
    a1x, a1y, a1z = c1 * c2, s2, -s1 * c2
    b1x, b1y, b1z = -c1 * s2, c2, s1 * s2
    e1x, e1z = s1, c1  # e1y = 0
    # b2, e2: R1 Rx(EY)
    b2x, b2y, b2z = c3 * b1x + s3 * e1x, c3 * b1y + s3 * 0.0, c3 * b1z + s3 * e1z
    e2x, e2y, e2z = -s3 * b1x + c3 * e1x, -s3 * b1y + c3 * 0.0, -s3 * b1z + c3 * e1z
    # a3, b3: R2 Rz(ER)
    a3x, a3y, a3z = c4 * a1x + s4 * b2x, c4 * a1y + s4 * b2y, c4 * a1z + s4 * b2z
    b3x, b3y, b3z = -s4 * a1x + c4 * b2x, -s4 * a1y + c4 * b2y, -s4 * a1z + c4 * b2z
    # e4: R3 Rx(WY)
    e4x, e4y, e4z = -s5 * b3x + c5 * e2x, -s5 * b3y + c5 * e2y, -s5 * b3z + c5 * e2z
    sign = 1.0 if left else -1.0
    shx, shy, shz = 0.0, sign * SHOULDER_OFFSET_Y, SHOULDER_OFFSET_Z
    off = sign * ELBOW_OFFSET_Y
    elx = shx + UPPER_ARM_LENGTH * a1x + off * b1x
    ely = shy + UPPER_ARM_LENGTH * a1y + off * b1y
    elz = shz + UPPER_ARM_LENGTH * a1z + off * b1z
    wrx = elx + LOWER_ARM_LENGTH * a3x
    wry = ely + LOWER_ARM_LENGTH * a3y
    wrz = elz + LOWER_ARM_LENGTH * a3z
    hax = wrx + HAND_OFFSET_X * a3x - HAND_OFFSET_Z * e4x
    hay = wry + HAND_OFFSET_X * a3y - HAND_OFFSET_Z * e4y
    haz = wrz + HAND_OFFSET_X * a3z - HAND_OFFSET_Z * e4z
    return (shx, shy, shz), (elx, ely, elz), (wrx, wry, wrz), (hax, hay, haz)


#: Sample parameters along a capsule axis (k / 8), as in :func:`arm_clearance_batch`.
_TS: Final[tuple[float, ...]] = tuple(
    k / (_SEGMENT_SAMPLES - 1) for k in range(_SEGMENT_SAMPLES)
)


def _capsule_clearance_scalar(a: tuple[float, ...], b: tuple[float, ...], radius: float) -> float:
    """Clearance of one capsule (axis a → b, ``radius``) to the torso box and the head
    sphere (no margin): :func:`arm_clearance_batch`'s arithmetic for one capsule."""
    cx, cy, cz = TORSO_BOX_CENTER
    hx, hy, hz = TORSO_BOX_HALF
    ax, ay, az = a
    dx, dy, dz = b[0] - ax, b[1] - ay, b[2] - az
    sqrt = math.sqrt
    best = math.inf
    for t in _TS:
        qx = abs(ax + t * dx - cx) - hx
        qy = abs(ay + t * dy - cy) - hy
        qz = abs(az + t * dz - cz) - hz
        if qx > 0.0 or qy > 0.0 or qz > 0.0:  # outside: distance to the box
            ox = qx if qx > 0.0 else 0.0
            oy = qy if qy > 0.0 else 0.0
            oz = qz if qz > 0.0 else 0.0
            sd = sqrt(ox * ox + oy * oy + oz * oz)
        else:  # inside: minus the depth
            sd = qx if qx >= qy and qx >= qz else (qy if qy >= qz else qz)
        best = sd if sd < best else best
    length2 = dx * dx + dy * dy + dz * dz
    box = best - (0.5 / (_SEGMENT_SAMPLES - 1)) * sqrt(length2)
    hcx, hcy, hcz = HEAD_CENTER
    t = ((hcx - ax) * dx + (hcy - ay) * dy + (hcz - az) * dz) / max(length2, 1e-12)
    t = 0.0 if t < 0.0 else (1.0 if t > 1.0 else t)
    head = math.dist((ax + t * dx, ay + t * dy, az + t * dz), HEAD_CENTER) - HEAD_RADIUS
    return (box if box < head else head) - radius


def _arm_clearance_scalar(q: tuple[float, ...], left: bool) -> float:
    """:func:`arm_clearance_one` without argument checks: ``q`` 5 floats."""
    _, el, wr, ha = _arm_points_scalar(q, left)
    fore = _capsule_clearance_scalar(el, wr, FOREARM_RADIUS)
    hand = _capsule_clearance_scalar(wr, ha, HAND_RADIUS)
    return (fore if fore < hand else hand) - COLLISION_MARGIN


def arm_clearance_one(q: tuple[float, ...] | list[float], side: str) -> float:
    """:func:`arm_clearance_batch` for one pose (5 angles), in pure Python (≈ 10× faster
    than the batched version for a single pose)."""
    if len(q) != 5:
        raise ValueError(f"q must hold 5 angles (ARM_ANGLES order), got {len(q)}")
    return _arm_clearance_scalar(tuple(float(x) for x in q), _side(side) == "L")


def arm_clearance(angles: Mapping[str, float], side: str) -> float:
    """Clearance (m, ``>= 0`` = collision-free) of one arm given a joint mapping
    (missing arm joints → 0)."""
    return arm_clearance_one(arm_angles(angles, side), side)


def is_collision_free(angles: Mapping[str, float]) -> bool:
    """True when neither arm's forearm or hand comes into the torso box or head sphere
    (with the margin); missing arm joints count as 0."""
    return all(arm_clearance(angles, s) >= 0.0 for s in ("L", "R"))


# --------------------------------------------------------------------------- arm vs arm


def _segment_distance(
    p1: NDArray[np.float64],
    q1: NDArray[np.float64],
    p2: NDArray[np.float64],
    q2: NDArray[np.float64],
) -> NDArray[np.float64]:
    """Exact distance between segments p1q1 and p2q2 (…, 3) → (…); closest points by the
    clamped-parameter method (Ericson, *Real-Time Collision Detection*, §5.1.9). The
    segments here have fixed non-zero length."""
    d1, d2, r = q1 - p1, q2 - p2, p1 - p2
    a = (d1 * d1).sum(-1)
    e = (d2 * d2).sum(-1)
    f = (d2 * r).sum(-1)
    c = (d1 * r).sum(-1)
    b = (d1 * d2).sum(-1)
    denom = a * e - b * b
    s = np.where(denom > 1e-15, np.clip((b * f - c * e) / np.maximum(denom, 1e-300), 0, 1), 0.0)
    t = (b * s + f) / e
    s = np.where(t < 0.0, np.clip(-c / a, 0, 1), np.where(t > 1.0, np.clip((b - c) / a, 0, 1), s))
    t = np.clip(t, 0.0, 1.0)
    gap = p1 + d1 * s[..., None] - (p2 + d2 * t[..., None])
    return np.asarray(np.sqrt((gap * gap).sum(-1)), dtype=np.float64)


def arms_clearance_batch(q_left: ArrayLike, q_right: ArrayLike) -> NDArray[np.float64]:
    """Clearance between the two arms for many poses, metres (``>= 0`` = apart).

    ``q_left``, ``q_right``: (N, 5) or (5,) in :data:`ARM_ANGLES` order. The smallest
    distance between a forearm/hand capsule of the left arm and one of the right arm,
    minus both radii and :data:`COLLISION_MARGIN` (exact). Returns (N,) or 0-d.
    """
    pl, pr = arm_points_batch(q_left, "L"), arm_points_batch(q_right, "R")
    single = pl.ndim == 2 and pr.ndim == 2
    pl, pr = np.broadcast_arrays(pl if pl.ndim == 3 else pl[None], pr if pr.ndim == 3 else pr[None])
    # capsules: 0 = forearm (elbow → wrist), 1 = hand (wrist → effector); all 4 pairs
    i = np.array([0, 0, 1, 1])
    j = np.array([0, 1, 0, 1])
    dist = _segment_distance(pl[:, 1 + i], pl[:, 2 + i], pr[:, 1 + j], pr[:, 2 + j])
    out = (dist - _RADII[i] - _RADII[j]).min(axis=-1) - COLLISION_MARGIN
    return np.asarray(out[0] if single else out, dtype=np.float64)


def arms_clearance(angles: Mapping[str, float]) -> float:
    """Clearance between the arms for one pose given as a joint mapping (missing → 0)."""
    return arms_clearance_one(arm_angles(angles, "L"), arm_angles(angles, "R"))


def is_self_collision_free(angles: Mapping[str, float]) -> bool:
    """:func:`is_collision_free` and the arms clear of each other."""
    return is_collision_free(angles) and arms_clearance(angles) >= 0.0


def _segment_distance_scalar(
    p1: tuple[float, ...], q1: tuple[float, ...], p2: tuple[float, ...], q2: tuple[float, ...]
) -> float:
    """Pure-Python :func:`_segment_distance` for one pair of segments."""
    d1x, d1y, d1z = q1[0] - p1[0], q1[1] - p1[1], q1[2] - p1[2]
    d2x, d2y, d2z = q2[0] - p2[0], q2[1] - p2[1], q2[2] - p2[2]
    rx, ry, rz = p1[0] - p2[0], p1[1] - p2[1], p1[2] - p2[2]
    a = d1x * d1x + d1y * d1y + d1z * d1z
    e = d2x * d2x + d2y * d2y + d2z * d2z
    f = d2x * rx + d2y * ry + d2z * rz
    c = d1x * rx + d1y * ry + d1z * rz
    b = d1x * d2x + d1y * d2y + d1z * d2z
    denom = a * e - b * b
    s = min(max((b * f - c * e) / denom, 0.0), 1.0) if denom > 1e-15 else 0.0
    t = (b * s + f) / e
    if t < 0.0:
        t, s = 0.0, min(max(-c / a, 0.0), 1.0)
    elif t > 1.0:
        t, s = 1.0, min(max((b - c) / a, 0.0), 1.0)
    return math.dist(
        (p1[0] + d1x * s, p1[1] + d1y * s, p1[2] + d1z * s),
        (p2[0] + d2x * t, p2[1] + d2y * t, p2[2] + d2z * t),
    )


def _arms_clearance_scalar(q_left: tuple[float, ...], q_right: tuple[float, ...]) -> float:
    """:func:`arms_clearance_one` without argument checks: 5 floats per arm."""
    _, el_l, wr_l, ha_l = _arm_points_scalar(q_left, True)
    _, el_r, wr_r, ha_r = _arm_points_scalar(q_right, False)
    fr, hr = FOREARM_RADIUS, HAND_RADIUS
    best = _segment_distance_scalar(el_l, wr_l, el_r, wr_r) - fr - fr
    d = _segment_distance_scalar(el_l, wr_l, wr_r, ha_r) - fr - hr
    best = d if d < best else best
    d = _segment_distance_scalar(wr_l, ha_l, el_r, wr_r) - hr - fr
    best = d if d < best else best
    d = _segment_distance_scalar(wr_l, ha_l, wr_r, ha_r) - hr - hr
    best = d if d < best else best
    return best - COLLISION_MARGIN


def arms_clearance_one(
    q_left: tuple[float, ...] | list[float], q_right: tuple[float, ...] | list[float]
) -> float:
    """:func:`arms_clearance_batch` for one pose of each arm (5 angles each), in pure
    Python (several times faster than the batched version for a single pose)."""
    if len(q_left) != 5 or len(q_right) != 5:
        raise ValueError(
            f"q_left and q_right must hold 5 angles each, got {len(q_left)} and {len(q_right)}"
        )
    return _arms_clearance_scalar(
        tuple(float(x) for x in q_left), tuple(float(x) for x in q_right)
    )
