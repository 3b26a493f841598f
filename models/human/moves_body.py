"""Background movement scripts of the whole body: legs (kicks, leg lifts, marching,
running, jumps, jumping jacks, lunges, climbing), the trunk (bows, toe touches,
looking around), dancing, and the T-pose start signal.

Each script draws its own style (sizes, tempo, repetitions, variant) from the step's
generator, scales tempo by ``speed`` and sizes by ``amplitude``, uses the step's side
(``handedness``) for one-sided movements and returns to rest when ``settle``.
Ranges are set so that the real performances of the shared Kinder-Gator recordings
(children and adults) fall inside what the scripts generate; see
:mod:`models.human.realism` and ``docs/synthetic-vs-real.md``.
"""

from __future__ import annotations

import math

import numpy as np

from models.body import FloatArray
from models.human.kinematics import arm_ik, rot_toward_many
from models.human.scripting import (
    _active_span,
    _amp,
    _bump,
    _cycles,
    _deg,
    _drop,
    _finish,
    _freq,
    _keys,
    _schedule,
    _side_sign,
    _swing,
)
from models.human.signals import _drift
from models.human.steps import _arm_travel, _base, _Ctx, _hold_arm, _u
from models.human.vocabulary import _DEG, _P, _SIDES, ARM_OFFSET, Handedness


def _other(side: Handedness) -> Handedness:
    return "left" if side == "right" else "right"


def _reach_from_start(c: _Ctx, core: FloatArray) -> float:
    """How far (rad) the arms travel from the step's start to the core's first pose."""
    return _arm_travel(core[0], c.start)


def _swinging_arm(
    c: _Ctx, a: FloatArray, out: float, elbow: FloatArray | float, rest_arm: FloatArray
) -> FloatArray:
    """Arm angles (T, 4) swinging ``a`` (rad, + forward) ``out`` from the body, the
    elbow bent ``elbow`` with the forearm turned forward/up as in walking."""
    elev, plane = _swing(a, out)
    el = np.broadcast_to(np.asarray(elbow, dtype=np.float64), a.shape)
    rot = rot_toward_many(elev, plane, np.array([0.0, 0.3, 1.0]))
    # with the elbow straight the rotation means nothing: stay near rest's
    w = np.clip(el / (30 * _DEG), 0.0, 1.0)
    rot = w * rot + (1.0 - w) * rest_arm[2]
    return np.stack([elev, plane, rot, el], -1)


def _blend_arm(c: _Ctx, act: FloatArray, side: Handedness, arm: FloatArray, w: FloatArray) -> None:
    """Add to ``act`` the motion taking the arm of ``side`` from rest to ``arm`` (T, 4)
    with weight ``w`` (T,), 0 → 1 (zero where the movement has not started)."""
    o = ARM_OFFSET[side]
    act[:, o : o + 4] += w[:, None] * (arm - c.rest[o : o + 4])


# --------------------------------------------------------------------------- lead-in


def _mv_tpose(c: _Ctx) -> FloatArray:
    """Arms straight out to the sides, held (the start signal of the Kinder-Gator
    protocol; a lead-in, not a movement)."""
    q = _base(c, 0.5)
    for side in ("right", "left"):
        arm = np.array([_deg(65, 100, c), _deg(-12, 20, c), _deg(-40, 40, c), _deg(0, 20, c)])
        _hold_arm(c, q, side, arm, 2.0)
    ph, _, _ = _active_span(c, _reach_from_start(c, q), 1.6)
    return _finish(c, q, None, ph)


# --------------------------------------------------------------------------- legs


def _mv_kick(c: _Ctx) -> FloatArray:
    """Kicking a ball, once or twice, with the ``handedness`` leg: a step onto the other
    leg, the foot swung back then forward through the ball, the arms counter-swinging,
    the trunk leaning back a little, then the foot put down again."""
    g, b, sp, amp = c.rng, c.body, c.step.speed, _amp(c, 0.4, 1.3)
    h = b.height_m
    kick, stand = c.dom, c.other
    sk, ss = _side_sign(kick), _side_sign(stand)
    q = _base(c, 0.7)
    act = np.zeros_like(q)
    n = 1 if g.random() < 0.6 else 2
    hard = g.random() < 0.5  # "as hard as you can": bigger, faster
    prep = _u(g, 0.25, 0.5) / sp
    swing = _u(g, 0.14, 0.3) / sp * (0.8 if hard else 1.0)
    follow = _u(g, 0.12, 0.3) / sp
    back = _u(g, 0.3, 0.6) / sp
    rep = prep + swing + follow + back + 0.15 / sp
    ph, t0, t1 = _active_span(c, _drop(c) + 0.2, 0.3)
    starts, k = _schedule(c, (t0, t1), n, rep, (0.3 / sp, 1.0 / sp))
    balance = g.random() < 0.3  # arms out to the sides instead of swinging
    # the arms counter-swing (from +A to -A) while the leg swings: peak ~10 rad/s
    swing_arm = min(_deg(0, 95, c) * amp, 2.5 * k * swing)
    elbow = _deg(10, 45, c)
    arm_k = np.zeros(len(c.t))  # sagittal swing angle of the kicking side's arm
    for s0 in starts:
        tk = np.array([0.0, prep, prep + swing, prep + swing + follow, rep - 0.15 / sp, rep])
        tk = s0 + k * tk
        lift_back = -_deg(5, 40, c)
        lift_fwd = min(_deg(30, 100, c) * amp * (1.15 if hard else 1.0), 110 * _DEG)
        knee_back = _deg(40, 95, c)
        knee_fwd = _deg(0, 25, c)
        lf, kf, fr = _P[f"{kick}_leg_lift"], _P[f"knee_{kick}"], _P[f"{kick}_leg_free"]
        act[:, lf] += _keys(c.t, tk, np.array([0, lift_back, lift_fwd, 0.8 * lift_fwd, 0, 0]))[:, 0]
        act[:, kf] += _keys(
            c.t, tk, np.array([0, knee_back, knee_fwd, knee_fwd + _deg(5, 25, c), 8 * _DEG, 0])
        )[:, 0]
        act[:, fr] += _keys(c.t, tk[[0, 1, 4, 5]], np.array([0.0, 1.0, 1.0, 0.0]))[:, 0]
        # over the standing leg; it bends a little; the trunk leans back at the kick
        act[:, _P["shift_right"]] += (
            ss * _u(g, 0.015, 0.045) * h * _bump(c.t, tk[0], k * prep, tk[4] - tk[1], k * 0.15 / sp)
        )
        act[:, _P[f"knee_{stand}"]] += (
            _deg(8, 35, c)
            * (1.4 if hard else 1.0)
            * _bump(c.t, tk[0], k * prep, tk[4] - tk[1], k * 0.15 / sp)
        )
        act[:, _P["lean_forward"]] += _keys(
            c.t, tk, np.array([0, _deg(0, 25, c), -_deg(5, 35, c), -_deg(0, 15, c), 0, 0])
        )[:, 0]
        act[:, _P["twist_left"]] += (
            sk
            * _keys(c.t, tk, np.array([0, -_deg(0, 10, c), _deg(2, 15, c), _deg(0, 8, c), 0, 0]))[
                :, 0
            ]
        )
        act[:, _P["lean_right"]] += (
            ss
            * _keys(c.t, tk, np.array([0, _deg(0, 8, c), _deg(2, 15, c), _deg(0, 8, c), 0, 0]))[
                :, 0
            ]
        )
        arm_k += _keys(c.t, tk, np.array([0, swing_arm, -swing_arm, -0.5 * swing_arm, 0, 0]))[:, 0]
        if hard and g.random() < 0.4:  # a hop on the standing leg after a hard kick
            act[:, _P["rise"]] += _u(g, 0.015, 0.06) * h * _bump(c.t, tk[3], 0.12, 0.0, 0.15)
        if g.random() < 0.5:  # the kicking foot lands ahead and stays there
            ahead = _u(g, 0.08, 0.45) * h * amp
            act[:, _P[f"{kick}_step_forward"]] += (
                ahead * _keys(c.t, tk[[3, 5]], np.array([0.0, 1.0]))[:, 0]
            )
            act[:, _P["shift_forward"]] += (
                0.4 * ahead * _keys(c.t, tk[[3, 5]], np.array([0.0, 1.0]))[:, 0]
            )
    if g.random() < 0.4:  # a step or two toward the ball first (the whole body moves)
        walk_t = _u(g, 0.4, 1.0) / sp
        w0 = max(starts[0] - 0.5 * walk_t, 0.0)
        act[:, _P["walk_forward"]] += (
            _u(g, 0.08, 0.4) * h * _keys(c.t, [w0, w0 + walk_t], np.array([0.0, 1.0]))[:, 0]
        )
    active = _bump(c.t, starts[0], 0.3 / sp, starts[-1] + k * rep - starts[0] - 0.3 / sp, 0.4 / sp)
    flail = _deg(10, 35, c) if g.random() < 0.6 else 0.0  # the arms busy keeping balance
    busy = _bump(c.t, t0, 0.4, max(t1 - t0 - 0.8, 0.0), 0.4)
    for side, size in ((kick, _u(g, 0.3, 0.9)), (stand, -1.0)):
        o = ARM_OFFSET[side]
        if balance:
            tgt = np.array([_deg(35, 80, c), _deg(-10, 30, c), c.rest[o + 2], _deg(5, 30, c)])
            _blend_arm(c, act, side, np.broadcast_to(tgt, (len(c.t), 4)), active)
        else:
            a = size * arm_k
            el = c.rest[o + 3] + elbow * np.abs(a) / max(swing_arm, 1e-6)
            _blend_arm(
                c, act, side, _swinging_arm(c, a, _deg(3, 9, c), el, c.rest[o : o + 4]), active
            )
        if flail > 0.0:
            for k_ang in (0, 1, 3):
                act[:, o + k_ang] += busy * _drift(c.t, g, flail, 0.8, 2.5)
    return _finish(c, q, act, ph)


def _mv_leg_lift_side(c: _Ctx) -> FloatArray:
    """One leg (the ``handedness`` side) lifted out to the side, held or lifted a few
    times, the trunk leaning the other way, the arms often out for balance."""
    g, b, sp, amp = c.rng, c.body, c.step.speed, _amp(c, 0.4, 1.3)
    h = b.height_m
    leg, stand = c.dom, c.other
    ss = _side_sign(stand)
    q = _base(c, 0.6)
    act = np.zeros_like(q)
    n = int(g.choice([1, 1, 2, 3]))
    up = _u(g, 0.25, 0.6) / sp
    hold = _u(g, 0.1, 1.2) / sp if n == 1 else _u(g, 0.0, 0.4) / sp
    down = _u(g, 0.25, 0.6) / sp
    rep = up + hold + down + 0.1
    ph, t0, t1 = _active_span(c, _drop(c) + 0.3, 0.4)
    starts, k = _schedule(c, (t0, t1), n, rep, (0.1 / sp, 0.6 / sp))
    out = min(_deg(25, 95, c) * amp, 100 * _DEG)
    fwd = _deg(-5, 45, c)  # a little forward too
    knee = _deg(0, 40, c)
    span_all = starts[-1] + k * rep - starts[0]
    for s0 in starts:
        w = _bump(c.t, s0, k * up, k * hold, k * down)
        act[:, _P[f"{leg}_leg_free"]] += np.clip(3.0 * w, 0.0, 1.0)
        act[:, _P[f"{leg}_leg_out"]] += out * w
        act[:, _P[f"{leg}_leg_lift"]] += fwd * w
        act[:, _P[f"knee_{leg}"]] += knee * w
    stance = _bump(c.t, starts[0] - 0.2 / sp, 0.3 / sp, span_all, 0.3 / sp)
    act[:, _P["shift_right"]] += ss * _u(g, 0.015, 0.045) * h * stance
    act[:, _P["lean_right"]] += ss * _deg(3, 28, c) * amp * stance
    act[:, _P[f"knee_{stand}"]] += _deg(0, 12, c) * stance
    if g.random() < 0.55:  # arms out for balance (or on the hips, or hanging)
        for side in ("right", "left"):
            o = ARM_OFFSET[side]
            tgt = np.array([_deg(30, 95, c), _deg(-15, 35, c), c.rest[o + 2], _deg(0, 35, c)])
            act[:, o : o + 4] += stance[:, None] * (tgt - c.rest[o : o + 4])
    return _finish(c, q, act, ph)


def _gait(c: _Ctx, run: bool) -> FloatArray:
    """Walking (``run`` False) or running in place: the knees lifted in turn."""
    g, b, amp = c.rng, c.body, _amp(c, 0.4, 1.3)
    h = b.height_m
    q = _base(c, 0.5)
    act = np.zeros_like(q)
    ph, t0, t1 = _active_span(c, _drop(c) + 0.3, 0.4)
    if run:
        f = _freq(c, 1.0, 2.4, 3.2)  # strides per second (each leg once)
        lift = _deg(10, 60, c) * amp
        knee_extra = _deg(20, 70, c)  # knees bend more: heels toward the bottom
        arm_size, elbow = _deg(30, 85, c) * amp, _deg(40, 110, c)
        # the hands pump at most ~3 m/s (a child's short arms turn faster)
        arm_size = min(arm_size, 3.0 / (2 * math.pi * f * b.arm_length))
        if g.random() < 0.25:  # the arms hardly pumping
            arm_size *= _u(g, 0.0, 0.3)
        bounce = _u(g, 0.01, 0.09) * h * amp
    else:
        f = _freq(c, 0.5, 1.6, 2.2)
        lift = _deg(5, 60, c) * amp
        knee_extra = _deg(0, 25, c)
        arm_size = _deg(0, 35, c) * amp if g.random() < 0.7 else 0.0
        arm_size = min(arm_size, 6.0 / (2 * math.pi * f))
        elbow = _deg(5, 40, c)
        bounce = 0.0  # walking: one foot always on the floor
    phase, env = _cycles(c.t, f, t0, t1, 0.6 / f)
    sway = _u(g, 0.005, 0.025) * h
    for side, s in _SIDES:
        # the right leg up while sin(phase) > 0, the left while < 0
        up = np.maximum(s * np.sin(phase), 0.0) * env
        swing = up**1.2
        act[:, _P[f"{side}_leg_free"]] += np.clip(4.0 * up, 0.0, 1.0)
        act[:, _P[f"{side}_leg_lift"]] += lift * swing
        act[:, _P[f"knee_{side}"]] += (lift * 1.25 + knee_extra) * swing
    act[:, _P["shift_right"]] += -sway * np.sin(phase) * env  # over the standing leg
    if not run and g.random() < 0.3:  # real steps: the feet land a little ahead / behind
        for side, s in _SIDES:
            act[:, _P[f"{side}_step_forward"]] += _u(g, 0.02, 0.12) * h * s * np.cos(phase) * env
    act[:, _P["rise"]] += bounce * np.abs(np.sin(phase)) * env
    # the standing knee gives a little at each step: the hips bob
    give = _deg(0, 20, c) * amp
    for side, s in _SIDES:
        act[:, _P[f"knee_{side}"]] += give * np.maximum(-s * np.sin(phase), 0.0) * env
    act[:, _P["lean_forward"]] += (_deg(0, 10, c) if run else _deg(-3, 5, c)) * env
    act[:, _P["twist_left"]] += _deg(0, 8, c) * np.sin(phase) * env
    for side, s in _SIDES:
        o = ARM_OFFSET[side]
        a = -s * arm_size * np.sin(phase)
        el = (
            c.rest[o + 3]
            + (elbow - c.rest[o + 3])
            + (_deg(0, 40, c) * np.sin(phase) * -s if run else 0.0)
        )
        arm = _swinging_arm(c, a, _deg(3, 9, c), np.maximum(el, 0.0), c.rest[o : o + 4])
        act[:, o : o + 4] += env[:, None] * (arm - c.rest[o : o + 4])
    return _finish(c, q, act, ph)


def _mv_march(c: _Ctx) -> FloatArray:
    """Walking in place: alternating knee lifts, the arms swinging opposite."""
    return _gait(c, run=False)


def _mv_run_in_place(c: _Ctx) -> FloatArray:
    """Running in place: faster, knees higher and heels up, elbows bent, small bounces."""
    return _gait(c, run=True)


def _mv_jump(c: _Ctx) -> FloatArray:
    """1–3 jumps on the spot: a crouch with the arms swung back, take-off with the arms
    swinging up, a landing on bent knees, back up."""
    g, b, sp, amp = c.rng, c.body, c.step.speed, _amp(c, 0.4, 1.3)
    h = b.height_m
    q = _base(c, 0.5)
    act = np.zeros_like(q)
    n = int(g.choice([1, 1, 2, 3]))
    high = g.random() < 0.5  # "as high as you can"
    crouch = _u(g, 0.3, 0.6) / sp
    push = _u(g, 0.2, 0.35) / sp
    height = _u(g, 0.05, 0.22) * h * amp * (1.4 if high else 1.0)
    flight = 2.0 * math.sqrt(2.0 * height / 9.81)  # ballistic: set by the height
    land = _u(g, 0.2, 0.4) / sp
    up = _u(g, 0.3, 0.6) / sp
    rep = crouch + push + flight + land + up
    ph, t0, t1 = _active_span(c, _drop(c) + 0.2, 0.3)
    starts, k = _schedule(c, (t0, t1), n, rep, (0.0, 0.8 / sp))
    knees = min(_deg(40, 110, c) * amp * (1.2 if high else 1.0), 130 * _DEG)
    tuck: Handedness | None = c.dom if g.random() < 0.5 else None
    arms_up = g.random() < 0.5
    elev_up = _deg(40, 170, c) if arms_up else _deg(10, 45, c)
    for s0 in starts:
        tk = s0 + np.cumsum([0.0, k * crouch, k * push, flight, k * land, k * up])
        # crouch, extend (take-off), in the air, land bent, stand up
        kn = _keys(c.t, tk, np.array([0.0, knees, 0.0, 0.15 * knees, 0.8 * knees, 0.0]))[:, 0]
        for side in ("right", "left"):
            act[:, _P[f"knee_{side}"]] += kn
        # in the air: a parabola between take-off and landing
        tf0, tf1 = tk[2], tk[3]
        s = np.clip((c.t - tf0) / max(tf1 - tf0, 1e-6), 0.0, 1.0)
        act[:, _P["rise"]] += height * 4.0 * s * (1.0 - s)
        if tuck is not None:  # one foot tucked up in the air (or leaving the floor late)
            w = _bump(c.t, tf0, 0.4 * (tf1 - tf0), 0.0, 0.6 * (tf1 - tf0))
            act[:, _P[f"{tuck}_leg_free"]] += w
            act[:, _P[f"{tuck}_leg_lift"]] += _deg(5, 50, c) * w
            act[:, _P[f"knee_{tuck}"]] += _deg(20, 80, c) * w
        act[:, _P["lean_forward"]] += _keys(
            c.t, tk, np.array([0.0, _deg(5, 55, c), _deg(0, 10, c), 0.0, _deg(0, 40, c), 0.0])
        )[:, 0]
        arm = _keys(
            c.t, tk, np.array([0.0, -_deg(10, 45, c), 0.5 * elev_up, elev_up, 0.5 * elev_up, 0.0])
        )[:, 0]
        w = _bump(
            c.t,
            tk[0],
            0.5 * (tk[1] - tk[0]),
            tk[5] - tk[0] - (tk[1] - tk[0]),
            0.5 * (tk[5] - tk[4]),
        )
        out = _deg(5, 25, c)
        for side, _s in _SIDES:
            o = ARM_OFFSET[side]
            _blend_arm(
                c, act, side, _swinging_arm(c, arm, out, c.rest[o + 3], c.rest[o : o + 4]), w
            )
    return _finish(c, q, act, ph)


def _mv_jumping_jacks(c: _Ctx) -> FloatArray:
    """Jumping jacks: on each hop the legs spread and the arms swing over the head
    (out to the sides), on the next hop back together; as many as the step holds (up
    to 9: asked for two, most people go on until told to stop), each a little
    different in timing and height. Young
    children sometimes make a looser version: the arms only to about the head, the
    elbows bent, the rhythm uneven.

    Kinder-Gator (tuning participants): 3–6 jacks at about one a second, the arms from
    ~15° to 130–170°, the elbows nearly straight."""
    g, b, amp = c.rng, c.body, _amp(c, 0.4, 1.3)
    h = b.height_m
    q = _base(c, 0.4)
    act = np.zeros_like(q)
    ph, t0, t1 = _active_span(c, _drop(c) + 0.3, 0.5)
    loose = h < 1.35 and g.random() < 0.35
    f = _freq(c, 0.6, 1.3, 1.6)  # whole jacks per second
    span = t1 - t0
    # as many as fit, now and then stopping early (a window ends when the person stops)
    n = max(math.floor(span * f * (1.0 if g.random() < 0.7 else _u(g, 0.4, 0.9))), 1)
    n = min(n, int(g.choice([5, 6, 7, 8, 9])))
    f = max(f, n / max(span, 1e-6))  # a short step: quicker jacks
    jitter = 0.25 if loose else 0.12
    durs = np.array([_u(g, 1.0 - jitter, 1.0 + jitter) / f for _ in range(n)])
    durs *= min(1.0, span / float(durs.sum()))
    start = t0 + _u(g, 0.0, 0.3) * max(span - float(durs.sum()), 0.0)
    edges = start + np.r_[0.0, np.cumsum(durs)]
    i = np.clip(np.searchsorted(edges, c.t, side="right") - 1, 0, n - 1)
    on = (c.t > edges[0]) & (c.t < edges[-1])
    u = np.clip((c.t - edges[i]) / durs[i], 0.0, 1.0)  # 0 → 1 through each jack
    size = np.array([_u(g, 0.8 if loose else 0.88, 1.05) for _ in range(n)])[i]
    open_ = (1.0 - np.cos(2 * math.pi * u)) / 2.0 * on
    hop = np.abs(np.sin(2 * math.pi * u)) * on
    spread = _u(g, 0.06, 0.28) * h * amp
    env = _bump(c.t, edges[0], 0.15, float(edges[-1] - edges[0]) - 0.3, 0.15)
    for side in ("right", "left"):
        act[:, _P[f"{side}_step_out"]] += spread * open_ * size
        act[:, _P[f"knee_{side}"]] += _deg(15, 70, c) * (1.0 - hop) * env
        o = ARM_OFFSET[side]
        if loose:
            top = np.array([_deg(95, 145, c), _deg(-10, 40, c), _deg(-30, 30, c), _deg(20, 60, c)])
        else:
            top = np.array([_deg(130, 175, c), _deg(-15, 25, c), _deg(-30, 30, c), _deg(0, 30, c)])
        act[:, o : o + 4] += (open_ * size)[:, None] * (top - c.rest[o : o + 4])
    act[:, _P["rise"]] += _u(g, 0.05, 0.24) * h * amp * hop * size
    return _finish(c, q, act, ph)


def _mv_lunge(c: _Ctx) -> FloatArray:
    """A forward lunge with the ``handedness`` leg: a step forward, both knees bending
    deep, held, pushed back up and the foot brought back. The arms mostly hang (the
    Kinder-Gator lunges: hanging, swung back a little, now and then the hands on the
    hips or on the front thigh; never held up)."""
    g, b, sp, amp = c.rng, c.body, c.step.speed, _amp(c, 0.4, 1.3)
    h = b.height_m
    front, rear = c.dom, c.other
    q = _base(c, 0.5)
    act = np.zeros_like(q)
    step_t = _u(g, 0.35, 0.7) / sp
    down = _u(g, 0.4, 0.9) / sp
    hold = _u(g, 0.2, 1.5) / sp
    rise_t = _u(g, 0.4, 0.9) / sp
    back_t = _u(g, 0.35, 0.7) / sp
    rep = step_t + down + hold + rise_t + back_t
    ph, t0, t1 = _active_span(c, _drop(c) + 0.3, 0.4)
    (s0,), k = _schedule(c, (t0, t1), 1, rep, (0.0, 0.0))
    tk = s0 + k * np.cumsum([0.0, step_t, down, hold, rise_t, back_t])
    dist = _u(g, 0.12, 0.5) * h * amp
    # the front foot travels through the air, then is planted ahead
    fr = _keys(
        c.t,
        tk[[0, 0, 1, 1]] + np.array([0.0, 0.08, -0.05, 0.05]) * k,
        np.array([0.0, 1.0, 1.0, 0.0]),
    )[:, 0]
    fr_back = _keys(
        c.t,
        tk[[4, 4, 5, 5]] + np.array([0.0, 0.08, -0.05, 0.05]) * k,
        np.array([0.0, 1.0, 1.0, 0.0]),
    )[:, 0]
    act[:, _P[f"{front}_leg_free"]] += fr + fr_back
    lift = _deg(30, 60, c)
    act[:, _P[f"{front}_leg_lift"]] += lift * (fr + fr_back)
    act[:, _P[f"knee_{front}"]] += _deg(30, 60, c) * (fr + fr_back)
    act[:, _P[f"{front}_step_forward"]] += _keys(
        c.t, tk, np.array([0.0, dist, dist, dist, dist, 0.0])
    )[:, 0]
    deep = _keys(c.t, tk, np.array([0.0, 0.0, 1.0, 1.0, 0.0, 0.0]))[:, 0] * amp
    act[:, _P[f"knee_{front}"]] += _deg(50, 110, c) * deep
    act[:, _P[f"knee_{rear}"]] += _deg(40, 100, c) * deep
    # the pelvis goes forward between the feet
    act[:, _P["shift_forward"]] += (
        _keys(c.t, tk, np.array([0.0, 0.3, 0.5, 0.5, 0.3, 0.0]))[:, 0] * dist
    )
    lean = _deg(-5, 35, c)
    act[:, _P["lean_forward"]] += lean * deep
    # the arms: mostly hanging (swinging a little with the step), else the hands on the
    # hips, the front hand (or both) on the front thigh, or swung back for balance
    arms = g.choice(4, p=[0.55, 0.15, 0.15, 0.15])
    held = _keys(c.t, tk[[0, 1, 4, 5]], np.array([0.0, 1.0, 1.0, 0.0]))[:, 0]
    for side in ("right", "left"):
        o = ARM_OFFSET[side]
        if arms == 0:  # hanging down as the trunk leans, swinging a little with the step
            hang = _u(g, 0.3, 1.0) * max(lean, 0.0)
            act[:, o] += hang * deep + _deg(0, 15, c) * (fr + fr_back)
            act[:, o + 1] += (90 * _DEG - c.rest[o + 1]) * np.clip(deep + fr + fr_back, 0, 1)
            continue
        if arms == 1:
            off = b.shoulder_offset(side)
            tgt = [b.shoulder_width * _u(g, 0.05, 0.2), -off[1] + _u(g, -0.02, 0.03) * h,
                   _u(g, -0.04, 0.02) * h]  # fmt: skip
            hint = [_u(g, 0.3, 0.8), _u(g, -0.5, 0.1), _u(g, -0.4, 0.1)]
            tgt_arm = arm_ik(tgt, b.upper_arm, b.forearm, elbow_dir=hint)
            weight = held
        elif arms == 2:
            if side == rear and g.random() < 0.5:
                continue
            e, pl = _deg(20, 50, c), _deg(60, 95, c)
            tgt_arm = np.array([e, pl, c.rest[o + 2], _deg(10, 60, c)])
            weight = deep / max(amp, 1e-6)
        else:
            tgt_arm = np.array([_deg(15, 45, c), -_deg(10, 50, c), c.rest[o + 2], _deg(5, 35, c)])
            weight = deep / max(amp, 1e-6)
        act[:, o : o + 4] += weight[:, None] * (tgt_arm - c.rest[o : o + 4])
    return _finish(c, q, act, ph)


def _mv_climb_ladder(c: _Ctx) -> FloatArray:
    """Climbing an imaginary ladder: the hands in turn reach up overhead and pull down,
    the knees lifting in turn with them."""
    g, amp = c.rng, _amp(c, 0.4, 1.3)
    q = _base(c, 0.5)
    act = np.zeros_like(q)
    ph, t0, t1 = _active_span(c, _drop(c) + 0.4, 0.6)
    f = _freq(c, 0.35, 1.2, 1.5)  # rungs per second, per hand
    phase, env = _cycles(c.t, f, t0, t1, 0.5 / f)
    top = _deg(80, 170, c)
    low = _deg(40, 110, c)
    plane = _deg(20, 85, c)
    legs = g.random() < 0.9
    lift = _deg(30, 80, c) * amp
    for side, s in _SIDES:
        o = ARM_OFFSET[side]
        reach = (1.0 + s * np.sin(phase)) / 2.0  # 1: this hand at the top
        elev = low + (top - low) * reach
        el = _deg(10, 30, c) + (_deg(70, 140, c) - _deg(10, 30, c)) * (1.0 - reach)
        rot = rot_toward_many(elev, np.full_like(elev, plane), np.array([0.0, 1.0, 0.3]))
        arm = np.stack([elev, np.full_like(elev, plane), rot, el], -1)
        act[:, o : o + 4] += env[:, None] * (arm - c.rest[o : o + 4])
        if legs:
            # the knee on the same side comes up as that hand reaches
            up = np.maximum(s * np.sin(phase - 0.5), 0.0) * env
            act[:, _P[f"{side}_leg_free"]] += np.clip(4.0 * up, 0.0, 1.0)
            act[:, _P[f"{side}_leg_lift"]] += lift * up
            act[:, _P[f"knee_{side}"]] += lift * 1.4 * up
    act[:, _P["head_pitch"]] -= _deg(0, 20, c) * env  # looking up
    return _finish(c, q, act, ph)


# --------------------------------------------------------------------------- trunk


def _mv_bow(c: _Ctx) -> FloatArray:
    """A bow: the trunk forward 30–70° (children sometimes less or more), held a
    moment, back up; the arms hang or stay along the body, the hips go back."""
    g, b, sp, amp = c.rng, c.body, c.step.speed, _amp(c, 0.4, 1.3)
    h = b.height_m
    q = _base(c, 0.5)
    act = np.zeros_like(q)
    n = 1 if g.random() < 0.8 else 2
    down = _u(g, 0.5, 1.1) / sp
    hold = _u(g, 0.1, 1.2) / sp
    up = _u(g, 0.5, 1.1) / sp
    rep = down + hold + up
    ph, t0, t1 = _active_span(c, _drop(c) + 0.2, 0.3)
    starts, k = _schedule(c, (t0, t1), n, rep, (0.2 / sp, 0.8 / sp))
    depth = _deg(25, 75, c) * amp
    hang = _u(g, 0.0, 1.3)  # how much the arms hang down (0: along the body)
    # children often bend their knees as they bow
    knees = _deg(0, 40, c) if g.random() < (0.6 if h < 1.35 else 0.3) else _deg(0, 10, c)
    for s0 in starts:
        w = _bump(c.t, s0, k * down, k * hold, k * up)
        act[:, _P["lean_forward"]] += depth * w
        act[:, _P["shift_forward"]] -= _u(g, 0.0, 0.05) * h * w
        act[:, _P["head_pitch"]] += _deg(0, 25, c) * w
        for side in ("right", "left"):
            act[:, _P[f"knee_{side}"]] += knees * w
            o = ARM_OFFSET[side]
            act[:, o] += hang * depth * w
            act[:, o + 1] += hang * (90 * _DEG - c.rest[o + 1]) * w
    return _finish(c, q, act, ph)


def _mv_touch_toes(c: _Ctx) -> FloatArray:
    """Touching the toes: a deep forward bend (knees straight or bent) or a squat, the
    hands reaching down to the feet, held, back up."""
    g, b, sp, amp = c.rng, c.body, c.step.speed, _amp(c, 0.4, 1.2)
    h = b.height_m
    q = _base(c, 0.4)
    act = np.zeros_like(q)
    down = _u(g, 0.6, 1.3) / sp
    hold = _u(g, 0.3, 2.0) / sp
    up = _u(g, 0.6, 1.3) / sp
    ph, t0, t1 = _active_span(c, _drop(c) + 0.3, 0.3)
    (s0,), k = _schedule(c, (t0, t1), 1, down + hold + up, (0.0, 0.0))
    w = _bump(c.t, s0, k * down, k * hold, k * up)
    squat = g.random() < 0.45  # many children squat down to reach their feet
    depth = _deg(30, 75, c) * amp if squat else _deg(45, 115, c) * amp
    knees = _deg(60, 125, c) if squat else (_deg(0, 50, c) if g.random() < 0.5 else _deg(0, 10, c))
    act[:, _P["lean_forward"]] += depth * w
    act[:, _P["shift_forward"]] -= _u(g, 0.02, 0.08) * h * w
    act[:, _P["head_pitch"]] += _deg(0, 25, c) * w
    for side in ("right", "left"):
        act[:, _P[f"knee_{side}"]] += knees * w
        o = ARM_OFFSET[side]
        # the arms hang toward the floor (the trunk bent ``depth``), reaching a bit
        arm = np.array(
            [
                min(depth + _deg(-10, 40, c), 170 * _DEG),
                _deg(70, 100, c),
                c.rest[o + 2],
                _deg(0, 20, c),
            ]
        )
        act[:, o : o + 4] += w[:, None] * (arm - c.rest[o : o + 4])
    return _finish(c, q, act, ph)


def _mv_look_around(c: _Ctx) -> FloatArray:
    """Looking around: mostly the head turning one way and the other (up to 80°), the
    chest following a little, now and then the whole body turning; the arms hang, or
    one hand shades the eyes, or the hands rest together in front of the belly —
    never on the hips (twisting with the hands on the hips is the library's
    ``hands_on_hips``)."""
    g, b, sp, amp = c.rng, c.body, c.step.speed, _amp(c, 0.4, 1.3)
    h = b.height_m
    q = _base(c, 0.8)
    act = np.zeros_like(q)
    ph, t0, t1 = _active_span(c, _drop(c) + 0.2, 0.3)
    n = int(g.choice([1, 2, 3]))
    dwell = [_u(g, 0.6, 1.6) / sp for _ in range(2 * n + 1)]
    times = [t0]
    for d in dwell:
        times.append(times[-1] + d)
    scale = min((t1 - t0) / max(times[-1] - t0, 1e-6), 1.0)
    times = [t0 + (x - t0) * scale for x in times]
    first = g.choice([-1.0, 1.0])
    yaw_keys = [0.0] + [first * (-1) ** i * _deg(25, 80, c) * amp for i in range(2 * n)] + [0.0]
    yaw = _keys(c.t, times, np.array(yaw_keys))[:, 0]
    body_turn = _u(g, 0.2, 0.6) if g.random() < 0.3 else 0.0
    act[:, _P["head_yaw"]] += (1.0 - body_turn) * yaw
    act[:, _P["twist_left"]] += _u(g, 0.05, 0.3) * (1.0 - body_turn) * yaw
    act[:, _P["turn_left"]] += body_turn * yaw
    env = _bump(c.t, times[0], times[1] - times[0], times[-2] - times[1], times[-1] - times[-2])
    act[:, _P["head_pitch"]] += env * _drift(c.t, g, 6 * _DEG, 0.1, 0.4)
    arms = g.choice(3, p=[0.65, 0.2, 0.15])
    if arms == 1:  # one hand flat above the eyes, the elbow out
        side = c.dom
        o = ARM_OFFSET[side]
        tgt = [-b.shoulder_width / 2 + _u(g, 0.0, 0.04) * h,
               b.shoulder_drop + b.head_neck * _u(g, 0.8, 1.1), _u(g, 0.05, 0.1) * h]  # fmt: skip
        ang = arm_ik(tgt, b.upper_arm, b.forearm, elbow_dir=[1.0, _u(g, -0.3, 0.3), 0.3])
        act[:, o : o + 4] += env[:, None] * (ang - c.rest[o : o + 4])
    elif arms == 2:  # the hands together in front of the belly
        for side in ("right", "left"):
            o = ARM_OFFSET[side]
            tgt = [-b.shoulder_width / 2 + _u(g, 0.0, 0.03) * h, -_u(g, 0.22, 0.3) * h,
                   _u(g, 0.08, 0.14) * h]  # fmt: skip
            ang = arm_ik(tgt, b.upper_arm, b.forearm, elbow_dir=[0.5, -1.0, 0.0])
            act[:, o : o + 4] += env[:, None] * (ang - c.rest[o : o + 4])
    return _finish(c, q, act, ph)


def _mv_dance(c: _Ctx) -> FloatArray:
    """Dancing: free arm motion on the beat, the knees bouncing, the hips swaying,
    sometimes stepping side to side."""
    g, b, amp = c.rng, c.body, _amp(c, 0.4, 1.3)
    h = b.height_m
    q = _base(c, 0.5)
    act = np.zeros_like(q)
    ph, t0, t1 = _active_span(c, _drop(c) + 0.4, 2.5)  # the arms may be up at the end
    beat = _freq(c, 1.3, 2.5, 3.2)  # beats per second
    phase, env = _cycles(c.t, beat / 2.0, t0, t1, 0.4)
    bounce = _deg(4, 20, c) * amp
    for side in ("right", "left"):
        act[:, _P[f"knee_{side}"]] += bounce * (1 - np.cos(2 * phase)) / 2 * env
    act[:, _P["shift_right"]] += _u(g, 0.0, 0.04) * h * np.sin(phase) * env
    act[:, _P["lean_right"]] += _deg(0, 8, c) * np.sin(phase) * env
    act[:, _P["twist_left"]] += _deg(0, 20, c) * np.sin(phase + _u(g, 0, 6.3)) * env
    act[:, _P["head_roll"]] += _deg(0, 10, c) * np.sin(phase) * env
    if g.random() < 0.4:  # side steps: one foot out and back, in turn
        for side, s in _SIDES:
            up = np.maximum(s * np.sin(phase), 0.0) * env
            act[:, _P[f"{side}_step_out"]] += _u(g, 0.03, 0.12) * h * up
    # arms: key poses on the beats (every one or two), joint-space minimum jerk
    every = float(g.choice([1.0, 2.0])) / beat
    times = np.arange(t0, t1 + every, every)
    for side in ("right", "left"):
        o = ARM_OFFSET[side]
        keys = np.array(
            [
                [
                    _deg(10, 170, c) * min(amp, 1.0) + 10 * _DEG * (1 - min(amp, 1.0)),
                    _deg(-20, 110, c),
                    _deg(-50, 70, c),
                    _deg(0, 120, c),
                ]
                for _ in times
            ]
        )
        keys[0] = c.rest[o : o + 4]
        keys[-1] = c.rest[o : o + 4]
        # from key to key at most ~8 rad/s at the peak of each minimum-jerk move
        step = 8.0 * every / 1.875
        for i in range(1, len(keys)):
            keys[i] = keys[i - 1] + np.clip(keys[i] - keys[i - 1], -step, step)
        arm = _keys(c.t, times, keys)
        act[:, o : o + 4] += arm - c.rest[o : o + 4]
    return _finish(c, q, act, ph)
