"""Background movement scripts of the arms: pointing, "stop", pushing a button,
throwing, drawing in the air, swiping, "come here", hands on the head, scratching the
head, shrugging.

One-armed gestures use the step's ``handedness`` arm. Hand paths (drawing, swiping,
pushing, touching the head) are placed relative to the shoulder and turned into joint
angles by inverse kinematics (:func:`~models.human.kinematics.arm_ik_many`); the
others are key poses in joint space. Ranges: see :mod:`models.human.moves_body`.
"""

from __future__ import annotations

import math
from typing import Final

import numpy as np

from models.body import FloatArray
from models.human.kinematics import arm_ik, rot_toward
from models.human.scripting import (
    _active_span,
    _amp,
    _arm_path,
    _bump,
    _deg,
    _drop,
    _finish,
    _freq,
    _keys,
    _schedule,
    _side_sign,
)
from models.human.signals import _drift
from models.human.steps import _arm_travel, _base, _Ctx, _hold_arm, _scaled, _u
from models.human.vocabulary import _DEG, _P, ARM_OFFSET, Handedness


def _with_arm(c: _Ctx, q: FloatArray, side: Handedness, arm: FloatArray) -> FloatArray:
    """A copy of poses ``q`` whose arm ``side`` follows ``arm`` (T, 4) plus the sway
    already in ``q`` (relative to rest)."""
    o = ARM_OFFSET[side]
    out = q.copy()
    out[:, o : o + 4] = arm + (q[:, o : o + 4] - c.rest[o : o + 4])
    return out


def _path_span(
    c: _Ctx, core_arm: FloatArray, side: Handedness, quick: float = 0.6
) -> tuple[tuple[float, float, float, float], float, float]:
    """Phases and span of a step whose arm ``side`` goes to ``core_arm`` (4,) first;
    ``quick`` < 1 for gestures made faster than a reach (a pointing arm is up in
    about half a second)."""
    o = ARM_OFFSET[side]
    probe = c.rest.copy()
    probe[o : o + 4] = core_arm
    return _active_span(c, quick * _arm_travel(probe, c.start), quick * _arm_travel(probe, c.rest))


def _free_arm(c: _Ctx, q: FloatArray, side: Handedness) -> None:
    """The arm not gesturing: hanging (the rest pose, most often) or bent, the hand in
    front of the belly or on the hip (poses q changed in place)."""
    g = c.rng
    if g.random() < 0.7:
        return
    e, p = _deg(10, 45, c), _deg(-10, 100, c)
    arm = np.array([e, p, rot_toward(e, p, [_u(g, -1.0, 0.2), 0.0, 1.0]), _deg(40, 110, c)])
    _hold_arm(c, q, side, arm, 2.0)


def _lean_into(c: _Ctx, q: FloatArray, side: Handedness, size: float = 1.0) -> None:
    """Reaching forward with the arm ``side``: the shoulder brought forward, the chest
    turned a little toward that arm's side forward, the trunk leaning in (adds to
    poses q in place; ``size`` scales it)."""
    g, h = c.rng, c.body.height_m
    q[:, _P[f"{side}_protract"]] += _u(g, 0.005, 0.06) * h * size
    q[:, _P["twist_left"]] += _side_sign(side) * _deg(0, 20, c) * size
    q[:, _P["lean_forward"]] += _deg(-3, 10, c) * size


# --------------------------------------------------------------------------- pointing


def _mv_point(c: _Ctx) -> FloatArray:
    """Pointing at the camera: one straight arm forward, held (now and then a small
    jab toward the target)."""
    g, amp = c.rng, c.step.amplitude
    q = _base(c, 0.6)
    o = ARM_OFFSET[c.dom]
    arm = np.array([_deg(35, 100, c), _deg(55, 105, c), _deg(-30, 30, c), _deg(0, 40, c)])
    _hold_arm(c, q, c.dom, _scaled(c.rest[o : o + 4], arm, amp), 2.0)
    _free_arm(c, q, c.other)
    _lean_into(c, q, c.dom)
    ph = _path_span(c, arm, c.dom)[0]
    act = np.zeros_like(q)
    if g.random() < 0.35:  # jabs: the elbow bends a little and straightens
        _, t0, t1 = _active_span(c)
        starts, k = _schedule(c, (t0 + 0.2, t1), int(g.choice([1, 2, 3])), 0.5, (0.1, 0.5))
        for s0 in starts:
            act[:, o + 3] += _deg(10, 35, c) * _bump(c.t, s0, 0.25 * k, 0.0, 0.25 * k)
    return _finish(c, q, act, ph)


def _mv_stop(c: _Ctx) -> FloatArray:
    """ "Stop!": an arm (sometimes both) held forward, the elbow a little bent, the
    hand up, palm toward the other person."""
    g, b, amp = c.rng, c.body, _amp(c, 0.5, 1.2)
    L = b.arm_length
    q = _base(c, 0.6)
    both = g.random() < 0.25
    arms = [c.dom, c.other] if both else [c.dom]
    first = None
    for side in arms:
        tgt = [_u(g, -0.25, 0.2) * L, _u(g, -0.2, 0.4) * L, _u(g, 0.72, 0.99) * L * amp]
        ang = arm_ik(
            tgt, b.upper_arm, b.forearm, elbow_dir=[_u(g, 0.2, 1.0), -1.0, _u(g, -0.3, 0.2)]
        )
        _hold_arm(c, q, side, ang, 2.0)
        first = ang if first is None else first
    assert first is not None
    if not both:
        _free_arm(c, q, c.other)
    _lean_into(c, q, c.dom, 0.5 if both else 1.0)
    q[:, _P[f"{c.dom}_protract"]] += _u(g, 0.0, 0.03) * b.height_m  # the palm pushed out
    ph, t0, t1 = _path_span(c, first, c.dom)
    act = np.zeros_like(q)
    if g.random() < 0.5:  # the hand pushed forward once or twice with the word
        starts, _ = _schedule(c, (t0, t1), int(g.choice([1, 2])), 0.6, (0.1, 0.4))
        o = ARM_OFFSET[c.dom]
        for s0 in starts:
            act[:, o + 3] -= min(float(first[3]), _deg(5, 25, c)) * _bump(c.t, s0, 0.2, 0.1, 0.3)
    return _finish(c, q, act, ph)


def _mv_push_button(c: _Ctx) -> FloatArray:
    """Pushing an imaginary button in front: the hand goes from near the chest straight
    forward, 1–3 times."""
    g, b, sp, amp = c.rng, c.body, c.step.speed, _amp(c, 0.5, 1.2)
    L = b.arm_length
    q = _base(c, 0.6)
    side = c.dom
    lat = _u(g, -0.3, 0.15) * L
    up = _u(g, -0.4, 0.25) * L
    far = np.array([lat + _u(g, -0.05, 0.05) * L, up, min(_u(g, 0.82, 1.0) * amp, 0.995) * L])
    if g.random() < 0.3:  # the arm held out, each push a small jab from the shoulder
        near = far - np.array([0.0, 0.0, _u(g, 0.08, 0.2) * L])
    else:
        near = np.array([lat, up - _u(g, 0.0, 0.15) * L, _u(g, 0.4, 0.75) * L])
    elbow_dir = [_u(g, 0.3, 1.0), -1.0, _u(g, -0.3, 0.1)]
    near_ang = arm_ik(near, b.upper_arm, b.forearm, elbow_dir=elbow_dir)
    ph, t0, t1 = _path_span(c, near_ang, side)
    n = int(g.choice([1, 2, 2, 3]))
    out_t, hold, back = _u(g, 0.2, 0.45) / sp, _u(g, 0.1, 1.0) / sp, _u(g, 0.25, 0.55) / sp
    starts, k = _schedule(c, (t0, t1), n, out_t + hold + back, (0.0, 0.5 / sp))
    # each push goes out from near the chest; between pushes the hand comes back only
    # part of the way, and after the last it stays out until the arm is lowered
    times, keys = [0.0], [near]
    for i, s0 in enumerate(starts):
        back_to = near if i == 0 else 0.5 * (near + far)
        times += [s0, s0 + k * out_t, s0 + k * (out_t + hold)]
        keys += [back_to, far, far]
        if i < len(starts) - 1:
            times.append(s0 + k * (out_t + hold + back))
            keys.append(0.5 * (near + far))
    path = _keys(c.t, times, np.array(keys))
    arm = _arm_path(c, side, path, elbow_dir)
    core = _with_arm(c, q, side, arm)
    _free_arm(c, core, c.other)
    _lean_into(c, core, side)
    return _finish(c, core, None, ph)


# --------------------------------------------------------------------------- throwing


def _mv_throw(c: _Ctx) -> FloatArray:
    """An overhand throw with the ``handedness`` arm: the arm cocked back and up with
    the trunk turned away, a fast swing forward over the shoulder with the trunk
    turning through, a follow-through down across the body."""
    g, b, sp, amp = c.rng, c.body, c.step.speed, _amp(c, 0.5, 1.3)
    h = b.height_m
    side, other = c.dom, c.other
    sd = _side_sign(side)
    q = _base(c, 0.6)
    act = np.zeros_like(q)
    o, oo = ARM_OFFSET[side], ARM_OFFSET[other]
    far = g.random() < 0.5  # "as far as you can": bigger wind-up, more trunk
    wind = _u(g, 0.35, 0.8) / sp
    throw = _u(g, 0.3, 0.7) / sp
    follow = _u(g, 0.2, 0.45) / sp
    back = _u(g, 0.4, 0.8) / sp
    rep = wind + throw + follow + back
    ph, t0, t1 = _active_span(c, _drop(c) + 0.3, 0.5)
    n = 1 if g.random() < 0.8 else 2
    starts, k = _schedule(c, (t0, t1), n, rep, (0.3 / sp, 1.0 / sp))
    e_c, p_c = _deg(95, 160, c), _deg(-45, 15, c)
    cocked = np.array([e_c, p_c, rot_toward(e_c, p_c, [0.0, 1.0, -0.6]), _deg(70, 160, c)])
    e_r, p_r = _deg(70, 150, c), _deg(20, 110, c)
    release = np.array([e_r, p_r, rot_toward(e_r, p_r, [0.0, 0.6, 1.0]), _deg(10, 45, c)])
    e_f, p_f = _deg(25, 90, c), _deg(80, 140, c)
    finish = np.array([e_f, p_f, rot_toward(e_f, p_f, [-0.5, -0.3, 1.0]), _deg(5, 110, c)])
    twist_scale = 1.0
    # young children often throw with an immature pattern (the arm chops down in front
    # of the body from beside the head, the elbow bent, little reach or trunk turn)
    kind = g.random() * (0.55 if h < 1.3 else 1.0)
    if kind < 0.2:  # the hand up beside the head, then a chop down close to the body
        L = b.arm_length
        elbow_dir = [1.0, -0.5, _u(g, -0.3, 0.3)]

        def at(
            lat: tuple[float, float], up: tuple[float, float], fwd: tuple[float, float]
        ) -> FloatArray:
            tgt = [_u(g, *lat) * L, _u(g, *up) * L, _u(g, *fwd) * L]
            return arm_ik(tgt, b.upper_arm, b.forearm, elbow_dir=elbow_dir)

        cocked = at((0.0, 0.3), (0.3, 0.8), (-0.2, 0.2))
        release = at((-0.1, 0.2), (-0.1, 0.4), (0.25, 0.55))
        finish = at((-0.3, 0.1), (-0.6, -0.2), (0.15, 0.45))
        twist_scale = 0.3
    elif kind < 0.4:  # underarm: back low, forward and up
        e_c, p_c = _deg(35, 75, c), _deg(-55, -20, c)
        cocked = np.array([e_c, p_c, c.rest[o + 2], _deg(5, 40, c)])
        e_r, p_r = _deg(50, 100, c), _deg(70, 100, c)
        release = np.array([e_r, p_r, c.rest[o + 2], _deg(5, 35, c)])
    rest_arm = c.rest[o : o + 4]
    # the swing forward: at most ~8 rad/s at the shoulder (peak of a minimum-jerk move),
    # the trunk turning and the shoulder coming forward add to the hand's speed
    throw_t = max(throw, 1.875 * float(np.max(np.abs(release - cocked))) / 8.0)
    wind_t = max(wind, 1.875 * float(np.max(np.abs(cocked - rest_arm))) / 8.0)
    twist_back = _deg(10, 30, c) * amp * (1.2 if far else 1.0) * twist_scale
    twist_thru = _deg(5, 25, c) * amp * twist_scale
    lean = _deg(0, 45, c) * amp
    protract = _u(g, 0.0, 0.07) * h * twist_scale  # the shoulder follows the ball
    guide = twist_scale == 1.0 and g.random() < 0.45  # the other arm points ahead
    e_g, p_g = _deg(30, 90, c), _deg(50, 100, c)
    guide_arm = np.array([e_g, p_g, c.rest[oo + 2], _deg(5, 40, c)])
    step = g.random() < 0.5  # a step forward with the other foot
    side_on = _deg(30, 80, c) if g.random() < 0.3 else 0.0  # standing side-on at first
    q[:, _P["turn_left"]] += sd * side_on
    for s0 in starts:
        tk = s0 + k * np.cumsum([0.0, wind_t, throw_t, follow, back])
        arm = _keys(c.t, tk, np.array([rest_arm, cocked, release, finish, rest_arm]))
        act[:, o : o + 4] += arm - rest_arm
        if s0 == starts[0]:  # facing the target from the first throw on
            act[:, _P["turn_left"]] -= (
                sd * side_on * _keys(c.t, tk, np.array([0.0, 0.0, 0.7, 1.0, 1.0]))[:, 0]
            )
        act[:, _P["twist_left"]] += (
            sd
            * _keys(c.t, tk, np.array([0.0, -twist_back, twist_thru * 0.5, twist_thru, 0.0]))[:, 0]
        )
        act[:, _P[f"{side}_protract"]] += (
            protract * _keys(c.t, tk, np.array([0.0, 0.0, 1.0, 0.8, 0.0]))[:, 0]
        )
        act[:, _P["lean_forward"]] += _keys(
            c.t, tk, np.array([0.0, -_deg(0, 15, c), 0.5 * lean, lean, 0.0])
        )[:, 0]
        act[:, _P["lean_right"]] += (
            sd * _keys(c.t, tk, np.array([0.0, _deg(0, 10, c), 0.0, -_deg(0, 10, c), 0.0]))[:, 0]
        )
        if guide:
            gw = _keys(c.t, tk, np.array([0.0, 1.0, 0.6, 0.0, 0.0]))[:, 0]
            act[:, oo : oo + 4] += gw[:, None] * (guide_arm - c.rest[oo : oo + 4])
        if step:
            fr = _bump(c.t, tk[0] + 0.3 * (tk[1] - tk[0]), 0.12, 0.1, 0.12)
            act[:, _P[f"{other}_leg_free"]] += fr
            act[:, _P[f"{other}_leg_lift"]] += _deg(15, 35, c) * fr
            act[:, _P[f"knee_{other}"]] += _deg(15, 35, c) * fr
            stepped = _keys(
                c.t,
                [tk[0] + 0.3 * (tk[1] - tk[0]), tk[0] + 0.3 * (tk[1] - tk[0]) + 0.34, tk[3], tk[4]],
                np.array([0.0, 1.0, 1.0, 0.0]),
            )[:, 0]
            act[:, _P[f"{other}_step_forward"]] += _u(g, 0.05, 0.2) * h * stepped
            act[:, _P["shift_forward"]] += (
                _u(g, 0.02, 0.08) * h * _keys(c.t, tk, np.array([0.0, -0.5, 0.5, 1.0, 0.0]))[:, 0]
            )
    return _finish(c, q, act, ph)


# --------------------------------------------------------------------------- drawing

#: Shapes and letters as strokes (polylines) in a unit box [-1, 1]² (x right, y up).
_SHAPES: Final[dict[str, tuple[tuple[tuple[float, float], ...], ...]]] = {
    "circle": (tuple((math.sin(a), math.cos(a)) for a in np.linspace(0, 2 * math.pi, 25)),),
    "square": (((-1, 1), (1, 1), (1, -1), (-1, -1), (-1, 1)),),
    "triangle": (((0, 1), (0.9, -0.8), (-0.9, -0.8), (0, 1)),),
    "A": (((-0.8, -1), (0, 1), (0.8, -1)), ((-0.45, -0.1), (0.45, -0.1))),
    "C": (
        tuple(
            (0.9 * math.cos(a), math.sin(a))
            for a in np.linspace(0.25 * math.pi, 1.75 * math.pi, 16)
        ),
    ),
    "K": (((-0.7, 1), (-0.7, -1)), ((0.7, 1), (-0.7, 0), (0.7, -1))),
    "M": (((-0.9, -1), (-0.9, 1), (0, 0), (0.9, 1), (0.9, -1)),),
    "X": (((-0.8, 1), (0.8, -1)), ((0.8, 1), (-0.8, -1))),
    "Z": (((-0.8, 1), (0.8, 1), (-0.8, -1), (0.8, -1)),),
    "star": (((0, 1), (0.59, -0.81), (-0.95, 0.31), (0.95, 0.31), (-0.59, -0.81), (0, 1)),),
}


def _polyline(points: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Cumulative arc length (K,) and points (K, 2) of a polyline."""
    seg = np.linalg.norm(np.diff(points, axis=0), axis=1)
    return np.r_[0.0, np.cumsum(seg)], points


def _mv_draw(c: _Ctx) -> FloatArray:
    """Drawing a shape (circle, square, triangle) or letters (A, C, K, M, X, …) in the
    air with the ``handedness`` hand: the hand comes up in front of the body, traces the
    strokes at once on a plane there (moving between strokes with the "pen" lifted)
    and goes back down as soon as the drawing is done.

    Kinder-Gator (tuning participants): big letters — 1–2.4 shoulder widths tall, from
    the belly to a little above the shoulders, 1.1–1.7 in front of the torso — drawn
    fast (the hand's median speed 2–5.5 shoulder widths a second) in 1.4–3 s; the hand
    is rarely above the head and hardly waits before or after."""
    g, b, sp, amp = c.rng, c.body, c.step.speed, _amp(c, 0.5, 1.3)
    h, L = b.height_m, b.arm_length
    q = _base(c, 0.6)
    side = c.dom
    o = ARM_OFFSET[side]
    names = list(_SHAPES)
    shape = str(g.choice(names))
    size = _u(g, 0.1, 0.24) * h * amp  # half the shape's height
    width = size * _u(g, 0.6, 1.3)
    centre = np.array([_u(g, -0.3, 0.2) * L, _u(g, -0.1, 0.1) * h, _u(g, 0.55, 0.92) * L])
    v = _u(g, 0.4, 1.1) * sp * h  # hand speed along the strokes (m/s)
    loops = int(g.choice([1, 1, 2, 3])) if shape == "circle" else int(g.choice([1, 1, 2]))
    strokes = [np.array(s, dtype=np.float64) for s in _SHAPES[shape]] * loops
    # timeline: each stroke at constant speed with smooth ends; pen-up moves between
    times: list[float] = []
    pts: list[FloatArray] = []
    t = 0.0
    for i, s in enumerate(strokes):
        xy = s * np.array([width, size])
        if i > 0:  # the pen lifted: to the next stroke's start, a little toward the body
            gap = float(np.linalg.norm(xy[0] - pts[-1][:2]))
            mid = 0.5 * (pts[-1] + np.r_[xy[0], -0.04 * h])
            t += max(gap / v, 0.15)
            times += [t - 0.5 * max(gap / v, 0.15), t]
            pts += [mid, np.r_[xy[0], 0.0]]
        arc, _ = _polyline(xy)
        n_pts = len(xy)
        seg_t = arc / v
        for k in range(n_pts):
            if i == 0 and k == 0:
                times.append(t)
                pts.append(np.r_[xy[0], 0.0])
                continue
            if k == 0:
                continue
            times.append(t + seg_t[k] + 0.05 * k / max(n_pts - 1, 1))
            pts.append(np.r_[xy[k], 0.0])
        t = times[-1]
    total = times[-1]
    first = centre + np.array([pts[0][0], pts[0][1], 0.0])
    elbow_dir = [_u(g, 0.3, 1.0), -1.0, _u(g, -0.4, 0.1)]
    first_ang = arm_ik(first, b.upper_arm, b.forearm, elbow_dir=elbow_dir)
    ph, t0, t1 = _active_span(c, _drop(c) + 0.2, 0.3)
    travel = float(np.max(np.abs(first_ang - c.rest[o : o + 4])))
    reach = (0.25 + 0.3 * travel) * _u(g, 0.9, 1.2) / sp
    back = (0.25 + 0.25 * travel) * _u(g, 0.9, 1.2) / sp
    wait, linger = _u(g, 0.0, 0.3) / sp, _u(g, 0.0, 0.4) / sp
    need = reach + wait + total + linger + back
    quick = min(max((t1 - t0) / need, 0.45), 1.0)  # a short step: everything quicker
    s0 = t0 + _u(g, 0.0, 0.7) * max(t1 - t0 - quick * need, 0.0)
    d0 = s0 + quick * (reach + wait)  # the drawing starts
    tk = d0 + quick * np.array(times)
    # along each polyline segment the hand moves at constant speed (linear)
    p = np.array(pts)
    local = np.stack([np.interp(c.t, tk, p[:, j]) for j in range(3)], -1)
    arm = _arm_path(c, side, centre + local, elbow_dir)
    w = _bump(c.t, s0, quick * reach, quick * (wait + total + linger), quick * back)
    act = np.zeros_like(q)
    act[:, o : o + 4] = w[:, None] * (arm - c.rest[o : o + 4])
    # the shoulder brought forward, the trunk leaning in a little, hardly turning
    act[:, _P[f"{side}_protract"]] += _u(g, 0.0, 0.025) * h * w
    act[:, _P["twist_left"]] += _side_sign(side) * _deg(0, 7, c) * w
    act[:, _P["lean_forward"]] += _deg(-2, 10, c) * w
    _free_arm(c, q, c.other)
    return _finish(c, q, act, ph)


def _mv_swipe(c: _Ctx) -> FloatArray:
    """Swiping across an imaginary screen in front: the ``handedness`` hand sweeps
    sideways at chest height (left to right or right to left), 1–3 times, pulled back
    a little between swipes."""
    g, b, sp, amp = c.rng, c.body, c.step.speed, _amp(c, 0.5, 1.3)
    L = b.arm_length
    q = _base(c, 0.6)
    side = c.dom
    outward = g.random() < 0.5  # toward this hand's own side (or across the body)
    wide = _u(g, 0.25, 0.65) * L * amp
    lat0, lat1 = -wide, _u(g, 0.2, 0.6) * L * amp
    if not outward:
        lat0, lat1 = lat1, lat0
    up = _u(g, -0.7, 0.7) * L
    fwd = _u(g, 0.5, 0.9) * L
    a = np.array([lat0, up, fwd])
    z = np.array([lat1, up + _u(g, -0.1, 0.1) * L, fwd])
    ret = 0.5 * (a + z) + np.array([0.0, -_u(g, 0.0, 0.15) * L, -_u(g, 0.1, 0.3) * L])
    elbow_dir = [_u(g, 0.3, 1.0), -1.0, _u(g, -0.3, 0.1)]
    a_ang = arm_ik(a, b.upper_arm, b.forearm, elbow_dir=elbow_dir)
    ph, t0, t1 = _path_span(c, a_ang, side)
    n = int(g.choice([1, 2, 3, 4]))
    sw, back = _u(g, 0.08, 0.3) / sp, _u(g, 0.2, 0.6) / sp
    starts, k = _schedule(c, (t0, t1), n, sw + back, (0.0, 0.3 / sp))
    times, keys = [0.0], [a]
    for i, s0 in enumerate(starts):
        times += [s0, s0 + k * sw]
        keys += [a, z]
        if i < len(starts) - 1:
            times += [s0 + k * (sw + 0.5 * back), s0 + k * (sw + back)]
            keys += [ret, a]
    path = _keys(c.t, times, np.array(keys))
    arm = _arm_path(c, side, path, elbow_dir)
    core = _with_arm(c, q, side, arm)
    _free_arm(c, core, c.other)
    _lean_into(c, core, side, 0.7)
    return _finish(c, core, None, ph)


# --------------------------------------------------------------------------- signals


def _mv_beckon(c: _Ctx) -> FloatArray:
    """ "Come here": the ``handedness`` arm held out in front at chest height, the
    forearm curling toward the body and out again 1–4 times (quick flicks or one or two
    slow pulls), then lowered — a wave is a hand above the shoulder swinging side to
    side; this is in front, toward and away, and brief.

    Kinder-Gator (tuning participants): the arm forward (raised 40–90°, the hand ~1.7
    shoulder widths ahead), the elbow curling from nearly straight to ~100°, for 1–2.5 s
    of a 3.5–5 s trial; hardly any sideways swing, the chest hardly turning."""
    g, b, sp, amp = c.rng, c.body, c.step.speed, _amp(c, 0.4, 1.3)
    h = b.height_m
    q = _base(c, 0.6)
    side = c.dom
    o = ARM_OFFSET[side]
    elev, plane = _deg(35, 90, c), _deg(65, 100, c)
    rot = rot_toward(elev, plane, [_u(g, -0.3, 0.2), _u(g, 0.2, 1.0), 1.0])
    open_el, curl = _deg(0, 35, c), min(_deg(50, 120, c) * amp, 145 * _DEG)
    arm = np.array([elev, plane, rot, open_el])
    ph, t0, t1 = _active_span(c, _drop(c) + 0.2, 0.3)
    travel = float(np.max(np.abs(arm - c.rest[o : o + 4])))
    reach = (0.25 + 0.3 * travel) * _u(g, 0.9, 1.2) / sp
    back = (0.25 + 0.25 * travel) * _u(g, 0.9, 1.2) / sp
    quick = g.random() < 0.6  # flicks of the forearm, or one or two slow pulls
    f = _freq(c, 1.5, 3.5, 4.0) if quick else _freq(c, 0.7, 1.3, 1.6)
    n = int(g.choice([2, 3, 3, 4])) if quick else int(g.choice([1, 2]))
    wait, linger = _u(g, 0.0, 0.3) / sp, _u(g, 0.0, 0.5) / sp
    need = reach + wait + n / f + linger + back
    k = min(max((t1 - t0) / need, 0.45), 1.0)
    s0 = t0 + _u(g, 0.0, 0.7) * max(t1 - t0 - k * need, 0.0)
    g0, g1 = s0 + k * (reach + wait), s0 + k * (reach + wait + n / f)
    on = (c.t >= g0) & (c.t <= g1)
    pull = np.where(on, (1.0 - np.cos(2 * math.pi * f / k * (c.t - g0))) / 2.0, 0.0)
    w = _bump(c.t, s0, k * reach, k * (wait + n / f + linger), k * back)
    act = np.zeros_like(q)
    act[:, o : o + 4] = w[:, None] * (arm - c.rest[o : o + 4]) + _drift(
        c.t, g, 1.5 * _DEG, 0.1, 0.7
    )[:, None] * w[:, None]
    act[:, o + 3] += curl * pull
    act[:, o] -= _deg(0, 10, c) * pull  # the upper arm follows a little
    act[:, _P[f"{side}_protract"]] += _u(g, 0.0, 0.02) * h * w
    act[:, _P["twist_left"]] += _side_sign(side) * _deg(0, 6, c) * w
    act[:, _P["lean_forward"]] += _deg(-2, 6, c) * w
    _free_arm(c, q, c.other)
    return _finish(c, q, act, ph)


def _head_target(c: _Ctx, side: Handedness, where: str) -> FloatArray:
    """A hand target (3,) on the head (``top``, ``side``, ``back``) for the arm
    ``side``, relative to its shoulder in arm-local coordinates (lateral, up, forward)."""
    g, b = c.rng, c.body
    h = b.height_m
    up_head = b.shoulder_drop + b.head_neck * _u(g, 0.9, 1.45)
    if where == "top":
        lat = -b.shoulder_width / 2 + _u(g, 0.0, 0.06) * h
        return np.array([lat, up_head, _u(g, -0.03, 0.04) * h])
    if where == "side":
        lat = -b.shoulder_width / 2 + _u(g, 0.05, 0.09) * h
        return np.array(
            [lat, b.shoulder_drop + b.head_neck * _u(g, 0.7, 1.1), _u(g, -0.03, 0.03) * h]
        )
    lat = -b.shoulder_width / 2 + _u(g, 0.0, 0.06) * h
    return np.array([lat, b.shoulder_drop + b.head_neck * _u(g, 0.8, 1.2), -_u(g, 0.03, 0.07) * h])


def _mv_hands_on_head(c: _Ctx) -> FloatArray:
    """Both hands on the head (on top or at the back), the elbows out, held."""
    g, b = c.rng, c.body
    q = _base(c, 0.6)
    where = "top" if g.random() < 0.6 else "back"
    elbow_dir = [1.0, _u(g, -0.6, 0.2), _u(g, 0.2, 0.8)]
    first = None
    for side in ("right", "left"):
        ang = arm_ik(_head_target(c, side, where), b.upper_arm, b.forearm, elbow_dir=elbow_dir)
        _hold_arm(c, q, side, ang, 1.5)
        first = ang if first is None else first
    assert first is not None
    q[:, _P["head_pitch"]] += _deg(-5, 10, c)
    ph = _path_span(c, first, "right", 1.0)[0]
    return _finish(c, q, None, ph)


def _mv_scratch_head(c: _Ctx) -> FloatArray:
    """Scratching the head: one hand on the top or side of the head, rubbing back and
    forth quickly, the head tilting toward it."""
    g, b = c.rng, c.body
    h = b.height_m
    q = _base(c, 0.7)
    side = c.dom
    where = str(g.choice(["top", "side", "back"]))
    tgt = _head_target(c, side, where)
    elbow_dir = [1.0, _u(g, -0.6, 0.2), _u(g, 0.2, 0.9)]
    ang = arm_ik(tgt, b.upper_arm, b.forearm, elbow_dir=elbow_dir)
    ph, t0, t1 = _path_span(c, ang, side, 1.0)
    f = _freq(c, 1.5, 4.0, 5.0)
    rub = _u(g, 0.01, 0.03) * h
    direction = g.normal(size=3) * np.array([0.5, 0.3, 1.0])
    direction /= max(float(np.linalg.norm(direction)), 1e-9)
    env = _bump(c.t, t0, 0.2, max(t1 - t0 - 0.4, 0.0), 0.2)
    path = tgt[None] + (rub * np.sin(2 * math.pi * f * c.t) * env)[:, None] * direction
    arm = _arm_path(c, side, path, elbow_dir)
    core = _with_arm(c, q, side, arm)
    core[:, _P["head_roll"]] += _side_sign(side) * _deg(0, 12, c)
    core[:, _P["head_pitch"]] += _deg(-5, 15, c)
    return _finish(c, core, None, ph)


def _mv_shrug(c: _Ctx) -> FloatArray:
    """A shrug ("I don't know"): the shoulders pulled up, both forearms turned out to
    the sides with the palms up, the elbows by the body, the head tilting; once or
    twice, briefly. The hands stay low (below the chest) and move together — unlike a
    wave, whose hand is up by the head, alone."""
    g, b, sp, amp = c.rng, c.body, c.step.speed, _amp(c, 0.4, 1.3)
    h = b.height_m
    q = _base(c, 0.6)
    act = np.zeros_like(q)
    ph, t0, t1 = _active_span(c, _drop(c) + 0.3, 0.4)
    n = 1 if g.random() < 0.7 else 2
    up, hold, down = _u(g, 0.25, 0.5) / sp, _u(g, 0.2, 0.9) / sp, _u(g, 0.3, 0.6) / sp
    starts, k = _schedule(c, (t0, t1), n, up + hold + down, (0.1 / sp, 0.5 / sp))
    arms = g.random() < 0.9
    tilt = _side_sign(c.dom) * _deg(0, 15, c)
    for s0 in starts:
        w = _bump(c.t, s0, k * up, k * hold, k * down)
        act[:, _P["shrug"]] += _u(g, 0.015, 0.05) * h * amp * w
        act[:, _P["head_roll"]] += tilt * w
        act[:, _P["head_pitch"]] -= _deg(0, 8, c) * w
        if arms:
            for side in ("right", "left"):
                o = ARM_OFFSET[side]
                e, p = _deg(8, 30, c), _deg(-10, 40, c)
                arm = np.array(
                    [
                        e,
                        p,
                        rot_toward(e, p, [_u(g, 0.4, 1.2), _u(g, -0.2, 0.15), 1.0]),
                        _deg(60, 100, c),
                    ]
                )
                act[:, o : o + 4] += w[:, None] * (arm - c.rest[o : o + 4])
    return _finish(c, q, act, ph)
