"""The Moving Pose member: naive-Bayes nearest neighbour on per-frame Moving Pose
descriptors (Zanfir et al., ICCV 2013; Boiman et al., CVPR 2008).

Every kept training frame (:mod:`models.recognition.training`: the sources' frames and
their mirror images') is a descriptor (:func:`models.features.moving_pose`: the 14
body-frame joint positions, their velocities and accelerations), each part divided by
its mean absolute value over the training frames and weighted (pose 1,
``MP_VELOCITY_WEIGHT``, ``MP_ACCEL_WEIGHT``). A step's score for a class is minus the
mean, over the step's frames, of the squared distance to the nearest training frame of
that class. With ``codebook`` = n > 0, each class's scaled frames are condensed to at
most n centres of a mini-batch k-means (seeded by ``random_state`` + the class index)
and the distances are computed in single precision; an incremental refit condenses
only the classes that changed.
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, ClassVar, Final

import numpy as np
from numpy.typing import NDArray

from models.body import FloatArray
from models.features import moving_pose_size, subwindow_slices
from models.recognition.members import as_float, as_int, scalar
from models.recognition.types import Arrays, Change, FitData, IntArray, Observations

#: Weights of the velocity and acceleration parts of the descriptor (each part first
#: divided by its mean absolute value over the training frames; the pose part has
#: weight 1). How they were chosen: docs/results-recognition.md.
MP_VELOCITY_WEIGHT: Final[float] = 1.5
MP_ACCEL_WEIGHT: Final[float] = 0.5


@dataclass(frozen=True, eq=False)
class MovingPoseMember:
    """Nearest training frames of each class.

    Parameters
    ----------
    codebook : int
        Centres kept per class (0: every frame, in double precision).
    random_state : int

    Attributes
    ----------
    inv : (P,)
        Per-value factor of the raw descriptor.
    train : (F, P)
        Scaled training frames (or centres), sorted by class.
    train_class : (F,)
        Class index of each row of ``train`` (non-decreasing).
    sq : (F,)
        Squared norm of each row of ``train``.
    n_classes : int
        K (a class without frames scores ``-inf``).
    temperature : float
    """

    codebook: int = 0
    random_state: int = 0
    inv: FloatArray = field(default_factory=lambda: np.zeros(moving_pose_size()))
    train: FloatArray = field(default_factory=lambda: np.empty((0, moving_pose_size())))
    train_class: IntArray = field(default_factory=lambda: np.empty(0, dtype=np.int64))
    sq: FloatArray = field(default_factory=lambda: np.empty(0))
    n_classes: int = 0
    temperature: float = 1.0

    name: ClassVar[str] = "moving_pose"
    uses_features: ClassVar[bool] = False
    uses_frames: ClassVar[bool] = True
    temperature_range: ClassVar[tuple[float, float]] = (1e-5, 1e3)
    # the scores' scale depends on the descriptor (squared distances of 126 values): a
    # coarse search over log t first, as the bounded search alone can stop on the
    # plateau where every posterior is saturated
    coarse_temperature: ClassVar[bool] = True

    # ------------------------------------------------------------------ fitting

    def fit(self, data: FitData) -> MovingPoseMember:
        F = data.frames
        p = F.shape[1]
        third = p // 3
        inv = np.zeros(p)
        if len(F):
            parts = (
                np.abs(F[:, :third] - F[:, :third].mean(axis=0)).mean(),
                np.abs(F[:, third : 2 * third]).mean(),
                np.abs(F[:, 2 * third :]).mean(),
            )
            for i, (part, weight) in enumerate(
                zip(parts, (1.0, MP_VELOCITY_WEIGHT, MP_ACCEL_WEIGHT), strict=True)
            ):
                inv[i * third : (i + 1) * third] = weight / max(float(part), 1e-9)
        fitted = self._condense(F, data.frame_class, inv, {}, data.k)
        return fitted.with_temperature(1.0)

    def update(self, data: FitData, change: Change) -> MovingPoseMember:
        """Keep the descriptor scaling; with a codebook, keep the centres of the
        unchanged classes and condense only the others' frames."""
        F, cls = data.frames, data.frame_class
        kept: Mapping[int, int] = {}
        if self.codebook and change.unchanged:
            kept = change.unchanged
            fresh = ~np.isin(cls, np.fromiter(kept, dtype=np.int64))
            F, cls = F[fresh], cls[fresh]
        return self._condense(F, cls, self.inv, kept, data.k)

    def _condense(
        self, F: FloatArray, cls: IntArray, inv: FloatArray, kept: Mapping[int, int], k: int
    ) -> MovingPoseMember:
        """The member holding frames ``F`` (f, P) of classes ``cls`` (f,) scaled by
        ``inv``, sorted by class, condensed with a codebook; ``kept`` (class index →
        this member's class index): classes whose centres this member already holds."""
        p = F.shape[1]
        order = np.argsort(cls, kind="stable")
        train, label = np.asarray(F[order] * inv), cls[order].astype(np.int64)
        if self.codebook:
            books: list[FloatArray] = []
            labels: list[IntArray] = []
            for c in np.union1d(label, np.fromiter(kept, dtype=np.int64)):
                old = kept.get(int(c))
                if old is not None:
                    centres = self.train[self.train_class == old]
                else:
                    centres = self._codebook_of(train[label == c], int(c))
                books.append(centres)
                labels.append(np.full(len(centres), c, dtype=np.int64))
            if books:
                train, label = np.vstack(books), np.concatenate(labels)
            else:
                train, label = np.empty((0, p)), np.empty(0, dtype=np.int64)
        return dataclasses.replace(
            self,
            inv=inv,
            train=train,
            train_class=label,
            sq=(train**2).sum(axis=1),
            n_classes=k,
        )

    def _codebook_of(self, frames: FloatArray, c: int) -> FloatArray:
        """At most ``codebook`` representatives of one class's scaled frames: the
        centres of a mini-batch k-means (every frame when there are no more)."""
        if len(frames) <= self.codebook:
            return frames
        from sklearn.cluster import MiniBatchKMeans

        km = MiniBatchKMeans(
            n_clusters=self.codebook,
            random_state=self.random_state + c,
            n_init=1,
            batch_size=1024,
            max_no_improvement=5,
        ).fit(frames)
        return np.asarray(km.cluster_centers_, dtype=np.float64)

    # ------------------------------------------------------------------ inference

    def frame_scores(self, D: FloatArray, n_sub: int, fraction: float = 1.0) -> FloatArray:
        """Scores (n_sub + 1, K) of one window's scaled descriptors ``D`` (T, P): for
        each step (:func:`models.features.subwindow_slices`, the whole window last)
        and class, minus the mean over the step's frames of the squared distance to
        the nearest training frame of the class (``-inf`` for a class without frames)."""
        k = self.n_classes
        steps = subwindow_slices(len(D), n_sub, fraction)
        present, starts, train_t, sq = self._layout
        out = np.full((len(steps), k), -np.inf)
        if present.size == 0 or len(D) == 0:
            return out
        # |d - t|² = |d|² + (|t|² - 2 d·t): the nearest t of each class from the part
        # that depends on t (``train_t`` holds -2 t), then |d|² added per frame
        Dc = D.astype(train_t.dtype)  # single precision with a codebook: half the time
        part = Dc @ train_t
        part += sq[None, :]
        nearest = np.minimum.reduceat(part, starts, axis=1) + (Dc**2).sum(axis=1)[:, None]
        nearest = np.maximum(nearest, 0.0)  # (T, present)
        for i, sl in enumerate(steps):
            out[i, present] = -nearest[sl].mean(axis=0)
        return out

    @functools.cached_property
    def _layout(
        self,
    ) -> tuple[IntArray, IntArray, NDArray[Any], NDArray[Any]]:
        """What :meth:`frame_scores` needs of the training frames, computed once: the
        classes that have frames, the first row of each, the transposed frames times −2
        and their squared norms (single precision with a codebook)."""
        counts = np.bincount(self.train_class, minlength=self.n_classes)
        present = np.flatnonzero(counts).astype(np.int64)
        starts = np.asarray((np.cumsum(counts) - counts)[present], dtype=np.int64)
        dtype = np.float32 if self.codebook > 0 else np.float64
        train_t = np.ascontiguousarray(-2.0 * self.train.T, dtype=dtype)
        return present, starts, train_t, self.sq.astype(dtype)

    def scores(self, obs: Observations) -> FloatArray:
        return np.stack(
            [self.frame_scores(D * self.inv, obs.n_sub, obs.fraction) for D in obs.frames]
        )

    def reorder(self, order: IntArray) -> MovingPoseMember:
        perm = np.empty(len(order), dtype=np.int64)
        perm[np.asarray(order, dtype=np.int64)] = np.arange(len(order))
        mp_class = perm[self.train_class]
        by_class = np.argsort(mp_class, kind="stable")
        return dataclasses.replace(
            self,
            train=self.train[by_class],
            train_class=mp_class[by_class],
            sq=self.sq[by_class],
        )

    def with_temperature(self, temperature: float) -> MovingPoseMember:
        return dataclasses.replace(self, temperature=float(temperature))

    # ------------------------------------------------------------------ persistence

    def to_arrays(self) -> Arrays:
        return {
            "inv": self.inv.copy(),
            "train": self.train.copy(),
            "train_class": self.train_class.copy(),
            "sq": self.sq.copy(),
            "n_classes": np.array([self.n_classes], dtype=np.int64),
            "temperature": np.array([self.temperature]),
        }

    def from_arrays(self, arrays: Mapping[str, NDArray[np.generic]]) -> MovingPoseMember:
        return dataclasses.replace(
            self,
            inv=as_float(arrays, "inv"),
            train=as_float(arrays, "train"),
            train_class=as_int(arrays, "train_class"),
            sq=as_float(arrays, "sq"),
            n_classes=int(as_int(arrays, "n_classes").ravel()[0]),
            temperature=scalar(arrays, "temperature"),
        )
