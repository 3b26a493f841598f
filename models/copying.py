"""How closely a child's movement followed one the robot showed: the copy-me score.

The copy (skeleton frames recorded while the child copies) is compared with the
movement's *signature* (its body-space trajectory, :mod:`models.generalize`). Both are
reduced to what a copy of an arm movement is about — the **directions** of the four arm
segments (each upper arm and forearm as a unit vector) in the body's own frame
(:func:`models.rom.trunk_frame`: up the trunk, across the shoulders, forward), so a
small child and an adult, near or far, turned or leaning, standing or seated, compare
alike. Both are resampled to :data:`FRAMES` samples (a slower copy is not penalised),
aligned by dynamic time warping within a band of a tenth of their length (:data:`BAND`;
a tenth at either end may stay unmatched, :data:`PSI`), and

    d = RMS distance between aligned frames / how far the movement travels

(the travel is the RMS distance of the frames from their mean, of copy and movement
together, at least :data:`FLOOR`). These choices were compared on the tuning
participants of the shared Kinder-Gator recordings (``bench/copy_me.py``): resampling
to one length and a band raised the separation of same from different motions (ROC
AUC) from 0.74 (unequal lengths, free warping, median as in
:func:`models.agreement.dissimilarity`) to 0.86. The score is

    score = 100 / (1 + d)

In plain words: *100 is a perfect copy; 50 means that, moment by moment after the best
matching of timing, the child's arms were typically as far from the robot's as the
movement itself is large.* (The score never reaches 0, so a poor copy that gets better
still shows it.) A child facing the robot copies it like a mirror (the robot shows
the movement as a mirror image, ``imitation.mirror``) — but copying it with the other
arm is copying too: the copy is also compared as its mirror image and the better of
the two counts (:class:`CopyResult` says which).

The praise thresholds (:data:`GOOD`, :data:`GREAT`) were chosen on real people of the
shared Kinder-Gator recordings (``bench/copy_me.py``; ``docs/therapist-measures.md``):
a performance of the same motion against its signature versus of a different one.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Final, Literal

import numpy as np
from numpy.typing import NDArray

from models.align import dtw_path
from models.body import INDEX, N_JOINTS
from models.gaps import fill_nan_columns
from models.rom import trunk_frame

FloatArray = NDArray[np.float64]

#: Score at or above which a copy looks like the movement shown ("very good"):
#: chosen by bench/copy_me.py at the best separation (Youden's J) of same-motion from
#: different-motion performances of the tuning participants (46.4; held out: 88 % of
#: same-motion copies and 29 % of different ones reach it).
GOOD: Final[float] = 46.0
#: Score at or above which a copy is praised as "just like me": at most 2 % of the
#: tuning participants' different-motion performances reach it (held out: 28 % of
#: same-motion copies, 2.9 % of different ones).
GREAT: Final[float] = 59.0

Praise = Literal["great", "good", "try"]

#: Samples both series are resampled to before DTW.
FRAMES: Final[int] = 60
#: Sakoe–Chiba band (samples): how far DTW may shift one series against the other.
BAND: Final[int] = 6
#: Samples at either end that may stay unmatched (psi-relaxed DTW).
PSI: Final[int] = 6
#: Smallest travel of a movement (in the units of :func:`arm_directions`): a held
#: pose is compared against this instead of against its own sensor noise.
FLOOR: Final[float] = 0.3

_SEGMENTS: Final[tuple[tuple[int, int], ...]] = (
    (INDEX["left_shoulder"], INDEX["left_elbow"]),
    (INDEX["left_elbow"], INDEX["left_hand"]),
    (INDEX["right_shoulder"], INDEX["right_elbow"]),
    (INDEX["right_elbow"], INDEX["right_hand"]),
)


def _check(frames: object, what: str) -> FloatArray:
    arr = np.asarray(frames, dtype=np.float64)
    if arr.ndim != 3 or arr.shape[1:] != (N_JOINTS, 3) or arr.shape[0] < 2:
        raise ValueError(f"{what} must have shape (T, 15, 3) with T >= 2, got {arr.shape}")
    return arr


def arm_directions(frames: FloatArray) -> FloatArray:
    """Skeletons (T, 15, 3) → (T, 12): the unit vectors of the left upper arm, left
    forearm, right upper arm and right forearm, in the trunk frame (right, up,
    forward) of each frame. A segment not seen in some frames is interpolated over
    time (one never seen points down).

    Raises ``ValueError`` for a bad shape or when the trunk is never seen."""
    arr = _check(frames, "frames")
    up, right, forward = trunk_frame(arr)
    basis = np.stack([right, up, forward], axis=1)  # (T, 3 axes, 3)
    if not np.isfinite(basis).all(axis=(1, 2)).any():
        raise ValueError("frames: the trunk (neck, shoulders, hips or torso) is never seen")
    basis = fill_nan_columns(basis.reshape(len(arr), 9)).reshape(len(arr), 3, 3)
    cols = []
    for a, b in _SEGMENTS:
        seg = arr[:, b] - arr[:, a]
        n = np.linalg.norm(seg, axis=1, keepdims=True)
        with np.errstate(invalid="ignore", divide="ignore"):
            unit = np.where(n > 1e-6, seg / n, np.nan)
        local = np.einsum("tij,tj->ti", basis, unit)
        if not np.isfinite(local).any():
            local = np.tile([0.0, -1.0, 0.0], (len(arr), 1))
        cols.append(fill_nan_columns(local))
    return np.concatenate(cols, axis=1)


def mirror_directions(x: FloatArray) -> FloatArray:
    """The mirror image of :func:`arm_directions` features (T, 12): the arms swapped,
    the sideways component negated (a left-arm wave becomes a right-arm wave)."""
    arr = np.asarray(x, dtype=np.float64)
    out = np.concatenate([arr[:, 6:12], arr[:, 0:6]], axis=1)
    out[:, 0::3] *= -1.0
    return out


def _resampled(x: FloatArray) -> FloatArray:
    """(T, d) → (FRAMES, d), linear in time."""
    src = np.linspace(0.0, 1.0, x.shape[0])
    dst = np.linspace(0.0, 1.0, FRAMES)
    return np.stack([np.interp(dst, src, x[:, c]) for c in range(x.shape[1])], axis=1)


def _travel(x: FloatArray) -> float:
    return float(np.sqrt(np.mean(np.sum((x - x.mean(axis=0)) ** 2, axis=1))))


def direction_dissimilarity(a: FloatArray, b: FloatArray) -> float:
    """How differently two series of :func:`arm_directions` features (T_a, 12) and
    (T_b, 12) move, after psi-relaxed DTW (see the module docstring); ≥ 0."""
    x, y = _resampled(np.asarray(a, np.float64)), _resampled(np.asarray(b, np.float64))
    path, _ = dtw_path(x, y, window=BAND, psi=PSI)
    idx = np.asarray(path, dtype=np.int64)
    typical = float(np.sqrt(np.mean(np.sum((x[idx[:, 0]] - y[idx[:, 1]]) ** 2, axis=1))))
    scale = max(FLOOR, float(np.sqrt(0.5 * (_travel(x) ** 2 + _travel(y) ** 2))))
    return typical / scale


@dataclass(frozen=True)
class CopyResult:
    """``score`` 0–100 (see the module docstring), the dissimilarity it came from,
    and whether the copy matched best as a mirror image (``mirrored``: the child
    used the other arm than a mirror-copy would)."""

    score: float
    dissimilarity: float
    mirrored: bool


def score_of(d: float) -> float:
    """The 0–100 score of a dissimilarity ``d`` ≥ 0."""
    if not np.isfinite(d) or d < 0:
        raise ValueError(f"dissimilarity must be a finite number >= 0, got {d}")
    return float(100.0 / (1.0 + d))


def copy_score(copy: FloatArray, reference: FloatArray, *, mirror_ok: bool = True) -> CopyResult:
    """Score the child's ``copy`` (T, 15, 3) against the ``reference`` movement
    (T', 15, 3; e.g. a body-space signature reshaped), see the module docstring.
    ``mirror_ok``: also accept the copy as a mirror image (the other arm).

    Raises ``ValueError`` for a bad shape or when the shoulders are never seen."""
    ref = arm_directions(_check(reference, "reference"))
    cp = arm_directions(_check(copy, "copy"))
    d = direction_dissimilarity(cp, ref)
    flipped = False
    if mirror_ok:
        d_m = direction_dissimilarity(mirror_directions(cp), ref)
        if d_m < d:
            d, flipped = d_m, True
    return CopyResult(score_of(d), float(d), flipped)


def praise(score: float) -> Praise:
    """What the robot says to a copy scored ``score``: ``great`` (just like me),
    ``good`` (close) or ``try`` (a good try; never a reproach)."""
    if score >= GREAT:
        return "great"
    if score >= GOOD:
        return "good"
    return "try"
