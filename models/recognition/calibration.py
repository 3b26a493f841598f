"""Held-out calibration: the cross-validation folds over source groups, the held-out
scores of every member, and the temperature of each member's softmax.

Every training source is scored by models fitted without its group (with ``groups`` =
the participant, as a new person's window would be); augmented variants always stay
with their source. The temperatures, the DBMM weights and the unknown rule are fitted
on these held-out scores. A member's posterior is the softmax of its scores times a
temperature fitted by maximum likelihood on them (temperature scaling, Guo et al.
2017): calibrated probabilities from one fit, where ``SVC(probability=True)`` would
refit five Platt models.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from models.body import FloatArray
from models.recognition.linalg import softmax
from models.recognition.types import BoolArray, IntArray

#: Probabilities are floored at this before taking logarithms.
EPS = 1e-12


def held_out_folds(
    y: IntArray, group: IntArray, is_source: BoolArray, cv_folds: int, random_state: int
) -> list[tuple[IntArray, IntArray]]:
    """Folds over source groups.

    Parameters
    ----------
    y, group, is_source : (n,)
        Class index, group and source flag of every training row.
    cv_folds : int
        Most folds; fewer when the best-populated class has fewer groups (none when
        that is under 2).

    Returns
    -------
    list of (train, held)
        Training rows of the fold (every row of the other groups) and its held-out
        rows (the sources of its groups).
    """
    from sklearn.model_selection import StratifiedGroupKFold

    src = np.flatnonzero(is_source)
    n_groups = len(np.unique(group))
    # sklearn refuses more folds than the best-populated class has groups (e.g. every
    # movement taught from one demonstration): then fewer folds, or none
    per_class = max(len(np.unique(group[src][y[src] == c])) for c in np.unique(y[src]))
    n_splits = min(cv_folds, n_groups, per_class)
    if n_splits < 2:
        return []
    cv = StratifiedGroupKFold(n_splits=n_splits, shuffle=True, random_state=random_state)
    folds = []
    for _, test_src in cv.split(src, y[src], group[src]):
        test_groups = np.unique(group[src[test_src]])
        test = np.isin(group, test_groups)
        folds.append((np.flatnonzero(~test), np.flatnonzero(test & is_source)))
    return folds


@dataclass(frozen=True, eq=False)
class HeldOut:
    """Held-out scores of the training sources.

    Attributes
    ----------
    scores : list of (n, K)
        Full-window scores of each member (``-inf`` for a class its fold lacked).
    density : (n,)
        Largest NB class-conditional log-density of each source.
    y : (n,)
        Class index of each source.
    rows : (n,)
        Its training row.
    train_rows : list of n arrays
        The training rows of the fold that scored it.
    """

    scores: list[FloatArray]
    density: FloatArray
    y: IntArray
    rows: IntArray
    train_rows: list[IntArray]


#: Scores a fold: (training rows, held-out rows, class indices present in the fold's
#: training rows) → (each member's scores (m, len(present)), NB log-density (m, len(present))).
FoldScorer = Callable[[IntArray, IntArray, IntArray], tuple[list[FloatArray], FloatArray]]


def held_out(
    folds: Sequence[tuple[IntArray, IntArray]], y: IntArray, k: int, score_fold: FoldScorer
) -> HeldOut | None:
    """Score every fold's held-out sources of the classes its training rows have with
    ``score_fold``; None when no fold has two classes and a held-out source."""
    parts: list[list[FloatArray]] = []
    dens_parts: list[FloatArray] = []
    y_parts: list[IntArray] = []
    held_parts: list[IntArray] = []
    train_parts: list[IntArray] = []
    for train, held in folds:
        present = np.unique(y[train])
        if len(present) < 2:
            continue
        test = held[np.isin(y[held], present)]
        if test.size == 0:
            continue
        member_scores, density = score_fold(train, test, present)
        fold = []
        for s in member_scores:
            full = np.full((len(test), k), -np.inf)
            full[:, present] = s
            fold.append(full)
        parts.append(fold)
        dens = np.full((len(test), k), -np.inf)
        dens[:, present] = density
        dens_parts.append(dens.max(axis=1))
        y_parts.append(y[test])
        held_parts.append(test)
        train_parts += [train] * len(test)
    if not y_parts:
        return None
    n_members = len(parts[0])
    return HeldOut(
        scores=[np.vstack([p[i] for p in parts]) for i in range(n_members)],
        density=np.concatenate(dens_parts),
        y=np.concatenate(y_parts),
        rows=np.concatenate(held_parts),
        train_rows=train_parts,
    )


def temperature_nll(scores: FloatArray, y: IntArray) -> Callable[[float], float]:
    """The mean negative log-likelihood of the true classes ``y`` (n,) under
    softmax(t · ``scores``) (n, K), as a function of the temperature t."""
    rows = np.arange(len(y))

    def f(t: float) -> float:
        p = softmax(np.where(np.isfinite(scores), scores * t, -np.inf))
        return float(-np.log(np.maximum(p[rows, y], EPS)).mean())

    return f


def fit_temperature(
    scores: FloatArray, y: IntArray, bounds: tuple[float, float], coarse: bool
) -> float:
    """The temperature minimising :func:`temperature_nll` within ``bounds``, by a
    bounded scalar search; with ``coarse``, between the neighbours of the best of 41
    log-spaced values first."""
    from scipy.optimize import minimize_scalar

    f = temperature_nll(scores, y)
    lo, hi = bounds
    if coarse:
        grid = np.exp(np.linspace(np.log(lo), np.log(hi), 41))
        best = int(np.argmin([f(float(t)) for t in grid]))
        lo, hi = float(grid[max(best - 1, 0)]), float(grid[min(best + 1, len(grid) - 1)])
    return float(minimize_scalar(f, bounds=(lo, hi), method="bounded").x)


def calibrated_proba(scores: FloatArray, temperature: float) -> FloatArray:
    """softmax(temperature · ``scores``) (n, K), ``-inf`` scores staying at 0."""
    return softmax(np.where(np.isfinite(scores), scores * temperature, -np.inf))
