"""Movement scripts of the default library (and standing still)."""

from __future__ import annotations

import math

import numpy as np

from models.body import FloatArray
from models.human.kinematics import arm_ik, rot_toward
from models.human.signals import _drift
from models.human.steps import (
    _base,
    _clip_arms,
    _compose,
    _Ctx,
    _envelope,
    _hold_arm,
    _scaled,
    _u,
)
from models.human.vocabulary import _DEG, _P, _SIDES, ARM_OFFSET


def _mv_still(c: _Ctx) -> FloatArray:
    core = _base(c)
    a_in, _, _ = _envelope(c)
    q = c.start + a_in[:, None] * (core - c.start)
    return _clip_arms(q)


def _mv_goodbye(c: _Ctx) -> FloatArray:
    g, amp, sp = c.rng, c.step.amplitude, c.step.speed
    q = _base(c)
    if g.random() < 0.35:
        return _big_wave(c, q)
    if g.random() < 0.5:
        # forearm upright, the elbow bent to make up for the upper arm's elevation
        elev = _u(g, 55, 135) * _DEG
        beta = min(max(math.pi - elev + _u(g, -25, 15) * _DEG, 35 * _DEG), 140 * _DEG)
    elif g.random() < 0.8:
        return _small_wave(c, q)
    else:
        # the whole arm raised, elbow only a little bent
        elev = _u(g, 95, 160) * _DEG
        beta = _u(g, 15, 55) * _DEG
    plane = _u(g, 5, 60) * _DEG
    up_dir = [_u(g, -0.3, 0.3), 1.0, _u(g, -0.2, 0.4)]
    rot = rot_toward(elev, plane, up_dir)
    center = _scaled(
        c.rest[ARM_OFFSET[c.dom] : ARM_OFFSET[c.dom] + 4], np.array([elev, plane, rot, beta]), amp
    )
    f = min(_u(g, 1.0, 3.0) * sp, 4.0)
    ph = 2 * math.pi * f * c.t
    w_elbow, w_rot, w_plane = g.dirichlet([2.0, 2.0, 1.0])
    swing = _u(g, 20, 40) * _DEG * amp  # half-amplitude of the forearm's swing
    swing = min(swing, 10.0 / (1.4 * 2 * math.pi * f))  # joints turn at most ~10 rad/s
    o = ARM_OFFSET[c.dom]
    _hold_arm(c, q, c.dom, center, 2.5)
    osc = np.zeros_like(q)
    osc[:, o + 3] = swing * 1.4 * w_elbow * np.sin(ph)
    osc[:, o + 2] = swing * 1.4 * w_rot * np.sin(ph + _u(g, -0.6, 0.6))
    osc[:, o + 1] = swing * 0.8 * w_plane * np.sin(ph + _u(g, -0.6, 0.6))
    osc[:, o + 0] = 3 * _DEG * amp * np.sin(2 * ph)
    side_sign = -1.0 if c.dom == "right" else 1.0
    q[:, _P["lean_right"]] += side_sign * _u(g, 0, 5) * _DEG  # lean away from the arm
    osc[:, _P["lean_right"]] = _u(g, 0, 1.0) * _DEG * amp * np.sin(ph + _u(g, 0, 6.3))
    osc[:, _P["twist_left"]] = _u(g, 0, 1.5) * _DEG * amp * np.sin(ph + _u(g, 0, 6.3))
    _turn_while_waving(c, osc)
    return _compose(c, q, osc)


def _small_wave(c: _Ctx, q: FloatArray) -> FloatArray:
    """Goodbye as many adults in the Kinder-Gator recordings wave: the elbow low and
    bent, the hand at about shoulder height or below, a small quick wave of the hand
    (a Kinect sees the hand joint move a few centimetres), often for only part of the
    time."""
    g, amp, sp = c.rng, c.step.amplitude, c.step.speed
    o = ARM_OFFSET[c.dom]
    elev = _u(g, 20, 75) * _DEG
    plane = _u(g, 20, 80) * _DEG
    beta = _u(g, 70, 125) * _DEG
    rot = rot_toward(elev, plane, [_u(g, -0.3, 0.3), 1.0, _u(g, -0.1, 0.5)])
    center = _scaled(c.rest[o : o + 4], np.array([elev, plane, rot, beta]), amp)
    f = min(_u(g, 0.8, 2.5) * sp, 4.0)
    ph = 2 * math.pi * f * c.t
    swing = _u(g, 2, 10) * _DEG * amp
    _hold_arm(c, q, c.dom, center, 2.5)
    osc = np.zeros_like(q)
    w_elbow, w_rot, w_plane = g.dirichlet([2.0, 2.0, 1.0])
    # waving all along, or in bursts (a smooth on / off a few seconds long)
    pulse = np.sin(2 * math.pi * _u(g, 0.2, 0.4) * c.t + _u(g, 0, 2 * math.pi))
    bursts = 1.0 if g.random() < 0.5 else 0.5 * (1.0 + np.tanh(4.0 * (pulse + 0.3)))
    osc[:, o + 3] = swing * 1.4 * w_elbow * np.sin(ph) * bursts
    osc[:, o + 2] = swing * 1.4 * w_rot * np.sin(ph + _u(g, -0.6, 0.6)) * bursts
    osc[:, o + 1] = swing * 0.8 * w_plane * np.sin(ph + _u(g, -0.6, 0.6)) * bursts
    osc[:, _P["twist_left"]] = _u(g, 0, 1.0) * _DEG * amp * np.sin(ph + _u(g, 0, 6.3))
    _turn_while_waving(c, osc)
    return _compose(c, q, osc)


def _big_wave(c: _Ctx, q: FloatArray) -> FloatArray:
    """Goodbye with the whole arm: raised overhead, nearly straight, swinging side to
    side like a windscreen wiper at a slow tempo (how most children in the Kinder-Gator
    recordings wave: big arcs over the head, about once a second)."""
    g, amp, sp = c.rng, c.step.amplitude, c.step.speed
    o = ARM_OFFSET[c.dom]
    elev = _u(g, 130, 168) * _DEG
    plane = _u(g, 55, 110) * _DEG  # the swing's centre: up and a little forward
    beta = _u(g, 5, 35) * _DEG
    rot = rot_toward(elev, plane, [_u(g, -0.3, 0.3), 1.0, _u(g, -0.2, 0.4)])
    center = _scaled(c.rest[o : o + 4], np.array([elev, plane, rot, beta]), amp)
    f = min(_u(g, 0.6, 1.5) * sp, 2.5)
    ph = 2 * math.pi * f * c.t
    sweep = _u(g, 30, 65) * _DEG * min(max(amp, 0.3), 1.3)  # half-amplitude of the plane
    sweep = min(sweep, 8.0 / (2 * math.pi * f))  # the arm turns at most ~8 rad/s
    _hold_arm(c, q, c.dom, center, 2.5)
    osc = np.zeros_like(q)
    osc[:, o + 1] = sweep * np.sin(ph)
    osc[:, o + 0] = _u(g, 4, 15) * _DEG * amp * np.sin(2 * ph + _u(g, -0.5, 0.5))
    osc[:, o + 3] = _u(g, 0, 15) * _DEG * amp * np.sin(ph + _u(g, -1.0, 1.0))
    side_sign = -1.0 if c.dom == "right" else 1.0
    q[:, _P["lean_right"]] += side_sign * _u(g, 0, 6) * _DEG
    osc[:, _P["lean_right"]] = _u(g, 0, 3.0) * _DEG * amp * np.sin(ph + _u(g, 0, 6.3))
    osc[:, _P["twist_left"]] = _u(g, 0, 4.0) * _DEG * amp * np.sin(ph + _u(g, 0, 6.3))
    _turn_while_waving(c, osc)
    return _compose(c, q, osc)


def _turn_while_waving(c: _Ctx, osc: FloatArray) -> None:
    """The whole body turns slowly while waving (toward whom it waves; the children of
    the Kinder-Gator recordings turned their hips by 10–25 degrees)."""
    osc[:, _P["turn_left"]] += _drift(c.t, c.rng, _u(c.rng, 1, 9) * _DEG, 0.05, 0.3)


def _mv_clapping(c: _Ctx) -> FloatArray:
    g, amp, sp, b = c.rng, c.step.amplitude, c.step.speed, c.body
    q = _base(c)
    h = b.height_m
    height = -_u(g, 0.06, 0.28) * h  # hands' height relative to the shoulders
    fwd = _u(g, 0.15, 0.26) * h
    gap = _u(g, 0.12, 0.26) * h * min(max(amp, 0.3), 1.5)  # hands apart (between claps)
    elbow_dir = [_u(g, 0.2, 1.0), -1.0, _u(g, -0.3, 0.3)]
    f = min(_u(g, 1.4, 3.0) * sp, 4.0)
    # beat shape: hands close quickly and separate
    beat = ((1 - np.cos(2 * math.pi * f * c.t)) / 2) ** _u(g, 0.6, 1.0)
    osc = np.zeros_like(q)
    for side in ("right", "left"):
        lat_closed = -b.shoulder_width / 2 + 0.015 * h
        closed = arm_ik([lat_closed, height, fwd], b.upper_arm, b.forearm, elbow_dir=elbow_dir)
        opened = arm_ik(
            [lat_closed + gap, height + 0.02 * h, fwd - 0.02 * h],
            b.upper_arm,
            b.forearm,
            elbow_dir=elbow_dir,
        )
        o = ARM_OFFSET[side]
        for k in range(4):
            q[:, o + k] = opened[k] + _drift(c.t, g, 1.5 * _DEG, 0.1, 0.5)
            osc[:, o + k] = (closed[k] - opened[k]) * (1 - beat)
    return _compose(c, q, osc)


def _mv_raise_arms(c: _Ctx) -> FloatArray:
    g, amp = c.rng, c.step.amplitude
    q = _base(c)
    elev = _u(g, 140, 178) * _DEG  # straight up to a V
    plane = _u(g, -5, 40) * _DEG
    for side in ("right", "left"):
        o = ARM_OFFSET[side]
        target = np.array(
            [
                elev + _u(g, -6, 6) * _DEG,
                plane + _u(g, -8, 8) * _DEG,
                _u(g, -30, 30) * _DEG,
                _u(g, 0, 12) * _DEG,
            ]
        )
        _hold_arm(c, q, side, _scaled(c.rest[o : o + 4], target, amp), 3.0)
    q[:, _P["head_pitch"]] -= _u(g, 0, 12) * _DEG
    if g.random() < 0.3:  # stretching up on tiptoe
        q[:, _P["rise"]] += _u(g, 0.01, 0.04) * c.body.height_m
    return _compose(c, q)


def _mv_bolt(c: _Ctx) -> FloatArray:
    g, amp, b = c.rng, c.step.amplitude, c.body
    h = b.height_m
    q = _base(c, 0.7)
    o = ARM_OFFSET[c.dom]
    point = np.array(
        [_u(g, 115, 150) * _DEG, _u(g, -10, 25) * _DEG, _u(g, -20, 20) * _DEG, _u(g, 0, 15) * _DEG]
    )
    _hold_arm(c, q, c.dom, _scaled(c.rest[o : o + 4], point, amp), 2.0)
    # the other hand across the chest, toward the pointing side, elbow out
    across = -b.shoulder_width * _u(g, 0.55, 1.0)
    bent = arm_ik(
        [across, -_u(g, 0.06, 0.18) * h, _u(g, 0.07, 0.15) * h],
        b.upper_arm,
        b.forearm,
        elbow_dir=[1.0, _u(g, -0.6, 0.1), _u(g, -0.2, 0.3)],
    )
    _hold_arm(c, q, c.other, bent, 2.0)
    side_sign = 1.0 if c.dom == "right" else -1.0
    q[:, _P["lean_forward"]] -= _u(g, 0, 8) * _DEG
    q[:, _P["lean_right"]] -= side_sign * _u(g, 0, 8) * _DEG
    q[:, _P["twist_left"]] -= side_sign * _u(g, 0, 15) * _DEG
    q[:, _P["head_roll"]] += side_sign * _u(g, 0, 10) * _DEG
    return _compose(c, q)


def _mv_crossed_arms(c: _Ctx) -> FloatArray:
    g, b = c.rng, c.body
    h = b.height_m
    q = _base(c, 0.8)
    height = -_u(g, 0.10, 0.19) * h
    fwd = _u(g, 0.07, 0.12) * h
    reach = -b.shoulder_width * _u(g, 0.75, 1.0)
    elbow_dir = [_u(g, 0.2, 0.8), -1.0, _u(g, 0.0, 0.5)]
    for side in ("right", "left"):
        on_top = side == c.dom
        tgt = [reach, height + (0.02 * h if on_top else 0.0), fwd + (0.025 * h if on_top else 0.0)]
        _hold_arm(c, q, side, arm_ik(tgt, b.upper_arm, b.forearm, elbow_dir=elbow_dir), 1.5)
    return _compose(c, q)


def _mv_hands_on_hips(c: _Ctx) -> FloatArray:
    g, b, amp, sp = c.rng, c.body, c.step.amplitude, c.step.speed
    h = b.height_m
    q = _base(c, 0.8)
    # the hands on the sides of the hips, at or a little above the hip joints (the
    # Kinect hand joint sits on the outside of the hip, wider than the shoulders)
    crest = _u(g, -0.05, 0.02) * h
    lat_center = b.shoulder_width * _u(g, 0.55, 0.75)
    fwd = _u(g, -0.04, 0.02) * h
    elbow_dir = np.array([_u(g, 0.2, 0.7), _u(g, -0.6, 0.1), _u(g, -0.4, 0.1)])
    for side in ("right", "left"):
        off = b.shoulder_offset(side)
        tgt = [
            lat_center - b.shoulder_width / 2 + _u(g, -0.01, 0.01) * h,
            crest - off[1] + _u(g, -0.01, 0.01) * h,
            fwd + _u(g, -0.01, 0.01) * h,
        ]
        ang = arm_ik(tgt, b.upper_arm, b.forearm, elbow_dir=elbow_dir + g.uniform(-0.1, 0.1, 3))
        _hold_arm(c, q, side, ang, 1.5)
    # people holding their hips rarely stand still: a side-to-side lean, a twist, or
    # (less often) neither — every hands-on-hips trial of Kinder-Gator has one of them
    kind = g.choice(3, p=[0.1, 0.5, 0.4])
    # a lean is slow: over to one side (and maybe the other) and back, at its
    # deepest mid-way; a twist goes back and forth
    dur = c.step.duration_s
    if kind == 1:
        f = _u(g, 0.4, 1.2) / dur
        wave = np.sin(2 * math.pi * f * (c.t - dur / 2) + math.pi / 2 * g.choice([-1, 1]))
    else:
        f = _u(g, 0.2, 0.6) * sp
        wave = np.sin(2 * math.pi * f * c.t + _u(g, 0, 2 * math.pi))
    osc = np.zeros_like(q)
    if kind == 1:
        osc[:, _P["lean_right"]] = _u(g, 15, 40) * _DEG * amp * wave
        knees = _u(g, 0, 12) * _DEG * amp
        osc[:, _P["knee_right"]] = knees * np.maximum(wave, 0.0)
        osc[:, _P["knee_left"]] = knees * np.maximum(-wave, 0.0)
        osc[:, _P["shift_right"]] = -_u(g, 0.01, 0.05) * h * amp * wave  # hips the other way
    elif kind == 2:
        osc[:, _P["twist_left"]] = _u(g, 20, 55) * _DEG * amp * wave
        # a twisting child leans too, over the turning side
        osc[:, _P["lean_right"]] = _u(g, 0, 15) * _DEG * amp * np.sin(
            2 * math.pi * f * c.t + _u(g, -1.0, 1.0)
        )
    return _compose(c, q, osc)


def _mv_airplane(c: _Ctx) -> FloatArray:
    g, amp, sp = c.rng, c.step.amplitude, c.step.speed
    q = _base(c, 0.6)
    f = _u(g, 0.2, 0.6) * sp
    bank = np.sin(2 * math.pi * f * c.t + _u(g, 0, 2 * math.pi))
    extra = _u(g, 0, 12) * _DEG * amp  # arms tilt relative to the trunk as well
    osc = np.zeros_like(q)
    for side, s in _SIDES:
        o = ARM_OFFSET[side]
        wing = np.array(
            [
                _u(g, 75, 102) * _DEG,
                _u(g, -15, 30) * _DEG,
                _u(g, -25, 25) * _DEG,
                _u(g, 0, 12) * _DEG,
            ]
        )
        _hold_arm(c, q, side, _scaled(c.rest[o : o + 4], wing, amp), 2.5)
        osc[:, o] = -s * extra * bank
    osc[:, _P["lean_right"]] = _u(g, 5, 22) * _DEG * amp * bank
    knees = _u(g, 0, 12) * _DEG * amp  # the knee on the low side gives
    osc[:, _P["knee_right"]] = knees * np.maximum(bank, 0.0)
    osc[:, _P["knee_left"]] = knees * np.maximum(-bank, 0.0)
    if g.random() < 0.7:  # the plane turns: the trunk twists with the bank
        osc[:, _P["twist_left"]] = (
            -_u(g, 5, 30) * _DEG * amp * np.sin(2 * math.pi * f * c.t + _u(g, -1, 1))
        )
    if g.random() < 0.4:  # children fly around a little
        h = c.body.height_m
        osc[:, _P["walk_right"]] = _drift(c.t, g, _u(g, 0.01, 0.04) * h, 0.1, 0.5)
        osc[:, _P["walk_forward"]] = _drift(c.t, g, _u(g, 0.01, 0.03) * h, 0.1, 0.5)
        osc[:, _P["turn_left"]] = _drift(c.t, g, _u(g, 5, 25) * _DEG, 0.1, 0.4)
    elif g.random() < 0.35:
        _fly_around(c, osc)
    return _compose(c, q, osc)


def _fly_around(c: _Ctx, osc: FloatArray) -> None:
    """The plane flies around the room (as several adults in the Kinder-Gator
    recordings did): steps with the knees lifted in turn, the whole body turning by up
    to a quarter turn and moving a few tens of centimetres."""
    g, sp = c.rng, c.step.speed
    h = c.body.height_m
    f = _u(g, 0.7, 1.8) * sp  # strides per second
    phase = 2 * math.pi * f * c.t + _u(g, 0, 2 * math.pi)
    on = np.clip((c.t - c.t[0] - _u(g, 0.3, 1.2)) / 0.5, 0.0, 1.0)  # after taking off
    lift = _u(g, 5, 35) * _DEG
    for side, s in _SIDES:
        up = np.maximum(s * np.sin(phase), 0.0) * on
        osc[:, _P[f"{side}_leg_free"]] += np.clip(4.0 * up, 0.0, 1.0)
        osc[:, _P[f"{side}_leg_lift"]] += lift * up**1.2
        osc[:, _P[f"knee_{side}"]] += 1.25 * lift * up**1.2
    osc[:, _P["walk_right"]] += _drift(c.t, g, _u(g, 0.03, 0.15) * h, 0.1, 0.4) * on
    osc[:, _P["walk_forward"]] += _drift(c.t, g, _u(g, 0.03, 0.12) * h, 0.1, 0.4) * on
    osc[:, _P["turn_left"]] += _drift(c.t, g, _u(g, 25, 90) * _DEG, 0.05, 0.3) * on


def _mv_calibration_pose(c: _Ctx) -> FloatArray:
    g = c.rng
    q = _base(c, 0.5)
    for side in ("right", "left"):
        elev = _u(g, 80, 102) * _DEG
        plane = _u(g, -10, 15) * _DEG
        rot = rot_toward(elev, plane, [_u(g, -0.15, 0.15), 1.0, _u(g, -0.2, 0.2)])
        _hold_arm(c, q, side, np.array([elev, plane, rot, _u(g, 75, 105) * _DEG]), 1.5)
    return _compose(c, q)


