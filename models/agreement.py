"""Do the demonstrations of one lesson show the same movement?

Before a movement is learned from a few demonstrations, each one should look like the
others once their timing is aligned: three demonstrations of unrelated movements
generalise into a signature that is none of them. The measure compares two
demonstrations after dynamic time warping (DTW), relative to how much they move:

    dissimilarity(a, b) = median over the DTW path of ‖a_i − b_j‖ / max(FLOOR, scale)

where ``scale`` is the RMS distance of the two demonstrations' frames from their own
mean posture (how far the movement travels), and the path may leave a tenth of either
demonstration unmatched at its start and end (:data:`PSI`). The median, not the mean,
lets a stretch that only one of them has (a pause, a late "stop") count for little.
Repeats of one movement score low whatever their speed or timing; different movements
score high. The median (:data:`QUANTILE`) also lets one demonstration hold more
repetitions of a movement than another, or be cut short, which a higher quantile does
not; the price is that it ignores what happens in fewer than half of the matched
frames, so short takes that share a long reach out and back near rest look alike
(docs/agreement.md: a bow among punches).

Both kinds of demonstration are compared as body points in shoulder widths, so one
threshold serves both: skeleton frames (T, 15, 3) are made torso-relative and scaled by
the person's shoulder width (:func:`body_points`), one width for all the demonstrations
compared (:func:`shoulder_width`, the median over all their frames: they are one
person's, and a skeleton fit's shoulder width wanders by several per cent within a few
seconds, so a width measured on each demonstration alone would rescale it against the
others — the head and feet, 1.5–3 shoulder widths from the torso, would move though
nobody moved them); NAO joint angles (T, D) from
kinesthetic teaching become the robot's elbow, wrist and hand positions by forward
kinematics, scaled by NAO's shoulder width (:func:`arm_points`), which ignores the
angles that do not move the arm (an elbow's yaw while it is straight). The thresholds
:data:`BODY_THRESHOLD` was chosen on real repeats: MSR Action3D's adults doing one
action two or three times (``bench/agreement_real.py``); :data:`ARM_THRESHOLD` on
synthetic repeats of one movement versus pairs of different movements, retargeted to
NAO (``bench/agreement.py``). With three or more demonstrations the odd one must also
stand out from how the others differ from each other (:data:`RELATIVE`,
:func:`odd_one`): a child's own looseness is the scale (``bench/agreement_lessons.py``
measures whole lessons). The numbers are in ``docs/agreement.md``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Final

import numpy as np
from numpy.typing import NDArray

from models.align import dtw_path
from models.gaps import fill_nan_columns
from models.nao import ARM_ANGLES, SHOULDER_OFFSET_Y, arm_points_batch

FloatArray = NDArray[np.float64]

#: Joint indices of the contract order (models.body.JOINTS) used for the body frame.
_TORSO, _LEFT_SHOULDER, _RIGHT_SHOULDER = 2, 3, 6
#: Smallest motion scale, in shoulder widths: a demonstration that hardly moves is
#: compared against this instead of against its own sensor noise.
FLOOR: Final[float] = 0.15
#: Dissimilarity above which two skeleton demonstrations show different movements: the
#: smallest that turns down at most 5 % of real people's repeats of one action
#: (bench/agreement_real.py, calibration subjects; see docs/agreement.md).
BODY_THRESHOLD: Final[float] = 0.87
#: The same for kinesthetic (NAO joint-angle) demonstrations.
ARM_THRESHOLD: Final[float] = 1.51
#: With three or more demonstrations, how many times further from the others than they
#: are from each other the odd one must be (as well as above the threshold): real
#: children's repeats differ from each other by about the threshold, so a fixed
#: threshold alone turns down one after another. The largest of 1.1, 1.2, … 1.5 whose
#: tuning children's lessons learn an odd take at most 5 points more often than with
#: the threshold alone (bench/agreement_lessons.py; docs/agreement.md "A child's own
#: looseness").
RELATIVE: Final[float] = 1.4
#: The quantile of the matched frames' distances that is measured: the median. The
#: 70th percentile separates real repeats from different actions better on MSR
#: Action3D's calibration subjects but turns down a demonstration with fewer
#: repetitions than the others, or cut short (docs/agreement.md).
QUANTILE: Final[float] = 0.5
#: Fraction of the shorter demonstration that may be left unmatched at either end
#: (psi-relaxed DTW): where a person says "start" and "stop" within the movement is
#: arbitrary.
PSI: Final[float] = 0.1
#: Frames longer demonstrations are resampled to before DTW (keeps the check ~ms).
_MAX_FRAMES: Final[int] = 120


def _widths(frames: FloatArray) -> FloatArray:
    """The shoulder width of each frame of (T, 15, 3) where both shoulders are seen."""
    arr = np.asarray(frames, dtype=np.float64)
    if arr.ndim != 3 or arr.shape[1:] != (15, 3):
        raise ValueError(f"frames must have shape (T, 15, 3), got {arr.shape}")
    width = np.linalg.norm(arr[:, _LEFT_SHOULDER] - arr[:, _RIGHT_SHOULDER], axis=1)
    return np.asarray(width[np.isfinite(width) & (width > 0.05)], dtype=np.float64)


def shoulder_width(*demos: FloatArray) -> float:
    """One body scale for skeleton demonstrations (T_i, 15, 3) of one person: the median
    shoulder width (m) over all their frames where both shoulders are seen.

    Raises ``ValueError`` for another shape or when the shoulders are never both seen.
    """
    width = np.concatenate([_widths(d) for d in demos]) if demos else np.zeros(0)
    if width.size == 0:
        raise ValueError("frames: the shoulders are never both tracked (cannot scale the body)")
    return float(np.median(width))


def body_points(frames: FloatArray, width: float | None = None) -> FloatArray:
    """Skeleton frames (T, 15, 3) → (T, 45) torso-relative coordinates in shoulder
    widths: ``width`` (m), or by default the frames' own :func:`shoulder_width`; a
    joint missing (NaN) in some frames is interpolated over time, one never seen stays
    at the torso.

    Raises ``ValueError`` for another shape, a ``width`` that is not a positive number,
    or (without ``width``) when the shoulders are never both seen.
    """
    arr = np.asarray(frames, dtype=np.float64)
    if width is None:
        width = shoulder_width(arr)
    elif arr.ndim != 3 or arr.shape[1:] != (15, 3):
        raise ValueError(f"frames must have shape (T, 15, 3), got {arr.shape}")
    if not (np.isfinite(width) and width > 0):
        raise ValueError(f"width must be a positive number of metres, got {width}")
    torso = fill_nan_columns(arr[:, _TORSO, :])
    rel = (arr - torso[:, None, :]).reshape(arr.shape[0], -1)
    return fill_nan_columns(rel) / float(width)


def arm_points(angles: FloatArray, columns: Sequence[str]) -> FloatArray:
    """NAO joint angles (T, D) named by ``columns`` → (T, 18): elbow, wrist and hand
    positions of both arms in the torso frame, in NAO shoulder widths (an arm joint
    not among ``columns`` is held at 0; other columns, e.g. the hands' opening, are
    not used).

    Raises ``ValueError`` when ``angles`` is not (T, len(columns)).
    """
    arr = np.asarray(angles, dtype=np.float64)
    cols = list(columns)
    if arr.ndim != 2 or arr.shape[1] != len(cols):
        raise ValueError(f"angles must have shape (T, {len(cols)}), got {arr.shape}")
    arr = fill_nan_columns(arr)
    out = []
    for side in ("L", "R"):
        q = np.zeros((arr.shape[0], len(ARM_ANGLES)))
        for k, a in enumerate(ARM_ANGLES):
            if side + a in cols:
                q[:, k] = arr[:, cols.index(side + a)]
        out.append(arm_points_batch(q, side)[:, 1:, :].reshape(arr.shape[0], -1))
    return np.concatenate(out, axis=1) / (2.0 * SHOULDER_OFFSET_Y)


def _prepared(
    demo: FloatArray, columns: Sequence[str] | None, width: float | None = None
) -> FloatArray:
    x = body_points(demo, width) if columns is None else arm_points(demo, columns)
    if x.shape[0] < 2:
        raise ValueError(f"a demonstration must have at least 2 frames, got {x.shape[0]}")
    if x.shape[0] > _MAX_FRAMES:  # linear resampling: the DTW is quadratic in length
        src = np.linspace(0.0, 1.0, x.shape[0])
        dst = np.linspace(0.0, 1.0, _MAX_FRAMES)
        x = np.stack([np.interp(dst, src, x[:, c]) for c in range(x.shape[1])], axis=1)
    return x


def _scale(x: FloatArray) -> float:
    return float(np.sqrt(np.mean(np.sum((x - x.mean(axis=0)) ** 2, axis=1))))


def dissimilarity(
    a: FloatArray,
    b: FloatArray,
    *,
    columns: Sequence[str] | None = None,
    width: float | None = None,
    quantile: float = QUANTILE,
) -> float:
    """How differently two demonstrations move, after DTW alignment (see the module).

    ``a`` and ``b``: skeleton frames (T, 15, 3) (``columns=None``) or NAO joint angles
    (T, len(columns)) in radians, any lengths T ≥ 2. Skeletons are scaled by ``width``
    (m), by default the :func:`shoulder_width` of both. ``quantile`` (in [0, 1]) of the
    matched frames' distances is the one measured (the thresholds are for
    :data:`QUANTILE`; another is for comparing measures). Returns a float ≥ 0; repeats of
    one movement are mostly below :data:`BODY_THRESHOLD` (skeletons) or
    :data:`ARM_THRESHOLD` (joint angles).
    """
    if not 0.0 <= quantile <= 1.0:
        raise ValueError(f"quantile must be in [0, 1], got {quantile}")
    if columns is None and width is None:
        width = shoulder_width(a, b)
    x, y = _prepared(a, columns, width), _prepared(b, columns, width)
    psi = int(PSI * min(x.shape[0], y.shape[0]))
    path, _ = dtw_path(x, y, psi=psi)
    idx = np.asarray(path, dtype=np.int64)
    typical = float(np.quantile(np.linalg.norm(x[idx[:, 0]] - y[idx[:, 1]], axis=1), quantile))
    scale = max(FLOOR, float(np.sqrt(0.5 * (_scale(x) ** 2 + _scale(y) ** 2))))
    return typical / scale


def dissimilarities(
    demos: Sequence[FloatArray], *, columns: Sequence[str] | None = None
) -> FloatArray:
    """The symmetric (n, n) matrix of :func:`dissimilarity` between ``demos`` (0 on the
    diagonal); skeletons all scaled by the :func:`shoulder_width` of all of them."""
    n = len(demos)
    width = shoulder_width(*demos) if columns is None and n > 1 else None
    out = np.zeros((n, n))
    for i in range(n):
        for j in range(i + 1, n):
            out[i, j] = out[j, i] = dissimilarity(
                demos[i], demos[j], columns=columns, width=width
            )
    return out


def odd_one(d: FloatArray, threshold: float, relative: float = RELATIVE) -> int | None:
    """The index of the odd demonstration from the (n, n) matrix ``d`` of their
    dissimilarities, or None.

    Of two, the second if they are more than ``threshold`` apart (one cannot tell which
    is right). Of more, the one with the largest median dissimilarity to the others, if
    that is above ``threshold`` and more than ``relative`` times the median
    dissimilarity among the others: a child whose repeats all differ by about as much
    as the odd one differs from them shows one movement loosely, not two movements.

    Raises ``ValueError`` unless ``d`` is square.
    """
    d = np.asarray(d, dtype=np.float64)
    if d.ndim != 2 or d.shape[0] != d.shape[1]:
        raise ValueError(f"dissimilarities must be a square (n, n) matrix, got {d.shape}")
    n = d.shape[0]
    if n < 2:
        return None
    if n == 2:
        return 1 if d[0, 1] > threshold else None
    score = np.array([np.median(np.delete(d[i], i)) for i in range(n)])
    worst = int(np.argmax(score))
    rest = np.delete(np.delete(d, worst, axis=0), worst, axis=1)
    among = float(np.median(rest[np.triu_indices(n - 1, 1)]))
    return worst if score[worst] > max(threshold, relative * among) else None


def outlier(
    demos: Sequence[FloatArray],
    *,
    columns: Sequence[str] | None = None,
    threshold: float | None = None,
) -> int | None:
    """The index of a demonstration that does not show the others' movement, or None.

    ``demos``: skeleton frames (T_i, 15, 3) each, or joint angles (T_i, len(columns)).
    Judged by :func:`odd_one` on their :func:`dissimilarities`, at ``threshold``
    (default :data:`BODY_THRESHOLD`, or :data:`ARM_THRESHOLD` with ``columns``) and
    :data:`RELATIVE`.
    """
    if len(demos) < 2:
        return None
    if threshold is None:
        threshold = BODY_THRESHOLD if columns is None else ARM_THRESHOLD
    return odd_one(dissimilarities(demos, columns=columns), threshold)
