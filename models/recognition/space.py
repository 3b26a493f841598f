"""Fitting the standardised feature space: per-feature scaling with block weights,
then a PCA embedding."""

from __future__ import annotations

from typing import Final

import numpy as np

from models.body import FloatArray
from models.features import feature_blocks
from models.recognition.linalg import pca_basis
from models.recognition.types import FeatureSpace

#: Floor of a feature's spread, as a fraction of its block's median spread.
STD_FLOOR: Final[float] = 0.25


def scaler(X: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Per-feature centring and scaling of the rows of ``X`` (n, D).

    Each block's spreads (:func:`models.features.feature_blocks`) are floored at
    ``STD_FLOOR`` × their median (a feature almost constant in the training data must
    not dominate on new data), and each block is weighted by 1/sqrt(its size).

    Returns
    -------
    mean, inv : (D,)
        Standardised rows are ``(X - mean) * inv``.
    """
    mean = X.mean(axis=0)
    std = X.std(axis=0)
    inv = np.empty_like(std)
    for sl in feature_blocks().values():
        block = std[sl]
        floor = max(STD_FLOOR * float(np.median(block)), 1e-9)
        inv[sl] = 1.0 / np.maximum(block, floor) / np.sqrt(sl.stop - sl.start)
    return mean, inv


def fit_space(X: FloatArray, n_components: int, random_state: int) -> FeatureSpace:
    """The :class:`FeatureSpace` of training rows ``X`` (n, D): the scaling of
    :func:`scaler` and a PCA of the standardised rows with at most ``n_components``
    components."""
    mean, inv = scaler(X)
    proj, offset, var = pca_basis((X - mean) * inv, n_components, random_state)
    return FeatureSpace(mean=mean, inv=inv, emb_proj=proj, emb_offset=offset, pca_var=var)
