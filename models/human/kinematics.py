"""Forward and inverse kinematics: pose vectors (angles) to joint positions."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from models.body import INDEX, N_JOINTS, FloatArray
from models.human.body import Body
from models.human.signals import min_jerk
from models.human.vocabulary import _DEG, _P, _SIDES, ARM_OFFSET, N_POSE


def _rot_x(a: FloatArray) -> FloatArray:
    c, s = np.cos(a), np.sin(a)
    o, z = np.ones_like(a), np.zeros_like(a)
    return np.stack(
        [np.stack([o, z, z], -1), np.stack([z, c, -s], -1), np.stack([z, s, c], -1)], -2
    )


def _rot_y(a: FloatArray) -> FloatArray:
    c, s = np.cos(a), np.sin(a)
    o, z = np.ones_like(a), np.zeros_like(a)
    return np.stack(
        [np.stack([c, z, s], -1), np.stack([z, o, z], -1), np.stack([-s, z, c], -1)], -2
    )


def _rot_z(a: FloatArray) -> FloatArray:
    c, s = np.cos(a), np.sin(a)
    o, z = np.ones_like(a), np.zeros_like(a)
    return np.stack(
        [np.stack([c, -s, z], -1), np.stack([s, c, z], -1), np.stack([z, z, o], -1)], -2
    )


def _trunk_rotation(q: FloatArray) -> FloatArray:
    """Rotation (T, 3, 3) of the upper body in body coordinates (right, up, back)."""
    return (
        _rot_y(q[:, _P["twist_left"]])
        @ _rot_z(-q[:, _P["lean_right"]])
        @ _rot_x(-q[:, _P["lean_forward"]])
    )


# --------------------------------------------------------------------------- arm kinematics


def _arm_frames(elev: FloatArray, plane: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Upper-arm direction d, and the two unit vectors n_ref, m spanning the plane
    perpendicular to it, in arm-local coordinates (lateral, up, forward); each (T, 3).

    n_ref is where a bent forearm points at ψ = 0 (forward when the arm hangs), m at
    ψ = +90° (toward the midline when the arm hangs). The frame is carried from the
    hanging arm by the rotation that raises it in its plane, so it has no singularity
    at the top.
    """
    ct, st = np.cos(elev), np.sin(elev)
    cp, sp = np.cos(plane), np.sin(plane)
    d = np.stack([st * cp, -ct, st * sp], -1)
    n_ref = np.stack([-sp * cp * (1 - ct), sp * st, ct + cp * cp * (1 - ct)], -1)
    m = np.stack([-ct - sp * sp * (1 - ct), -cp * st, sp * cp * (1 - ct)], -1)
    return d, n_ref, m


def arm_vectors(
    angles: FloatArray, upper_arm: float, forearm: float
) -> tuple[FloatArray, FloatArray]:
    """Elbow and hand positions relative to the shoulder, arm-local coordinates
    (lateral = away from the body, up, forward), from angles (T, 4) = elev, plane,
    rot, elbow. Returns (elbow (T, 3), hand (T, 3)) in metres."""
    a = np.asarray(angles, dtype=np.float64)
    if a.ndim != 2 or a.shape[1] != 4:
        raise ValueError(f"angles must have shape (T, 4), got {a.shape}")
    d, n_ref, m = _arm_frames(a[:, 0], a[:, 1])
    psi, beta = a[:, 2:3], a[:, 3:4]
    n = np.cos(psi) * n_ref + np.sin(psi) * m
    e = np.cos(beta) * d + np.sin(beta) * n
    elbow = upper_arm * d
    return elbow, elbow + forearm * e


def arm_ik(
    target: Sequence[float] | FloatArray,
    upper_arm: float,
    forearm: float,
    *,
    elbow_dir: Sequence[float] | FloatArray = (1.0, -1.0, 0.0),
    plane_hint: float = 0.0,
    rot_hint: float = 0.0,
) -> FloatArray:
    """Arm angles (4,) = elev, plane, rot, elbow putting the hand at ``target`` (3,),
    given relative to the shoulder in arm-local coordinates (lateral, up, forward), m.

    A target out of reach is pulled onto the reachable shell. Of the circle of possible
    elbow positions, the one closest to the direction ``elbow_dir`` (arm-local; default
    out and down) is chosen. ``plane_hint``/``rot_hint`` are used where the angle is
    undefined (arm straight down/up, elbow straight).
    """
    p = np.asarray(target, dtype=np.float64).reshape(3)
    if not np.isfinite(p).all():
        raise ValueError(f"target must be 3 finite numbers, got {p}")
    hint = np.asarray(elbow_dir, dtype=np.float64).reshape(3)
    l1, l2 = float(upper_arm), float(forearm)
    dist = float(np.linalg.norm(p))
    u = p / dist if dist > 1e-9 else np.array([0.0, -1.0, 0.0])
    dist = min(max(dist, abs(l1 - l2) + 1e-4), l1 + l2 - 1e-6)
    cos_int = (l1 * l1 + l2 * l2 - dist * dist) / (2 * l1 * l2)
    beta = math.pi - math.acos(min(max(cos_int, -1.0), 1.0))
    cos_g = (l1 * l1 + dist * dist - l2 * l2) / (2 * l1 * dist)
    gamma = math.acos(min(max(cos_g, -1.0), 1.0))
    w = hint - float(hint @ u) * u
    if np.linalg.norm(w) < 1e-6:  # the hint is along the shoulder–hand line
        alt = np.array([0.0, -1.0, 0.0]) if abs(u[1]) < 0.9 else np.array([1.0, 0.0, 0.0])
        w = alt - float(alt @ u) * u
    w /= np.linalg.norm(w)
    d = math.cos(gamma) * u + math.sin(gamma) * w
    d /= np.linalg.norm(d)
    elev = math.acos(min(max(-float(d[1]), -1.0), 1.0))
    plane = math.atan2(float(d[2]), float(d[0])) if math.sin(elev) > 1e-6 else plane_hint
    elbow_pos = l1 * d
    e = (u * dist - elbow_pos) / l2
    rot = rot_hint
    if math.sin(beta) > 1e-6:
        _, n_ref, m = _arm_frames(np.array([elev]), np.array([plane]))
        n = (e - math.cos(beta) * d) / math.sin(beta)
        rot = math.atan2(float(n @ m[0]), float(n @ n_ref[0]))
    return np.array([elev, plane, rot, beta])


def rot_toward(elev: float, plane: float, direction: Sequence[float]) -> float:
    """The humeral rotation ψ that bends the forearm as close as possible to
    ``direction`` (arm-local lateral, up, forward) for an upper arm at (elev, plane)."""
    v = np.asarray(direction, dtype=np.float64)
    _, n_ref, m = _arm_frames(np.array([elev]), np.array([plane]))
    return math.atan2(float(v @ m[0]), float(v @ n_ref[0]))


# --------------------------------------------------------------------------- forward kinematics


def _unit_rows(v: FloatArray) -> FloatArray:
    return np.asarray(v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), 1e-12))


def pose_to_frames(body: Body, poses: FloatArray) -> FloatArray:
    """Joint positions (T, 15, 3), sensor coordinates, of poses (T, N_POSE)."""
    q = np.asarray(poses, dtype=np.float64)
    if q.ndim == 1:
        q = q[None]
    if q.ndim != 2 or q.shape[1] != N_POSE:
        raise ValueError(f"poses must have shape (T, {N_POSE}), got {q.shape}")
    T = q.shape[0]
    out = np.zeros((T, N_JOINTS, 3))
    rt = _trunk_rotation(q)  # (T, 3, 3), body coords (right, up, back)
    # pelvis: follows the sway and half the twist
    rp = _rot_y(q[:, _P["twist_left"]] / 2.0)
    pelvis_xz = np.stack([q[:, _P["shift_right"]], np.zeros(T), -q[:, _P["shift_forward"]]], -1)
    # legs: feet planted; a bent knee shortens its leg and lowers that hip
    hips: dict[str, FloatArray] = {}
    feet: dict[str, FloatArray] = {}
    for side, s in _SIDES:
        hip_xz = pelvis_xz + rp @ np.array([s * body.hip_width / 2, 0.0, 0.0])
        foot = np.array(
            [
                s * body.stance_width / 2,
                body.foot_height,
                body.foot_back - s * body.foot_stagger / 2,
            ]
        )
        k = q[:, _P[f"knee_{side}"]]
        leg = np.sqrt(body.thigh**2 + body.shin**2 + 2 * body.thigh * body.shin * np.cos(k))
        horiz = np.hypot(hip_xz[:, 0] - foot[0], hip_xz[:, 2] - foot[2])
        hip = hip_xz.copy()
        hip[:, 1] = foot[1] + np.sqrt(np.maximum(leg**2 - horiz**2, (0.5 * leg) ** 2))
        # the pelvis tilts with a side lean (the hip on the leaning side drops)
        hip[:, 1] -= s * body.hip_width / 2 * np.sin(0.7 * q[:, _P["lean_right"]])
        hips[side], feet[side] = hip, np.broadcast_to(foot, (T, 3))
    hip_c = 0.5 * (hips["right"] + hips["left"])
    for side in ("right", "left"):
        hip, foot = hips[side], feet[side]
        a = hip - foot
        dist = np.linalg.norm(a, axis=1)
        u = a / dist[:, None]
        cos_f = (body.shin**2 + dist**2 - body.thigh**2) / (2 * body.shin * dist)
        ang = np.arccos(np.clip(cos_f, -1.0, 1.0))
        fwd = np.array([0.0, 0.0, -1.0])
        w = _unit_rows(fwd - (u @ fwd)[:, None] * u)  # knees bend forward
        out[:, INDEX[f"{side}_hip"]] = hip
        knee = foot + body.shin * (np.cos(ang)[:, None] * u + np.sin(ang)[:, None] * w)
        knee[:, 2] += body.knee_back  # where a Kinect reports the knee (behind the leg line)
        out[:, INDEX[f"{side}_knee"]] = knee
        out[:, INDEX[f"{side}_foot"]] = foot

    def upper(local: Sequence[float] | FloatArray) -> FloatArray:
        loc = np.asarray(local, dtype=np.float64)
        rotated = (rt @ loc[..., None])[..., 0] if loc.ndim == 2 else rt @ loc
        return np.asarray(hip_c + rotated)

    # As the arms go overhead a Kinect reports the torso and hip joints much higher
    # (and the neck a little): the fitted skeleton "stretches" (Kinder-Gator: the hips
    # rise 5–9 cm, the neck 1–3 cm when an adult makes a Y).
    arms_up = 0.5 * (
        min_jerk((q[:, ARM_OFFSET["right"]] - 50 * _DEG) / (110 * _DEG))
        + min_jerk((q[:, ARM_OFFSET["left"]] - 50 * _DEG) / (110 * _DEG))
    )
    lift_low = (body.stretch * arms_up)[:, None] * np.array([0.0, 1.0, 0.0])
    for side in ("right", "left"):
        out[:, INDEX[f"{side}_hip"]] += lift_low
    hip_c = hip_c + 0.25 * lift_low
    out[:, INDEX["torso"]] = (
        upper([0.0, body.torso_fraction * body.trunk, body.torso_depth]) + 0.75 * lift_low
    )
    neck = upper([0.0, body.trunk, 0.0])
    out[:, INDEX["neck"]] = neck
    rh = rt @ _rot_z(-q[:, _P["head_roll"]]) @ _rot_x(-q[:, _P["head_pitch"]])
    out[:, INDEX["head"]] = neck + rh @ np.array([0.0, body.head_neck, -0.25 * body.head_neck])
    for side, s in _SIDES:
        o = ARM_OFFSET[side]
        # the shoulder joint rises (and comes in a little) as its arm goes overhead
        lift = body.shrug * min_jerk((q[:, o] - 50 * _DEG) / (110 * _DEG))
        off = np.broadcast_to(body.shoulder_offset(side), (T, 3)).copy()
        off[:, 1] += lift
        off[:, 0] -= s * 0.3 * lift
        shoulder = upper(off)
        out[:, INDEX[f"{side}_shoulder"]] = shoulder
        elbow_l, hand_l = arm_vectors(q[:, o : o + 4], body.upper_arm, body.forearm)
        # arm-local (lateral, up, forward) → body (right, up, back)
        basis = np.stack([s * rt[:, :, 0], rt[:, :, 1], -rt[:, :, 2]], -1)  # (T, 3, 3)
        out[:, INDEX[f"{side}_elbow"]] = shoulder + np.einsum("tij,tj->ti", basis, elbow_l)
        out[:, INDEX[f"{side}_hand"]] = shoulder + np.einsum("tij,tj->ti", basis, hand_l)
    # the whole person: walked, turned, raised
    turn = _rot_y(q[:, _P["turn_left"]])
    shift = np.stack([q[:, _P["walk_right"]], q[:, _P["rise"]], -q[:, _P["walk_forward"]]], -1)
    out = np.einsum("tij,tkj->tki", turn, out) + shift[:, None, :]
    return _place(body, out)


def _place(body: Body, pts: FloatArray) -> FloatArray:
    """Body coordinates (right, up, back; origin on the floor between the feet) →
    sensor coordinates."""
    c, s = math.cos(body.facing_rad), math.sin(body.facing_rad)
    yaw = np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
    world = pts @ yaw.T + np.array([body.lateral_m, -body.sensor_height_m, body.distance_m])
    ct, st = math.cos(body.sensor_tilt_rad), math.sin(body.sensor_tilt_rad)
    # sensor axes in world coordinates (pitched up by the tilt): rows x_s, y_s, z_s
    axes = np.array([[1.0, 0.0, 0.0], [0.0, ct, -st], [0.0, st, ct]])
    return np.asarray(world @ axes.T)
