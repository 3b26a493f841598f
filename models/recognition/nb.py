"""The Naive Bayes member: Gaussian NB on a discriminant projection of the
standardised window features.

The features (of its view) are projected on a whitened PCA basis (the shared
embedding of the feature space without a view, its own PCA with one), then by LDA
(Ledoit–Wolf shrinkage, :func:`models.recognition.linalg.lda_scalings`) to K − 1
dimensions, where NB's Gaussian, independent-feature assumptions are reasonable. Each
class's variances are shrunk toward the pooled within-class variance (``pooling``).
Scores are the class log-likelihoods with the class log-priors; the classifier turns
them into probabilities with a held-out temperature. The log-density without the
priors is the unknown rule's *density* test.
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np
from numpy.typing import NDArray

from models.body import FloatArray
from models.recognition.extract import view_mask
from models.recognition.linalg import lda_scalings, pca_basis
from models.recognition.members import as_float, scalar
from models.recognition.types import Arrays, Change, FitData, IntArray, Observations


def _empty() -> FloatArray:
    return np.zeros(0)


@dataclass(frozen=True, eq=False)
class NaiveBayesMember:
    """Gaussian Naive Bayes in a discriminant space.

    Parameters
    ----------
    pooling : float
        Weight in [0, 1] of the pooled within-class variance in each class's variances.
    view : tuple of str or None
        Feature blocks it sees (None: all; then the shared PCA embedding is its basis).
    n_components : int
        Size of its own PCA (with a view).
    random_state : int

    Attributes
    ----------
    pca_proj : (D, q)
        Its PCA basis (standardised features → scores), zero outside its view.
    pca_offset, pca_var : (q,)
        Offset and variance of each score (the whitening).
    proj : (D, m)
        Standardised features → discriminant space (m ≤ K − 1).
    offset : (m,)
    theta, var : (K, m)
        Class means and variances there.
    logprior : (K,)
        Log of each class's share of the training rows.
    temperature : float
    """

    pooling: float = 0.8
    view: tuple[str, ...] | None = None
    n_components: int = 128
    random_state: int = 0
    pca_proj: FloatArray = field(default_factory=lambda: np.zeros((0, 0)))
    pca_offset: FloatArray = field(default_factory=_empty)
    pca_var: FloatArray = field(default_factory=_empty)
    proj: FloatArray = field(default_factory=lambda: np.zeros((0, 0)))
    offset: FloatArray = field(default_factory=_empty)
    theta: FloatArray = field(default_factory=lambda: np.zeros((0, 0)))
    var: FloatArray = field(default_factory=lambda: np.zeros((0, 0)))
    logprior: FloatArray = field(default_factory=_empty)
    temperature: float = 1.0

    name: ClassVar[str] = "nb"
    uses_features: ClassVar[bool] = True
    uses_frames: ClassVar[bool] = False
    temperature_range: ClassVar[tuple[float, float]] = (1e-4, 10.0)
    coarse_temperature: ClassVar[bool] = False

    def fit(self, data: FitData) -> NaiveBayesMember:
        mask = view_mask(self.view)
        if mask is None:
            space = data.space
            basis = (space.emb_proj, space.emb_offset, space.pca_var)
        else:
            pproj, poff, pvar = pca_basis(
                data.features * mask, self.n_components, self.random_state
            )
            basis = (pproj * mask[:, None], poff, pvar)  # exactly blind outside the view
        return self._fit_on(data, *basis).with_temperature(1.0)

    def update(self, data: FitData, change: Change) -> NaiveBayesMember:
        """Refit the discriminant projection and the Gaussians on the kept PCA basis."""
        return self._fit_on(data, self.pca_proj, self.pca_offset, self.pca_var)

    def _fit_on(
        self, data: FitData, pproj: FloatArray, poff: FloatArray, pvar: FloatArray
    ) -> NaiveBayesMember:
        Xs, y, k = data.features, data.y, data.k
        n = len(Xs)
        # without a view the basis is the space's embedding, already computed
        scores = data.embedding if self.view is None else Xs @ pproj + poff
        Z = scores / np.sqrt(pvar)
        if k >= 2 and n > k:
            scal = lda_scalings(Z, y, k)[:, : min(k - 1, Z.shape[1])]
        else:
            scal = np.eye(Z.shape[1])
        proj = (pproj / np.sqrt(pvar)) @ scal
        offset = (poff / np.sqrt(pvar)) @ scal
        U = Z @ scal
        theta = np.stack([U[y == c].mean(axis=0) for c in range(k)])
        var = np.stack([U[y == c].var(axis=0) for c in range(k)])
        # each class's variances shrunk toward the pooled within-class variance
        pooled = ((U - theta[y]) ** 2).mean(axis=0)
        var = (1.0 - self.pooling) * var + self.pooling * pooled[None]
        var = var + 1e-9 * max(float(U.var(axis=0).max()), 1e-12)  # GaussianNB's var_smoothing
        prior = np.bincount(y, minlength=k) / n
        return dataclasses.replace(
            self,
            pca_proj=pproj,
            pca_offset=poff,
            pca_var=pvar,
            proj=proj,
            offset=offset,
            theta=theta,
            var=var,
            logprior=np.log(prior),
        )

    # ------------------------------------------------------------------ inference

    def loglik(self, Xs: FloatArray) -> FloatArray:
        """Log-likelihood plus log-prior (n, K) of standardised rows ``Xs`` (n, D)."""
        U = Xs @ self.proj + self.offset
        log_norm, inv_var = self._gauss
        diff = U[:, None, :] - self.theta[None]
        ll = log_norm[None] - 0.5 * (diff**2 * inv_var[None]).sum(-1)
        return np.asarray(ll + self.logprior)

    @functools.cached_property
    def _gauss(self) -> tuple[FloatArray, FloatArray]:
        """The Gaussians' log normalisers (K,) and inverse variances (K, q), once."""
        return -0.5 * np.log(2 * np.pi * self.var).sum(-1), 1.0 / self.var

    def log_density(self, Xs: FloatArray) -> FloatArray:
        """Class-conditional log-density log p(x | class) (n, K) of standardised rows
        ``Xs`` (n, D), without the priors."""
        return np.asarray(self.loglik(Xs) - self.logprior)

    def scores(self, obs: Observations) -> FloatArray:
        n, s, d = obs.features.shape
        return self.loglik(obs.features.reshape(n * s, d)).reshape(n, s, -1)

    def reorder(self, order: IntArray) -> NaiveBayesMember:
        return dataclasses.replace(
            self, theta=self.theta[order], var=self.var[order], logprior=self.logprior[order]
        )

    def with_temperature(self, temperature: float) -> NaiveBayesMember:
        return dataclasses.replace(self, temperature=float(temperature))

    # ------------------------------------------------------------------ persistence

    _ARRAYS: ClassVar[tuple[str, ...]] = (
        "pca_proj",
        "pca_offset",
        "pca_var",
        "proj",
        "offset",
        "theta",
        "var",
        "logprior",
    )

    def to_arrays(self) -> Arrays:
        out: Arrays = {k: np.asarray(getattr(self, k)).copy() for k in self._ARRAYS}
        out["temperature"] = np.array([self.temperature])
        return out

    def from_arrays(self, arrays: Mapping[str, NDArray[np.generic]]) -> NaiveBayesMember:
        fields = {k: as_float(arrays, k) for k in self._ARRAYS}
        return dataclasses.replace(self, **fields, temperature=scalar(arrays, "temperature"))  # type: ignore[arg-type]
