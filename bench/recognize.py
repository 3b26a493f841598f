"""Benchmark: movement recognition — fit time, per-window classify latency, accuracy.

Data: MSR Action3D from the shared folder (``$NAOMI_SHARED_DATA`` or ``../shared/data``),
the usual cross-subject split (train subjects 1 3 5 7 9, test 2 4 6 8 10). Measures:

- ``fit``: the MSR classifier's ``fit`` on the 284 training sequences (with their
  augmented variants and the held-out calibration);
- ``classify``: the median and 95th percentile of ``classify(window)`` per test window
  (DBMM: features of the whole window and of its sub-windows, both base classifiers,
  the mixture and the unknown test) — target under 5 ms;
- ``add_class``: teaching one more movement from 3 demonstrations to that classifier,
  and to the shipped library's classifier (the "punch" of :mod:`models.human` taught)
  — target well under a second;
- ``adapt``: the shipped library adapting to one confirmed window of a child, with its
  next answer for that child — target under 200 ms;
- accuracy of DBMM, SVM and NB on the test subjects (closed set).

The verdicts are the product's: the shipped library as the daemon builds it
(:class:`app.library.MovementLibrary`, default configuration, its classifier cache: the
first run trains the base classifier, minutes); the MSR figures
(``app.evaluate.MSR_SETTINGS``: the shipped settings without mirroring) are information.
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
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from app.evaluate import MSR_SETTINGS  # noqa: E402
from app.recognition import classifier_from_settings  # noqa: E402
from models.datasets import MSR_RATE_HZ, list_msr_action3d, read_msr_action3d  # noqa: E402
from models.human import LIBRARY_MOVEMENTS, synthetic_dataset  # noqa: E402
from models.recognition import MovementClassifier  # noqa: E402

CLASSIFY_TARGET_MS = 5.0
ADD_TARGET_S = 1.0
ADAPT_TARGET_MS = 200.0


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
    med, p95 = statistics.median(lat), float(np.percentile(lat, 95))
    verdict = "met" if lib.classify_ms < CLASSIFY_TARGET_MS else "NOT met"
    add_verdict = "met" if lib.add_s < ADD_TARGET_S else "NOT met"
    adapt_verdict = "met" if lib.adapt_ms < ADAPT_TARGET_MS else "NOT met"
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
        f"{add_verdict}), adapt to a confirmed window {lib.adapt_ms:.0f} ms with the next "
        f"answer (target < {ADAPT_TARGET_MS:.0f} ms: {adapt_verdict}), start-up "
        f"{lib.fit_s:.1f} s | "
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
    adapt_ms: float


def _library(override: dict[str, object] | None) -> _LibraryTimes:
    """The shipped library's classifier, as the daemon builds it
    (:class:`app.library.MovementLibrary` on the default configuration with a fresh
    store; ``override``: other ``recognition`` settings; the base classifier comes from
    the configured cache when it holds it, else it is trained and cached): the median and
    p95 time (ms) of :meth:`MovementLibrary.classify` (resampling, classifier, decision)
    on 48 synthetic 5 s windows like the real ones, the seconds to teach "punch" (3
    demonstrations; median of 3 tries on restored copies), and the time to adapt to one
    confirmed window including the next answer for that child (median of 8)."""
    import tempfile

    from app.config import config_from_dict
    from app.library import TRAIN_LEAD_IN, MovementLibrary
    from app.store import Store

    overrides: dict[str, object] = {"recognition": override or {}}
    with tempfile.TemporaryDirectory(prefix="naomi-bench-") as tmp:
        cfg = config_from_dict({**overrides, "store": {"path": f"{tmp}/naomi.db"}})
        if override:  # another classifier: its own cache, not the shipped one's
            cfg = config_from_dict({**overrides, "store": {"path": f"{tmp}/naomi.db"},
                                    "library": {"cache": f"{tmp}/cache"}})  # fmt: skip
        with Store(cfg.resolve(cfg.store.path)) as store:
            store.add_child("bench-child")
            lib = MovementLibrary(cfg, store)
            t0 = time.perf_counter()
            lib.setup()
            fit_s = time.perf_counter() - t0
            clf = lib._classifier
            # windows as the daemon records them (fsm.record_seconds), of the library's
            # movements and of movements it must not take for its own
            from models.human.sensor import KINECT_V1
            from models.human.vocabulary import NOT_LIBRARY_MOVEMENTS

            common: dict[str, Any] = {"duration_s": (cfg.fsm.record_seconds,) * 2,
                                      "lead_in": TRAIN_LEAD_IN, "sensor": KINECT_V1}  # fmt: skip
            probe, names = synthetic_dataset(LIBRARY_MOVEMENTS, 4, rng=7, **common)
            other, other_names = synthetic_dataset(NOT_LIBRARY_MOVEMENTS[:16], 1, rng=8, **common)
            probe, names = probe + other, names + other_names
            times = [np.arange(len(w)) / 30.0 for w in probe]
            for w, t in zip(probe[:5], times[:5], strict=True):
                lib.classify(w, t)
            lat = []
            for w, t in zip(probe, times, strict=True):
                t1 = time.perf_counter()
                lib.classify(w, t)
                lat.append((time.perf_counter() - t1) * 1e3)
            lib.set_child("bench-child")
            adapt = []
            mine = [(w, t, n) for w, t, n in zip(probe, times, names, strict=True)
                    if n in clf.movements_]  # fmt: skip
            for w, t, name in mine[:8]:
                t1 = time.perf_counter()
                lib.adapt(name, w, t)
                lib.classify(w, t)
                adapt.append(time.perf_counter() - t1)
            demos, _ = synthetic_dataset(["punch"], 3, rng=5)
            arrays = clf.to_arrays()
            add = []
            for _ in range(3):
                c = MovementClassifier.from_arrays(arrays)
                t1 = time.perf_counter()
                c.add_class("punch", demos)
                add.append(time.perf_counter() - t1)
    return _LibraryTimes(
        moving_pose=clf.moving_pose,
        codebook=clf.mp_codebook,
        size=sum(clf.training_size().values()),
        frames=len(arrays.get("moving_pose.train", ())),
        fit_s=fit_s,
        classify_ms=statistics.median(lat),
        p95_ms=float(np.percentile(lat, 95)),
        add_s=statistics.median(add),
        adapt_ms=1e3 * statistics.median(adapt),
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
