"""The three-way answer to "do you know this movement?" and its calibrated confidence.

A recogniser describes each window by a few *decision features* (how sure its best
class is, how novel the window looks, how much of it looks like movements it knows are
not its own: :func:`models.recognition.answer.decision_features`);
:class:`DecisionRule` turns them into an answer:

- ``known`` — say the name and show it — when ``P(right)`` ≥ ``known_at``;
- ``ask`` — "Is it …?" — when ``ask_at`` ≤ ``P(right)`` < ``known_at``;
- ``unknown`` — ask to be taught — otherwise;

where ``P(right)`` is the probability that the best class is the movement performed, from
a logistic regression on the features, and the answer's *confidence* is the probability
that the answer is right: ``P(right)`` for ``known`` and ``ask``, ``1 − P(mine)`` for
``unknown`` (``P(mine)``: that the movement is one of the recogniser's, a second
logistic regression).

:meth:`DecisionRule.fit` learns both regressions from labelled windows (which should be
real people's, held out from the recogniser's training: its own training windows are
too easy) and chooses the two thresholds as the loosest that keep, on those windows,
the share of *other* movements accepted (asked about or named) at most
``max_accept_other`` and the share named wrongly — another movement's name asserted —
at most ``max_wrong_name``.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Final, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]
Decision = Literal["known", "ask", "unknown"]

#: Regularisation of the logistic regressions (sklearn's C).
DEFAULT_C: Final[float] = 1.0


def _sigmoid(z: FloatArray) -> FloatArray:
    return np.asarray(1.0 / (1.0 + np.exp(-np.clip(z, -40.0, 40.0))))


@dataclass(frozen=True)
class DecisionRule:
    """Logistic regressions ``P(right | f)`` and ``P(mine | f)`` on standardised
    decision features ``f`` (``mean``, ``scale``: their standardisation), and the
    thresholds ``known_at`` ≥ ``ask_at`` on ``P(right)``. ``names``: what each feature
    is (checked against the recogniser's when the rule is loaded)."""

    names: tuple[str, ...]
    mean: FloatArray
    scale: FloatArray
    coef_right: FloatArray
    intercept_right: float
    coef_mine: FloatArray
    intercept_mine: float
    known_at: float
    ask_at: float

    def __post_init__(self) -> None:
        d = len(self.names)
        for name in ("mean", "scale", "coef_right", "coef_mine"):
            arr = np.asarray(getattr(self, name), dtype=np.float64)
            if arr.shape != (d,) or not np.isfinite(arr).all():
                raise ValueError(f"{name} must be {d} finite numbers, got shape {arr.shape}")
            object.__setattr__(self, name, arr)
        if not (np.asarray(self.scale) > 0).all():
            raise ValueError("scale must be positive")
        if not 0.0 <= self.ask_at <= self.known_at <= 1.0:
            raise ValueError(
                f"thresholds must satisfy 0 <= ask_at <= known_at <= 1, got ask_at "
                f"{self.ask_at}, known_at {self.known_at}"
            )

    # ------------------------------------------------------------------ use

    def _z(self, features: FloatArray) -> FloatArray:
        f = np.asarray(features, dtype=np.float64)
        if f.ndim == 1:
            f = f[None]
        if f.ndim != 2 or f.shape[1] != len(self.names):
            raise ValueError(
                f"features must have shape (n, {len(self.names)}) ({', '.join(self.names)}), "
                f"got {np.shape(features)}"
            )
        f = np.nan_to_num(f, nan=0.0, posinf=50.0, neginf=-50.0)
        return np.asarray((f - self.mean) / self.scale)

    def p_right(self, features: FloatArray) -> FloatArray:
        """(n,) probability that the best class is the movement performed."""
        return _sigmoid(self._z(features) @ self.coef_right + self.intercept_right)

    def p_mine(self, features: FloatArray) -> FloatArray:
        """(n,) probability that the movement is one of the recogniser's."""
        return _sigmoid(self._z(features) @ self.coef_mine + self.intercept_mine)

    def decide(self, features: FloatArray) -> list[tuple[Decision, float]]:
        """The answer and its confidence for each row of ``features`` (n, d)."""
        pr = self.p_right(features)
        pm = np.maximum(self.p_mine(features), pr)  # right implies mine
        out: list[tuple[Decision, float]] = []
        for r, m in zip(pr, pm, strict=True):
            if r >= self.known_at:
                out.append(("known", float(r)))
            elif r >= self.ask_at:
                out.append(("ask", float(r)))
            else:
                out.append(("unknown", float(1.0 - m)))
        return out

    # ------------------------------------------------------------------ fitting

    @classmethod
    def fit(
        cls,
        features: ArrayLike,
        right: ArrayLike,
        mine: ArrayLike,
        names: Sequence[str],
        *,
        groups: ArrayLike | None = None,
        max_accept_other: float = 0.05,
        max_wrong_name: float = 0.02,
        C: float = DEFAULT_C,
    ) -> DecisionRule:
        """Fit on windows described by ``features`` (n, d): ``right`` whether each
        window's best class was the movement performed, ``mine`` whether that movement
        is one of the recogniser's. The thresholds are chosen on cross-validated
        probabilities (folds by ``groups``, e.g. the participant, when given), so that
        they hold on people the regressions did not see."""
        from sklearn.linear_model import LogisticRegression
        from sklearn.model_selection import GroupKFold, StratifiedKFold

        F = np.asarray(features, dtype=np.float64)
        r = np.asarray(right, dtype=bool)
        m = np.asarray(mine, dtype=bool)
        n = len(F)
        if F.ndim != 2 or F.shape[1] != len(names) or r.shape != (n,) or m.shape != (n,):
            raise ValueError(
                f"features must be (n, {len(names)}) with one right/mine flag per row, got "
                f"{F.shape}, {r.shape}, {m.shape}"
            )
        if (r & ~m).any():
            raise ValueError(
                "right must imply mine (a right best class is one of the recogniser's)"
            )
        if r.all() or not r.any() or m.all():
            raise ValueError("need windows whose best class is right, wrong, and other movements")
        F = np.nan_to_num(F, nan=0.0, posinf=50.0, neginf=-50.0)
        mean = F.mean(axis=0)
        scale = np.maximum(F.std(axis=0), 1e-9)
        Z = (F - mean) / scale

        def lr(y: NDArray[np.bool_], rows: NDArray[np.intp] | slice = slice(None)) -> Any:
            return LogisticRegression(C=C, max_iter=5000).fit(Z[rows], y[rows])

        # cross-validated P(right) for the thresholds
        if groups is not None:
            g = np.asarray([str(x) for x in np.asarray(groups).ravel()])
            n_splits = min(5, len(np.unique(g)))
            splits = list(GroupKFold(n_splits=n_splits).split(Z, r, g)) if n_splits >= 2 else []
        else:
            n_splits = min(5, int(r.sum()), int((~r).sum()))
            cv = StratifiedKFold(n_splits=max(n_splits, 2), shuffle=True, random_state=0)
            splits = list(cv.split(Z, r)) if n_splits >= 2 else []
        held = np.full(n, np.nan)
        for train, test in splits:
            if r[train].all() or not r[train].any():
                continue
            held[test] = lr(r, train).predict_proba(Z[test])[:, 1]
        full_r, full_m = lr(r), lr(m)
        if np.isnan(held).any():
            held[np.isnan(held)] = full_r.predict_proba(Z[np.isnan(held)])[:, 1]
        ask_at, known_at = choose_thresholds(held, r, m, max_accept_other, max_wrong_name)
        return cls(
            names=tuple(names),
            mean=mean,
            scale=scale,
            coef_right=np.asarray(full_r.coef_[0], dtype=np.float64),
            intercept_right=float(full_r.intercept_[0]),
            coef_mine=np.asarray(full_m.coef_[0], dtype=np.float64),
            intercept_mine=float(full_m.intercept_[0]),
            known_at=known_at,
            ask_at=ask_at,
        )

    # ------------------------------------------------------------------ persistence

    def to_json(self) -> str:
        """The rule as JSON text (numbers only)."""
        return json.dumps(
            {
                "names": list(self.names),
                "mean": self.mean.tolist(),
                "scale": self.scale.tolist(),
                "coef_right": self.coef_right.tolist(),
                "intercept_right": self.intercept_right,
                "coef_mine": self.coef_mine.tolist(),
                "intercept_mine": self.intercept_mine,
                "known_at": self.known_at,
                "ask_at": self.ask_at,
            },
            indent=1,
        )

    @classmethod
    def from_json(cls, text: str) -> DecisionRule:
        """A rule written by :meth:`to_json` (ValueError naming what is wrong)."""
        try:
            d = json.loads(text)
            return cls(
                names=tuple(str(x) for x in d["names"]),
                mean=np.asarray(d["mean"], dtype=np.float64),
                scale=np.asarray(d["scale"], dtype=np.float64),
                coef_right=np.asarray(d["coef_right"], dtype=np.float64),
                intercept_right=float(d["intercept_right"]),
                coef_mine=np.asarray(d["coef_mine"], dtype=np.float64),
                intercept_mine=float(d["intercept_mine"]),
                known_at=float(d["known_at"]),
                ask_at=float(d["ask_at"]),
            )
        except (json.JSONDecodeError, KeyError, TypeError) as err:
            raise ValueError(
                f"decision rule: not a rule written by DecisionRule.to_json ({err})"
            ) from err


def choose_thresholds(
    p_right: FloatArray,
    right: NDArray[np.bool_],
    mine: NDArray[np.bool_],
    max_accept_other: float,
    max_wrong_name: float,
) -> tuple[float, float]:
    """(ask_at, known_at): the lowest thresholds on ``p_right`` that accept (ask or
    name) at most ``max_accept_other`` of the other movements' windows (``~mine``), and
    name wrongly (known, best class wrong) at most ``max_wrong_name`` of all windows of
    either kind."""
    p = np.asarray(p_right, dtype=np.float64)
    other = ~np.asarray(mine, dtype=bool)
    wrong = ~np.asarray(right, dtype=bool)
    cands = np.unique(np.concatenate([p, [0.0, 1.0]]))

    def ok_ask(t: float) -> bool:
        return not other.any() or float((p[other] >= t).mean()) <= max_accept_other

    def ok_known(t: float) -> bool:
        named = p >= t
        wrong_mine = float((named & wrong & ~other).sum()) / max(int((~other).sum()), 1)
        wrong_other = float((named & other).mean()) if other.any() else 0.0
        return wrong_mine <= max_wrong_name and wrong_other <= max_wrong_name

    ask_at = next((float(t) for t in cands if ok_ask(float(t))), 1.0)
    known_at = next((float(t) for t in cands if t >= ask_at and ok_known(float(t))), 1.0)
    # a threshold just above the last value it has to exclude, not on a sample
    return _between(p, ask_at), _between(p, known_at)


def _between(p: FloatArray, t: float) -> float:
    """``t`` moved down to halfway between it and the largest value below it (so that a
    window with exactly the excluded value stays excluded by a margin)."""
    below = p[p < t]
    if below.size == 0 or t >= 1.0:
        return float(t)
    return float(0.5 * (t + below.max()))
