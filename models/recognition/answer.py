"""What a window's answer is made of: background classes and the decision features.

*Background classes* are movements the recogniser is taught *not* to know: their
labels start with :data:`BACKGROUND_PREFIX` (``"~kick"``, ``"~bow"``…). They compete
with the movements like any class, but are never answered: a window whose posterior
goes to them looks like something the recogniser knows is not one of its movements.

The *decision features* of a window (:func:`decision_features`, in the order of
:data:`DECISION_FEATURES`) are what :class:`models.recognition.decision.DecisionRule`
turns into known / ask / unknown:

- ``p_best``: logit of the posterior of the best movement;
- ``p_background``: logit of the posterior mass of the background classes;
- ``ratio_second``: log of the best movement's posterior over the second's;
- ``distance``: log of the unknown rule's distance test for the best movement (the
  nearest training window of that class, in units of its scale);
- ``doubt``: log of one minus the largest posterior of the members' static mixture;
- ``density``: log of minus the largest NB log-density (floored at 1);
- ``frame``: log of one plus the Moving Pose member's nearest-frame distance (0
  without the member);
- ``mp_best``, ``mp_background``: the logits of the best movement's posterior and of
  the background mass under the Moving Pose member alone (0 without the member);
- ``mp_agrees``: 1 when the Moving Pose member alone puts the best movement first, else
  0 (0.5 without the member).

They are logs and logits so that a logistic regression on them is close to linear.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Final

import numpy as np

from models.body import FloatArray

#: Labels that start with this are background classes, never answered.
BACKGROUND_PREFIX: Final[str] = "~"
#: The decision features, in order.
DECISION_FEATURES: Final[tuple[str, ...]] = (
    "p_best",
    "p_background",
    "ratio_second",
    "distance",
    "doubt",
    "density",
    "frame",
    "mp_best",
    "mp_background",
    "mp_agrees",
)
_EPS: Final[float] = 1e-6


def is_background(label: str) -> bool:
    """Whether ``label`` names a background class."""
    return label.startswith(BACKGROUND_PREFIX)


def background_label(kind: str) -> str:
    """The label of the background class of movement ``kind`` (``"kick"`` → ``"~kick"``)."""
    return BACKGROUND_PREFIX + kind


def movement_mask(classes: Sequence[str]) -> FloatArray:
    """1.0 for the movements of ``classes``, 0.0 for the background classes (K,)."""
    return np.array([0.0 if is_background(c) else 1.0 for c in classes])


def best_movement(post: FloatArray, mask: FloatArray) -> int:
    """Index of the most probable movement (not a background class) of a posterior
    (K,); ValueError when there is none."""
    if not mask.any():
        raise ValueError("the classifier knows no movement (only background classes)")
    return int(np.argmax(np.where(mask > 0, post, -np.inf)))


def _logit(p: float) -> float:
    q = min(max(p, _EPS), 1.0 - _EPS)
    return math.log(q / (1.0 - q))


def decision_features(
    post: FloatArray,
    mask: FloatArray,
    *,
    distance: float,
    doubt: float,
    density: float,
    frame: float,
    frame_post: FloatArray | None = None,
) -> FloatArray:
    """The decision features (len(DECISION_FEATURES),) of one window from its
    posterior ``post`` (K,), the movement ``mask`` (K,), the unknown rule's raw test
    values for its best movement (``frame`` NaN without the Moving Pose member) and the
    Moving Pose member's own posterior ``frame_post`` (K,; None without the member)."""
    p = np.asarray(post, dtype=np.float64)
    movements = np.sort(p[mask > 0])[::-1]
    first = float(movements[0])
    second = float(movements[1]) if len(movements) > 1 else 0.0
    background = float(p[mask == 0].sum())
    if frame_post is None:
        member = [0.0, 0.0, 0.5]
    else:
        q = np.asarray(frame_post, dtype=np.float64)
        c = best_movement(p, mask)
        member = [
            _logit(float(q[c])),
            _logit(float(q[mask == 0].sum())),
            1.0 if int(np.argmax(q)) == c else 0.0,
        ]
    return np.array(
        [
            _logit(first),
            _logit(background),
            math.log(first + _EPS) - math.log(second + _EPS),
            math.log(min(distance, 1e6) + 1e-3),
            math.log(max(doubt, 0.0) + 1e-4),
            math.log(max(density, 1.0)),
            math.log(frame + 1.0) if math.isfinite(frame) and frame >= 0 else 0.0,
            *member,
        ]
    )
