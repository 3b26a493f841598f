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

After them come the *class features*, one per class of the recogniser (background
classes included), in the order of its classes (:func:`class_feature_names`):
``post:<class>``, the logit of that class's posterior, then, with the Moving Pose
member, ``mp:<class>``, the logit of that class's posterior under the member alone.
They let a rule learn *where* a window's posterior goes: a real wave that the
classifier half gives to "come here" differs from a real kick that goes to "kick". A
rule may read any subset of them by name (:func:`rule_columns`); a class the recogniser
no longer has reads as posterior 0.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Final

import numpy as np
from numpy.typing import NDArray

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
#: Prefix of the class features' names: the posterior of a class.
POSTERIOR_PREFIX: Final[str] = "post:"
#: Prefix of the class features' names: a class's posterior under the Moving Pose member.
MEMBER_PREFIX: Final[str] = "mp:"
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


def class_feature_names(classes: Sequence[str], member: bool) -> tuple[str, ...]:
    """The names of the class features of a recogniser with ``classes`` (K,), with or
    without the Moving Pose member's (2K or K names)."""
    names = [POSTERIOR_PREFIX + c for c in classes]
    if member:
        names += [MEMBER_PREFIX + c for c in classes]
    return tuple(names)


def class_features(post: FloatArray, frame_post: FloatArray | None) -> FloatArray:
    """The class features (K or 2K,) of one window: the logits of its posterior ``post``
    (K,) and, when given, of the Moving Pose member's ``frame_post`` (K,)."""
    parts = [np.asarray(post, dtype=np.float64)]
    if frame_post is not None:
        parts.append(np.asarray(frame_post, dtype=np.float64))
    q = np.clip(np.concatenate(parts), _EPS, 1.0 - _EPS)
    return np.asarray(np.log(q) - np.log1p(-q))


#: The value of a class feature whose class the recogniser does not have (posterior 0).
ABSENT_CLASS: Final[float] = _logit(0.0)


def is_class_feature(name: str) -> bool:
    """Whether ``name`` names a class feature (``post:<class>`` or ``mp:<class>``)."""
    return any(
        name.startswith(prefix) and len(name) > len(prefix)
        for prefix in (POSTERIOR_PREFIX, MEMBER_PREFIX)
    )


def readable_rule(names: Sequence[str]) -> bool:
    """Whether a decision rule on features ``names`` can be answered by today's
    recogniser: :data:`DECISION_FEATURES` first, then class features only."""
    n = len(DECISION_FEATURES)
    return tuple(names[:n]) == DECISION_FEATURES and all(
        is_class_feature(x) for x in names[n:]
    )


def rule_columns(rule_names: Sequence[str], names: Sequence[str]) -> NDArray[np.intp]:
    """For each of a rule's features (``rule_names``), its column among a recogniser's
    decision features ``names``, or -1 for a class feature of a class the recogniser
    does not have (read as :data:`ABSENT_CLASS`).

    Raises
    ------
    ValueError
        If a feature that is not a class feature is missing from ``names``.
    """
    where = {x: i for i, x in enumerate(names)}
    out = np.empty(len(rule_names), dtype=np.intp)
    for j, x in enumerate(rule_names):
        i = where.get(x)
        if i is None and not is_class_feature(x):
            raise ValueError(f"the recogniser gives no decision feature {x!r}")
        out[j] = -1 if i is None else i
    return out


def renamed_feature(name: str, old: str, new: str) -> str:
    """A feature name after class ``old`` was renamed ``new`` (class features of
    ``old`` change, every other name stays)."""
    for prefix in (POSTERIOR_PREFIX, MEMBER_PREFIX):
        if name == prefix + old:
            return prefix + new
    return name
