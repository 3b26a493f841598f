"""Backwards-compatible names of :mod:`models.recognition` (the recogniser's package);
new code imports from there."""

from models.recognition.classifier import FORMAT_VERSION, MovementClassifier
from models.recognition.moving_pose import MP_ACCEL_WEIGHT, MP_VELOCITY_WEIGHT
from models.recognition.novelty import (
    DEFAULT_THRESHOLD,
    MIN_CALIBRATION,
    MIN_DOUBT,
    NORM_QUANTILE,
    SPREAD_FLOOR,
)
from models.recognition.space import STD_FLOOR
from models.recognition.svm import WARM_MARGIN, WORKING_SET_ROUNDS, WORKING_SET_SEED
from models.recognition.training import is_one_armed
from models.recognition.types import IntArray, Member, Method, MirrorMode, Recognition

__all__ = [
    "DEFAULT_THRESHOLD",
    "FORMAT_VERSION",
    "MIN_CALIBRATION",
    "MIN_DOUBT",
    "MP_ACCEL_WEIGHT",
    "MP_VELOCITY_WEIGHT",
    "NORM_QUANTILE",
    "SPREAD_FLOOR",
    "STD_FLOOR",
    "WARM_MARGIN",
    "WORKING_SET_ROUNDS",
    "WORKING_SET_SEED",
    "IntArray",
    "Member",
    "Method",
    "MirrorMode",
    "MovementClassifier",
    "Recognition",
    "is_one_armed",
]
