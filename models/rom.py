"""Active range of motion of the arms, time spent moving, movement bouts — from skeletons.

Camera estimates, not clinical goniometry: the joints are a depth camera's (or
BlazePose's) fit of a body, a few centimetres off at best; the numbers say how a child
used their arms during a session and how that changes over weeks, measured the same way
every time. Validated on synthetic people with known joint angles (``bench/rom.py``,
``docs/therapist-measures.md``).

Angles, per arm, in a trunk frame made of the skeleton itself (so the child's place,
turn and lean in front of the camera do not matter):

* *up*: from the middle of the hips to the neck (from the torso joint to the neck when
  the hips are not seen, e.g. a child sitting in a wheelchair);
* *out*: along the shoulder line toward the arm's side, made perpendicular to up;
* *forward*: up × (toward the user's right).

The upper arm (shoulder → elbow) then has an **elevation** (0° hanging, 90° level,
180° straight up) and a **plane of elevation** (0° out to the side, 90° forward), as in
the ISB "globe" convention. **Shoulder flexion** is the elevation while the arm moves in
front (plane 45°–135°), **shoulder abduction** the elevation while it moves to the side
(plane −45°–45°); with the arm hanging (elevation under 20°) the plane is undefined and
the frame counts for both. **Elbow flexion** is the angle between the upper arm and the
forearm (elbow → hand joint; 0° straight); **elbow extension** is reported as the
straightest the elbow got (degrees of flexion left, 0° = fully straight; a child with an
elbow flexion contracture keeps, say, 25°).

A session's range of motion is the *sustained* extreme of each angle: the largest
(smallest) value the angle stayed at or beyond for :data:`HOLD_S` seconds, so a single
frame of a bad skeleton fit does not count. Each comes with the seconds of data it is
based on and a reliability grade (:func:`reliability`).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, dataclass
from typing import Final, Literal

import numpy as np
from numpy.typing import NDArray

from models.body import INDEX, N_JOINTS

FloatArray = NDArray[np.float64]
Side = Literal["left", "right"]
SIDES: Final[tuple[Side, Side]] = ("left", "right")
#: The four measures of each arm, in report order.
MEASURES: Final[tuple[str, ...]] = (
    "shoulder_flexion",
    "shoulder_abduction",
    "elbow_flexion",
    "elbow_extension",
)
#: Plain-words names of :data:`MEASURES`.
MEASURE_TITLES: Final[Mapping[str, str]] = {
    "shoulder_flexion": "shoulder flexion (arm raised in front)",
    "shoulder_abduction": "shoulder abduction (arm raised to the side)",
    "elbow_flexion": "elbow flexion (most bent)",
    "elbow_extension": "elbow extension (straightest; 0° = fully straight)",
}

#: Seconds an angle must be held at or beyond a value for it to count as reached.
HOLD_S: Final[float] = 0.3
#: Elevation (degrees) under which the plane of elevation is undefined (arm hanging).
HANGING_DEG: Final[float] = 20.0
#: Half-width (degrees) of the flexion (around 90°) and abduction (around 0°) sectors.
SECTOR_DEG: Final[float] = 45.0
#: Hand/elbow speed (shoulder widths per second, see :func:`arm_speed`) above which an
#: arm counts as moving. A still person under the Kinect-v1-like sensor model stays
#: below it (99th percentile about 0.4); a slow, deliberate reach is well above.
MOVING_SPEED: Final[float] = 0.5
#: Positions are smoothed over this many seconds before speeds are taken.
SMOOTH_S: Final[float] = 0.3
#: Speeds are displacements over this many seconds (centred).
SPEED_WINDOW_S: Final[float] = 0.4
#: Shortest movement bout (s) and longest pause inside one (s).
BOUT_MIN_S: Final[float] = 0.5
BOUT_GAP_S: Final[float] = 0.5
#: Longest gap between frames still counted as continuous data (s).
MAX_GAP_S: Final[float] = 0.5

_HEAD, _NECK, _TORSO = INDEX["head"], INDEX["neck"], INDEX["torso"]
_LH, _RH = INDEX["left_hip"], INDEX["right_hip"]
_ARM: Final[Mapping[Side, tuple[int, int, int]]] = {
    "left": (INDEX["left_shoulder"], INDEX["left_elbow"], INDEX["left_hand"]),
    "right": (INDEX["right_shoulder"], INDEX["right_elbow"], INDEX["right_hand"]),
}


def _check(frames: object, times: object | None = None) -> tuple[FloatArray, FloatArray]:
    arr = np.asarray(frames, dtype=np.float64)
    if arr.ndim != 3 or arr.shape[1:] != (N_JOINTS, 3):
        raise ValueError(f"frames must have shape (T, 15, 3), got {arr.shape}")
    if times is None:
        return arr, np.arange(arr.shape[0], dtype=np.float64) / 30.0
    t = np.asarray(times, dtype=np.float64)
    if t.shape != (arr.shape[0],):
        raise ValueError(f"times must have shape ({arr.shape[0]},), got {t.shape}")
    if t.size > 1 and not np.all(np.diff(t) > 0):
        raise ValueError("times must be strictly increasing")
    return arr, t


def _unit(v: FloatArray) -> FloatArray:
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.asarray(np.where(n > 1e-9, v / n, np.nan))


def trunk_frame(frames: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """(up, right, forward) unit vectors (T, 3) each, of the skeletons ``frames``
    (T, 15, 3); NaN rows where the trunk is not seen (no neck, no shoulders, neither
    hips nor torso)."""
    arr, _ = _check(frames)
    hips = 0.5 * (arr[:, _LH] + arr[:, _RH])
    base = np.where(np.isfinite(hips).all(axis=1, keepdims=True), hips, arr[:, _TORSO])
    up = _unit(arr[:, _NECK] - base)
    across = arr[:, _ARM["right"][0]] - arr[:, _ARM["left"][0]]
    right = _unit(across - np.sum(across * up, axis=1, keepdims=True) * up)
    forward = np.cross(up, right)
    return up, right, forward


@dataclass(frozen=True)
class ArmAngles:
    """Per-frame angles of one arm (T,) each, degrees, NaN where not seen: the upper
    arm's ``elevation`` and ``plane`` of elevation and the ``elbow`` flexion; the
    ``upper_arm`` and ``forearm`` lengths (m)."""

    elevation: FloatArray
    plane: FloatArray
    elbow: FloatArray
    upper_arm: FloatArray
    forearm: FloatArray

    @property
    def flexion(self) -> FloatArray:
        """Elevation where the arm moves in front (else NaN)."""
        return np.where(_in_sector(self.plane, self.elevation, 90.0), self.elevation, np.nan)

    @property
    def abduction(self) -> FloatArray:
        """Elevation where the arm moves to the side (else NaN)."""
        return np.where(_in_sector(self.plane, self.elevation, 0.0), self.elevation, np.nan)


def _in_sector(plane: FloatArray, elevation: FloatArray, centre: float) -> NDArray[np.bool_]:
    with np.errstate(invalid="ignore"):
        near = np.abs(((plane - centre + 180.0) % 360.0) - 180.0) <= SECTOR_DEG
        return np.asarray((near | (elevation < HANGING_DEG)) & np.isfinite(elevation))


def arm_angles(frames: FloatArray, side: Side) -> ArmAngles:
    """The angles of the ``side`` arm in every frame of ``frames`` (T, 15, 3)."""
    if side not in SIDES:
        raise ValueError(f"side must be 'left' or 'right', got {side!r}")
    arr, _ = _check(frames)
    up, right, forward = trunk_frame(arr)
    out = right if side == "right" else -right
    s, e, h = _ARM[side]
    upper = arr[:, e] - arr[:, s]
    fore = arr[:, h] - arr[:, e]
    u, f = _unit(upper), _unit(fore)
    with np.errstate(invalid="ignore"):
        elevation = np.degrees(np.arccos(np.clip(-np.sum(u * up, axis=1), -1.0, 1.0)))
        plane = np.degrees(np.arctan2(np.sum(u * forward, axis=1), np.sum(u * out, axis=1)))
        elbow = np.degrees(np.arccos(np.clip(np.sum(u * f, axis=1), -1.0, 1.0)))
    return ArmAngles(
        elevation=elevation,
        plane=plane,
        elbow=elbow,
        upper_arm=np.linalg.norm(upper, axis=1),
        forearm=np.linalg.norm(fore, axis=1),
    )


def sustained(values: FloatArray, times: FloatArray, *, largest: bool = True,
              hold_s: float = HOLD_S) -> float:
    """The largest (``largest``) or smallest value ``values`` (T,) stayed at or beyond
    for ``hold_s`` seconds of continuous data (frames closer than :data:`MAX_GAP_S`);
    NaN when no stretch is that long. The extreme of a single frame never counts."""
    v = np.asarray(values, dtype=np.float64)
    t = np.asarray(times, dtype=np.float64)
    best = np.nan
    ok = np.isfinite(v)
    n = len(v)
    i = 0
    while i < n:  # over runs of valid, continuous frames
        if not ok[i]:
            i += 1
            continue
        j = i + 1
        while j < n and ok[j] and t[j] - t[j - 1] <= MAX_GAP_S:
            j += 1
        run_v, run_t = v[i:j], t[i:j]
        dt = float(np.median(np.diff(run_t))) if len(run_t) > 1 else np.inf
        k = round(hold_s / dt) + 1 if np.isfinite(dt) and dt > 0 else len(run_v) + 1
        if len(run_v) >= max(k, 2):
            windows = np.lib.stride_tricks.sliding_window_view(run_v, max(k, 2))
            held = windows.min(axis=1).max() if largest else windows.max(axis=1).min()
            if np.isnan(best) or (held > best if largest else held < best):
                best = float(held)
        i = j
    return best


def seconds_of(valid: NDArray[np.bool_], times: FloatArray) -> float:
    """Seconds covered by the frames where ``valid`` (each frame stands for the time to
    the next one, at most :data:`MAX_GAP_S`)."""
    t = np.asarray(times, dtype=np.float64)
    if t.size == 0:
        return 0.0
    dt = np.diff(t, append=t[-1] + (np.median(np.diff(t)) if t.size > 1 else 0.1))
    dt = np.clip(dt, 0.0, MAX_GAP_S)
    return float(np.sum(dt[np.asarray(valid, dtype=bool)]))


Grade = Literal["good", "fair", "poor", "none"]


def reliability(seconds: float, tracked_share: float, bone_cv: float) -> Grade:
    """How far a range-of-motion value can be trusted, in one word.

    ``good``: at least 5 s of data for it, the arm seen in ≥ 80 % of the session's
    frames, bone lengths steady (coefficient of variation ≤ 10 %: the camera's
    skeleton fit did not stretch the arm); ``fair``: at least 2 s and CV ≤ 20 %;
    ``poor`` otherwise; ``none`` without data."""
    if seconds <= 0 or not np.isfinite(bone_cv):
        return "none"
    if seconds >= 5.0 and tracked_share >= 0.8 and bone_cv <= 0.10:
        return "good"
    if seconds >= 2.0 and bone_cv <= 0.20:
        return "fair"
    return "poor"


@dataclass(frozen=True)
class Measure:
    """One range-of-motion value: ``deg`` (None without enough data), the ``seconds``
    of data it is based on and its :func:`reliability`."""

    deg: float | None
    seconds: float
    reliability: Grade


@dataclass(frozen=True)
class ArmRom:
    """The range of motion of one arm over a session."""

    shoulder_flexion: Measure
    shoulder_abduction: Measure
    elbow_flexion: Measure
    elbow_extension: Measure
    tracked_share: float  # frames with the arm and the trunk seen / all frames
    bone_cv: float  # coefficient of variation of the upper-arm and forearm lengths

    def as_dict(self) -> dict[str, object]:
        """JSON-ready (numbers rounded to 0.1° / 0.01)."""
        out: dict[str, object] = {}
        for name in MEASURES:
            m: Measure = getattr(self, name)
            out[name] = {
                "deg": None if m.deg is None else round(m.deg, 1),
                "seconds": round(m.seconds, 1),
                "reliability": m.reliability,
            }
        out["tracked_share"] = round(self.tracked_share, 3)
        out["bone_cv"] = None if not np.isfinite(self.bone_cv) else round(self.bone_cv, 3)
        return out


def _measure(values: FloatArray, times: FloatArray, largest: bool, tracked: float,
             cv: float) -> Measure:
    valid = np.isfinite(values)
    secs = seconds_of(valid, times)
    deg = sustained(values, times, largest=largest)
    grade = reliability(secs, tracked, cv) if np.isfinite(deg) else "none"
    return Measure(None if not np.isfinite(deg) else float(deg), secs, grade)


def arm_rom(frames: FloatArray, times: FloatArray, side: Side) -> ArmRom:
    """The range of motion of the ``side`` arm over the skeletons ``frames``
    (T, 15, 3) at ``times`` (T,) seconds (any rate; the session store keeps ~10 Hz)."""
    arr, t = _check(frames, times)
    a = arm_angles(arr, side)
    seen = np.isfinite(a.elevation) & np.isfinite(a.elbow)
    tracked = float(seen.mean()) if seen.size else 0.0
    cvs = [
        float(np.std(x[seen]) / np.mean(x[seen]))
        for x in (a.upper_arm, a.forearm)
        if seen.sum() >= 3 and np.mean(x[seen]) > 0
    ]
    cv = max(cvs) if cvs else float("nan")
    elbow = np.where(seen, a.elbow, np.nan)
    return ArmRom(
        shoulder_flexion=_measure(np.where(seen, a.flexion, np.nan), t, True, tracked, cv),
        shoulder_abduction=_measure(np.where(seen, a.abduction, np.nan), t, True, tracked, cv),
        elbow_flexion=_measure(elbow, t, True, tracked, cv),
        elbow_extension=_measure(elbow, t, False, tracked, cv),
        tracked_share=tracked,
        bone_cv=cv,
    )


# --------------------------------------------------------------------------- moving


def _shoulder_width(arr: FloatArray) -> float:
    d = np.linalg.norm(arr[:, _ARM["left"][0]] - arr[:, _ARM["right"][0]], axis=1)
    d = d[np.isfinite(d) & (d > 0.05)]
    return float(np.median(d)) if d.size else float("nan")


def _smooth(x: FloatArray, times: FloatArray, seconds: float) -> FloatArray:
    """Centred moving average over ``seconds`` (NaN-aware) of x (T,)."""
    if x.size == 0:
        return x
    dt = float(np.median(np.diff(times))) if times.size > 1 else 0.1
    k = max(1, round(seconds / max(dt, 1e-3)))
    ok = np.isfinite(x)
    kernel = np.ones(k)
    num = np.convolve(np.where(ok, x, 0.0), kernel, mode="same")
    den = np.convolve(ok.astype(np.float64), kernel, mode="same")
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.asarray(np.where(den > 0, num / np.maximum(den, 1e-12), np.nan))


def arm_speed(frames: FloatArray, times: FloatArray, side: Side) -> FloatArray:
    """The faster of the ``side`` elbow and hand, relative to the torso, in shoulder
    widths per second (T,); NaN where not seen. Positions are smoothed over
    :data:`SMOOTH_S` first and the speed is the displacement over
    :data:`SPEED_WINDOW_S` (centred), so the camera's frame-to-frame jitter does not
    look like movement."""
    arr, t = _check(frames, times)
    out = np.full(arr.shape[0], np.nan)
    if arr.shape[0] < 2:
        return out
    width = _shoulder_width(arr)
    centre = arr[:, _TORSO]
    _, e, h = _ARM[side]
    dt = float(np.median(np.diff(t)))
    k = max(1, round(0.5 * SPEED_WINDOW_S / max(dt, 1e-3)))
    if arr.shape[0] <= 2 * k:
        return out
    span = t[2 * k :] - t[: -2 * k]
    speeds = []
    for j in (e, h):
        rel = (arr[:, j] - centre) / width
        rel = np.stack([_smooth(rel[:, c], t, SMOOTH_S) for c in range(3)], axis=1)
        v = np.full(arr.shape[0], np.nan)
        v[k:-k] = np.linalg.norm(rel[2 * k :] - rel[: -2 * k], axis=1) / span
        v[k:-k] = np.where(span <= SPEED_WINDOW_S + MAX_GAP_S, v[k:-k], np.nan)
        speeds.append(v)
    return np.asarray(np.fmax(speeds[0], speeds[1]))


@dataclass(frozen=True)
class Activity:
    """How much a session's child moved: seconds with either arm moving and per arm,
    the seconds seen at all, and the number of movement bouts (stretches of at least
    :data:`BOUT_MIN_S` s moving, pauses under :data:`BOUT_GAP_S` s inside)."""

    seconds_seen: float
    seconds_moving: float
    seconds_moving_by_arm: dict[str, float]
    bouts: int

    def as_dict(self) -> dict[str, object]:
        d = asdict(self)
        d["seconds_seen"] = round(self.seconds_seen, 1)
        d["seconds_moving"] = round(self.seconds_moving, 1)
        d["seconds_moving_by_arm"] = {k: round(v, 1) for k, v in
                                      self.seconds_moving_by_arm.items()}
        return d


def activity(frames: FloatArray, times: FloatArray) -> Activity:
    """Time moving and movement bouts over skeletons ``frames`` (T, 15, 3) at
    ``times`` (T,)."""
    arr, t = _check(frames, times)
    if arr.shape[0] < 2:
        seen0 = np.asarray(np.isfinite(arr[:, _TORSO]).all(axis=1))
        return Activity(seconds_of(seen0, t), 0.0,
                        {s: 0.0 for s in SIDES}, 0)
    seen = np.asarray(np.isfinite(arr[:, _TORSO]).all(axis=1))
    moving_by: dict[str, NDArray[np.bool_]] = {}
    for side in SIDES:
        with np.errstate(invalid="ignore"):
            moving_by[side] = np.asarray(arm_speed(arr, t, side) > MOVING_SPEED)
    moving = np.asarray(moving_by["left"] | moving_by["right"])
    return Activity(
        seconds_seen=seconds_of(seen, t),
        seconds_moving=seconds_of(moving, t),
        seconds_moving_by_arm={s: seconds_of(m, t) for s, m in moving_by.items()},
        bouts=_bouts(moving, t),
    )


def _bouts(moving: NDArray[np.bool_], t: FloatArray) -> int:
    spans: list[list[float]] = []
    start: float | None = None
    for i, m in enumerate(moving):
        if m and start is None:
            start = float(t[i])
        if start is not None and (not m or i == len(moving) - 1):
            end = float(t[i])
            if spans and start - spans[-1][1] < BOUT_GAP_S:
                spans[-1][1] = end
            else:
                spans.append([start, end])
            start = None
    return sum(1 for a, b in spans if b - a >= BOUT_MIN_S)


def rom(frames: FloatArray, times: FloatArray) -> dict[str, ArmRom]:
    """:func:`arm_rom` of both arms: ``{"left": …, "right": …}``."""
    return {side: arm_rom(frames, times, side) for side in SIDES}
