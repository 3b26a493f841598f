"""Benchmark: movement recognition — fit time, per-window classify latency, accuracy.

Data: MSR Action3D from the shared folder (``$NAOMI_SHARED_DATA`` or ``../shared/data``),
the usual cross-subject split (train subjects 1 3 5 7 9, test 2 4 6 8 10). Measures:

- ``fit``: ``MovementClassifier("dbmm").fit`` on the 284 training sequences (with their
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

Prints one line. Measured (2 shared cores, load average ≈ 5; before → after this
round of changes): fit 23.7 s; classify 2.9 → 4.1 ms median (p95 10.9; the same CPU
time per window as before, 4.0 ms vs 3.9 ms for a 5 s window of the library, measured
single-threaded — the difference is the load); add_class on MSR (19 → 20 actions)
1–1.6 → 2.2 s wall, 1.0 s CPU (``C`` = 0.1 there: softer margins, so most one-vs-rest
SVMs must be retrained); on the default library 0.79 s wall, 0.5 s CPU (was 0.75 s).
With the MSR feature views of :mod:`app.evaluate` (load average ≈ 1–3): fit 10.5 s;
classify 2.9 ms median (p95 3.2); add_class 0.82 s on MSR, 0.39 s on the default
library (which keeps every block for both members). With the Moving Pose NN as the
third member on MSR (``app.evaluate.MSR_MOVING_POSE``; one BLAS thread, load ≈ 1, two
runs): fit 7.9–8.3 s; classify 6.5–7.0 ms median (p95 8.5–9.0; 2.9 ms without the
member) — over the 5 ms target on MSR; add_class 0.66–0.71 s on MSR, 0.40–0.43 s on
the default library; accuracy on this 19-action split DBMM 92.7 %, SVM 84.9 %, NB
78.8 %, Moving Pose NN 91.5 %. The default library (product default, member off):
classify 4.2 ms median; with the member switched on: classify 88–92 ms median,
add_class 0.49 s — why it stays off there.

    .venv/bin/python bench/recognize.py
"""

from __future__ import annotations

import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from app.config import AppConfig  # noqa: E402
from app.evaluate import (  # noqa: E402
    MSR_C,
    MSR_DYNAMIC_WEIGHTS,
    MSR_MOVING_POSE,
    MSR_NB_VIEW,
    MSR_SVM_VIEW,
)
from app.library import TRAIN_PER_MOVEMENT, new_classifier  # noqa: E402
from models.datasets import MSR_RATE_HZ, list_msr_action3d, read_msr_action3d  # noqa: E402
from models.human import LIBRARY_MOVEMENTS, synthetic_dataset  # noqa: E402
from models.recognize import MovementClassifier  # noqa: E402

CLASSIFY_TARGET_MS = 5.0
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
    clf = MovementClassifier(
        "dbmm",
        random_state=0,
        rate_hz=MSR_RATE_HZ,
        C=MSR_C,
        dynamic_weights=MSR_DYNAMIC_WEIGHTS,
        svm_view=MSR_SVM_VIEW,
        nb_view=MSR_NB_VIEW,
        moving_pose=MSR_MOVING_POSE,
    )
    clf.fit(train_w, train_y, groups=train_g)
    fit_s = time.perf_counter() - t0
    for w in test_w[:5]:  # warm-up
        clf.classify(w)
    lat = []
    for w in test_w:
        t = time.perf_counter()
        clf.classify(w)
        lat.append((time.perf_counter() - t) * 1e3)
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
    lib_add_s, lib_size, lib_ms = _library_add_class(False)
    lib_mp_add_s, _, lib_mp_ms = _library_add_class(True)
    med, p95 = statistics.median(lat), float(np.percentile(lat, 95))
    verdict = "met" if med < CLASSIFY_TARGET_MS else "NOT met"
    add_verdict = "met" if lib_add_s < ADD_TARGET_S else "NOT met"
    print(
        f"recognize: fit {fit_s:.1f} s ({len(clf.training_size())} actions, "
        f"{sum(clf.training_size().values())} training windows), classify {med:.2f} ms/window "
        f"median (p95 {p95:.2f}; target < {CLASSIFY_TARGET_MS:.0f} ms: {verdict}), add_class "
        f"{add_s:.2f} s from 3 demos ({len(clf.classes_)} actions), {lib_add_s:.2f} s on the "
        f"default library ({lib_size} training windows; target < {ADD_TARGET_S:.0f} s: "
        f"{add_verdict}); MSR "
        f"cross-subject accuracy on {len(test_w)} windows of 19 actions: DBMM {acc['dbmm']:.1%}, "
        f"SVM {acc['svm']:.1%}, NB {acc['nb']:.1%}"
        + (f", Moving Pose NN {acc['pose-nn']:.1%}" if "pose-nn" in acc else "")
        + f"; default library (product default, no Moving Pose member): classify {lib_ms:.2f} "
        f"ms/window median; with the Moving Pose member on: classify {lib_mp_ms:.2f} ms/window "
        f"median, add_class {lib_mp_add_s:.2f} s"
    )


def _library_add_class(moving_pose: bool) -> tuple[float, int, float]:
    """Seconds to teach "punch" (3 demonstrations) to the default library's classifier
    (the median of 3 tries on copies), its number of training windows, and the median
    classify time (ms) of 20 windows; ``moving_pose``: with the Moving Pose member on
    (off in the product default)."""
    cfg = AppConfig()
    windows, labels = synthetic_dataset(LIBRARY_MOVEMENTS, TRAIN_PER_MOVEMENT, rng=0)
    lib = new_classifier(cfg)
    if moving_pose:
        lib = MovementClassifier(**{**lib.get_params(), "moving_pose": True})
    lib.fit(windows, labels)
    probe, _ = synthetic_dataset(LIBRARY_MOVEMENTS, 3, rng=7)
    lat = []
    for w in probe[:20]:
        t = time.perf_counter()
        lib.classify(w)
        lat.append((time.perf_counter() - t) * 1e3)
    demos, _ = synthetic_dataset(["punch"], 3, rng=5)
    arrays = lib.to_arrays()
    times = []
    for _ in range(3):
        c = MovementClassifier.from_arrays(arrays)
        t0 = time.perf_counter()
        c.add_class("punch", demos)
        times.append(time.perf_counter() - t0)
    return statistics.median(times), sum(lib.training_size().values()), statistics.median(lat)


if __name__ == "__main__":
    main()
