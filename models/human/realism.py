"""Per-trial summary statistics to compare synthetic performances with real recordings.

Each statistic is one number per trial that a therapist or biomechanist would
recognise: how high and how far the hands go, how bent the elbows are, how far the
trunk leans, how high a foot is lifted, how much the hips go up and down (jumps), how
fast the hands move, the tempo of a repeated movement, how long the trial is. They are
computed in body units (:func:`models.features.normalise_window`: origin at the
torso, axes left/up/forward of the body, lengths divided by the shoulder width), so a
child and an adult doing the same movement give the same numbers, wherever they stand.

:func:`coverage` says which share of real trials falls inside the range the generator
makes (its 2–98 % quantiles) — the question "does the generator cover real people?",
asked one statistic at a time. :data:`KINDER_GATOR_COUNTERPARTS` names, for the
generator's movements, the motions of the Kinder-Gator recordings (Aloba et al. 2018)
that are the same movement; the recordings themselves are not part of the project.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from typing import Final

import numpy as np

from models.body import INDEX, FloatArray
from models.features import normalise_window

#: The statistics of :func:`trial_statistics`, in order, with their meaning and unit
#: ("bu" = body units, shoulder widths; heights are along the body's up axis).
STATISTICS: Final[dict[str, str]] = {
    "hand_high": "95th percentile over frames of the higher hand's height above the "
    "shoulders' midpoint (bu)",
    "hand_low": "5th percentile over frames of the lower hand's height above the "
    "shoulders' midpoint (bu; negative = below)",
    "hand_lateral": "95th percentile of the hand farther from the body's midline, "
    "sideways distance (bu)",
    "hand_forward": "95th percentile of the hand farther in front of the torso (bu)",
    "elbow_flexion": "median over frames of the two elbows' mean flexion (degrees, 0 = straight)",
    "elbow_flexion_max": "95th percentile over frames of the more bent elbow (degrees)",
    "trunk_lean": "95th percentile of the trunk's angle from its most upright posture in "
    "the trial (degrees; bows, toe touches, lunges)",
    "foot_lift": "highest foot height above its resting level (98th percentile, bu)",
    "feet_height_gap": "98th percentile of the height difference between the feet (bu; "
    "one foot lifted, not a jump)",
    "foot_reach": "98th percentile of a foot's horizontal distance from its resting "
    "place (bu; kicks, side lifts, lunges)",
    "hip_vertical": "vertical excursion of the hips' midpoint, 95th minus 5th percentile "
    "(bu; jumps, squats)",
    "hand_speed_median": "median speed of the faster hand (bu/s)",
    "hand_speed_high": "95th percentile speed of the faster hand (bu/s)",
    "foot_speed_high": "95th percentile speed of the faster foot (bu/s)",
    "tempo": "dominant frequency of the hands' and feet's velocities, 0.4–5 Hz (Hz)",
    "duration": "length of the trial (s)",
    "hand_overhead": "share of frames (0–1) in which a hand is above the head joint",
    "raised_swing": "side-to-side swing of a raised hand: 5–95 % range of its sideways "
    "position about its 1 s running mean, over the frames it is above the shoulders "
    "(the hand that swings more; 0 if no hand is raised for 1/3 s; bu)",
    "raised_forward": "how far in front of the torso the higher-going hand is when it is "
    "highest (median over the frames of its top 10 % of heights; bu)",
    "hands_at_hips": "share of frames (0–1) with both hands within 0.9 bu of their own "
    "hip joint and both elbows bent more than 45° (hands on the hips)",
    "hip_turn": "how far the pelvis turns: 5–95 % range of the hip line's yaw (degrees)",
    "trunk_twist": "how far the chest turns relative to the pelvis: 5–95 % range of the "
    "shoulder line's yaw minus the hip line's (degrees)",
    "hands_symmetry": "correlation (−1–1) of the two hands' heights over the trial (both "
    "arms together: near 1; one arm or the arms in turn: lower)",
}

#: The Kinder-Gator participants (four children, four adults) the generator is
#: calibrated on; the others are held out for evaluating the shipped library (the
#: same set as ``app.eval_library.KG_TUNING_PARTICIPANTS``).
TUNING_PARTICIPANTS: Final[frozenset[str]] = frozenset(
    {"103", "169", "342", "595", "565", "604", "876", "934"}
)

#: Kinder-Gator motions (file-name spelling) that show each generator movement.
KINDER_GATOR_COUNTERPARTS: Final[dict[str, tuple[str, ...]]] = {
    "kick": (
        "Kick-a-ball",
        "Kick-a-ball-with-the-other-leg",
        "Kick-a-ball-as-far-as-you-can",
        "Kick-a-ball-as-far-as-you-can-with-the-other-leg",
    ),
    "leg_lift_side": ("Lift-your-leg-to-one-side", "Lift-your-leg-to-the-other-side"),
    "march": ("Walk-in-place", "Walk-in-place-as-fast-as-you-can"),
    "run_in_place": ("Run-in-place", "Run-in-place-as-fast-as-you-can"),
    "jump": ("Jump", "Jump-as-high-as-you-can"),
    "jumping_jacks": ("Do-two-jumping-jacks",),
    "bow": ("Bow",),
    "touch_toes": ("Touch-your-toes",),
    "lunge": ("Do-a-forward-lunge",),
    "point": ("Point-at-the-camera",),
    "stop": ("Signal-someone-to-stop",),
    "push_button": ("Push-an-imaginary-button-in-front-of-you",),
    "throw": (
        "Throw-a-ball",
        "Throw-a-ball-with-your-other-arm",
        "Throw-a-ball-as-far-as-you-can",
        "Throw-a-ball-as-far-as-you-can-with-the-other-arm",
    ),
    "draw": (
        "Draw-a-circle",
        "Draw-a-square",
        "Draw-a-triangle",
        "Draw-the-letter-A",
        "Draw-the-letter-C",
        "Draw-the-letter-K",
        "Draw-the-letter-M",
        "Draw-the-letter-X",
    ),
    "swipe": (
        "Swipe-across-an-imaginary-screen-in-front-of-you-from-left-to-right",
        "Swipe-across-an-imaginary-screen-in-front-of-you-from-right-to-left",
    ),
    "climb_ladder": ("Climb-and-imaginary-ladder",),
    "beckon": ("Signal-someone-to-come-here",),
    "punch": ("Punch",),
    "swim": ("Swim",),
}

_LS, _RS = INDEX["left_shoulder"], INDEX["right_shoulder"]
_LE, _RE = INDEX["left_elbow"], INDEX["right_elbow"]
_LH, _RH = INDEX["left_hand"], INDEX["right_hand"]
_LF, _RF = INDEX["left_foot"], INDEX["right_foot"]
_LHIP, _RHIP = INDEX["left_hip"], INDEX["right_hip"]
_T, _N, _H = INDEX["torso"], INDEX["neck"], INDEX["head"]


def _yaw(across: FloatArray) -> FloatArray:
    """Yaw (T,) in degrees of a left-minus-right vector (T, 3) about the body's up
    axis, unwrapped (0 = facing the sensor's way)."""
    return np.asarray(np.degrees(np.unwrap(np.arctan2(across[:, 2], across[:, 0]))))


def _spread(x: FloatArray) -> float:
    """5–95 % range of x (T,)."""
    return float(np.quantile(x, 0.95) - np.quantile(x, 0.05))


def _raised_swing(p: FloatArray, rel_h: FloatArray, rate_hz: float) -> float:
    """:data:`STATISTICS` ``raised_swing`` of a normalised window p (T, 15, 3); rel_h
    (T, 2, 3): the hands (left, right) relative to the shoulders' midpoint."""
    from scipy.ndimage import gaussian_filter1d, uniform_filter1d

    w = max(round(rate_hz), 3)
    best = 0.0
    for k, sh in ((0, _LS), (1, _RS)):
        raised = rel_h[:, k, 1] > 0.0
        if raised.sum() < rate_hz / 3.0:
            continue
        x = p[:, (_LH, _RH)[k], 0] - p[:, sh, 0]
        if len(x) > 4:
            x = gaussian_filter1d(x, 1.0, mode="nearest")
        hp = x - uniform_filter1d(x, w, mode="nearest")
        best = max(best, _spread(hp[raised]))
    return best


def _raised_forward(p: FloatArray, hands: FloatArray) -> float:
    """:data:`STATISTICS` ``raised_forward`` of a normalised window p (T, 15, 3); hands
    (T, 2, 3): left, right."""
    k = int(np.argmax(np.quantile(hands[:, :, 1], 0.9, axis=0)))
    y = hands[:, k, 1]
    top = y >= np.quantile(y, 0.9)
    return float(np.median(hands[top, k, 2] - p[top, _T, 2]))


def _flexion(p: FloatArray, s: int, e: int, h: int) -> FloatArray:
    """Elbow flexion (T,) in degrees, 0 = straight."""
    a, b = p[:, s] - p[:, e], p[:, h] - p[:, e]
    cos = (a * b).sum(-1) / np.maximum(
        np.linalg.norm(a, axis=-1) * np.linalg.norm(b, axis=-1), 1e-9
    )
    return np.asarray(180.0 - np.degrees(np.arccos(np.clip(cos, -1.0, 1.0))))


def _speed(x: FloatArray, rate_hz: float) -> FloatArray:
    """Speed (T-1, ...) of smoothed positions x (T, ..., 3)."""
    from scipy.ndimage import gaussian_filter1d

    smooth = gaussian_filter1d(x, 2.0, axis=0, mode="nearest") if len(x) > 4 else x
    return np.asarray(np.linalg.norm(np.diff(smooth, axis=0), axis=-1) * rate_hz)


def _tempo(p: FloatArray, rate_hz: float) -> float:
    """Dominant frequency (Hz, 0.4–5) of the hands' and feet's velocities (relative to
    the torso): the tempo of a repeated movement (velocities, so that a single slow
    reach does not dominate)."""
    ends = p[:, [_LH, _RH, _LF, _RF]] - p[:, [_T]]
    if len(ends) < 8:
        return math.nan
    from scipy.ndimage import gaussian_filter1d

    v = np.diff(gaussian_filter1d(ends, 1.0, axis=0, mode="nearest"), axis=0).reshape(
        len(ends) - 1, -1
    )
    v = v - v.mean(axis=0)
    n = max(512, 1 << math.ceil(math.log2(len(v))))
    spec = np.abs(np.fft.rfft(v * np.hanning(len(v))[:, None], n=n, axis=0)) ** 2
    power = spec.sum(axis=1)
    freqs = np.fft.rfftfreq(n, 1.0 / rate_hz)
    band = (freqs >= 0.4) & (freqs <= 5.0)
    return float(freqs[band][np.argmax(power[band])])


def trial_statistics(frames: FloatArray, rate_hz: float = 30.0) -> dict[str, float]:
    """The :data:`STATISTICS` of one trial ``frames`` (T, 15, 3) in metres (sensor
    coordinates, NaN for missing joints; T ≥ 2) seen at ``rate_hz``.

    Raises ValueError when the window shows no body (see
    :func:`models.features.normalise_window`) or ``rate_hz`` is not positive.
    """
    if not (math.isfinite(rate_hz) and rate_hz > 0):
        raise ValueError(f"rate_hz must be a positive number, got {rate_hz}")
    p = normalise_window(frames)  # (T, 15, 3): left, up, forward; shoulder width 1
    if len(p) < 2:
        raise ValueError(f"frames must hold at least 2 frames, got {len(p)}")
    sh = 0.5 * (p[:, _LS] + p[:, _RS])
    hands = p[:, [_LH, _RH]]
    rel_h = hands - sh[:, None]
    flex = np.stack([_flexion(p, _LS, _LE, _LH), _flexion(p, _RS, _RE, _RH)], 1)
    # trunk lean: angle of hips→neck from its most upright direction in the trial
    trunk = p[:, _N] - 0.5 * (p[:, _LHIP] + p[:, _RHIP])
    trunk /= np.maximum(np.linalg.norm(trunk, axis=1, keepdims=True), 1e-9)
    upright_rows = trunk[trunk[:, 1] >= np.quantile(trunk[:, 1], 0.8)]
    ref = upright_rows.mean(axis=0)
    ref /= max(float(np.linalg.norm(ref)), 1e-9)
    lean = np.degrees(np.arccos(np.clip(trunk @ ref, -1.0, 1.0)))
    feet = p[:, [_LF, _RF]]
    rest_y = np.quantile(feet[:, :, 1], 0.1, axis=0)  # (2,)
    lift = np.quantile(feet[:, :, 1], 0.98, axis=0) - rest_y
    rest_xz = np.median(feet[:, :, [0, 2]], axis=0)  # (2, 2)
    reach = np.linalg.norm(feet[:, :, [0, 2]] - rest_xz[None], axis=-1)  # (T, 2)
    hips_y = 0.5 * (p[:, _LHIP, 1] + p[:, _RHIP, 1])
    hand_speed = _speed(hands, rate_hz).max(axis=1)
    foot_speed = _speed(feet, rate_hz).max(axis=1)
    at_hips = np.ones(len(p), dtype=bool)
    for k, hip in enumerate((_LHIP, _RHIP)):
        near = np.linalg.norm(hands[:, k] - p[:, hip], axis=1) < 0.9
        at_hips &= near & (flex[:, k] > 45.0)
    hip_yaw = _yaw(p[:, _LHIP] - p[:, _RHIP])
    twist = _yaw(p[:, _LS] - p[:, _RS]) - hip_yaw
    yh = rel_h[:, :, 1]
    sym = (
        float(np.corrcoef(yh[:, 0], yh[:, 1])[0, 1])
        if min(float(np.std(yh[:, 0])), float(np.std(yh[:, 1]))) > 1e-6
        else 0.0
    )
    return {
        "hand_high": float(np.quantile(rel_h[:, :, 1].max(axis=1), 0.95)),
        "hand_low": float(np.quantile(rel_h[:, :, 1].min(axis=1), 0.05)),
        "hand_lateral": float(
            np.quantile(np.abs(hands[:, :, 0] - p[:, [_T], 0]).max(axis=1), 0.95)
        ),
        "hand_forward": float(np.quantile((hands[:, :, 2] - p[:, [_T], 2]).max(axis=1), 0.95)),
        "elbow_flexion": float(np.median(flex.mean(axis=1))),
        "elbow_flexion_max": float(np.quantile(flex.max(axis=1), 0.95)),
        "trunk_lean": float(np.quantile(lean, 0.95)),
        "foot_lift": float(lift.max()),
        "feet_height_gap": float(
            np.quantile(np.abs(feet[:, 0, 1] - feet[:, 1, 1]), 0.98)
            - np.median(np.abs(feet[:, 0, 1] - feet[:, 1, 1]))
        ),
        "foot_reach": float(np.quantile(reach.max(axis=1), 0.98)),
        "hip_vertical": float(np.quantile(hips_y, 0.95) - np.quantile(hips_y, 0.05)),
        "hand_speed_median": float(np.median(hand_speed)),
        "hand_speed_high": float(np.quantile(hand_speed, 0.95)),
        "foot_speed_high": float(np.quantile(foot_speed, 0.95)),
        "tempo": _tempo(p, rate_hz),
        "duration": len(p) / rate_hz,
        "hand_overhead": float(np.mean((hands[:, :, 1] > p[:, [_H], 1]).any(axis=1))),
        "raised_swing": _raised_swing(p, rel_h, rate_hz),
        "raised_forward": _raised_forward(p, hands),
        "hands_at_hips": float(np.mean(at_hips)),
        "hip_turn": _spread(hip_yaw),
        "trunk_twist": _spread(twist),
        "hands_symmetry": sym,
    }


def statistics_table(
    windows: Iterable[FloatArray], rate_hz: float | Sequence[float] = 30.0
) -> dict[str, FloatArray]:
    """:func:`trial_statistics` of many trials: {statistic: values (N,)}. ``rate_hz``:
    one rate for all, or one per trial."""
    rows: list[dict[str, float]] = []
    for i, w in enumerate(windows):
        r = rate_hz if isinstance(rate_hz, (int, float)) else rate_hz[i]
        rows.append(trial_statistics(w, float(r)))
    if not rows:
        raise ValueError("windows is empty (expected at least one trial)")
    return {k: np.array([r[k] for r in rows]) for k in STATISTICS}


def coverage(
    synthetic: Mapping[str, FloatArray],
    real: Mapping[str, FloatArray],
    quantiles: tuple[float, float] = (0.02, 0.98),
) -> dict[str, float]:
    """For each statistic in both tables, the share (0–1) of ``real`` trials whose value
    lies inside the ``quantiles`` range of the ``synthetic`` values (NaN ignored)."""
    lo_q, hi_q = quantiles
    if not 0.0 <= lo_q < hi_q <= 1.0:
        raise ValueError(f"quantiles must satisfy 0 <= lo < hi <= 1, got {quantiles}")
    out: dict[str, float] = {}
    for k in synthetic:
        if k not in real:
            continue
        s = synthetic[k][np.isfinite(synthetic[k])]
        r = real[k][np.isfinite(real[k])]
        if not len(s) or not len(r):
            out[k] = math.nan
            continue
        lo, hi = np.quantile(s, [lo_q, hi_q])
        out[k] = float(np.mean((r >= lo) & (r <= hi)))
    return out


#: How long the Kinder-Gator trials of each movement last (s, about their 5th–95th
#: percentiles, rounded): the windows to generate when comparing.
TRIAL_DURATION_S: Final[dict[str, tuple[float, float]]] = {
    "kick": (2.5, 6.0),
    "leg_lift_side": (2.5, 7.0),
    "march": (4.0, 10.0),
    "run_in_place": (3.5, 7.5),
    "jump": (2.5, 5.5),
    "jumping_jacks": (5.5, 10.0),
    "bow": (2.5, 6.5),
    "touch_toes": (3.5, 8.5),
    "lunge": (3.5, 8.0),
    "point": (3.0, 6.5),
    "stop": (3.0, 6.5),
    "push_button": (3.0, 6.5),
    "throw": (3.0, 6.0),
    "draw": (3.0, 7.5),
    "swipe": (3.0, 6.5),
    "climb_ladder": (6.0, 14.0),
    "beckon": (3.0, 6.0),
    "punch": (2.5, 5.5),
    "swim": (6.0, 13.0),
}

#: The statistics that describe each movement itself (the body parts it moves, its
#: tempo); the others mostly measure the sensor and what else the person does.
KEY_STATISTICS: Final[dict[str, tuple[str, ...]]] = {
    "kick": (
        "foot_lift",
        "feet_height_gap",
        "foot_reach",
        "foot_speed_high",
        "trunk_lean",
        "hand_speed_high",
        "hip_vertical",
    ),
    "leg_lift_side": (
        "foot_lift",
        "feet_height_gap",
        "foot_reach",
        "foot_speed_high",
        "trunk_lean",
        "hand_lateral",
    ),
    "march": (
        "foot_lift",
        "feet_height_gap",
        "foot_reach",
        "foot_speed_high",
        "tempo",
        "hand_forward",
        "hip_vertical",
    ),
    "run_in_place": (
        "foot_lift",
        "feet_height_gap",
        "foot_speed_high",
        "tempo",
        "elbow_flexion",
        "hip_vertical",
        "hand_speed_high",
    ),
    "jump": (
        "hip_vertical",
        "foot_lift",
        "trunk_lean",
        "hand_high",
        "hand_speed_high",
        "feet_height_gap",
    ),
    "jumping_jacks": (
        "hand_high",
        "hand_lateral",
        "hip_vertical",
        "foot_reach",
        "tempo",
        "hand_speed_high",
    ),
    "bow": ("trunk_lean", "hand_low", "hand_forward", "hip_vertical"),
    "touch_toes": ("trunk_lean", "hand_low", "hand_forward", "hip_vertical"),
    "lunge": ("foot_reach", "hip_vertical", "trunk_lean", "foot_lift", "foot_speed_high"),
    "point": ("hand_forward", "hand_high", "elbow_flexion", "hand_speed_high"),
    "stop": ("hand_forward", "hand_high", "elbow_flexion", "hand_speed_high"),
    "push_button": (
        "hand_forward",
        "hand_high",
        "elbow_flexion",
        "elbow_flexion_max",
        "hand_speed_high",
    ),
    "throw": ("hand_high", "hand_forward", "trunk_lean", "hand_speed_high", "elbow_flexion_max"),
    "draw": ("hand_high", "hand_forward", "elbow_flexion", "hand_speed_median", "hand_speed_high"),
    "swipe": ("hand_lateral", "hand_forward", "hand_high", "hand_speed_high"),
    "climb_ladder": ("hand_high", "foot_lift", "tempo", "elbow_flexion_max", "hand_speed_high"),
    "beckon": ("hand_forward", "hand_high", "elbow_flexion_max", "hand_speed_high"),
    "punch": ("hand_forward", "hand_high", "elbow_flexion_max", "hand_speed_high"),
    "swim": ("hand_high", "hand_forward", "elbow_flexion", "hand_speed_high", "tempo"),
}
