"""Small linear-algebra helpers of the recogniser: softmax, shrunk covariance, LDA
directions and a PCA basis, arrays in and out."""

from __future__ import annotations

import numpy as np

from models.body import FloatArray
from models.recognition.types import IntArray


def softmax(z: FloatArray) -> FloatArray:
    """Softmax along the last axis of ``z`` (any shape; ``-inf`` entries get 0)."""
    z = z - z.max(axis=-1, keepdims=True)
    e = np.exp(z)
    return np.asarray(e / e.sum(axis=-1, keepdims=True))


def shrunk_cov(X: FloatArray) -> FloatArray:
    """Ledoit–Wolf shrunk covariance (p, p) of the rows of ``X`` (n, p).

    The columns are standardised, shrunk, and scaled back, as
    ``sklearn.discriminant_analysis``'s ``shrinkage="auto"`` does, without its overhead.
    """
    Xc = X - X.mean(axis=0)
    scale = Xc.std(axis=0)
    scale[scale == 0.0] = 1.0
    Xc = Xc / scale
    n, p = Xc.shape
    emp = Xc.T @ Xc / n
    if p == 1:
        return np.asarray(emp * scale[:, None] * scale[None, :])
    X2 = Xc**2
    trace = X2.sum(axis=0) / n
    mu = float(trace.sum()) / p
    beta_ = float((X2.T @ X2).sum())
    delta_ = float((emp**2).sum())
    beta = (beta_ / n - delta_) / (p * n)
    delta = (delta_ - 2.0 * mu * float(trace.sum()) + p * mu**2) / p
    beta = min(beta, delta)
    shrink = 0.0 if beta == 0 else beta / delta
    cov = (1.0 - shrink) * emp
    cov.flat[:: p + 1] += shrink * mu
    return np.asarray(cov * scale[:, None] * scale[None, :])


def lda_scalings(Z: FloatArray, y: IntArray, k: int) -> FloatArray:
    """Discriminant directions (p, p), as columns, best first, of ``Z`` (n, p) labelled
    ``y`` (n,) in 0..k−1.

    The eigen solver of ``LinearDiscriminantAnalysis(solver="eigen",
    shrinkage="auto")``: the within-class scatter is the class-prior-weighted sum of
    the classes' Ledoit–Wolf covariances.
    """
    from scipy import linalg

    prior = np.bincount(y, minlength=k) / len(y)
    Sw = sum(prior[c] * shrunk_cov(Z[y == c]) for c in range(k) if prior[c] > 0)
    Sb = shrunk_cov(Z) - Sw
    evals, evecs = linalg.eigh(Sb, Sw)
    return np.asarray(evecs[:, np.argsort(evals)[::-1]], dtype=np.float64)


def pca_basis(
    X: FloatArray, n_components: int, random_state: int
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """A PCA of the rows of ``X`` (n, d) with at most ``n_components`` components.

    Returns
    -------
    proj : (d, q)
        Projection; the scores of ``X`` are ``X @ proj + offset``.
    offset : (q,)
    var : (q,)
        Variance of each score (floored at 1e-12). With fewer than two rows:
        ``proj`` zeros (d, 1), ``offset`` zeros, ``var`` ones.
    """
    from sklearn.decomposition import PCA

    n, d = X.shape
    if n < 2:
        return np.zeros((d, 1)), np.zeros(1), np.ones(1)
    q = max(1, min(n_components, n - 1, d))
    pca = PCA(n_components=q, svd_solver="randomized", random_state=random_state)
    pca.fit(X)
    comps = np.asarray(pca.components_, dtype=np.float64)
    offset = -np.asarray(pca.mean_, dtype=np.float64) @ comps.T
    pvar = np.maximum(np.asarray(pca.explained_variance_, dtype=np.float64), 1e-12)
    return comps.T, offset, pvar
