"""What the recogniser computes from one window: its feature rows and per-frame
descriptors, with the window's frame rate and normalisation settings."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Final

from models.body import FloatArray
from models.features import (
    feature_blocks,
    feature_size,
    moving_pose,
    moving_pose_of,
    normalise_window,
    subwindow_features_of,
    window_features,
)

#: Rate (per second) at which a window's Moving Pose descriptors are scored.
SCORE_RATE_HZ: Final[float] = 15.0


@dataclass(frozen=True)
class Extractor:
    """Feature rows and per-frame descriptors of windows (T, 15, 3).

    Parameters
    ----------
    rate_hz : float
        Frame rate of the windows (speeds are per second).
    facing : bool
        Normalise the body's facing (:func:`models.features.normalise_window`).
    proportions : bool
        Standard bone lengths (:func:`models.features.standard_proportions`).
    """

    rate_hz: float = 30.0
    facing: bool = True
    proportions: bool = False

    def features(self, window: FloatArray) -> FloatArray:
        """Feature vector (D,) of the whole window (:func:`models.features.window_features`)."""
        return window_features(window, self.rate_hz, self.facing, self.proportions)

    def frames(self, window: FloatArray) -> FloatArray:
        """Moving Pose descriptors (T, P) of the window's frames."""
        return moving_pose(window, self.rate_hz, self.facing, self.proportions)

    def normalise(self, window: FloatArray) -> FloatArray:
        """The window in the body frame (T, 15, 3) (:func:`models.features.normalise_window`)."""
        return normalise_window(window, self.facing, self.proportions)

    def step_features(self, normalised: FloatArray, n_sub: int, fraction: float) -> FloatArray:
        """Features (n_sub + 1, D) of the DBMM steps of a normalised window: ``n_sub``
        sub-windows of ``fraction`` of it, then the whole window."""
        return subwindow_features_of(normalised, n_sub, fraction, self.rate_hz)

    def frames_of(self, normalised: FloatArray) -> FloatArray:
        """Moving Pose descriptors (T, P) of a normalised window."""
        return moving_pose_of(normalised, self.rate_hz)

    @property
    def score_stride(self) -> int:
        """Every how many frames a window's Moving Pose descriptors are scored against
        the training frames: about :data:`SCORE_RATE_HZ` of them per second (the
        descriptors are smooth over a few frames, so scoring every one at 30 Hz costs
        twice the time for the same nearest distances)."""
        return max(1, round(self.rate_hz / SCORE_RATE_HZ))

    def scored(self, frames: FloatArray) -> FloatArray:
        """The descriptors (T', P) of ``frames`` (T, P) that are scored (every
        :attr:`score_stride`-th, from the first)."""
        return frames[:: self.score_stride]


def check_view(view: Sequence[str] | None, name: str) -> tuple[str, ...] | None:
    """A feature view: None (every block) or block names of
    :func:`models.features.feature_blocks`, returned in the vector's order.

    Raises
    ------
    ValueError
        Naming ``name`` when ``view`` is empty, a string, or names an unknown block.
    """
    if view is None:
        return None
    blocks = feature_blocks()
    if isinstance(view, str | bytes) or not view or any(b not in blocks for b in view):
        raise ValueError(
            f"{name} must be None or a non-empty list of feature blocks {list(blocks)}, "
            f"got {view!r}"
        )
    return tuple(b for b in blocks if b in view)


def view_mask(view: tuple[str, ...] | None) -> FloatArray | None:
    """(D,) 1 on the features of the view's blocks, 0 elsewhere; None for every feature."""
    if view is None:
        return None
    import numpy as np

    mask = np.zeros(feature_size())
    for name, sl in feature_blocks().items():
        if name in view:
            mask[sl] = 1.0
    return mask
