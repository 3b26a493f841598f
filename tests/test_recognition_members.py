"""A member of another kind joins the DBMM by following the ``DbmmMember`` protocol and
being listed in ``build_members``: it is fitted, calibrated, mixed in, updated by
add/remove/rename, persisted and restored like the built-in members."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import ClassVar

import numpy as np
import pytest
from numpy.typing import NDArray

from models.features import moving_pose_size, subwindow_slices
from models.recognition import (
    Change,
    DbmmMember,
    FitData,
    MovementClassifier,
    Observations,
)
from tests.test_features import synthetic_window
from tests.test_recognize import _data

MOVES = ("wave_right", "raise_both", "clap", "t_pose")


@dataclass(frozen=True, eq=False)
class CentroidMember:
    """A toy member on per-frame descriptors: each class's mean frame; a step scores
    minus the squared distance of its mean frame to it."""

    centres: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, moving_pose_size())))
    temperature: float = 1.0

    name: ClassVar[str] = "centroid"
    uses_features: ClassVar[bool] = False
    uses_frames: ClassVar[bool] = True
    temperature_range: ClassVar[tuple[float, float]] = (1e-6, 1e2)
    coarse_temperature: ClassVar[bool] = True

    def fit(self, data: FitData) -> CentroidMember:
        return self.update(data, Change({}, np.empty((0, data.features.shape[1]))))

    def update(self, data: FitData, change: Change) -> CentroidMember:
        centres = np.stack(
            [data.frames[data.frame_class == c].mean(axis=0) for c in range(data.k)]
        )
        return dataclasses.replace(self, centres=centres)

    def reorder(self, order: NDArray[np.int64]) -> CentroidMember:
        return dataclasses.replace(self, centres=self.centres[order])

    def with_temperature(self, temperature: float) -> CentroidMember:
        return dataclasses.replace(self, temperature=float(temperature))

    def scores(self, obs: Observations) -> NDArray[np.float64]:
        out = []
        for D in obs.frames:
            steps = subwindow_slices(len(D), obs.n_sub, obs.fraction)
            means = np.stack([D[sl].mean(axis=0) for sl in steps])
            out.append(-((means[:, None, :] - self.centres[None]) ** 2).sum(axis=-1))
        return np.stack(out)

    def to_arrays(self) -> dict[str, NDArray[np.generic]]:
        return {"centres": self.centres.copy(), "temperature": np.array([self.temperature])}

    def from_arrays(self, arrays: Mapping[str, NDArray[np.generic]]) -> CentroidMember:
        return dataclasses.replace(
            self,
            centres=np.asarray(arrays["centres"], dtype=np.float64),
            temperature=float(np.asarray(arrays["temperature"])[0]),
        )


class WithCentroid(MovementClassifier):
    """The default members and the toy one."""

    def build_members(self) -> list[DbmmMember]:
        return [*super().build_members(), CentroidMember()]


def test_a_fourth_kind_of_member_joins_the_mixture(tmp_path: Path) -> None:
    member: DbmmMember = CentroidMember()  # the protocol is satisfied (mypy checks it)
    assert member.name == "centroid"
    windows, labels = _data(MOVES, 4, seed=1)
    probe, truth = _data(MOVES, 2, seed=2)
    clf = WithCentroid("dbmm", random_state=0, n_augment=1, cv_folds=2, moving_pose=True)
    clf.fit(windows, labels)
    assert clf.weights_.shape == (4,) and np.isclose(clf.weights_.sum(), 1.0)
    own = clf.member_proba(probe, "centroid")
    assert own.shape == (len(probe), len(MOVES)) and np.allclose(own.sum(axis=1), 1.0)
    state = clf._fitted()
    assert [m.name for m in state.members] == ["svm", "nb", "moving_pose", "centroid"]
    assert state.members[-1].temperature != 1.0  # calibrated on the held-out folds
    best = [clf.classes_[i] for i in clf.predict_proba(probe).argmax(axis=1)]
    assert np.mean(np.array(best) == np.array(truth)) >= 0.9
    # persisted with the others and restored by the same class
    clf.save(tmp_path / "clf.npz")
    back = WithCentroid.load(tmp_path / "clf.npz")
    assert np.array_equal(back.predict_proba(probe), clf.predict_proba(probe))
    assert np.array_equal(back.member_proba(probe, "centroid"), own)
    with pytest.raises(ValueError, match=r"centroid\.centres"):
        WithCentroid.from_arrays(
            {k: v for k, v in clf.to_arrays().items() if k != "centroid.centres"}
        )
    # a plain classifier refuses the arrays: one weight per member
    with pytest.raises(ValueError, match=r"dbmm\.weights"):
        MovementClassifier.from_arrays(clf.to_arrays())
    # incremental changes reach it
    rng = np.random.default_rng(5)
    clf.add_class("circle_right", [synthetic_window("circle_right", rng) for _ in range(3)])
    later = [synthetic_window("circle_right", rng) for _ in range(4)]
    assert clf.member_proba(later, "centroid").shape == (4, len(MOVES) + 1)
    clf.rename_class("circle_right", "a_circle")
    assert clf.classes_[0] == "a_circle"
    assert sum(p == "a_circle" for p in clf.predict(later)) >= 3
    clf.remove_class("a_circle")
    assert clf.member_proba(probe, "centroid").shape == (len(probe), len(MOVES))
    with pytest.raises(ValueError, match="member must be one of"):
        clf.member_proba(probe, "minirocket")
