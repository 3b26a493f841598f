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


def _leg_directions(
    q: FloatArray, side: str, s: float, rp: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Thigh and shin directions and the back-of-thigh normal (each (T, 3), body
    coordinates) of a free leg, from its lift, spread and knee flexion."""
    lift, spread = q[:, _P[f"{side}_leg_lift"]], q[:, _P[f"{side}_leg_out"]]
    shin_pitch = lift - q[:, _P[f"knee_{side}"]]
    # the leg swung forward/back in its plane, that plane turned out about the
    # front-back axis: R_z(±spread) applied to sagittal directions (up, back)
    co, so = np.cos(spread), s * np.sin(spread)

    def turned_out(v_up: FloatArray, v_back: FloatArray) -> FloatArray:
        v = np.stack([-v_up * so, v_up * co, v_back], -1)
        return np.asarray(np.einsum("tij,tj->ti", rp, v))

    thigh = turned_out(-np.cos(lift), -np.sin(lift))
    shin = turned_out(-np.cos(shin_pitch), -np.sin(shin_pitch))
    back = turned_out(-np.sin(lift), np.cos(lift))
    return thigh, shin, back


def _legs(
    body: Body, q: FloatArray, pelvis_xz: FloatArray, rp: FloatArray
) -> tuple[dict[str, FloatArray], dict[str, FloatArray], dict[str, FloatArray]]:
    """Hips, feet and knees (each side (T, 3), body coordinates) of poses q (T, N_POSE).

    A planted foot (``leg_free`` 0) stands where the person stands, moved by its
    ``step_*`` fields; a bent knee shortens its leg and lowers that hip, and the knee is
    placed by two-link inverse kinematics between hip and foot. A free leg
    (``leg_free`` 1) hangs from its hip, which is held at the height the standing leg
    gives; thigh (``leg_lift``, ``leg_out``) and shin (bent back by the knee) follow by
    forward kinematics, the foot never below the floor. In between, hip height, knee
    and foot are blended, so lifting a foot and putting it down again are smooth.
    """
    T = q.shape[0]
    planted_hip: dict[str, FloatArray] = {}
    planted_foot: dict[str, FloatArray] = {}
    free_w: dict[str, FloatArray] = {}
    for side, s in _SIDES:
        hip_xz = pelvis_xz + rp @ np.array([s * body.hip_width / 2, 0.0, 0.0])
        foot = np.array(
            [
                s * body.stance_width / 2,
                body.foot_height,
                body.foot_back - s * body.foot_stagger / 2,
            ]
        )
        step_fwd, step_out = q[:, _P[f"{side}_step_forward"]], q[:, _P[f"{side}_step_out"]]
        feet_t: FloatArray = np.repeat(foot[None], T, axis=0)
        if np.any(step_fwd != 0.0) or np.any(step_out != 0.0):
            feet_t[:, 0] += s * step_out
            feet_t[:, 2] -= step_fwd
        k = q[:, _P[f"knee_{side}"]]
        leg = np.sqrt(body.thigh**2 + body.shin**2 + 2 * body.thigh * body.shin * np.cos(k))
        horiz = np.hypot(hip_xz[:, 0] - feet_t[:, 0], hip_xz[:, 2] - feet_t[:, 2])
        hip = hip_xz.copy()
        hip[:, 1] = foot[1] + np.sqrt(np.maximum(leg**2 - horiz**2, (0.5 * leg) ** 2))
        planted_hip[side], planted_foot[side] = hip, feet_t
        free_w[side] = np.clip(q[:, _P[f"{side}_leg_free"]], 0.0, 1.0)
    free = any(bool(np.any(w > 0.0)) for w in free_w.values())
    if free:
        # the height the standing leg(s) give the hips (both legs off the floor, as
        # in a tuck jump: where the two would hold them)
        sup_r = 1.02 - free_w["right"]
        sup_l = 1.02 - free_w["left"]
        y_r, y_l = planted_hip["right"][:, 1], planted_hip["left"][:, 1]
        stand_y = (sup_r * y_r + sup_l * y_l) / (sup_r + sup_l)
    hips: dict[str, FloatArray] = {}
    for side, s in _SIDES:
        hip = planted_hip[side]
        if free:
            hip = hip.copy()
            hip[:, 1] += free_w[side] * (stand_y - hip[:, 1])
        # the pelvis tilts with a side lean (the hip on the leaning side drops)
        hip[:, 1] -= s * body.hip_width / 2 * np.sin(0.7 * q[:, _P["lean_right"]])
        hips[side] = hip
    feet: dict[str, FloatArray] = {}
    knees: dict[str, FloatArray] = {}
    fwd = np.array([0.0, 0.0, -1.0])
    for side, s in _SIDES:
        hip, foot_t = hips[side], planted_foot[side]
        a = hip - foot_t
        dist = np.linalg.norm(a, axis=1)
        u = a / dist[:, None]
        cos_f = (body.shin**2 + dist**2 - body.thigh**2) / (2 * body.shin * dist)
        ang = np.arccos(np.clip(cos_f, -1.0, 1.0))
        w_dir = _unit_rows(fwd - (u @ fwd)[:, None] * u)  # knees bend forward
        knee = foot_t + body.shin * (np.cos(ang)[:, None] * u + np.sin(ang)[:, None] * w_dir)
        knee[:, 2] += body.knee_back  # where a Kinect reports the knee (behind the leg line)
        w = free_w[side]
        if np.any(w > 0.0):
            thigh_d, shin_d, back = _leg_directions(q, side, s, rp)
            knee_free = hip + body.thigh * thigh_d
            foot_free = knee_free + body.shin * shin_d
            knee = knee + w[:, None] * (knee_free + body.knee_back * back - knee)
            foot_t = foot_t + w[:, None] * (foot_free - foot_t)
            foot_t[:, 1] = np.maximum(foot_t[:, 1], body.foot_height)
        feet[side], knees[side] = foot_t, knee
    return hips, feet, knees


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
    hips, feet, knees = _legs(body, q, pelvis_xz, rp)
    hip_c = 0.5 * (hips["right"] + hips["left"])
    for side in ("right", "left"):
        out[:, INDEX[f"{side}_hip"]] = hips[side]
        out[:, INDEX[f"{side}_knee"]] = knees[side]
        out[:, INDEX[f"{side}_foot"]] = feet[side]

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
    # Bent forward past 12°, a Kinect reports the hips and knees lower and further back
    # (Kinder-Gator bows of 45–60°: hips 11–28 cm down and 6–18 cm back, knees 7–14 cm
    # down and 2–13 cm back, the thighs 10–30 % shorter).
    bend = min_jerk((q[:, _P["lean_forward"]] - 12 * _DEG) / (35 * _DEG))
    if np.any(bend > 0.0):
        hb = (body.height_m * bend)[:, None]
        for side in ("right", "left"):
            out[:, INDEX[f"{side}_hip"]] += hb * np.array([0.0, -0.13, 0.09])
            out[:, INDEX[f"{side}_knee"]] += hb * np.array([0.0, -0.07, 0.06])
    hip_c = hip_c + 0.25 * lift_low
    out[:, INDEX["torso"]] = (
        upper([0.0, body.torso_fraction * body.trunk, body.torso_depth]) + 0.75 * lift_low
    )
    neck = upper([0.0, body.trunk, 0.0])
    out[:, INDEX["neck"]] = neck
    rh = rt @ _rot_z(-q[:, _P["head_roll"]]) @ _rot_x(-q[:, _P["head_pitch"]])
    if np.any(q[:, _P["head_yaw"]] != 0.0):
        rh = rh @ _rot_y(q[:, _P["head_yaw"]])
    out[:, INDEX["head"]] = neck + rh @ np.array([0.0, body.head_neck, -0.25 * body.head_neck])
    for side, s in _SIDES:
        o = ARM_OFFSET[side]
        # the shoulder joint rises (and comes in a little) as its arm goes overhead
        lift = body.shrug * min_jerk((q[:, o] - 50 * _DEG) / (110 * _DEG))
        off = np.broadcast_to(body.shoulder_offset(side), (T, 3)).copy()
        off[:, 1] += lift
        if np.any(q[:, _P["shrug"]] != 0.0):
            off[:, 1] += q[:, _P["shrug"]]
        if np.any(q[:, _P[f"{side}_protract"]] != 0.0):
            off[:, 2] -= q[:, _P[f"{side}_protract"]]  # forward = −back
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


def arm_ik_many(
    targets: FloatArray,
    upper_arm: float,
    forearm: float,
    *,
    elbow_dir: Sequence[float] | FloatArray = (1.0, -1.0, 0.0),
    plane_hint: float = 0.0,
    rot_hint: float = 0.0,
) -> FloatArray:
    """:func:`arm_ik` for many hand targets at once: ``targets`` (T, 3) relative to the
    shoulder, arm-local (lateral, up, forward), m; ``elbow_dir`` (3,) or (T, 3).
    Returns angles (T, 4) = elev, plane, rot, elbow."""
    p = np.asarray(targets, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 3:
        raise ValueError(f"targets must have shape (T, 3), got {p.shape}")
    if not np.isfinite(p).all():
        raise ValueError("targets must be finite")
    T = len(p)
    hint = np.broadcast_to(np.asarray(elbow_dir, dtype=np.float64), (T, 3))
    l1, l2 = float(upper_arm), float(forearm)
    dist = np.linalg.norm(p, axis=1)
    u = np.where(dist[:, None] > 1e-9, p / np.maximum(dist, 1e-12)[:, None], [0.0, -1.0, 0.0])
    dist = np.clip(dist, abs(l1 - l2) + 1e-4, l1 + l2 - 1e-6)
    cos_int = (l1 * l1 + l2 * l2 - dist * dist) / (2 * l1 * l2)
    beta = math.pi - np.arccos(np.clip(cos_int, -1.0, 1.0))
    cos_g = (l1 * l1 + dist * dist - l2 * l2) / (2 * l1 * dist)
    gamma = np.arccos(np.clip(cos_g, -1.0, 1.0))
    w = hint - np.sum(hint * u, axis=1)[:, None] * u
    bad = np.linalg.norm(w, axis=1) < 1e-6
    if bad.any():  # the hint is along the shoulder–hand line
        alt = np.where(np.abs(u[:, 1:2]) < 0.9, [[0.0, -1.0, 0.0]], [[1.0, 0.0, 0.0]])
        w_alt = alt - np.sum(alt * u, axis=1)[:, None] * u
        w = np.where(bad[:, None], w_alt, w)
    w = _unit_rows(w)
    d = _unit_rows(np.cos(gamma)[:, None] * u + np.sin(gamma)[:, None] * w)
    elev = np.arccos(np.clip(-d[:, 1], -1.0, 1.0))
    plane = np.where(np.sin(elev) > 1e-6, np.arctan2(d[:, 2], d[:, 0]), plane_hint)
    e = (u * dist[:, None] - l1 * d) / l2
    _, n_ref, m = _arm_frames(elev, plane)
    sb = np.sin(beta)
    n = (e - np.cos(beta)[:, None] * d) / np.maximum(sb, 1e-12)[:, None]
    rot = np.where(
        sb > 1e-6, np.arctan2(np.sum(n * m, axis=1), np.sum(n * n_ref, axis=1)), rot_hint
    )
    return np.stack([elev, plane, rot, beta], -1)


def rot_toward_many(elev: FloatArray, plane: FloatArray, direction: FloatArray) -> FloatArray:
    """:func:`rot_toward` for arrays: ``elev``, ``plane`` (T,), ``direction`` (3,) or
    (T, 3) arm-local; returns ψ (T,)."""
    e = np.asarray(elev, dtype=np.float64)
    v = np.broadcast_to(np.asarray(direction, dtype=np.float64), (len(e), 3))
    _, n_ref, m = _arm_frames(e, np.asarray(plane, dtype=np.float64))
    return np.asarray(np.arctan2(np.sum(v * m, axis=1), np.sum(v * n_ref, axis=1)))
