"""Names and small records shared by the modules of :mod:`models.recognition`."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Literal, NamedTuple

import numpy as np
from numpy.typing import NDArray

from models.body import FloatArray

IntArray = NDArray[np.int64]
BoolArray = NDArray[np.bool_]
Arrays = dict[str, NDArray[np.generic]]

#: How a classifier answers: the DBMM mixture or one of its members alone.
Method = Literal["dbmm", "svm", "nb"]
#: The built-in DBMM members, for :meth:`MovementClassifier.member_proba`.
Member = Literal["svm", "nb", "moving_pose"]
#: Which classes are also trained on their mirror images.
MirrorMode = Literal["none", "one_armed", "all"]
#: The three answers to "do you know this movement?".
Decision = Literal["known", "ask", "unknown"]


class Recognition(NamedTuple):
    """One window's answer.

    Attributes
    ----------
    label : str or None
        The movement, or None when the window is not answered with a name.
    best : str
        The most probable movement (also when unknown; never a background class).
    confidence : float
        The probability that the answer is right, in [0, 1] (with a decision rule: for
        ``known``/``ask`` that ``best`` is the movement performed, for ``unknown`` that
        it is none of the known ones; without one, the method's posterior of ``best``).
    decision : {"known", "ask", "unknown"}
        Say the name; ask whether it is ``best``; or answer unknown.
    """

    label: str | None
    best: str
    confidence: float
    decision: Decision = "unknown"


@dataclass(frozen=True, eq=False)
class FeatureSpace:
    """The standardised feature space shared by the members and the unknown rule.

    Attributes
    ----------
    mean : (D,)
        Feature means of the training rows.
    inv : (D,)
        Per-feature factor: 1 / (floored spread · sqrt(block size)).
    emb_proj : (D, q)
        PCA of the standardised training rows (the novelty embedding and, without a
        feature view, the first stage of the NB projection).
    emb_offset : (q,)
    pca_var : (q,)
        Variance of each PCA score.
    """

    mean: FloatArray
    inv: FloatArray
    emb_proj: FloatArray
    emb_offset: FloatArray
    pca_var: FloatArray

    def standardise(self, X: FloatArray) -> FloatArray:
        """Standardised rows ``(X - mean) * inv``, same shape as ``X`` (..., D)."""
        return np.asarray((X - self.mean) * self.inv)

    def embed(self, Xs: FloatArray) -> FloatArray:
        """PCA scores (n, q) of standardised rows ``Xs`` (n, D)."""
        return np.asarray(Xs @ self.emb_proj + self.emb_offset)


@dataclass(frozen=True, eq=False)
class FitData:
    """What a member is fitted on.

    Attributes
    ----------
    features : (n, D)
        Standardised feature rows (in ``space``).
    y : (n,)
        Class index of each row, in 0..k−1 (every class has rows).
    k : int
        Number of classes.
    space : FeatureSpace
        The space ``features`` are in.
    embedding : (n, q)
        The rows in the space's PCA embedding (``space.embed(features)``).
    frames : (f, P)
        Raw per-frame descriptors (:func:`models.features.moving_pose`) of the rows'
        frames, empty (0, P) unless a member uses frames.
    frame_class : (f,)
        Class index of each frame.
    """

    features: FloatArray
    y: IntArray
    k: int
    space: FeatureSpace
    embedding: FloatArray
    frames: FloatArray
    frame_class: IntArray


@dataclass(frozen=True, eq=False)
class Change:
    """What changed in the training data since a member's previous fit (an
    incremental :meth:`DbmmMember.update`).

    Attributes
    ----------
    unchanged : Mapping[int, int]
        Class index now → class index before, for every class that neither gained nor
        lost windows.
    rows : (m, D)
        The added or removed feature rows, standardised in the kept space.
    """

    unchanged: Mapping[int, int]
    rows: FloatArray


@dataclass(frozen=True, eq=False)
class Observations:
    """A batch of n windows to score, each seen at the same number S of DBMM steps
    (``n_sub`` sub-windows of ``fraction`` of the window, then the whole window;
    :func:`models.features.subwindow_slices`).

    Attributes
    ----------
    features : (n, S, D)
        Standardised feature rows of each window's steps (D = 0 when only members
        that do not use features score them).
    frames : sequence of n arrays (T_i, P)
        Raw per-frame descriptors of each window (empty when no member uses frames).
    n_sub : int
    fraction : float
    """

    features: FloatArray
    frames: Sequence[FloatArray]
    n_sub: int
    fraction: float
