"""Every movement script by name, and the poses of one step."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Final

import numpy as np

from models.body import FloatArray
from models.human.body import Body
from models.human.moves_body import (
    _mv_bow,
    _mv_climb_ladder,
    _mv_dance,
    _mv_jump,
    _mv_jumping_jacks,
    _mv_kick,
    _mv_leg_lift_side,
    _mv_look_around,
    _mv_lunge,
    _mv_march,
    _mv_run_in_place,
    _mv_touch_toes,
    _mv_tpose,
)
from models.human.moves_gestures import (
    _mv_beckon,
    _mv_draw,
    _mv_hands_on_head,
    _mv_point,
    _mv_push_button,
    _mv_scratch_head,
    _mv_shrug,
    _mv_stop,
    _mv_swipe,
    _mv_throw,
)
from models.human.moves_library import (
    _mv_airplane,
    _mv_bolt,
    _mv_calibration_pose,
    _mv_clapping,
    _mv_crossed_arms,
    _mv_goodbye,
    _mv_hands_on_hips,
    _mv_raise_arms,
    _mv_still,
)
from models.human.moves_other import _mv_arm_circles, _mv_punch, _mv_random, _mv_swim
from models.human.steps import Step, _Ctx, rest_pose
from models.human.vocabulary import N_POSE

_MOVES: Final[dict[str, Callable[[_Ctx], FloatArray]]] = {
    "goodbye": _mv_goodbye,
    "clapping": _mv_clapping,
    "raise_arms": _mv_raise_arms,
    "bolt": _mv_bolt,
    "crossed_arms": _mv_crossed_arms,
    "hands_on_hips": _mv_hands_on_hips,
    "airplane": _mv_airplane,
    "calibration_pose": _mv_calibration_pose,
    "still": _mv_still,
    "random": _mv_random,
    "punch": _mv_punch,
    "arm_circles": _mv_arm_circles,
    "swim": _mv_swim,
    "kick": _mv_kick,
    "leg_lift_side": _mv_leg_lift_side,
    "march": _mv_march,
    "run_in_place": _mv_run_in_place,
    "jump": _mv_jump,
    "jumping_jacks": _mv_jumping_jacks,
    "bow": _mv_bow,
    "touch_toes": _mv_touch_toes,
    "lunge": _mv_lunge,
    "point": _mv_point,
    "stop": _mv_stop,
    "push_button": _mv_push_button,
    "throw": _mv_throw,
    "draw": _mv_draw,
    "swipe": _mv_swipe,
    "climb_ladder": _mv_climb_ladder,
    "beckon": _mv_beckon,
    "hands_on_head": _mv_hands_on_head,
    "scratch_head": _mv_scratch_head,
    "shrug": _mv_shrug,
    "look_around": _mv_look_around,
    "dance": _mv_dance,
    "tpose": _mv_tpose,
}


def step_poses(
    step: Step,
    body: Body,
    *,
    rate_hz: float = 30.0,
    rest: FloatArray | None = None,
    start: FloatArray | None = None,
    rng: np.random.Generator | int | None = None,
) -> FloatArray:
    """Noise-free poses (T, N_POSE) of one step at ``rate_hz`` (T = round(duration·rate)),
    starting from ``start`` (default: the rest pose)."""
    if not (math.isfinite(rate_hz) and 1.0 <= rate_hz <= 240.0):
        raise ValueError(f"rate_hz must be in [1, 240], got {rate_hz}")
    g = np.random.default_rng(step.style if step.style is not None else rng)
    r = rest_pose() if rest is None else np.asarray(rest, dtype=np.float64)
    s = r if start is None else np.asarray(start, dtype=np.float64)
    for name, v in (("rest", r), ("start", s)):
        if v.shape != (N_POSE,):
            raise ValueError(f"{name} must have shape ({N_POSE},), got {v.shape}")
    n = max(1, round(step.duration_s * rate_hz))
    ctx = _Ctx(body=body, rest=r, start=s, step=step, rng=g, t=np.arange(n) / rate_hz)
    return _MOVES[step.movement](ctx)
