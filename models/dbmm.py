"""Dynamic Bayesian Mixture Model (DBMM) fusion of classifier posteriors.

The DBMM of Faria, Premebida and Nunes (IEEE RO-MAN 2014; Vieira et al. 2015; fact
sheet ``shared/design/dbmm_facts.md``) combines N base classifiers' class posteriors
into one, weighting each classifier by its confidence, and carries the result over
time as the prior of the next step::

    P(C_t = k | A_1..t) = β_t · P(C_t = k | C_t-1) · Σ_i w_i · P_i(C = k | A_t)
    P(C_t | C_t-1)      = the previous DBMM posterior (uniform 1/K at t = 0)
    β_t                 = normalisation over k

    H_i = − Σ_k P_i(k) log P_i(k)
    w_i = (1 − H_i / Σ_j H_j) / Σ_l (1 − H_l / Σ_j H_j)       (entropy weights)

What this module does, and where it departs from the published form:

- **Static weights** (:func:`entropy_weights` of :func:`mean_entropy`) come from each
  classifier's *held-out* (cross-validated) posteriors on the training data — the papers
  use the training posteriors, which are over-confident; the reference code hard-codes
  NB 0.7 / SVM 0.3 and its deployed file drops the "1 −" (inverting the weights).
- **Dynamic update** (the reference code's ``weight_update``): at every step the
  weights are multiplied by the entropy weights of the classifiers' posteriors *at that
  step* (a memory of one step instead of the code's 15 frames, and the entropy of the
  class distribution instead of the code's entropy of the top class's posterior over
  time), then renormalised and kept in ``[w_min, 1 − w_min]`` by a clip followed by a
  renormalisation (the code clips to [0.1, 0.9] without renormalising).
- **Temporal prior with additive smoothing**: the prior of step t + 1 is
  ``(1 − α) · posterior_t + α / K`` (the additive smoothing of Premebida et al.,
  Autonomous Robots 2017) instead of the reference code's clamp at 0.65, so the final
  posterior is a proper probability that can approach 1, and a rejection threshold on
  it is not capped.
- The output is the posterior after the last step (the code averages the per-frame
  posteriors).

Here the "time steps" are successive sub-windows of one recording window (see
:mod:`models.recognition.classifier`); nothing in this module depends on that.
:class:`DbmmMixture` holds a fitted mixture (static weights and the recursion's
settings).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from models.body import FloatArray

#: Probabilities are clipped to [EPS, 1] before taking logarithms.
EPS = 1e-6


def entropy(p: FloatArray) -> FloatArray:
    """Shannon entropy (nats) of distributions along the last axis of ``p``."""
    q = np.clip(np.asarray(p, dtype=np.float64), EPS, 1.0)
    return np.asarray(-(q * np.log(q)).sum(axis=-1))


def mean_entropy(p: FloatArray) -> float:
    """Mean entropy of the rows of a posterior matrix (n, K)."""
    arr = np.asarray(p, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[0] == 0:
        raise ValueError(f"p must have shape (n, K) with n >= 1, got {arr.shape}")
    return float(entropy(arr).mean())


def entropy_weights(h: FloatArray) -> FloatArray:
    """Published DBMM weights (N,) from the classifiers' entropies ``h`` (N,):
    ``w_i = (1 − H_i/ΣH) / Σ_l (1 − H_l/ΣH)``. The lower a classifier's entropy, the
    larger its weight. One classifier, or all entropies zero: uniform weights."""
    h = np.asarray(h, dtype=np.float64)
    if h.ndim != 1 or h.size == 0 or (h < 0).any():
        raise ValueError(f"h must be a non-negative vector (N,), got {h!r}")
    total = h.sum()
    if h.size == 1 or total <= 0.0:
        return np.full(h.size, 1.0 / h.size)
    raw = 1.0 - h / total
    return np.asarray(raw / raw.sum())


def _bounded(w: FloatArray, w_min: float) -> FloatArray:
    w = w / w.sum()
    if w.size < 2 or w_min <= 0.0:
        return w
    for _ in range(3):  # clip then renormalise; converges in one or two passes
        w = np.clip(w, w_min, 1.0 - w_min)
        w = w / w.sum()
    return w


@dataclass(frozen=True)
class DbmmResult:
    """``posterior`` (K,) after the last step; ``trace`` (S, K) posterior after each
    step; ``weights`` (S, N) the classifier weights used at each step."""

    posterior: FloatArray
    trace: FloatArray
    weights: FloatArray


def dbmm(
    step_probs: FloatArray,
    weights: FloatArray,
    smoothing: float = 0.1,
    update: bool = True,
    w_min: float = 0.1,
) -> DbmmResult:
    """Run the DBMM recursion over S steps.

    Parameters
    ----------
    step_probs : (S, N, K)
        Posterior of each of N classifiers over K classes at each step.
    weights : (N,)
        The static weights (normalised to sum to 1).
    smoothing : float
        Additive smoothing α of the prior, in [0, 1).
    update : bool
        Dynamic weight update.
    w_min : float
        Bound of the dynamic weights (ignored for N = 1).

    Returns
    -------
    DbmmResult

    Raises
    ------
    ValueError
        Naming the argument with the wrong shape or value.
    """
    p = np.asarray(step_probs, dtype=np.float64)
    if p.ndim != 3 or 0 in p.shape:
        raise ValueError(f"step_probs must have shape (S, N, K) with S, N, K >= 1, got {p.shape}")
    w = np.asarray(weights, dtype=np.float64)
    if w.shape != (p.shape[1],) or (w < 0).any() or w.sum() <= 0:
        raise ValueError(f"weights must be non-negative with shape ({p.shape[1]},), got {w.shape}")
    if not 0.0 <= smoothing < 1.0:
        raise ValueError(f"smoothing must be in [0, 1), got {smoothing}")
    n_steps, _, k = p.shape
    w = w / w.sum()
    prior = np.full(k, 1.0 / k)
    trace = np.empty((n_steps, k))
    used = np.empty((n_steps, p.shape[1]))
    for s in range(n_steps):
        if update:
            w = _bounded(w * entropy_weights(entropy(p[s])), w_min)
        used[s] = w
        mix = w @ p[s]
        post = prior * np.clip(mix, EPS, None)
        post = post / post.sum()
        trace[s] = post
        prior = (1.0 - smoothing) * post + smoothing / k
    return DbmmResult(posterior=trace[-1].copy(), trace=trace, weights=used)


@dataclass(frozen=True, eq=False)
class DbmmMixture:
    """A DBMM of N classifiers.

    Parameters
    ----------
    weights : (N,)
        Static weights (summing to 1).
    smoothing : float
        Additive smoothing α of the temporal prior, in [0, 1).
    update : bool
        Dynamic weight update at every step.
    """

    weights: FloatArray
    smoothing: float = 0.1
    update: bool = True

    @classmethod
    def uniform(cls, n: int, smoothing: float = 0.1, update: bool = True) -> DbmmMixture:
        """Equal weights 1/n."""
        return cls(np.full(n, 1.0 / n), smoothing, update)

    def with_weights_from(self, posteriors: Sequence[FloatArray]) -> DbmmMixture:
        """The entropy weights (:func:`entropy_weights`) of the classifiers' held-out
        posteriors (each (n, K), in classifier order)."""
        h = np.array([mean_entropy(p) for p in posteriors])
        return DbmmMixture(entropy_weights(h), self.smoothing, self.update)

    def combine(self, step_probs: FloatArray) -> DbmmResult:
        """:func:`dbmm` of ``step_probs`` (S, N, K) with these weights and settings."""
        return dbmm(step_probs, self.weights, self.smoothing, self.update)

    def static(self, probs: FloatArray) -> FloatArray:
        """The static mixture (K,) of one step's posteriors ``probs`` (N, K)."""
        return np.asarray(self.weights @ probs)

    def static_batch(self, probs: Sequence[FloatArray]) -> FloatArray:
        """The static mixture (n, K) of each classifier's posteriors (n, K)."""
        return np.asarray(np.einsum("m,mnk->nk", self.weights, np.stack(probs)))
