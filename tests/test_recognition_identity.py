"""The recogniser answers what it answered before its split into the package
:mod:`models.recognition`, and restores what it saves.

- ``tests/data/recognition_regression.json`` holds the outputs of the former
  ``models/recognize.py`` (commit f1e51e1) on two small cases of
  :func:`tests.recognition_reference.small_cases`, along the whole story of
  :func:`tests.recognition_reference.run_case` (fit, a new class, more demonstrations,
  rename, removal, recalibration, a classifier grown by ``add_class`` alone). Labels
  must be equal; numbers equal to 1e-5: the Moving Pose member's single-precision
  distances differ by up to ~1e-6 between BLAS thread counts (measured on the former
  code), which a fixture recorded on one machine cannot pin down further.
- With ``NAOMI_RECOGNITION_REFERENCE`` naming a file written by
  ``python -m tests.recognition_reference FILE`` from the former code (synthetic,
  MSR Action3D and Kinder-Gator cases), every output must be equal bit for bit (run
  both with the same BLAS thread count, e.g. ``OPENBLAS_NUM_THREADS=1``).
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from models.recognition import MovementClassifier
from tests.recognition_reference import (
    Case,
    Outputs,
    load_reference,
    outputs_from_json,
    run_case,
    small_cases,
)

FIXTURE = Path(__file__).parent / "data" / "recognition_regression.json"


def _compare(ref: Outputs, got: Outputs, tol: float) -> None:
    assert sorted(got) == sorted(ref)
    for key in sorted(ref):
        a, b = np.asarray(ref[key]), np.asarray(got[key])
        assert a.shape == b.shape, key
        if a.dtype.kind in "fc":
            assert np.array_equal(np.isinf(a), np.isinf(b)), key
            assert np.array_equal(a[np.isinf(a)], b[np.isinf(b)]), key
            finite = np.isfinite(a)
            if tol == 0.0:
                assert np.array_equal(a[finite], b[finite]), key
            else:
                assert np.allclose(a[finite], b[finite], rtol=tol, atol=tol), (
                    key,
                    float(np.abs(a[finite] - b[finite]).max()),
                )
        else:
            assert np.array_equal(a, b), key


@pytest.fixture(scope="module", autouse=True)
def one_thread() -> Iterator[None]:
    """One BLAS/OpenMP thread, as the fixture was recorded (and much faster here: the
    codebook's k-means costs 40 times more with two threads on a loaded machine)."""
    import sklearn.cluster  # noqa: F401  (loads the OpenMP runtime the limit must see)
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1):
        yield


@pytest.fixture(autouse=True)
def every_frame_scored(monkeypatch: pytest.MonkeyPatch) -> None:
    """The former code scored every frame of a window against the Moving Pose member's
    training frames; the recogniser now scores them at
    :data:`models.recognition.extract.SCORE_RATE_HZ` (every other frame at 30 Hz). The
    comparison is made with every frame scored, so that it still pins all the rest."""
    import math

    from models.recognition import extract

    monkeypatch.setattr(extract, "SCORE_RATE_HZ", math.inf)


@pytest.fixture(scope="module")
def small() -> dict[str, Case]:
    return {c.name: c for c in small_cases()}


@pytest.mark.parametrize("name", ["small-two-members", "small-product-members"])
def test_outputs_equal_those_of_the_former_code(small: dict[str, Case], name: str) -> None:
    reference: dict[str, Any] = json.loads(FIXTURE.read_text())[name]
    _compare(outputs_from_json(reference), run_case(small[name], MovementClassifier), 1e-5)


@pytest.mark.skipif(
    not os.environ.get("NAOMI_RECOGNITION_REFERENCE"),
    reason="set NAOMI_RECOGNITION_REFERENCE to a reference file of the former code",
)
def test_outputs_equal_the_reference_file_bit_for_bit() -> None:
    for case, ref in load_reference(Path(os.environ["NAOMI_RECOGNITION_REFERENCE"])):
        _compare(ref, run_case(case, MovementClassifier), 0.0)


def _same_answers(a: MovementClassifier, b: MovementClassifier, probe: list[np.ndarray]) -> None:
    assert a.classes_ == b.classes_
    assert a.training_size() == b.training_size()
    assert np.array_equal(a.weights_, b.weights_)
    for method in ("dbmm", "svm", "nb"):
        ca, cb = a.with_method(method), b.with_method(method)
        assert np.array_equal(ca.predict_proba(probe), cb.predict_proba(probe)), method
        assert np.array_equal(ca.novelty(probe), cb.novelty(probe)), method
        assert ca.thresholds_ == cb.thresholds_, method
    for member in ("svm", "nb", "moving_pose"):
        assert np.array_equal(a.member_proba(probe, member), b.member_proba(probe, member))


def test_what_it_saves_it_restores_at_every_step(small: dict[str, Case]) -> None:
    """``from_arrays(to_arrays())`` answers exactly as the saved classifier after fit,
    add, rename and remove, and learns like it (up to the float32 storage of the
    training rows, which the incremental refit sees)."""
    case = small["small-product-members"]
    clf = MovementClassifier(**case.params).fit(case.train, case.labels)

    def restored() -> MovementClassifier:
        arrays = clf.to_arrays()
        assert all(v.dtype != object for v in arrays.values())
        return MovementClassifier.from_arrays(arrays)

    _same_answers(clf, restored(), case.probe)
    copy = restored()
    clf.add_class(case.new_name, case.new_demos)
    copy.add_class(case.new_name, case.new_demos)
    assert copy.predict(case.probe) == clf.predict(case.probe)
    assert np.allclose(copy.predict_proba(case.probe), clf.predict_proba(case.probe), atol=1e-6)
    assert np.allclose(copy.novelty(case.probe), clf.novelty(case.probe), atol=1e-3)
    _same_answers(clf, restored(), case.probe)
    clf.rename_class(case.new_name, "zz")
    _same_answers(clf, restored(), case.probe)
    clf.remove_class(case.more_of)
    _same_answers(clf, restored(), case.probe)
