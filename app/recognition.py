"""The one factory of movement classifiers: :class:`app.config.RecognitionSettings` →
:class:`models.recognition.MovementClassifier`, used by the daemon's library
(:mod:`app.library`) and by ``naomi eval`` (:mod:`app.evaluate`)."""

from __future__ import annotations

from typing import Final

from app.config import RecognitionSettings
from models.recognition import MovementClassifier

#: Frame rate the daemon's classifier works at (the synthetic users' and Kinect's 30 Hz).
CLASSIFIER_RATE_HZ: Final[float] = 30.0


def classifier_from_settings(
    settings: RecognitionSettings, seed: int = 0, *, rate_hz: float = CLASSIFIER_RATE_HZ
) -> MovementClassifier:
    """An untrained classifier as ``settings`` ask.

    Parameters
    ----------
    settings : RecognitionSettings
        Every classifier parameter but the seed and the frame rate.
    seed : int
        ``random_state``.
    rate_hz : float
        Frame rate of the windows it will see (a property of the data, not a setting).
    """
    return MovementClassifier(
        method=settings.method,
        random_state=seed,
        rate_hz=rate_hz,
        facing=settings.facing,
        proportions=settings.proportions,
        mirror=settings.mirror,
        n_augment=settings.n_augment,
        C=settings.C,
        n_sub=settings.n_sub,
        sub_fraction=settings.sub_fraction,
        smoothing=settings.smoothing,
        dynamic_weights=settings.dynamic_weights,
        known_recall=settings.known_recall,
        cv_folds=settings.cv_folds,
        n_components=settings.n_components,
        nb_pooling=settings.nb_pooling,
        svm_view=settings.svm_view,
        nb_view=settings.nb_view,
        moving_pose=settings.moving_pose,
        mp_codebook=settings.mp_codebook,
        mp_novelty=settings.mp_novelty,
    )
