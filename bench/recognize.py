"""Benchmark: movement recognition — fit time, per-window classify latency, accuracy.

Data: MSR Action3D from the shared folder (``$NAOMI_SHARED_DATA`` or ``../shared/data``),
the usual cross-subject split (train subjects 1 3 5 7 9, test 2 4 6 8 10). Measures:

- ``fit``: the MSR classifier's ``fit`` on the 284 training sequences (with their
  augmented variants and the held-out calibration);
- ``classify``: the median and 95th percentile of ``classify(window)`` per test window
  (DBMM: features of the whole window and of its sub-windows, both base classifiers,
  the mixture and the unknown test) — target under 5 ms;
- ``add_class``: teaching one more movement from 3 demonstrations to that classifier,
  and to the product's default library classifier (``app.library.train_classifier``'s
  training: the 8 built-in movements × ``TRAIN_PER_MOVEMENT`` synthetic users, the
  configured method and mirroring; the "punch" of :mod:`models.human` taught) — target
  well under a second;
- accuracy of DBMM, SVM and NB on the test subjects (closed set).

The verdicts are the product's: ``classify`` and ``add_class`` of the default library's
classifier as :func:`app.recognition.classifier_from_settings` makes it from the
default ``recognition`` settings; the same library without the Moving Pose member (or,
when the product default has none, with it condensed to ``CODEBOOK`` centres) is printed
beside it, and the MSR figures (``app.evaluate.MSR_SETTINGS``) are information only.
Prints one line; what it printed over time: ``docs/results-recognition.md``. Run it
with one BLAS thread, as those measurements were::

    OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 .venv/bin/python bench/recognize.py
"""

from __future__ import annotations

import os
import statistics
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from app.config import AppConfig  # noqa: E402
from app.evaluate import MSR_SETTINGS  # noqa: E402
from app.library import TRAIN_PER_MOVEMENT  # noqa: E402
from app.recognition import classifier_from_settings  # noqa: E402
from models.datasets import MSR_RATE_HZ, list_msr_action3d, read_msr_action3d  # noqa: E402
from models.human import LIBRARY_MOVEMENTS, synthetic_dataset  # noqa: E402
from models.recognition import MovementClassifier  # noqa: E402

CLASSIFY_TARGET_MS = 5.0
#: Codebook size of the condensed Moving Pose member measured beside a product default
#: without the member.
CODEBOOK = 32
ADD_TARGET_S = 1.0


def main() -> None:
    data = Path(os.environ.get("NAOMI_SHARED_DATA", ROOT.parent / "shared" / "data"))
    train_w: list[np.ndarray] = []
    test_w: list[np.ndarray] = []
    train_y: list[str] = []
    test_y: list[str] = []
    train_g: list[int] = []
    held_out_action = "pick up and throw"
    new_demos: list[np.ndarray] = []
    for e in list_msr_action3d(data / "msr-action3d"):
        rec = read_msr_action3d(e.path)
        if rec.label == held_out_action:
            if e.subject % 2 == 1 and len(new_demos) < 3:
                new_demos.append(rec.frames)
            continue
        if e.subject % 2 == 1:
            train_w.append(rec.frames)
            train_y.append(rec.label)
            train_g.append(e.subject)
        else:
            test_w.append(rec.frames)
            test_y.append(rec.label)
    t0 = time.perf_counter()
    clf = classifier_from_settings(MSR_SETTINGS, 0, rate_hz=MSR_RATE_HZ)
    clf.fit(train_w, train_y, groups=train_g)
    fit_s = time.perf_counter() - t0
    lat = _classify_ms(clf, test_w)
    acc = {}
    for m in ("dbmm", "svm", "nb"):
        c = clf if m == "dbmm" else clf.with_method(m)
        pred = [c.classes_[i] for i in c.predict_proba(test_w).argmax(axis=1)]
        acc[m] = float(np.mean(np.array(pred) == np.array(test_y)))
    if clf.moving_pose:
        proba = clf.member_proba(test_w, "moving_pose")
        pred = [clf.classes_[i] for i in proba.argmax(axis=1)]
        acc["pose-nn"] = float(np.mean(np.array(pred) == np.array(test_y)))
    t0 = time.perf_counter()
    clf.add_class(held_out_action, new_demos)
    add_s = time.perf_counter() - t0
    lib = _library(None)
    if lib.moving_pose:
        other, other_name = _library({"moving_pose": False}), "without the member"
    else:
        other = _library({"moving_pose": True, "mp_codebook": CODEBOOK})
        other_name = f"with the member condensed to {CODEBOOK} centres per class"
    med, p95 = statistics.median(lat), float(np.percentile(lat, 95))
    verdict = "met" if lib.classify_ms < CLASSIFY_TARGET_MS else "NOT met"
    add_verdict = "met" if lib.add_s < ADD_TARGET_S else "NOT met"
    member = (
        f"Moving Pose member on, codebook {lib.codebook or 'off (every frame)'}"
        if lib.moving_pose
        else "no Moving Pose member"
    )
    print(
        f"recognize: default library (product default: {member}; {lib.size} training "
        f"windows, {lib.frames} member frames): classify {lib.classify_ms:.2f} ms/window "
        f"median (p95 {lib.p95_ms:.2f}; target < {CLASSIFY_TARGET_MS:.0f} ms: {verdict}), "
        f"add_class {lib.add_s:.2f} s from 3 demos (target < {ADD_TARGET_S:.0f} s: "
        f"{add_verdict}), fit {lib.fit_s:.1f} s; {other_name}: classify "
        f"{other.classify_ms:.2f} ms/window median (p95 {other.p95_ms:.2f}), add_class "
        f"{other.add_s:.2f} s | "
        f"MSR (information, not the verdict): fit {fit_s:.1f} s ({len(clf.training_size())} "
        f"actions, {sum(clf.training_size().values())} training windows), classify "
        f"{med:.2f} ms/window median (p95 {p95:.2f}), add_class {add_s:.2f} s from 3 demos "
        f"({len(clf.classes_)} actions); cross-subject accuracy on {len(test_w)} windows of "
        f"19 actions: DBMM {acc['dbmm']:.1%}, SVM {acc['svm']:.1%}, NB {acc['nb']:.1%}"
        + (f", Moving Pose NN {acc['pose-nn']:.1%}" if "pose-nn" in acc else "")
    )


@dataclass(frozen=True)
class _LibraryTimes:
    moving_pose: bool
    codebook: int
    size: int
    frames: int
    fit_s: float
    classify_ms: float
    p95_ms: float
    add_s: float


def _library(override: dict[str, object] | None) -> _LibraryTimes:
    """The default library's classifier (``app.recognition.classifier_from_settings`` of
    the default ``recognition`` settings, the product default; ``override``: other
    settings) fitted on the built-in movements' synthetic users: the median and p95
    classify time (ms) of 48 other synthetic windows, and the seconds to teach "punch"
    (3 demonstrations; the median of 3 tries on restored copies)."""
    settings = AppConfig().recognition
    windows, labels = synthetic_dataset(LIBRARY_MOVEMENTS, TRAIN_PER_MOVEMENT, rng=0)
    lib = classifier_from_settings(settings.model_copy(update=override or {}))
    t0 = time.perf_counter()
    lib.fit(windows, labels)
    fit_s = time.perf_counter() - t0
    probe, _ = synthetic_dataset(LIBRARY_MOVEMENTS, 6, rng=7)
    lat = _classify_ms(lib, probe)
    demos, _ = synthetic_dataset(["punch"], 3, rng=5)
    arrays = lib.to_arrays()
    times = []
    for _ in range(3):
        c = MovementClassifier.from_arrays(arrays)
        t0 = time.perf_counter()
        c.add_class("punch", demos)
        times.append(time.perf_counter() - t0)
    return _LibraryTimes(
        moving_pose=lib.moving_pose,
        codebook=lib.mp_codebook,
        size=sum(lib.training_size().values()),
        frames=len(arrays.get("moving_pose.train", ())),
        fit_s=fit_s,
        classify_ms=statistics.median(lat),
        p95_ms=float(np.percentile(lat, 95)),
        add_s=statistics.median(times),
    )


def _classify_ms(clf: MovementClassifier, windows: list[np.ndarray]) -> list[float]:
    """Milliseconds to classify each window (after classifying the first five once)."""
    for w in windows[:5]:  # warm-up
        clf.classify(w)
    lat = []
    for w in windows:
        t = time.perf_counter()
        clf.classify(w)
        lat.append((time.perf_counter() - t) * 1e3)
    return lat


if __name__ == "__main__":
    main()
