"""The SVM member: one linear SVM per class against the rest, on the standardised
window features (of its feature view).

``LinearSVC`` (squared hinge, ``C``); a class with fewer windows than the median class
has its positives weighted up to it. Scores are the decision values; the classifier
turns them into probabilities with a held-out temperature.

Incremental refits (:meth:`SvmMember.update`) keep a binary SVM when the change cannot
move its optimum (the class gained no windows and every added or removed window lies
beyond its margin: they add no hinge loss), and otherwise train on a *working set*:
the windows inside or near the margin of a previous solution (or, for a new class, of
the same SVM trained in the PCA embedding), grown by the windows that violate the new
margin until none does — the solution of training on every window, several times
faster.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import ClassVar, Final

import numpy as np
from numpy.typing import NDArray

from models.body import FloatArray
from models.recognition.extract import view_mask
from models.recognition.members import as_float, scalar
from models.recognition.types import Arrays, Change, FitData, IntArray, Observations

#: Incremental SVM refits start from the windows whose margin under the previous
#: solution is below this (the support vectors, margin < 1, and a little more).
WARM_MARGIN: Final[float] = 1.2
#: Rounds of the SVM working set before falling back to training on every window.
WORKING_SET_ROUNDS: Final[int] = 10
#: Most margin violators added to the SVM working set per round (or half its size).
WORKING_SET_SEED: Final[int] = 100


def _pos_weight(y: IntArray, t: IntArray) -> float:
    counts = np.bincount(y)
    return max(1.0, float(np.median(counts[counts > 0])) / max(int(t.sum()), 1))


@dataclass(frozen=True, eq=False)
class SvmMember:
    """One-vs-rest linear SVMs.

    Parameters
    ----------
    C : float
        Regularisation of ``LinearSVC``.
    view : tuple of str or None
        Feature blocks it sees (None: all); its weights outside them are zero.
    random_state : int

    Attributes
    ----------
    coef : (K, D)
        Weights of each class's SVM (zeros with one class).
    intercept : (K,)
    temperature : float
    """

    C: float = 1.0
    view: tuple[str, ...] | None = None
    random_state: int = 0
    coef: FloatArray = field(default_factory=lambda: np.zeros((0, 0)))
    intercept: FloatArray = field(default_factory=lambda: np.zeros(0))
    temperature: float = 1.0

    name: ClassVar[str] = "svm"
    uses_features: ClassVar[bool] = True
    uses_frames: ClassVar[bool] = False
    temperature_range: ClassVar[tuple[float, float]] = (1e-3, 1e3)
    coarse_temperature: ClassVar[bool] = False

    # ------------------------------------------------------------------ fitting

    def _inputs(self, data: FitData) -> FloatArray:
        mask = view_mask(self.view)
        return data.features if mask is None else data.features * mask

    def fit(self, data: FitData) -> SvmMember:
        Xsvm = self._inputs(data)
        k, d = data.k, Xsvm.shape[1]
        coef, intercept = np.zeros((k, d)), np.zeros(k)
        if k >= 2:
            for c in range(k):
                coef[c], intercept[c] = self._fit_binary(Xsvm, data.y, c)
        return dataclasses.replace(self, coef=coef, intercept=intercept, temperature=1.0)

    def update(self, data: FitData, change: Change) -> SvmMember:
        Xsvm = self._inputs(data)
        k, d = data.k, Xsvm.shape[1]
        reuse = self._reusable(change)
        coef, intercept = np.zeros((k, d)), np.zeros(k)
        if k >= 2:
            for c in range(k):
                old = reuse.get(c)
                if old is not None and old[2]:
                    coef[c], intercept[c] = old[0], old[1]
                elif old is not None:
                    coef[c], intercept[c] = self._fit_binary(Xsvm, data.y, c, (old[0], old[1]))
                else:
                    # a new or grown class: start from the likely support vectors
                    seed = self._seed_rows(Xsvm, data, c)
                    coef[c], intercept[c] = self._fit_binary(Xsvm, data.y, c, seed=seed)
        return dataclasses.replace(self, coef=coef, intercept=intercept)

    def _reusable(self, change: Change) -> dict[int, tuple[FloatArray, float, bool]]:
        """This member's binary SVMs by new class index, for the unchanged classes,
        with a flag: True when the change cannot move its optimum (every added or
        removed window lies beyond its margin), False when it must be retrained (the
        old solution then tells which windows to start from)."""
        dec = None
        if len(change.rows):
            dec = change.rows @ self.coef.T + self.intercept
        out: dict[int, tuple[FloatArray, float, bool]] = {}
        for new, old in change.unchanged.items():
            exact = dec is None or not (dec[:, old] > -1.0 + 1e-6).any()
            out[new] = (self.coef[old], float(self.intercept[old]), exact)
        return out

    def _fit_binary(
        self,
        Xs: FloatArray,
        y: IntArray,
        c: int,
        start: tuple[FloatArray, float] | None = None,
        seed: NDArray[np.intp] | None = None,
    ) -> tuple[FloatArray, float]:
        """The SVM of class ``c`` against the rest on rows ``Xs`` (n, D) labelled
        ``y`` (n,): on every row, or on a working set grown from the rows near the
        margin of ``start`` (a previous solution) or from the ``seed`` rows.

        Returns
        -------
        coef : (D,)
        intercept : float
        """
        from sklearn.svm import LinearSVC

        t = (y == c).astype(np.int64)
        pos_weight = _pos_weight(y, t)
        sign = 2.0 * t - 1.0

        def train(rows: NDArray[np.intp] | slice) -> tuple[FloatArray, float]:
            svm = LinearSVC(
                C=self.C,
                tol=1e-2,
                max_iter=5000,
                random_state=self.random_state,
                class_weight={0: 1.0, 1: pos_weight},
            )
            svm.fit(Xs[rows], t[rows])
            return np.asarray(svm.coef_[0], dtype=np.float64), float(svm.intercept_[0])

        if start is not None:
            margin = sign * (Xs @ start[0] + start[1])
            active = np.flatnonzero(margin < WARM_MARGIN)
        elif seed is not None:
            active = np.union1d(seed, np.flatnonzero(t))
        else:
            return train(slice(None))
        for _ in range(WORKING_SET_ROUNDS):
            if not (0 < active.size < len(t) and 0 < t[active].sum() < active.size):
                break
            w, b = train(active)
            margin = sign * (Xs @ w + b)
            margin[active] = np.inf
            inside = np.flatnonzero(margin < 1.0)
            if inside.size == 0:
                return w, b
            # the worst violators first: most of them are outside the final margin
            worst = inside[np.argsort(margin[inside], kind="stable")]
            active = np.union1d(active, worst[: max(WORKING_SET_SEED, active.size // 2)])
        return train(slice(None))

    def _seed_rows(self, Xs: FloatArray, data: FitData, c: int) -> NDArray[np.intp]:
        """Likely support vectors of class ``c``'s SVM on its inputs ``Xs`` (n, D): the
        rows inside the margin of the same SVM trained in the PCA embedding of the
        feature space (q values instead of D: a few milliseconds)."""
        from sklearn.svm import LinearSVC

        y, space = data.y, data.space
        E = data.embedding if self.view is None else Xs @ space.emb_proj + space.emb_offset
        t = (y == c).astype(np.int64)
        svm = LinearSVC(
            C=self.C,
            tol=1e-2,
            max_iter=2000,
            random_state=self.random_state,
            class_weight={0: 1.0, 1: _pos_weight(y, t)},
        ).fit(E, t)
        margin = (2.0 * t - 1.0) * svm.decision_function(E)
        return np.flatnonzero(margin < WARM_MARGIN)

    # ------------------------------------------------------------------ inference

    def decision(self, Xs: FloatArray) -> FloatArray:
        """Decision values (n, K) of standardised rows ``Xs`` (n, D)."""
        return np.asarray(Xs @ self.coef.T + self.intercept)

    def scores(self, obs: Observations) -> FloatArray:
        n, s, d = obs.features.shape
        return self.decision(obs.features.reshape(n * s, d)).reshape(n, s, -1)

    def reorder(self, order: IntArray) -> SvmMember:
        return dataclasses.replace(self, coef=self.coef[order], intercept=self.intercept[order])

    def with_temperature(self, temperature: float) -> SvmMember:
        return dataclasses.replace(self, temperature=float(temperature))

    # ------------------------------------------------------------------ persistence

    def to_arrays(self) -> Arrays:
        return {
            "coef": self.coef.copy(),
            "intercept": self.intercept.copy(),
            "temperature": np.array([self.temperature]),
        }

    def from_arrays(self, arrays: Mapping[str, NDArray[np.generic]]) -> SvmMember:
        return dataclasses.replace(
            self,
            coef=as_float(arrays, "coef"),
            intercept=as_float(arrays, "intercept"),
            temperature=scalar(arrays, "temperature"),
        )
