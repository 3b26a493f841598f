"""The protocol every DBMM member follows, and the temperature-scaled posterior.

A member is an immutable object: its hyperparameters and, once fitted, its state (the
arrays inference needs and its softmax ``temperature``). :meth:`DbmmMember.fit`,
:meth:`~DbmmMember.update`, :meth:`~DbmmMember.reorder`,
:meth:`~DbmmMember.with_temperature` and :meth:`~DbmmMember.from_arrays` return new
members; nothing is changed in place, so a classifier can keep its previous members
while it fits new ones.

The members of a :class:`~models.recognition.classifier.MovementClassifier` are
listed by its :meth:`~models.recognition.classifier.MovementClassifier.build_members`
(SVM, NB and, when on, Moving Pose); a new kind of member is one class following
:class:`DbmmMember` added to that list.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Protocol, Self

import numpy as np
from numpy.typing import NDArray

from models.body import FloatArray
from models.recognition.linalg import softmax
from models.recognition.types import Arrays, Change, FitData, IntArray, Observations


class DbmmMember(Protocol):
    """One member of the DBMM: scores every class for each DBMM step of a window.

    Attributes
    ----------
    name : str
        Its name: the key of :meth:`MovementClassifier.member_proba` and the prefix of
        its arrays in :meth:`MovementClassifier.to_arrays`.
    uses_features : bool
        Whether it scores the window features (``Observations.features``).
    uses_frames : bool
        Whether it needs per-frame descriptors (of the training windows, kept by the
        training set, and of a window to classify).
    temperature_range : (float, float)
        Bounds of its held-out temperature search.
    coarse_temperature : bool
        Search a log grid first (scores whose scale is unknown in advance).
    temperature : float
        Softmax temperature of its scores (1 until calibrated).
    """

    @property
    def name(self) -> str: ...

    @property
    def uses_features(self) -> bool: ...

    @property
    def uses_frames(self) -> bool: ...

    @property
    def temperature_range(self) -> tuple[float, float]: ...

    @property
    def coarse_temperature(self) -> bool: ...

    @property
    def temperature(self) -> float: ...

    def fit(self, data: FitData) -> Self:
        """A member fitted on ``data`` from scratch (temperature 1)."""
        ...

    def update(self, data: FitData, change: Change) -> Self:
        """A member refitted on ``data`` after classes were added, grown or removed
        (``change``), reusing this fitted member's state where the change cannot
        affect it; keeps the temperature."""
        ...

    def reorder(self, order: IntArray) -> Self:
        """The same member with its classes reordered: new class j is old class
        ``order[j]`` (after a rename)."""
        ...

    def with_temperature(self, temperature: float) -> Self:
        """The same member with another softmax temperature."""
        ...

    def scores(self, obs: Observations) -> FloatArray:
        """Scores (n, S, K) of each class at each step of each window (higher: more
        likely; ``-inf`` for a class the member cannot score)."""
        ...

    def to_arrays(self) -> Arrays:
        """The fitted state as plain arrays (keys without the member's prefix)."""
        ...

    def from_arrays(self, arrays: Mapping[str, NDArray[np.generic]]) -> Self:
        """This member with the fitted state of :meth:`to_arrays` (KeyError when an
        array is missing)."""
        ...


def member_proba(member: DbmmMember, obs: Observations) -> FloatArray:
    """The member's posterior (n, S, K): softmax of its scores times its temperature."""
    return softmax(member.scores(obs) * member.temperature)


def scalar(arrays: Mapping[str, NDArray[np.generic]], key: str) -> float:
    """The float stored as a one-value array under ``key``."""
    return float(np.asarray(arrays[key]).ravel()[0])


def as_float(arrays: Mapping[str, NDArray[np.generic]], key: str) -> FloatArray:
    return np.asarray(arrays[key], dtype=np.float64)


def as_int(arrays: Mapping[str, NDArray[np.generic]], key: str) -> IntArray:
    return np.asarray(arrays[key], dtype=np.int64)
