"""models.align.dtw_path with relaxed ends (psi), checked against a plain dynamic
programme: dtaidistance 2.5.1's own psi-relaxed path is a single cell whenever the
cheapest end is not the last-last corner."""

from __future__ import annotations

import itertools
from typing import Any

import numpy as np
import pytest

from models.align import dtw_path

Series = np.ndarray[Any, Any]


def plain_dtw(a: Series, b: Series, psi: int) -> float:
    """Psi-relaxed DTW distance by the textbook recursion: the path starts in the first
    psi + 1 samples of either series and ends in the last psi + 1 of either; the cost
    is the square root of the summed squared Euclidean distances (dtaidistance's)."""
    n, m = len(a), len(b)
    cost = ((a[:, None, :] - b[None, :, :]) ** 2).sum(axis=2)
    acc = np.full((n + 1, m + 1), np.inf)
    acc[0, : psi + 1] = 0.0
    acc[: psi + 1, 0] = 0.0
    for i in range(1, n + 1):
        for j in range(1, m + 1):
            acc[i, j] = cost[i - 1, j - 1] + min(acc[i - 1, j - 1], acc[i - 1, j], acc[i, j - 1])
    ends = [acc[n, j] for j in range(m - psi, m + 1)] + [acc[i, m] for i in range(n - psi, n)]
    return float(np.sqrt(min(ends)))


def check_path(path: list[tuple[int, int]], n: int, m: int, psi: int) -> None:
    (i0, j0), (i1, j1) = path[0], path[-1]
    assert min(i0, j0) == 0 and max(i0, j0) <= psi, path[0]
    assert (i1 == n - 1 and j1 >= m - 1 - psi) or (j1 == m - 1 and i1 >= n - 1 - psi), path[-1]
    for (ia, ja), (ib, jb) in itertools.pairwise(path):
        assert (ib - ia, jb - ja) in ((1, 0), (0, 1), (1, 1))


def test_a_take_that_starts_late_and_runs_on_is_matched_along_its_movement() -> None:
    """The second take misses the first 5 samples of the movement ("start" said late)
    and holds its last pose 2 samples more (a late "stop"): both ends stay unmatched,
    and the path still follows the whole shared movement."""
    t = np.linspace(0.0, 2.0 * np.pi, 60)
    a = np.stack([np.sin(t), np.cos(2 * t), t / 3.0], axis=1)
    noise = 0.02 * np.random.default_rng(0).standard_normal((55, 3))
    b = a[5:] + noise
    b = np.concatenate([b, np.repeat(b[-1:] + np.array([0.0, 0.3, 0.0]), 2, axis=0)])
    path, dist = dtw_path(a, b, psi=11)
    assert len(path) >= 50  # before: the single cell (59, 56)
    check_path(path, len(a), len(b), 11)
    assert path[0] == (5, 0) and path[-1][0] == 59 and path[-1][1] <= 55
    assert dist == pytest.approx(plain_dtw(a, b, 11))


def test_the_path_and_distance_match_a_plain_dynamic_programme() -> None:
    rng = np.random.default_rng(0)
    for _ in range(60):
        n, m, d = int(rng.integers(2, 40)), int(rng.integers(2, 40)), int(rng.integers(1, 4))
        a = np.cumsum(rng.standard_normal((n, d)), axis=0)
        b = np.cumsum(rng.standard_normal((m, d)), axis=0)
        psi = int(rng.integers(0, max(1, min(n, m) // 3)))
        path, dist = dtw_path(a, b, psi=psi)
        assert dist == pytest.approx(plain_dtw(a, b, psi))
        check_path(path, n, m, psi)
        along = np.sqrt(sum(float(((a[i] - b[j]) ** 2).sum()) for i, j in path))
        assert along == pytest.approx(dist)  # the path is the one the distance is of


def test_a_band_with_relaxed_ends_needs_series_of_one_length() -> None:
    rng = np.random.default_rng(1)
    a, b = rng.standard_normal((30, 2)), rng.standard_normal((30, 2))
    path, _ = dtw_path(a, b, window=5, psi=3)
    check_path(path, 30, 30, 3)
    assert all(abs(i - j) < 5 for i, j in path)
    with pytest.raises(ValueError, match="one length"):
        dtw_path(a, b[:25], window=5, psi=3)
