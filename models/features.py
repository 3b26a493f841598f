"""Body-normalised movement features for recognition.

A *window* is an array (T, 15, 3) in metres, contract joint order (:mod:`models.body`),
NaN for a joint that was not tracked in a frame. :func:`window_features` turns it into
one vector of :func:`feature_size` values whatever T is:

1. **Gaps.** Each joint's missing frames are filled by linear interpolation in time
   (held before its first and after its last tracked frame). A joint never tracked in
   the window is put at its place in a neutral standing pose (``NEUTRAL_POSE``, body
   units), so it carries no motion. A window in which the torso, the neck and both
   shoulders are never seen together raises ``ValueError`` (no body to normalise).
2. **Body frame** (:func:`body_frame`). One rigid frame for the whole window, from
   medians over its frames: origin at the torso; *up* from the hips' midpoint to the
   neck; *left* from the right to the left shoulder, made orthogonal to *up*;
   *forward* = left × up. Coordinates are divided by the median shoulder width. The
   features are thus invariant to where the user stands, how tall they are and which
   way they face (any rigid rotation of the whole skeleton, so also a tilted camera),
   while the torso's own motion inside the window (bowing, leaning, twisting) stays
   visible. ``facing=False`` keeps the sensor's axes (translation and scale only).
   ``proportions=True`` further rebuilds the skeleton from the torso outwards with
   every bone along its measured direction but of a standard length
   (:func:`standard_proportions`, the skeleton normalisation of Zanfir et al., "The
   Moving Pose", ICCV 2013), so that a child's relatively shorter forearms and larger
   head do not look like another posture (off by default; see
   ``docs/results-recognition.md``).
3. **Per-frame descriptors** (:func:`frame_descriptors`): positions of the 14 other
   joints; elbow flexion, shoulder elevation and azimuth, hip and knee flexion angles.
   Their speeds (body units or radians per second at ``rate_hz``) come from a central
   difference of a lightly smoothed (σ = 50 ms) trajectory.
4. **Statistics over time** (the *blocks*, :func:`feature_blocks`), computed on the
   descriptors resampled to ``N_SAMPLES`` samples, so that window length does not
   change the vector (only the movement does):

   - ``pose_mean``, ``pose_std``: mean and standard deviation of the joint positions in
     every segment of a temporal pyramid (whole window, halves, quarters);
   - ``speed``: mean absolute speed of positions and angles per pyramid segment;
   - ``fourier``: magnitudes of the first ``N_FOURIER`` Fourier coefficients of the
     positions over the window (the low-frequency shape of the trajectory);
   - ``covariance``: covariance over time of head, elbow, hand, knee and foot
     coordinates (Cov3DJ, Hussein et al., IJCAI 2013);
   - ``hod``: histograms of oriented displacements (Gowayyed et al., IJCAI 2013): for
     every joint and each of the three body planes, an 8-bin histogram of the
     direction of its frame-to-frame displacement weighted by the displacement's
     length, normalised, per pyramid segment; it describes *how* a joint moves,
     independently of the speed.

   The blocks have very different sizes; :mod:`models.recognition.space` standardises
   each feature and weighs each block equally.

:func:`subwindow_features_of` (the DBMM's steps: sub-windows and the whole window)
does the per-frame work — smoothing, descriptors, speeds, displacement directions —
once for the whole window and slices it for each step (a sub-window's speeds and
smoothing at its ends thus see the frames just outside it), with the pyramid
statistics taken level by level and one resampling per step; the whole window's row
equals :func:`window_features`.

:func:`moving_pose` gives per-frame descriptors instead (body-frame positions, their
velocities and accelerations, for the frame-level nearest-neighbour member of
:mod:`models.recognition.moving_pose`); it does not change the vector above.

What was measured, and the blocks tried and not kept: ``docs/results-recognition.md``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Final, NamedTuple

import numpy as np
from numpy.typing import NDArray

from models.body import INDEX, N_JOINTS, FloatArray, check_window

_H: Final = INDEX["head"]
_N: Final = INDEX["neck"]
_T: Final = INDEX["torso"]
_LS: Final = INDEX["left_shoulder"]
_LE: Final = INDEX["left_elbow"]
_LH: Final = INDEX["left_hand"]
_RS: Final = INDEX["right_shoulder"]
_RE: Final = INDEX["right_elbow"]
_RH: Final = INDEX["right_hand"]
_LHIP: Final = INDEX["left_hip"]
_LK: Final = INDEX["left_knee"]
_LF: Final = INDEX["left_foot"]
_RHIP: Final = INDEX["right_hip"]
_RK: Final = INDEX["right_knee"]
_RF: Final = INDEX["right_foot"]

#: Joints whose positions are descriptors (all but the torso, the origin).
POS_JOINTS: Final[tuple[int, ...]] = tuple(j for j in range(N_JOINTS) if j != _T)
#: Joints whose coordinates enter the covariance block.
COV_JOINTS: Final[tuple[int, ...]] = (_H, _LE, _LH, _RE, _RH, _LK, _RK, _LF, _RF)

#: A neutral standing pose in body units (x left, y up, z forward; shoulder width 1),
#: used for a joint never tracked in a window. Rounded from standing adults in the
#: Kinder-Gator recordings.
NEUTRAL_POSE: Final[FloatArray] = np.array(
    [
        [0.0, 1.25, 0.0],  # head
        [0.0, 0.85, 0.0],  # neck
        [0.0, 0.0, 0.0],  # torso
        [0.5, 0.70, 0.0],  # left shoulder
        [0.62, 0.05, 0.0],  # left elbow
        [0.65, -0.55, 0.1],  # left hand
        [-0.5, 0.70, 0.0],  # right shoulder
        [-0.62, 0.05, 0.0],  # right elbow
        [-0.65, -0.55, 0.1],  # right hand
        [0.27, -0.60, 0.0],  # left hip
        [0.30, -1.75, 0.0],  # left knee
        [0.32, -2.80, 0.1],  # left foot
        [-0.27, -0.60, 0.0],  # right hip
        [-0.30, -1.75, 0.0],  # right knee
        [-0.32, -2.80, 0.1],  # right foot
    ]
)

#: Version of the feature definition: change it whenever a change here changes the
#: vector, so that classifiers saved with other features are refused on load.
FEATURES_VERSION: Final[int] = 1
#: Samples the descriptors are resampled to before the statistics over time.
N_SAMPLES: Final[int] = 32
#: Temporal pyramid: number of equal segments at each level.
PYRAMID: Final[tuple[int, ...]] = (1, 2, 4)
#: Temporal pyramid of the displacement histograms.
HOD_PYRAMID: Final[tuple[int, ...]] = (1, 2)
#: Fourier magnitudes kept per position coordinate (after the constant term).
N_FOURIER: Final[int] = 4
#: Direction bins of the displacement histograms.
HOD_BINS: Final[int] = 8
#: Smoothing of trajectories before differences (seconds, Gaussian σ).
SMOOTH_S: Final[float] = 0.05
#: Smoothing of the joint trajectories of :func:`moving_pose` (seconds, Gaussian σ:
#: one frame at MSR Action3D's 15 Hz).
MP_SMOOTH_S: Final[float] = 1.0 / 15.0

_N_POS: Final[int] = 3 * len(POS_JOINTS)
_N_ANG: Final[int] = 10
_N_SEG: Final[int] = sum(PYRAMID)
_N_COV: Final[int] = 3 * len(COV_JOINTS)
#: Upper triangle (diagonal included) of the covariance block's matrix.
_TRIU: Final[tuple[NDArray[np.intp], NDArray[np.intp]]] = np.triu_indices(_N_COV)
#: Block name → length, in the order of the feature vector.
_BLOCK_SIZES: Final[tuple[tuple[str, int], ...]] = (
    ("pose_mean", _N_SEG * _N_POS),
    ("pose_std", _N_SEG * _N_POS),
    ("speed", _N_SEG * (_N_POS + _N_ANG)),
    ("fourier", N_FOURIER * _N_POS),
    ("covariance", _N_COV * (_N_COV + 1) // 2),
    ("hod", sum(HOD_PYRAMID) * 3 * len(POS_JOINTS) * HOD_BINS),
)


def feature_blocks() -> dict[str, slice]:
    """Block name → slice of the feature vector."""
    out: dict[str, slice] = {}
    start = 0
    for name, size in _BLOCK_SIZES:
        out[name] = slice(start, start + size)
        start += size
    return out


def feature_size() -> int:
    """Length of the vector :func:`window_features` returns."""
    return sum(size for _, size in _BLOCK_SIZES)


# --------------------------------------------------------------------------- body frame


def _unit(v: FloatArray) -> FloatArray:
    n = float(np.linalg.norm(v))
    return v / n if n > 1e-9 else np.zeros_like(v)


def _cross(a: FloatArray, b: FloatArray) -> FloatArray:
    """The cross product of two 3-vectors (``np.cross`` without its per-call overhead)."""
    return np.array(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


def _axes(up: FloatArray, lateral: FloatArray) -> FloatArray:
    """Rows (left, up, forward) from an up vector and a right→left shoulder vector."""
    u = _unit(up)
    if not u.any():
        u = np.array([0.0, 1.0, 0.0])
    left = _unit(lateral - u * float(lateral @ u))
    if not left.any():
        left = _unit(_cross(u, np.array([0.0, 0.0, 1.0])))
    return np.stack([left, u, _cross(left, u)])


def body_frame(window: FloatArray, facing: bool = True) -> tuple[FloatArray, FloatArray, float]:
    """The body frame of a window.

    The axes are estimated in two passes: means over the frames give a first frame
    (exactly rotation-equivariant), then medians taken in that frame refine it (robust
    to a few wrong frames, and still equivariant because the first frame turns with the
    body).

    Parameters
    ----------
    window : (T, 15, 3)
    facing : bool
        False: the rotation is the identity (sensor axes kept).

    Returns
    -------
    origin : (3,)
        The torso, in sensor coordinates.
    rotation : (3, 3)
        Rows: the body axes (left, up, forward) in sensor coordinates.
    scale : float
        Median shoulder width (metres).

    Raises
    ------
    ValueError
        When the torso, neck and both shoulders are never seen together, or the
        shoulder width is zero.
    """
    w = check_window(window)
    core = np.isfinite(w[:, [_T, _N, _LS, _RS]]).all(axis=(1, 2))
    if not core.any():
        raise ValueError(
            "window never shows the torso, neck and both shoulders together "
            "(cannot normalise the body)"
        )
    wc = w[core]
    scale = float(np.median(np.linalg.norm(wc[:, _LS] - wc[:, _RS], axis=1)))
    if not scale > 1e-3:
        raise ValueError("window has a zero shoulder width (cannot normalise the body)")
    if not facing:
        return np.median(wc[:, _T], axis=0), np.eye(3), scale
    hips = w[:, [_LHIP, _RHIP]]
    hips_ok = np.isfinite(hips).all(axis=(1, 2))
    mid_hips = hips[hips_ok].mean(axis=1)
    # pass 1: means
    o0 = wc[:, _T].mean(axis=0)
    low0 = mid_hips.mean(axis=0) if hips_ok.any() else o0
    r0 = _axes(wc[:, _N].mean(axis=0) - low0, (wc[:, _LS] - wc[:, _RS]).mean(axis=0))
    # pass 2: medians in the pass-1 frame (torso, neck and shoulder line in one call)
    core_pts = np.concatenate(
        [wc[:, _T] - o0, wc[:, _N] - o0, wc[:, _LS] - wc[:, _RS]], axis=1
    ).reshape(-1, 3, 3)
    med = np.median(core_pts @ r0.T, axis=0)
    o1, lat1 = med[0], med[2]
    low1 = np.median((mid_hips - o0) @ r0.T, axis=0) if hips_ok.any() else o1
    up1 = med[1] - low1
    r1 = _axes(up1, lat1)
    return o0 + o1 @ r0, r1 @ r0, scale


def _fill_gaps(window: FloatArray) -> tuple[FloatArray, NDArray[np.bool_]]:
    """Interpolate each joint over its missing frames; return (filled, never_seen (15,))."""
    out = window.copy()
    valid = np.asarray(np.isfinite(window).all(axis=2))  # (T, 15)
    never = np.asarray(~valid.any(axis=0))
    t = np.arange(window.shape[0], dtype=np.float64)
    for j in np.flatnonzero(valid.any(axis=0) & ~valid.all(axis=0)):
        ok = valid[:, j]
        for c in range(3):
            out[:, j, c] = np.interp(t, t[ok], window[ok, j, c])
    return out, never


def normalise_window(
    window: FloatArray, facing: bool = True, proportions: bool = False
) -> FloatArray:
    """A window in the body frame (:func:`body_frame`) and body units, gaps filled.

    Parameters
    ----------
    window : (T, 15, 3)
    facing : bool
        Normalise the body's facing.
    proportions : bool
        Also rebuild it with standard bone lengths (:func:`standard_proportions`).

    Returns
    -------
    (T, 15, 3)
        No NaN: a joint's missing frames interpolated, a joint never seen at its
        ``NEUTRAL_POSE`` place.
    """
    w = check_window(window)
    origin, rot, scale = body_frame(w, facing)
    filled, never = _fill_gaps(w)
    body = (filled - origin) @ rot.T / scale
    if never.any():
        # a joint never seen: at its neutral place relative to the torso
        body[:, never] = NEUTRAL_POSE[never] + body[:, [_T]]
    if proportions:
        body = standard_proportions(body)
    return np.asarray(body)


#: Bones from the torso outwards (parent, child).
BONES: Final[tuple[tuple[int, int], ...]] = (
    (_T, _N),
    (_N, _H),
    (_N, _LS),
    (_LS, _LE),
    (_LE, _LH),
    (_N, _RS),
    (_RS, _RE),
    (_RE, _RH),
    (_T, _LHIP),
    (_LHIP, _LK),
    (_LK, _LF),
    (_T, _RHIP),
    (_RHIP, _RK),
    (_RK, _RF),
)


def standard_proportions(p: FloatArray) -> FloatArray:
    """A normalised window (T, 15, 3) rebuilt from the torso outwards with every bone
    along its measured direction but of the length it has in ``NEUTRAL_POSE``."""
    out = np.empty_like(p)
    out[:, _T] = p[:, _T]
    for a, b in BONES:
        d = p[:, b] - p[:, a]
        n = np.linalg.norm(d, axis=1, keepdims=True)
        length = float(np.linalg.norm(NEUTRAL_POSE[b] - NEUTRAL_POSE[a]))
        out[:, b] = out[:, a] + d / np.maximum(n, 1e-9) * length
    return out


# --------------------------------------------------------------------------- descriptors


def _angle(a: FloatArray, b: FloatArray) -> FloatArray:
    """Angle (radians) between vectors a and b (..., 3)."""
    na = np.linalg.norm(a, axis=-1)
    nb = np.linalg.norm(b, axis=-1)
    cos = np.einsum("...i,...i->...", a, b) / np.maximum(na * nb, 1e-9)
    return np.asarray(np.arccos(np.clip(cos, -1.0, 1.0)))


#: The vector pairs of the :func:`joint_angles` between two vectors, in its column
#: order (elbow flexion and shoulder elevation per arm, hip and knee flexion per leg):
#: (from, to) joints of the first vector, then of the second ("down" = neck → torso).
_ANGLE_PAIRS: Final[tuple[tuple[int, int, int, int], ...]] = (
    (_LE, _LS, _LE, _LH),
    (_LS, _LE, _N, _T),
    (_RE, _RS, _RE, _RH),
    (_RS, _RE, _N, _T),
    (_LHIP, _LK, _N, _T),
    (_LK, _LHIP, _LK, _LF),
    (_RHIP, _RK, _N, _T),
    (_RK, _RHIP, _RK, _RF),
)
_PAIR_INDEX: Final[NDArray[np.intp]] = np.array(_ANGLE_PAIRS, dtype=np.intp)


def joint_angles(p: FloatArray) -> FloatArray:
    """Angles (T, 10) of a normalised window (T, 15, 3), radians: per arm (left, right)
    elbow flexion, shoulder elevation (upper arm from the spine's down direction),
    shoulder azimuth (forward vs sideways); per leg hip and knee flexion."""
    ix = _PAIR_INDEX
    # the eight angles between two vectors at once (T, 8)
    between = _angle(p[:, ix[:, 1]] - p[:, ix[:, 0]], p[:, ix[:, 3]] - p[:, ix[:, 2]])
    left_upper = p[:, _LE] - p[:, _LS]
    right_upper = p[:, _RE] - p[:, _RS]
    cols = [
        between[:, 0],
        between[:, 1],
        np.arctan2(left_upper[:, 2], np.abs(left_upper[:, 0]) + 1e-9),
        between[:, 2],
        between[:, 3],
        np.arctan2(right_upper[:, 2], np.abs(right_upper[:, 0]) + 1e-9),
        *between[:, 4:].T,
    ]
    return np.stack(cols, axis=1)


def frame_descriptors(p: FloatArray) -> FloatArray:
    """Per-frame descriptors (T, 52) of a normalised window: the 14 joint positions
    relative to the torso (42 values, joint-major) then the 10 :func:`joint_angles`."""
    pos = p[:, list(POS_JOINTS)].reshape(len(p), -1)
    return np.concatenate([pos, joint_angles(p)], axis=1)


def _smooth(x: FloatArray, rate_hz: float) -> FloatArray:
    """Gaussian smoothing in time (σ = ``SMOOTH_S``) along axis 0."""
    from scipy.ndimage import gaussian_filter1d

    sigma = SMOOTH_S * rate_hz
    if len(x) < 3 or sigma < 0.3:
        return x
    return np.asarray(gaussian_filter1d(x, sigma=sigma, axis=0, mode="nearest"))


def _resample(x: FloatArray, n: int) -> FloatArray:
    """Linear resampling of (T, ...) to (n, ...) along time."""
    if len(x) == 1:
        return np.repeat(x, n, axis=0)
    pos = np.linspace(0.0, len(x) - 1.0, n)
    i0 = np.minimum(np.floor(pos).astype(int), len(x) - 2)
    frac = (pos - i0).reshape((n,) + (1,) * (x.ndim - 1))
    return np.asarray(x[i0] * (1.0 - frac) + x[i0 + 1] * frac)


class _FrameTerms(NamedTuple):
    """The per-frame work of :func:`_features` on a normalised window, shared by its
    sub-windows: smoothed positions, descriptors and their speeds (T, ...), and the
    direction bin and length of every joint's frame-to-frame displacement in each
    body plane (T − 1, 3, J)."""

    smoothed: FloatArray
    desc: FloatArray
    speed: FloatArray
    hod_bins: NDArray[np.intp]
    hod_mag: FloatArray


def _hod_terms(p: FloatArray) -> tuple[NDArray[np.intp], FloatArray]:
    """Direction bins and lengths (T − 1, 3, J) of the displacements of joints (T, J, 3)
    in the three planes (x, y), (y, z), (x, z) (one zero displacement if T = 1)."""
    n_j = p.shape[1]
    d = np.diff(p, axis=0) if len(p) > 1 else np.zeros((1, n_j, 3))
    dx, dy, dz = d[..., 0], d[..., 1], d[..., 2]
    a = np.stack([dx, dy, dx], axis=1)  # (T − 1, 3, J): the planes' first axes
    b = np.stack([dy, dz, dz], axis=1)
    mag = np.hypot(a, b)
    angle = np.arctan2(b, a)
    angle += np.pi
    angle *= HOD_BINS / (2 * np.pi)
    bins = angle.astype(np.intp)
    bins %= HOD_BINS
    return bins, mag


def _hod_hist(bins: NDArray[np.intp], mag: FloatArray) -> FloatArray:
    """Histograms of oriented displacements per pyramid segment, from the displacement
    bins and lengths (N, 3, J) of :func:`_hod_terms`."""
    n = max(len(bins), 1)
    n_cells = bins.shape[1] * bins.shape[2]
    # histograms at the finest pyramid level, summed up for the coarser ones
    finest = max(HOD_PYRAMID)
    seg = np.minimum(np.arange(len(bins)) * finest // n, finest - 1)
    cell = np.arange(n_cells).reshape(1, bins.shape[1], bins.shape[2]) * HOD_BINS
    idx = (seg[:, None, None] * (n_cells * HOD_BINS) + cell + bins).ravel()
    hist = np.bincount(idx, weights=mag.ravel(), minlength=finest * n_cells * HOD_BINS)
    hist = hist.reshape(finest, n_cells, HOD_BINS)
    out = []
    for k in HOD_PYRAMID:
        for part in np.split(hist, k, axis=0):
            h = part.sum(axis=0)
            out.append((h / np.maximum(h.sum(axis=1, keepdims=True), 1e-9)).ravel())
    return np.concatenate(out)


def _hod(p: FloatArray) -> FloatArray:
    """Histograms of oriented displacements of joints (T, J, 3) per pyramid segment."""
    return _hod_hist(*_hod_terms(p))


def window_features(
    window: FloatArray, rate_hz: float = 30.0, facing: bool = True, proportions: bool = False
) -> FloatArray:
    """The feature vector of one window.

    Parameters
    ----------
    window : (T, 15, 3)
    rate_hz : float
        Frame rate of the window (speeds are per second).
    facing : bool
        Normalise the body's orientation.
    proportions : bool
        Standard bone lengths (see the module docstring).

    Returns
    -------
    (feature_size(),)
        The blocks of :func:`feature_blocks`, in order.

    Raises
    ------
    ValueError
        For a bad ``rate_hz`` or a window without a body to normalise.
    """
    if not rate_hz > 0:
        raise ValueError(f"rate_hz must be > 0, got {rate_hz}")
    return _features(normalise_window(window, facing, proportions), rate_hz)


def subwindow_features(
    window: FloatArray,
    n_sub: int,
    fraction: float,
    rate_hz: float = 30.0,
    *,
    facing: bool = True,
    proportions: bool = False,
) -> FloatArray:
    """The features of the DBMM's steps of one window.

    Parameters
    ----------
    window : (T, 15, 3)
    n_sub : int
        Sub-windows, each ``fraction`` of the window's length, evenly spaced from its
        start to its end (:func:`subwindow_slices`).
    fraction : float
        In (0, 1].
    rate_hz, facing, proportions
        As for :func:`window_features`.

    Returns
    -------
    (n_sub + 1, feature_size())
        One row per sub-window, then the whole window (equal to
        :func:`window_features`). The body frame is the whole window's, computed once.
    """
    if not rate_hz > 0:
        raise ValueError(f"rate_hz must be > 0, got {rate_hz}")
    if n_sub < 0:
        raise ValueError(f"n_sub must be >= 0, got {n_sub}")
    if not 0.0 < fraction <= 1.0:
        raise ValueError(f"fraction must be in (0, 1], got {fraction}")
    return subwindow_features_of(
        normalise_window(window, facing, proportions), n_sub, fraction, rate_hz
    )


def subwindow_features_of(
    p: FloatArray, n_sub: int, fraction: float, rate_hz: float = 30.0
) -> FloatArray:
    """:func:`subwindow_features` of a window already normalised by
    :func:`normalise_window` (parameters not checked): a caller that also needs
    :func:`moving_pose_of` normalises once. The per-frame work (smoothing, descriptors,
    speeds, displacement directions) is done once on the whole window and sliced for
    each sub-window, so a sub-window's speeds and smoothing near its ends see the frames
    just outside it."""
    terms = _frame_terms(p, rate_hz)
    steps = subwindow_slices(len(p), n_sub, fraction)
    if min(sl.stop - sl.start for sl in steps) < 2:  # too short to batch the displacements
        return np.stack([_window_stats(p, terms, sl) for sl in steps])
    return _steps_stats(p, terms, steps)


def _steps_stats(p: FloatArray, terms: _FrameTerms, steps: Sequence[slice]) -> FloatArray:
    """:func:`_window_stats` of several steps (slices of at least 2 frames) at once:
    the same rows (S, D), from one gather of the resampled frames and batched
    statistics instead of one pass per step."""
    n_desc = terms.desc.shape[1]
    both = np.concatenate(
        [terms.desc, terms.speed, p[:, list(COV_JOINTS)].reshape(len(p), -1)], axis=1
    )
    starts = np.array([sl.start for sl in steps])
    lengths = np.array([sl.stop - sl.start for sl in steps])
    # linear resampling of every step to N_SAMPLES rows (as _resample, per step)
    pos = np.linspace(0.0, 1.0, N_SAMPLES)[None, :] * (lengths[:, None] - 1.0)
    i0 = np.minimum(np.floor(pos).astype(np.intp), lengths[:, None] - 2)
    frac = (pos - i0)[..., None]
    i0 = i0 + starts[:, None]
    resampled = both[i0] * (1.0 - frac) + both[i0 + 1] * frac  # (S, N, F)
    n_steps = len(steps)
    pos_r = resampled[..., :_N_POS]
    speed_r = np.abs(resampled[..., n_desc : 2 * n_desc])
    cj = resampled[..., 2 * n_desc :]
    means, stds, speeds = [], [], []
    for k in PYRAMID:
        pos_k = pos_r.reshape(n_steps, k, N_SAMPLES // k, -1)
        means.append(pos_k.mean(axis=2).reshape(n_steps, -1))
        stds.append(pos_k.std(axis=2).reshape(n_steps, -1))
        speeds.append(
            speed_r.reshape(n_steps, k, N_SAMPLES // k, -1).mean(axis=2).reshape(n_steps, -1)
        )
    fourier = (np.abs(np.fft.rfft(pos_r, axis=1))[:, 1 : 1 + N_FOURIER] / N_SAMPLES).reshape(
        n_steps, -1
    )
    centred = cj - cj.mean(axis=1, keepdims=True)
    cov = np.einsum("snc,snd->scd", centred, centred) / (N_SAMPLES - 1)
    covariance = cov[:, _TRIU[0], _TRIU[1]]
    hod = _hod_hists(terms.hod_bins, terms.hod_mag, starts, lengths - 1)
    return np.concatenate([*means, *stds, *speeds, fourier, covariance, hod], axis=1)


def _hod_hists(
    bins: NDArray[np.intp], mag: FloatArray, starts: NDArray[np.intp], counts: NDArray[np.intp]
) -> FloatArray:
    """:func:`_hod_hist` (S, ...) of the displacements ``starts[s]`` to
    ``starts[s] + counts[s]`` (each at least 1) of ``bins``, ``mag`` (N, 3, J), in one
    histogram."""
    n_cells = bins.shape[1] * bins.shape[2]
    finest = max(HOD_PYRAMID)
    size = finest * n_cells * HOD_BINS
    cell = np.arange(n_cells).reshape(1, bins.shape[1], bins.shape[2]) * HOD_BINS
    idx, weights = [], []
    for s, (start, n) in enumerate(zip(starts.tolist(), counts.tolist(), strict=True)):
        seg = np.minimum(np.arange(n) * finest // n, finest - 1)
        idx.append((s * size + seg[:, None, None] * (n_cells * HOD_BINS) + cell
                    + bins[start : start + n]).ravel())  # fmt: skip
        weights.append(mag[start : start + n].ravel())
    hist = np.bincount(
        np.concatenate(idx), weights=np.concatenate(weights), minlength=len(starts) * size
    ).reshape(len(starts), finest, n_cells, HOD_BINS)
    out = []
    for k in HOD_PYRAMID:
        for part in np.split(hist, k, axis=1):
            h = part.sum(axis=1)
            out.append(
                (h / np.maximum(h.sum(axis=2, keepdims=True), 1e-9)).reshape(len(starts), -1)
            )
    return np.concatenate(out, axis=1)


def subwindow_slices(n: int, n_sub: int, fraction: float) -> list[slice]:
    """The frames of the steps of :func:`subwindow_features` in a window of ``n``
    frames: ``n_sub`` sub-windows of ``fraction`` of it, evenly spaced from its start to
    its end, then the whole window."""
    length = max(2, round(fraction * n)) if n >= 2 else n
    starts = [int(s) for s in np.linspace(0, n - length, n_sub).round()] if n_sub else []
    return [slice(s, s + length) for s in starts] + [slice(0, n)]


def moving_pose_size() -> int:
    """Length of each row :func:`moving_pose` returns."""
    return 3 * _N_POS


def moving_pose(
    window: FloatArray, rate_hz: float = 30.0, facing: bool = True, proportions: bool = False
) -> FloatArray:
    """Per-frame "Moving Pose" descriptors (T, :func:`moving_pose_size`) of a window
    (Zanfir, Leordeanu and Sminchisescu, ICCV 2013): the 14 joint positions in the body
    frame (:func:`normalise_window`), smoothed in time (Gaussian σ = ``MP_SMOOTH_S``),
    then their velocities (per second) and accelerations (per second²) from central
    differences — the pose and how it is moving at each instant. The three parts are
    in their own units; :mod:`models.recognition.moving_pose` weighs them."""
    if not rate_hz > 0:
        raise ValueError(f"rate_hz must be > 0, got {rate_hz}")
    return moving_pose_of(normalise_window(window, facing, proportions), rate_hz)


def moving_pose_of(p: FloatArray, rate_hz: float = 30.0) -> FloatArray:
    """:func:`moving_pose` of a window already normalised by :func:`normalise_window`
    (``rate_hz`` not checked)."""
    from scipy.ndimage import gaussian_filter1d

    pos = p[:, list(POS_JOINTS)].reshape(len(p), -1)
    sigma = MP_SMOOTH_S * rate_hz
    if len(pos) > 3 and sigma >= 0.3:
        pos = gaussian_filter1d(pos, sigma=sigma, axis=0, mode="nearest")
    if len(pos) >= 2:
        vel = np.asarray(np.gradient(pos, axis=0)) * rate_hz
        acc = np.asarray(np.gradient(vel, axis=0)) * rate_hz
    else:
        vel = acc = np.zeros_like(pos)
    return np.asarray(np.concatenate([pos, vel, acc], axis=1))


def _pyramid_stats(
    pos_r: FloatArray, speed_r: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Mean and standard deviation of the resampled positions and mean of the resampled
    speeds (``N_SAMPLES`` rows) in every segment of the temporal pyramid, level by level
    (the segments of a level are equal, so one reshape computes them all)."""
    means, stds, speeds = [], [], []
    for k in PYRAMID:
        pos_k = pos_r.reshape(k, N_SAMPLES // k, -1)
        means.append(pos_k.mean(axis=1).ravel())
        stds.append(pos_k.std(axis=1).ravel())
        speeds.append(speed_r.reshape(k, N_SAMPLES // k, -1).mean(axis=1).ravel())
    return np.concatenate(means), np.concatenate(stds), np.concatenate(speeds)


def _frame_terms(p: FloatArray, rate_hz: float) -> _FrameTerms:
    """The per-frame work on a normalised window (T, 15, 3) (:class:`_FrameTerms`)."""
    ps = _smooth(p.reshape(len(p), -1), rate_hz).reshape(p.shape)
    desc = frame_descriptors(ps)
    speed = np.gradient(desc, axis=0) * rate_hz if len(desc) >= 2 else np.zeros_like(desc)
    bins, mag = _hod_terms(ps[:, list(POS_JOINTS)])
    return _FrameTerms(ps, desc, speed, bins, mag)


def _window_stats(p: FloatArray, terms: _FrameTerms, sl: slice) -> FloatArray:
    """Feature vector of the frames ``sl`` of a normalised window ``p`` from its
    per-frame ``terms``: the statistics over time of the module docstring."""
    n_desc = terms.desc.shape[1]
    # one resampling of descriptors, speeds and covariance coordinates side by side
    both = np.concatenate(
        [terms.desc[sl], terms.speed[sl], p[sl][:, list(COV_JOINTS)].reshape(len(p[sl]), -1)],
        axis=1,
    )
    resampled = _resample(both, N_SAMPLES)
    pos_r = resampled[:, :_N_POS]
    speed_r = np.abs(resampled[:, n_desc : 2 * n_desc])
    cj = resampled[:, 2 * n_desc :]
    pose_mean, pose_std, speed_b = _pyramid_stats(pos_r, speed_r)
    fourier = (np.abs(np.fft.rfft(pos_r, axis=0))[1 : 1 + N_FOURIER] / N_SAMPLES).ravel()
    cov = np.cov(cj, rowvar=False)
    covariance = cov[_TRIU]
    start, stop, _ = sl.indices(len(p))
    if stop - start > 1:
        hod = _hod_hist(terms.hod_bins[start : stop - 1], terms.hod_mag[start : stop - 1])
    else:
        hod = _hod(terms.smoothed[sl][:, list(POS_JOINTS)])
    return np.concatenate([pose_mean, pose_std, speed_b, fourier, covariance, hod])


def _features(p: FloatArray, rate_hz: float) -> FloatArray:
    """Feature vector of a normalised window (T, 15, 3)."""
    return _window_stats(p, _frame_terms(p, rate_hz), slice(0, len(p)))


def feature_matrix(
    windows: Sequence[object],
    rate_hz: float = 30.0,
    facing: bool = True,
    name: str = "windows",
    proportions: bool = False,
) -> FloatArray:
    """Features (n, D) of several windows; a bad window raises ValueError naming it
    (``name[i]``)."""
    rows = []
    for i, w in enumerate(windows):
        arr = check_window(w, f"{name}[{i}]")
        try:
            rows.append(window_features(arr, rate_hz, facing, proportions))
        except ValueError as err:
            raise ValueError(f"{name}[{i}]: {err}") from err
    if not rows:
        raise ValueError(f"{name} is empty (expected at least one window (T, 15, 3))")
    return np.stack(rows)
