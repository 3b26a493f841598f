"""Movement scripts outside the library: movements a child may do that the robot was
never taught, and free arm motion."""

from __future__ import annotations

import math

import numpy as np

from models.body import FloatArray
from models.human.kinematics import arm_ik
from models.human.moves_body import _swinging_arm
from models.human.scripting import (
    _active_span,
    _amp,
    _arm_path,
    _bump,
    _cycles,
    _deg,
    _drop,
    _finish,
    _freq,
    _keys,
    _schedule,
    _side_sign,
)
from models.human.signals import min_jerk
from models.human.steps import (
    _base,
    _clip_arms,
    _compose,
    _Ctx,
    _envelope,
    _hold_arm,
    _u,
)
from models.human.vocabulary import _DEG, _P, _SIDES, ARM_OFFSET, Handedness


def _mv_punch(c: _Ctx) -> FloatArray:
    """Punching straight ahead 1–3 times (the arms taking turns, or the ``handedness``
    arm again): the fist drawn back beside the chest, the elbow folded, shot out
    straight at shoulder height with the shoulder and the chest turning into it, held
    an instant, pulled back. Often a step forward with the other foot, the other arm up
    in a guard or hanging.

    Kinder-Gator (tuning participants): one punch or two, the elbow folded to
    130–160° before it, the arm straight (hand ~2 shoulder widths ahead of the torso)
    for 0.2–0.8 s, the front foot up to ~1.4 shoulder widths ahead, the trunk leaning
    5–27°."""
    g, b, sp, amp = c.rng, c.body, c.step.speed, _amp(c, 0.5, 1.2)
    h, L = b.height_m, b.arm_length
    q = _base(c, 0.6)
    act = np.zeros_like(q)
    n = int(g.choice([1, 1, 2, 2, 2, 3]))
    alternate = g.random() < 0.5
    sides: list[Handedness] = [
        (c.dom if i % 2 == 0 else c.other) if alternate else c.dom for i in range(n)
    ]
    guard = g.random() < 0.5  # both fists up in front of the chest between punches
    elbow_dir = [_u(g, 0.3, 1.0), -1.0, _u(g, -0.2, 0.3)]

    def fist(side: Handedness) -> FloatArray:
        """The fist drawn back beside the chest, the elbow folded (arm angles (4,))."""
        tgt = [_u(g, -0.2, 0.1) * L, _u(g, -0.25, 0.05) * L, _u(g, 0.1, 0.3) * L]
        return arm_ik(tgt, b.upper_arm, b.forearm, elbow_dir=elbow_dir)

    fists = {side: fist(side) for side in ("right", "left")}
    hits = {
        side: arm_ik(
            [_u(g, -0.35, 0.05) * L, _u(g, -0.15, 0.2) * L, min(_u(g, 0.9, 1.0) * amp, 0.995) * L],
            b.upper_arm,
            b.forearm,
            elbow_dir=elbow_dir,
        )
        for side in ("right", "left")
    }
    # the joints turn at most ~18 rad/s (the peak of a minimum-jerk move): a punch
    # straightens the elbow in a quarter of a second
    fast = (
        max(
            float(np.max(np.abs(a - z)))
            for s in ("right", "left")
            for a, z in ((hits[s], fists[s]), (fists[s], c.rest[ARM_OFFSET[s] : ARM_OFFSET[s] + 4]),
                         (hits[s], c.rest[ARM_OFFSET[s] : ARM_OFFSET[s] + 4]))
        )
        * 1.875
        / 18.5
    )  # fmt: skip
    cock_t, out_t = max(_u(g, 0.25, 0.5) / sp, fast), max(_u(g, 0.1, 0.22) / sp, fast)
    hold_t, back_t = _u(g, 0.1, 0.7) / sp, max(_u(g, 0.25, 0.5) / sp, fast)
    rep = cock_t + out_t + hold_t + back_t
    ph, t0, t1 = _active_span(c, _drop(c) + 0.3, 0.5)
    starts, k = _schedule(c, (t0, t1), n, rep, (0.05 / sp, 0.5 / sp))
    sides = sides[: len(starts)]
    if guard:  # held up from the first punch to the last
        w = _bump(c.t, starts[0], k * cock_t, starts[-1] + k * rep - starts[0] - k * cock_t,
                  k * back_t)  # fmt: skip
        for side in ("right", "left"):
            o = ARM_OFFSET[side]
            act[:, o : o + 4] += w[:, None] * (fists[side] - c.rest[o : o + 4])
    lean = _deg(0, 20, c)
    step_side: Handedness | None = None
    if g.random() < 0.6:  # a step forward with the foot opposite the (first) punching arm
        step_side = "left" if sides[0] == "right" else "right"
    for i, (s0, side) in enumerate(zip(starts, sides, strict=True)):
        o = ARM_OFFSET[side]
        sd = _side_sign(side)
        hit = hits[side]
        tk = s0 + k * np.cumsum([0.0, cock_t, out_t, hold_t, back_t])
        base = fists[side] if guard else c.rest[o : o + 4]
        arm = _keys(c.t, tk, np.array([base, fists[side], hit, hit, base]))
        act[:, o : o + 4] += arm - base
        into = _keys(c.t, tk, np.array([0.0, -0.3, 1.0, 1.0, 0.0]))[:, 0]  # wind up, turn in
        act[:, _P["twist_left"]] += sd * _deg(3, 20, c) * amp * into
        act[:, _P[f"{side}_protract"]] += _u(g, 0.02, 0.08) * h * np.maximum(into, 0.0)
        act[:, _P["lean_forward"]] += lean * np.maximum(into, 0.0)
        if step_side is not None and i == 0:
            dist = _u(g, 0.06, 0.3) * h * amp
            fr = _bump(c.t, tk[1] - 0.1 * k, 0.12, 0.06, 0.12)  # the foot in the air
            act[:, _P[f"{step_side}_leg_free"]] += fr
            act[:, _P[f"{step_side}_leg_lift"]] += _deg(15, 35, c) * fr
            act[:, _P[f"knee_{step_side}"]] += _deg(15, 35, c) * fr
            ahead = _keys(c.t, [tk[1] - 0.1 * k, tk[1] + 0.25 * k], np.array([0.0, 1.0]))[:, 0]
            if g.random() < 0.5:  # and back again after the last punch
                ahead = ahead * (1.0 - _keys(c.t, [tk[4] + k * 0.05, tk[4] + k * 0.45],
                                               np.array([0.0, 1.0]))[:, 0])  # fmt: skip
            act[:, _P[f"{step_side}_step_forward"]] += dist * ahead
            act[:, _P["shift_forward"]] += 0.4 * dist * ahead
            act[:, _P[f"knee_{step_side}"]] += _deg(0, 20, c) * ahead
    return _finish(c, q, act, ph)


def _mv_arm_circles(c: _Ctx) -> FloatArray:
    """Both arms held out (to the sides, now and then forward) drawing circles, both the
    same way round, at about one to two circles a second — quicker and rounder than an
    airplane's slow tilting of its wings."""
    g, b, amp, sp = c.rng, c.body, c.step.amplitude, c.step.speed
    q = _base(c, 0.6)
    osc = np.zeros_like(q)
    f = min(_u(g, 1.0, 2.0) * sp, 2.5)
    radius = _u(g, 18, 40) * _DEG * min(max(amp, 0.3), 1.3)
    radius = min(radius, 3.0 / (2 * math.pi * f * b.arm_length))  # hand at most ~3 m/s
    direction = g.choice([-1.0, 1.0])
    forward = g.random() < 0.25
    ph = 2 * math.pi * f * c.t
    for side in ("right", "left"):
        o = ARM_OFFSET[side]
        plane = _u(g, 60, 90) if forward else _u(g, 0, 20)
        arm = np.array(
            [_u(g, 80, 100) * _DEG, plane * _DEG, _u(g, -20, 10) * _DEG, _u(g, 0, 15) * _DEG]
        )
        _hold_arm(c, q, side, arm, 1.5)
        osc[:, o] = radius * np.sin(ph)
        osc[:, o + 1] = direction * radius * np.cos(ph)
    return _compose(c, q, osc)


def _mv_swim(c: _Ctx) -> FloatArray:
    """Swimming standing up, the trunk leaning forward: a front crawl (most often: each
    arm swings up and forward in turn, reaching ahead at or above the shoulders, then
    pulls down and back past the hip, the elbow bending on the way up), a breaststroke
    (both hands pushed forward together from the chest, swept out to the sides, pulled
    back in), or a dog paddle (small quick alternating circles of the hands in front of
    the chest, the trunk bent well forward). Children often walk or bob as they swim.

    Kinder-Gator (tuning participants): the arm rises to 100–150° and reaches ~2
    shoulder widths ahead of the torso, 0.5–1.3 strokes per second per arm, the elbow
    bending to 70–150°, the trunk leaning 8–30°; one adult swam breaststroke, two
    children paddled low with the trunk bent 30°."""
    g, b, amp = c.rng, c.body, _amp(c, 0.5, 1.2)
    h, L = b.height_m, b.arm_length
    child = h < 1.35
    q = _base(c, 0.6)
    act = np.zeros_like(q)
    ph, t0, t1 = _active_span(c, _drop(c) + 0.3, 0.6)
    r = g.random()
    kind = "crawl" if r < 0.7 else ("breast" if r < 0.85 else "paddle")
    if child and kind == "breast" and g.random() < 0.5:
        kind = "paddle"
    f = {
        "crawl": _freq(c, 0.5, 1.3, 1.7),
        "breast": _freq(c, 0.45, 1.0, 1.3),
        "paddle": _freq(c, 0.8, 1.6, 2.2),
    }[kind]
    phase, env = _cycles(c.t, f, t0, t1, max(0.5 / f, 0.7))
    lean = _deg(15, 35, c) if kind == "paddle" else _deg(4, 22, c)
    act[:, _P["lean_forward"]] += lean * env
    act[:, _P["head_pitch"]] -= _deg(0, 15, c) * env  # looking ahead, not at the floor
    if kind == "crawl":
        top = min(_deg(95, 150, c) * amp, 160 * _DEG)
        low = -_deg(10, 40, c)  # past the hip, a little behind
        out = _deg(3, 20, c)
        bend = _deg(40, 120, c)
        lag = _u(g, 0.4, 0.6) * 2 * math.pi  # the other arm about half a stroke later
        # the hand at most ~5.5 m/s (the peak of the swing)
        f_max = 5.5 / (math.pi * (top - low) * L)
        if f > f_max:
            f = f_max
            phase, env = _cycles(c.t, f, t0, t1, max(0.5 / f, 0.7))
        for i, side in enumerate((c.dom, c.other)):
            o = ARM_OFFSET[side]
            phi = phase - i * lag
            a = low + (top - low) * (1.0 - np.cos(phi)) / 2.0  # 0: low behind, π: up ahead
            el = c.rest[o + 3] * 0.5 + bend * np.maximum(np.sin(phi), 0.0) ** 1.5
            arm = _swinging_arm(c, a, out, el, c.rest[o : o + 4])
            arm[:, 2] = c.rest[o + 2] + _deg(-10, 30, c)  # the forearm bends in, under
            w = env * min_jerk(phase - i * lag)  # the second arm joins a moment later
            act[:, o : o + 4] += w[:, None] * (arm - c.rest[o : o + 4])
            reach = np.clip(np.sin(a), 0.0, 1.0) * w  # the shoulder follows the reaching arm
            act[:, _P[f"{side}_protract"]] += _u(g, 0.01, 0.05) * h * reach
            act[:, _P["twist_left"]] += _side_sign(side) * _deg(3, 12, c) * reach
            act[:, _P["lean_right"]] -= _side_sign(side) * _deg(0, 6, c) * reach
    elif kind == "breast":
        elbow_dir = [1.0, -_u(g, 0.2, 1.0), _u(g, -0.3, 0.2)]
        up = _u(g, -0.15, 0.15) * L
        for side in ("right", "left"):
            o = ARM_OFFSET[side]
            chest = [_u(g, -0.35, -0.15) * L, up - _u(g, 0.05, 0.25) * L, _u(g, 0.25, 0.45) * L]
            ahead = [_u(g, -0.3, -0.1) * L, up, _u(g, 0.9, 0.99) * L]
            wide = [_u(g, 0.4, 0.8) * L, up - _u(g, 0.0, 0.2) * L, _u(g, 0.3, 0.6) * L]
            pts = (chest, ahead, wide)
            keys = np.array([arm_ik(x, b.upper_arm, b.forearm, elbow_dir=elbow_dir) for x in pts])
            keys[:, 1:3] = np.unwrap(keys[:, 1:3], axis=0)
            u = (phase / (2 * math.pi)) % 1.0  # chest → ahead → out to the sides → chest
            seg = np.array([0.0, 0.35, 0.7, 1.0])
            arm = _keys(u, seg, np.vstack([keys, keys[:1]]))
            act[:, o : o + 4] += env[:, None] * (arm - c.rest[o : o + 4])
            act[:, _P[f"{side}_protract"]] += _u(g, 0.01, 0.04) * h * env * np.sin(math.pi * u) ** 2
    else:  # paddle: the hands circle in front of the chest, in turn
        radius = _u(g, 0.12, 0.3) * L * amp
        centre = np.array([-_u(g, 0.05, 0.3) * L, -_u(g, 0.0, 0.4) * L, _u(g, 0.5, 0.7) * L])
        elbow_dir = [_u(g, 0.3, 1.0), -1.0, 0.0]
        for i, side in enumerate((c.dom, c.other)):
            phi = phase - i * math.pi
            path = centre[None] + radius * np.stack(
                [np.zeros_like(phi), np.sin(phi), np.cos(phi)], -1
            )
            arm = _arm_path(c, side, path, elbow_dir)
            o = ARM_OFFSET[side]
            act[:, o : o + 4] += env[:, None] * (arm - c.rest[o : o + 4])
    if g.random() < (0.6 if child else 0.2):  # walking about while swimming, or bobbing
        if g.random() < 0.6:
            for side, s in _SIDES:
                lift = np.maximum(s * np.sin(phase * _u(g, 0.4, 0.6)), 0.0) * env
                act[:, _P[f"{side}_leg_free"]] += np.clip(4.0 * lift, 0.0, 1.0)
                act[:, _P[f"{side}_leg_lift"]] += _deg(10, 35, c) * lift
                act[:, _P[f"knee_{side}"]] += _deg(15, 45, c) * lift
            there = np.cumsum(env) / max(float(env.sum()), 1.0)  # 0 → 1 over the strokes
            act[:, _P["walk_forward"]] += _u(g, 0.03, 0.2) * h * np.sin(math.pi * there)
        else:
            for side in ("right", "left"):
                act[:, _P[f"knee_{side}"]] += _deg(5, 25, c) * (1 - np.cos(2 * phase)) / 2 * env
    return _finish(c, q, act, ph)


def _random_arm_key(g: np.random.Generator, high: bool = True) -> FloatArray:
    """A random comfortable arm configuration (``high``: the arm may be raised above
    the shoulder, else at most 90°)."""
    return np.array(
        [
            g.uniform(0, 125 if high else 90) * _DEG,
            g.uniform(-20, 110) * _DEG,
            g.uniform(-50, 70) * _DEG,
            g.uniform(0, 125) * _DEG,
        ]
    )


def _mv_random(c: _Ctx) -> FloatArray:
    """Free arm motion: each arm moves between random configurations (0.6–2 s apart,
    pausing now and then, one arm often resting), joint-space minimum-jerk segments.
    An arm raised above the shoulder comes straight back down (the next configuration
    is low, no pause): free motion does not hold a hand up nor swing it there, which
    is what a wave does."""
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
            raised = keys[-1][0] > 90 * _DEG
            if not active or r < 0.2:
                key = c.rest[o : o + 4] + g.normal(0, 3, 4) * _DEG
            elif r < 0.35 and not raised:
                key = keys[-1].copy()  # pause
            else:
                key = _random_arm_key(g, high=not raised)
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


