"""One factory from ``recognition`` settings to a classifier, for the daemon and for
``naomi eval``: every classifier parameter is a setting, and the daemon's and the
evaluation's classifiers are built with the parameters they had before the factory."""

from __future__ import annotations

import inspect

import pytest

from adapters.base import ConfigError
from app.config import RecognitionSettings, config_from_dict
from app.evaluate import KG_SETTINGS, MSR_SETTINGS, _kg_spec
from app.recognition import classifier_from_settings
from models.datasets import MSR_RATE_HZ
from models.recognition import MovementClassifier

#: Parameters of a classifier that are not settings: the seed and the data's frame rate.
NOT_SETTINGS = {"random_state", "rate_hz"}


def _params(**kw: object) -> dict[str, object]:
    return MovementClassifier(**kw).get_params()  # type: ignore[arg-type]


def test_every_classifier_parameter_is_a_setting_with_the_classifier_default() -> None:
    params = set(inspect.signature(MovementClassifier).parameters) - NOT_SETTINGS
    assert params == set(RecognitionSettings.model_fields)
    product = {"mirror": "one_armed"}  # the classifier's default mirrors nothing
    defaults = _params()
    for name in params - set(product):
        value = RecognitionSettings.model_fields[name].default
        assert value == defaults[name], name
    # the daemon's classifier: the former app.library.new_classifier's parameters
    assert classifier_from_settings(RecognitionSettings()).get_params() == _params(**product)


def test_evaluation_settings_build_the_former_classifiers() -> None:
    views = {
        "svm_view": ["pose_mean", "pose_std", "speed", "fourier", "covariance"],
        "nb_view": ["speed", "hod"],
    }
    # MSR: the shipped classifier, without mirroring (the classifier's defaults)
    msr = classifier_from_settings(MSR_SETTINGS, 3, rate_hz=MSR_RATE_HZ)
    assert msr.get_params() == _params(random_state=3, rate_hz=MSR_RATE_HZ)
    assert msr.get_params() != _params(random_state=3, rate_hz=MSR_RATE_HZ, **views)
    kg = dict(method="dbmm", rate_hz=30.0, mirror="all", n_augment=2, mp_codebook=0)
    assert KG_SETTINGS.mp_codebook == 0
    assert _kg_spec(5, True).make().get_params() == _params(random_state=5, **kg)
    standard = _kg_spec(5, False, standard=True).make().get_params()
    assert standard == _params(random_state=5, **{**kg, "moving_pose": False, "proportions": True})


def test_recognition_section_is_validated_and_accepts_the_former_mirror_key() -> None:
    def cfg(**recognition: object) -> RecognitionSettings:
        return config_from_dict({"recognition": recognition}).recognition

    assert cfg(mirror_one_armed=False).mirror == "none"
    assert cfg(mirror_one_armed=True).mirror == "one_armed"
    assert cfg(mirror="all", svm_view=["hod", "speed"]).svm_view == ("speed", "hod")
    for bad, key in (
        ({"mirror": "all", "mirror_one_armed": True}, "mirror_one_armed"),
        ({"svm_view": ["nope"]}, "recognition.svm_view"),
        ({"n_sub": -1}, "recognition.n_sub"),
        ({"sub_fraction": 0.0}, "recognition.sub_fraction"),
    ):
        with pytest.raises(ConfigError, match=key):
            cfg(**bad)
