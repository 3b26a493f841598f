"""The unknown rule: tests that grow as a window looks less like the taught movements,
each normalised by its held-out values on known movements, and a threshold.

The tests (columns of the rule's arrays, ``TESTS``):

- ``distance``: the distance, in the PCA embedding of the standardised features, to
  the nearest training window of the predicted class, divided by that class's scale
  (:func:`class_scales`) — movements unlike anything taught;
- ``doubt``: 1 − the largest full-window posterior of the method (for the DBMM, the
  static mixture of its members) — movements between taught ones;
- ``density``: − the largest NB class-conditional log-density (no priors) — how
  improbable the window is under every taught movement;
- ``frame_distance`` (only the DBMM, only with ``mp_novelty``): minus the Moving Pose
  member's best full-window class score.

Each test value v becomes (v − loc) / spread, with loc the median and loc + spread the
``NORM_QUANTILE`` quantile of its held-out values (spread floored by ``SPREAD_FLOOR``;
infinite spread: test off). A window's novelty is the largest of them; its threshold is
the ``known_recall`` quantile of the held-out novelty of known windows. The rule has
one row per method (``METHOD_ROWS``). With fewer than ``MIN_CALIBRATION`` held-out
sources the rule stays uncalibrated: the distance test alone at
``DEFAULT_THRESHOLD``. Incremental changes keep the rule; only the class scales are
recomputed.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Final

import numpy as np
from numpy.typing import NDArray

from models.body import FloatArray
from models.recognition.calibration import HeldOut
from models.recognition.members import as_float, as_int
from models.recognition.types import Arrays, BoolArray, IntArray, Method

#: Fewest calibration sources for a data-driven rule (and for the distance scale of a
#: class to be its own).
MIN_CALIBRATION: Final[int] = 5
#: Smallest doubt threshold: a window whose best class has a posterior of at least
#: 1 − MIN_DOUBT is never rejected for doubt.
MIN_DOUBT: Final[float] = 0.05
#: Threshold of the distance test (distance / class scale) when there are too few
#: held-out sources to calibrate the rule.
DEFAULT_THRESHOLD: Final[float] = 2.0
#: Each test is normalised by the median and this quantile of its held-out values.
NORM_QUANTILE: Final[float] = 0.9
#: Smallest spread of each test's normalisation (distance, doubt, density, frame
#: distance): when the held-out values hardly vary, slightly unusual windows must not
#: look novel.
SPREAD_FLOOR: Final[FloatArray] = np.array([0.25, MIN_DOUBT, 1.0, 1e-9])
#: The tests, in the order of the rule's columns.
TESTS: Final[tuple[str, ...]] = ("distance", "doubt", "density", "frame_distance")
#: The methods, in the order of the rule's rows.
METHOD_ROWS: Final[tuple[Method, ...]] = ("svm", "nb", "dbmm")


@dataclass(frozen=True, eq=False)
class NearestTraining:
    """The reference of the distance test: the embedded training windows.

    Attributes
    ----------
    embedding : (n, q)
        PCA scores of every training row.
    train_class : (n,)
        Class index of each.
    class_scale : (K,)
        Typical leave-source-out nearest-neighbour distance of each class.
    """

    embedding: FloatArray
    train_class: IntArray
    class_scale: FloatArray

    def distance(self, e: FloatArray, c: int, rows: IntArray | None = None) -> float:
        """Distance from ``e`` (q,) to the nearest training row of class ``c`` (among
        ``rows`` if given), in units of the class's scale (inf when there is none)."""
        members = self.train_class == c
        if rows is not None:
            keep = np.zeros(len(members), dtype=bool)
            keep[rows] = True
            members &= keep
        if not members.any():
            return float("inf")
        d2 = ((self.embedding[members] - e) ** 2).sum(axis=1)
        return float(np.sqrt(d2.min())) / float(self.class_scale[c])

    def reorder(self, order: IntArray) -> NearestTraining:
        """Classes reordered: new class j is old class ``order[j]``."""
        perm = np.empty(len(order), dtype=np.int64)
        perm[np.asarray(order, dtype=np.int64)] = np.arange(len(order))
        return NearestTraining(self.embedding, perm[self.train_class], self.class_scale[order])

    def to_arrays(self) -> Arrays:
        return {
            "embedding": self.embedding.copy(),
            "train_class": self.train_class.copy(),
            "class_scale": self.class_scale.copy(),
        }

    @classmethod
    def from_arrays(cls, arrays: Mapping[str, NDArray[np.generic]]) -> NearestTraining:
        return cls(
            as_float(arrays, "embedding"),
            as_int(arrays, "train_class"),
            as_float(arrays, "class_scale"),
        )


def class_scales(
    embedding: FloatArray, y: IntArray, k: int, is_source: BoolArray, group: IntArray
) -> FloatArray:
    """Each class's distance scale (K,).

    The median, over the class's sources, of the distance to the nearest row of the
    class from *another* group (its own variants excluded). A class with fewer than
    ``MIN_CALIBRATION`` such distances (a movement just taught from a few
    demonstrations, usually one person's: they only tell how alike one person's
    repetitions are) gets at least the median scale of the well-sampled classes; a
    class with none gets the median of the others (1 if there is none).

    Parameters
    ----------
    embedding : (n, q)
    y : (n,)
        Class index of each row.
    k : int
    is_source, group : (n,)
    """
    emb = embedding
    src = np.flatnonzero(is_source)
    nn = np.full(len(src), np.inf)
    for c in range(k):
        members = np.flatnonzero(y == c)
        mine = np.flatnonzero(y[src] == c)
        if mine.size == 0:
            continue
        a, b = emb[src[mine]], emb[members]
        d2 = np.maximum((a**2).sum(1)[:, None] + (b**2).sum(1)[None, :] - 2.0 * a @ b.T, 0.0)
        same = group[src[mine]][:, None] == group[members][None, :]
        d2[same] = np.inf
        nn[mine] = np.sqrt(d2.min(axis=1))
    scales = np.full(k, np.nan)
    n_src = np.zeros(k, dtype=np.int64)
    for c in range(k):
        vals = nn[(y[src] == c) & np.isfinite(nn)]
        n_src[c] = vals.size
        if vals.size:
            scales[c] = max(float(np.median(vals)), 1e-9)
    fallback = float(np.nanmedian(scales)) if np.isfinite(scales).any() else 1.0
    well = n_src >= MIN_CALIBRATION
    if well.any():
        typical = float(np.median(scales[well]))
        scales = np.where(well, scales, np.fmax(scales, typical))
    return np.asarray(np.where(np.isfinite(scales), scales, fallback))


@dataclass(frozen=True, eq=False)
class NoveltyRule:
    """The calibrated rule, one row per method of ``METHOD_ROWS``, one column per test
    of ``TESTS``.

    Attributes
    ----------
    loc, spread : (3, 4)
        Normalisation of each test (spread inf: test off). Uncalibrated: only the
        distance test, at ``DEFAULT_THRESHOLD``.
    threshold : (3,)
        Largest normalised test value still answered known.
    """

    loc: FloatArray = field(default_factory=lambda: np.zeros((3, 4)))
    spread: FloatArray = field(
        default_factory=lambda: np.array([[1.0, np.inf, np.inf, np.inf]] * 3)
    )
    threshold: FloatArray = field(default_factory=lambda: np.full(3, DEFAULT_THRESHOLD))

    def novelty(self, method: Method, values: FloatArray) -> float:
        """1 + (largest normalised test value − threshold) of one window's test
        ``values`` (4,) (NaN allowed for a test that is off); above 1: unknown."""
        m = METHOD_ROWS.index(method)
        spread = self.spread[m]
        on = np.isfinite(spread)
        z = float(((values[on] - self.loc[m][on]) / spread[on]).max())
        return 1.0 + z - float(self.threshold[m])

    def thresholds(self, method: Method, names: Sequence[str]) -> dict[str, float]:
        """The value of each of the tests ``names`` at which it alone makes a window
        unknown (inf: test off)."""
        m = METHOD_ROWS.index(method)
        t = float(self.threshold[m])
        return {
            name: float(self.loc[m, TESTS.index(name)] + t * self.spread[m, TESTS.index(name)])
            for name in names
        }

    def calibrated(
        self, method: Method, values: FloatArray, on: BoolArray, known_recall: float
    ) -> NoveltyRule:
        """The rule with ``method``'s row calibrated on held-out test ``values`` (n, 4)
        of known windows, for the tests ``on`` (4,)."""
        m = METHOD_ROWS.index(method)
        loc = np.where(on, np.median(values, axis=0), 0.0)
        spread = np.where(on, np.quantile(values, NORM_QUANTILE, axis=0) - loc, np.inf)
        loc_all, spread_all, thr = self.loc.copy(), self.spread.copy(), self.threshold.copy()
        loc_all[m] = loc
        spread_all[m] = np.maximum(spread, SPREAD_FLOOR)
        z = ((values[:, on] - loc[on]) / spread_all[m][on]).max(axis=1)
        thr[m] = float(np.quantile(z, known_recall))
        return dataclasses.replace(self, loc=loc_all, spread=spread_all, threshold=thr)

    def to_arrays(self) -> Arrays:
        return {
            "loc": self.loc.copy(),
            "spread": self.spread.copy(),
            "threshold": self.threshold.copy(),
        }

    @classmethod
    def from_arrays(cls, arrays: Mapping[str, NDArray[np.generic]]) -> NoveltyRule:
        return cls(
            as_float(arrays, "loc"), as_float(arrays, "spread"), as_float(arrays, "threshold")
        )


def calibrate_rule(
    rule: NoveltyRule,
    nearest: NearestTraining,
    held_out: HeldOut,
    posteriors: Sequence[tuple[Method, FloatArray]],
    frame_distance: FloatArray | None,
    *,
    frame_test: Method | None,
    known_recall: float,
) -> NoveltyRule:
    """The rule calibrated on the held-out sources.

    Parameters
    ----------
    rule : NoveltyRule
        The rule to start from (rows not in ``posteriors`` are kept).
    nearest : NearestTraining
        The full model's embedded training rows: each held-out source's distance test
        looks only at the training rows of the fold that scored it.
    held_out : HeldOut
        Held-out rows, their folds' training rows and NB densities.
    posteriors : sequence of (method, (n, K))
        Each method's held-out full-window posteriors (for the DBMM, the static mixture).
    frame_distance : (n,) or None
        The frame-distance test's held-out values (None: no member gives them).
    frame_test : method or None
        The method whose rule includes the frame-distance test.
    known_recall : float
        Share of the held-out known windows each method's threshold accepts.
    """
    density = -held_out.density
    frames = density * np.nan if frame_distance is None else frame_distance
    for method, p in posteriors:
        pred = p.argmax(axis=1)
        dist = np.array(
            [
                nearest.distance(nearest.embedding[i], c, train_rows)
                for i, c, train_rows in zip(
                    held_out.rows, pred, held_out.train_rows, strict=True
                )
            ]
        )
        values = np.stack([dist, 1.0 - p.max(axis=1), density, frames], axis=1)
        on = np.ones(len(TESTS), dtype=bool)
        on[TESTS.index("frame_distance")] = method == frame_test
        rule = rule.calibrated(method, values, on, known_recall)
    return rule
