"""Resampling, cycle counting and DTW alignment of multivariate trajectories.

The time-alignment half of motion generalisation (:mod:`models.generalize`): every
trajectory is an array (T, d) sampled on a regular grid.

- :func:`resample` — cubic-spline resize of a (T, d) array to a new number of samples
  (scipy ``CubicSpline``; linear for T = 2).
- :func:`count_peaks` — prominent local maxima of a 1-D signal: the number of waves,
  used to size the mixture and to flag demonstrations that do not have the same number
  of cycles (DTW would silently swallow the extra ones).
- :func:`count_cycles` — oscillations about the mean (crossings with a hysteresis band),
  for signals without a slower trend.
- :func:`dtw_align` — align one trajectory onto a reference of the same length with
  dtaidistance's C DTW (Sakoe–Chiba band) and return the trajectory re-timed on the
  reference's samples, the time map and the worst one-to-many run.
- :func:`medoid` — the trajectory closest (in DTW distance) to all the others.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


def resample(x: FloatArray, n: int) -> FloatArray:
    """Resize ``x`` (T, d), T ≥ 2, to (n, d) samples spanning the same interval.

    A natural-free ("not-a-knot") cubic spline through the samples for T ≥ 4, a
    quadratic/linear one below; n = T returns a copy.
    """
    from scipy.interpolate import CubicSpline, make_interp_spline

    arr = np.asarray(x, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[0] < 2:
        raise ValueError(f"x must have shape (T, d) with T >= 2, got {arr.shape}")
    if n < 2:
        raise ValueError(f"n must be >= 2, got {n}")
    t_old = arr.shape[0]
    if n == t_old:
        return arr.copy()
    src = np.linspace(0.0, 1.0, t_old)
    dst = np.linspace(0.0, 1.0, n)
    if t_old >= 4:
        return np.asarray(CubicSpline(src, arr, axis=0)(dst), dtype=np.float64)
    spline = make_interp_spline(src, arr, k=t_old - 1, axis=0)
    return np.asarray(spline(dst), dtype=np.float64)


def count_cycles(x: FloatArray, hysteresis: float = 0.3) -> float:
    """Oscillations of the 1-D signal ``x`` (T,): half the number of lobes about the mean.

    A lobe is a stretch on one side of the mean; the signal must leave a band of
    ± ``hysteresis`` × std on the other side to start a new one (Schmitt trigger), so
    noise does not add cycles. ``sin`` over c whole periods counts c; a single stroke
    (low, high, low again) counts 1.5; a constant signal 0.0.
    """
    v = np.asarray(x, dtype=np.float64).ravel()
    centred = v - v.mean()
    sd = float(centred.std())
    if sd == 0.0:
        return 0.0
    h = hysteresis * sd
    state = 0
    crossings = 0
    for value in centred:
        if state <= 0 and value > h:
            if state < 0:
                crossings += 1
            state = 1
        elif state >= 0 and value < -h:
            if state > 0:
                crossings += 1
            state = -1
    return (crossings + 1) / 2.0


def count_peaks(x: FloatArray, prominence: float) -> int:
    """Local maxima of the 1-D signal ``x`` (T,) that stand at least ``prominence`` above
    their surroundings (``scipy.signal.find_peaks``). Unlike mean crossings this counts
    waves riding on a slower movement (a hand waving while the arm rises): ``sin`` over
    c whole periods has c peaks."""
    from scipy.signal import find_peaks

    v = np.asarray(x, dtype=np.float64).ravel()
    if prominence <= 0:
        raise ValueError(f"prominence must be > 0, got {prominence}")
    return int(find_peaks(v, prominence=prominence)[0].shape[0])


@dataclass(frozen=True, eq=False)
class Alignment:
    """One trajectory re-timed onto a reference.

    ``aligned`` (T_ref, d): the trajectory sampled at ``time_map``; ``time_map`` (T_ref,):
    for every reference sample, the (fractional) index of the trajectory matched to it
    (non-decreasing, from 0 to T−1); ``max_run``: the largest number of trajectory
    samples matched to one reference sample (a DTW singularity diagnostic: a run of
    many samples means part of the movement was squeezed into one instant);
    ``distance``: the DTW distance.
    """

    aligned: FloatArray
    time_map: FloatArray
    max_run: int
    distance: float


def dtw_path(
    x: FloatArray, ref: FloatArray, window: int | None = None, psi: int = 0
) -> tuple[list[tuple[int, int]], float]:
    """The DTW warping path [(i_x, j_ref), ...] and distance (dtaidistance, C).

    ``x`` (T_x, d) and ``ref`` (T_ref, d); d = 1 is passed as 1-D arrays (the C
    multivariate path rejects (T, 1) buffers). ``window``: Sakoe–Chiba band half-width
    in samples (None: unconstrained). ``psi``: samples at either end of either series
    that may stay unmatched (psi-relaxed DTW; 0: both ends matched): the path starts at
    (i, 0) or (0, j) with i, j ≤ psi and ends at (T_x − 1, j) or (i, T_ref − 1) within
    psi of the last samples, wherever the distance is least (the corner on a tie).

    With ``psi``, the accumulated costs come from dtaidistance's C code with only the
    starts relaxed, and the end and the path back from it are found here:
    dtaidistance 2.5.1's own psi-relaxed ``warping_path`` often returns one cell, the
    last-last one, as the whole path when the best end is not that corner (its distance
    is right). With both ``window`` and ``psi`` the series must have the same
    length (dtaidistance's band for unequal lengths is not the one its paths follow);
    ``ValueError`` otherwise.
    """
    from dtaidistance import dtw, dtw_ndim

    # the C extension needs writable, C-contiguous float64 buffers
    a = np.require(x, dtype=np.float64, requirements=["C", "W"])
    b = np.require(ref, dtype=np.float64, requirements=["C", "W"])
    one = a.shape[1] == 1
    if one:
        a, b = a[:, 0].copy(), b[:, 0].copy()
    kwargs: dict[str, object] = {"use_c": True}
    if window is not None:
        kwargs["window"] = int(window)
    if not psi:
        kwargs["include_distance"] = True
        path, dist = (dtw if one else dtw_ndim).warping_path(a, b, **kwargs)
        return [(int(i), int(j)) for i, j in path], float(dist)
    n, m, k = a.shape[0], b.shape[0], int(psi)
    if window is not None and n != m:
        raise ValueError(
            f"dtw_path with both window and psi needs series of one length, got {n} and {m}"
        )
    # accumulated costs (n + 1, m + 1), row and column 0 the start; ends not relaxed
    _, acc = (dtw if one else dtw_ndim).warping_paths(
        a, b, psi=(k, 0, k, 0), psi_neg=False, **kwargs
    )
    k = min(k, n - 1, m - 1)
    ends = [(n, m)] + [(n, j) for j in range(m - k, m)] + [(i, m) for i in range(n - k, n)]
    costs = np.array([acc[i, j] for i, j in ends])
    i, j = ends[int(np.argmin(costs))]  # the first (the corner) on a tie
    path = dtw.best_path(acc, row=i, col=j)
    return [(int(r), int(c)) for r, c in path], float(acc[i, j])


def dtw_distance(x: FloatArray, y: FloatArray, window: int | None = None) -> float:
    """Multivariate DTW distance between (T_x, d) and (T_y, d) (dtaidistance, C)."""
    from dtaidistance import dtw, dtw_ndim

    a = np.require(x, dtype=np.float64, requirements=["C", "W"])
    b = np.require(y, dtype=np.float64, requirements=["C", "W"])
    if a.ndim != 2 or b.ndim != 2 or a.shape[1] != b.shape[1]:
        raise ValueError(
            f"x and y must have shapes (T_x, d) and (T_y, d), got {a.shape} and {b.shape}"
        )
    kwargs: dict[str, object] = {"use_c": True}
    if window is not None:
        kwargs["window"] = int(window)
    if a.shape[1] == 1:
        return float(dtw.distance(a[:, 0].copy(), b[:, 0].copy(), **kwargs))
    return float(dtw_ndim.distance(a, b, **kwargs))


def time_map_from_path(path: list[tuple[int, int]], n_ref: int) -> tuple[FloatArray, int]:
    """Mean trajectory index matched to each reference index (the first and last pinned
    to the trajectory's ends), and the longest run."""
    p = np.asarray(path, dtype=np.int64)
    counts = np.bincount(p[:, 1], minlength=n_ref).astype(np.float64)
    sums = np.bincount(p[:, 1], weights=p[:, 0].astype(np.float64), minlength=n_ref)
    tau = sums / np.maximum(counts, 1.0)
    # DTW's boundary condition matches first with first and last with last; keep it
    # exact rather than averaged with the neighbours matched to the same sample
    tau[0] = 0.0
    tau[-1] = float(p[:, 0].max())
    return tau, int(counts.max())


def warp(x: FloatArray, tau: FloatArray) -> FloatArray:
    """``x`` (T, d) linearly interpolated at fractional indices ``tau`` (n,) → (n, d)."""
    t_len = x.shape[0]
    lo = np.clip(np.floor(tau).astype(np.int64), 0, t_len - 1)
    hi = np.minimum(lo + 1, t_len - 1)
    frac = (tau - lo)[:, None]
    return np.asarray(x[lo] * (1.0 - frac) + x[hi] * frac, dtype=np.float64)


def dtw_align(x: FloatArray, ref: FloatArray, window: int | None = None) -> Alignment:
    """Align ``x`` (T_x, d) onto ``ref`` (T_ref, d).

    For each reference sample the matched samples of ``x`` are summarised by their mean
    index (a monotone time map), and ``x`` is interpolated there: the result is ``x``
    re-timed, not an average of values, so a peak keeps its height.
    """
    path, dist = dtw_path(x, ref, window)
    tau, max_run = time_map_from_path(path, ref.shape[0])
    return Alignment(aligned=warp(x, tau), time_map=tau, max_run=max_run, distance=dist)


def medoid(series: list[FloatArray], window: int | None = None) -> int:
    """Index of the series (each (T_i, d)) with the least total DTW distance to the others.

    Ties go to the lower index; the distances do not depend on the list's order, so the
    chosen series does not either (barring exact ties).
    """
    n = len(series)
    if n == 0:
        raise ValueError("series must hold at least one array (T_i, d)")
    total = np.zeros(n)
    for i in range(n):
        for j in range(i + 1, n):
            d = dtw_distance(series[i], series[j], window)
            total[i] += d
            total[j] += d
    return int(np.argmin(total))
