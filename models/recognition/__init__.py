"""Movement recognition: DBMM members behind one protocol, their DBMM mixture and an
explicit "unknown" answer, with incremental learning of new movements.

Modules, each named for what it does:

- :mod:`~models.recognition.classifier`: :class:`MovementClassifier`, the facade;
- :mod:`~models.recognition.training`: the training set (windows → feature rows,
  augmented variants, mirror images, per-frame descriptors);
- :mod:`~models.recognition.extract`: features and descriptors of one window;
- :mod:`~models.recognition.space`: the standardised feature space and its PCA;
- :mod:`~models.recognition.members`: the :class:`DbmmMember` protocol;
  :mod:`~models.recognition.svm`, :mod:`~models.recognition.nb`,
  :mod:`~models.recognition.moving_pose`: the members;
- :mod:`~models.recognition.calibration`: held-out folds, scores and temperatures;
- :mod:`~models.recognition.novelty`: the unknown rule;
- :mod:`~models.recognition.linalg`: softmax, shrunk covariance, LDA, PCA.

The DBMM recursion itself is :mod:`models.dbmm`.
"""

from models.recognition.classifier import FORMAT_VERSION, FittedState, MovementClassifier
from models.recognition.members import DbmmMember
from models.recognition.moving_pose import MovingPoseMember
from models.recognition.nb import NaiveBayesMember
from models.recognition.svm import SvmMember
from models.recognition.training import TrainingSet, is_one_armed
from models.recognition.types import (
    Change,
    FeatureSpace,
    FitData,
    Member,
    Method,
    MirrorMode,
    Observations,
    Recognition,
)

__all__ = [
    "FORMAT_VERSION",
    "Change",
    "DbmmMember",
    "FeatureSpace",
    "FitData",
    "FittedState",
    "Member",
    "Method",
    "MirrorMode",
    "MovementClassifier",
    "MovingPoseMember",
    "NaiveBayesMember",
    "Observations",
    "Recognition",
    "SvmMember",
    "TrainingSet",
    "is_one_armed",
]
