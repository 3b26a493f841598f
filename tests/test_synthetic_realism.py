"""Do synthetic users look like real people to the models? (Kinder-Gator, 16 people)

Real data: the shared Kinder-Gator recordings (8 children aged 5–9 and 8 adults,
Kinect v1). Their motions closest to the original system's:

* ``Wave-your-hand`` / ``Wave-your-other-hand`` → ``goodbye``;
* ``Make-the-letter-Y`` → ``raise_arms``. Chosen over ``Raise-your-hand`` because
  ``raise_arms`` is *both* arms to the top and a Y is exactly that (both arms overhead,
  a little apart); ``Raise-your-hand`` is one arm — a classifier trained on the
  synthetic movements calls it ``goodbye`` (a raised hand), which is printed below;
* ``Fly-like-an-airplane`` → ``airplane``;
* ``Put-your-hands-on-your-hips-and-{twist, lean-to-the-side, lean-to-the-other-side}``
  → ``hands_on_hips``.

Almost every Kinder-Gator trial begins with the participant's arms held out to the
sides for about a second (a start signal of their protocol, not part of the motion);
:func:`strip_start_pose` cuts it, by the arms alone, before any comparison.

Two checks: (1) per-trial summaries a therapist would recognise (hand heights, spread,
elbow angle, hand speed, hands near the hips — in shoulder widths, so size does not
matter) put each synthetic movement nearest to its real counterpart; (2) the project's
classifier trained on synthetic movements only (all eight library movements, 8-way)
labels the real people's trials far above chance (1/8). Run with ``-s`` to see the
numbers.
"""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from models.body import INDEX, FloatArray
from models.datasets import list_kinder_gator, read_kinder_gator
from models.features import normalise_window
from models.human import LIBRARY_MOVEMENTS, synthetic_dataset

KG_CLASSES: dict[str, tuple[str, ...]] = {
    "goodbye": ("Wave-your-hand", "Wave-your-other-hand"),
    "raise_arms": ("Make-the-letter-Y",),
    "airplane": ("Fly-like-an-airplane",),
    "hands_on_hips": (
        "Put-your-hands-on-your-hips-and-twist",
        "Put-your-hands-on-your-hips-and-lean-to-the-side",
        "Put-your-hands-on-your-hips-and-lean-to-the-other-side",
    ),
}
TRAIN_PER_MOVEMENT = 40
CHANCE = 1.0 / len(LIBRARY_MOVEMENTS)


def strip_start_pose(frames: FloatArray) -> FloatArray:
    """Drop a leading "arms out to the sides" hold (the Kinder-Gator start signal):
    if the first frame has a hand more than 1.3 shoulder widths out, cut until both
    hands are within 1.0."""
    p = normalise_window(frames)
    out = np.maximum(np.abs(p[:, INDEX["left_hand"], 0]), np.abs(p[:, INDEX["right_hand"], 0]))
    if out[0] <= 1.3:
        return frames
    inside = np.flatnonzero(out < 1.0)
    return frames[int(inside[0]) :] if len(inside) and len(frames) - inside[0] >= 30 else frames


@pytest.fixture(scope="module")
def real(shared_data: Path) -> dict[str, list[FloatArray]]:
    wanted = {m: c for c, ms in KG_CLASSES.items() for m in ms}
    out: dict[str, list[FloatArray]] = {c: [] for c in KG_CLASSES}
    for e in list_kinder_gator(shared_data / "kinder-gator"):
        if e.motion in wanted:
            out[wanted[e.motion]].append(strip_start_pose(read_kinder_gator(e.path).frames))
    return out


@pytest.fixture(scope="module")
def raise_hand(shared_data: Path) -> list[FloatArray]:
    return [
        strip_start_pose(read_kinder_gator(e.path).frames)
        for e in list_kinder_gator(shared_data / "kinder-gator")
        if e.motion in ("Raise-your-hand", "Raise-your-other-hand")
    ]


@pytest.fixture(scope="module")
def synthetic() -> tuple[list[FloatArray], list[str]]:
    return synthetic_dataset(LIBRARY_MOVEMENTS, TRAIN_PER_MOVEMENT, rng=2024)


# --------------------------------------------------------------------------- 1. distributions


def _angle(a: FloatArray, b: FloatArray) -> FloatArray:
    cos = (a * b).sum(-1) / np.maximum(
        np.linalg.norm(a, axis=-1) * np.linalg.norm(b, axis=-1), 1e-9
    )
    return np.asarray(np.degrees(np.arccos(np.clip(cos, -1, 1))))


def summaries(frames: FloatArray, rate_hz: float = 30.0) -> dict[str, float]:
    """Per-trial summaries in the body frame (shoulder widths, degrees, per second)."""
    p = normalise_window(frames)  # torso origin, y up the spine, shoulder width 1
    sh = 0.5 * (p[:, INDEX["left_shoulder"]] + p[:, INDEX["right_shoulder"]])
    lh, rh = p[:, INDEX["left_hand"]] - sh, p[:, INDEX["right_hand"]] - sh
    high = np.maximum(lh[:, 1], rh[:, 1])
    low = np.minimum(lh[:, 1], rh[:, 1])
    elbows = np.stack(
        [
            _angle(
                p[:, INDEX[f"{s}_shoulder"]] - p[:, INDEX[f"{s}_elbow"]],
                p[:, INDEX[f"{s}_hand"]] - p[:, INDEX[f"{s}_elbow"]],
            )
            for s in ("left", "right")
        ],
        1,
    )
    from scipy.ndimage import gaussian_filter1d

    smooth = gaussian_filter1d(p[:, [INDEX["left_hand"], INDEX["right_hand"]]], 2.0, axis=0)
    speed = np.linalg.norm(np.diff(smooth, axis=0), axis=2).max(axis=1) * rate_hz
    to_hip = np.minimum(
        np.linalg.norm(p[:, INDEX["left_hand"]] - p[:, INDEX["left_hip"]], axis=1),
        np.linalg.norm(p[:, INDEX["right_hand"]] - p[:, INDEX["right_hip"]], axis=1),
    )
    return {
        "higher hand (p90)": float(np.percentile(high, 90)),
        "lower hand (p90)": float(np.percentile(low, 90)),
        "hands apart (p90)": float(np.percentile(np.linalg.norm(lh - rh, axis=1), 90)),
        "elbow angle, straighter arm (median)": float(np.median(elbows.max(axis=1))),
        "hand speed (p90)": float(np.percentile(speed, 90)),
        "hand to hip (p25)": float(np.percentile(to_hip, 25)),
    }


def _spread(x: FloatArray) -> str:
    lo, mid, hi = np.percentile(x, [10, 50, 90])
    return f"{mid:7.2f} [{lo:6.2f}–{hi:6.2f}]"


def _table(groups: dict[str, list[FloatArray]]) -> dict[str, dict[str, FloatArray]]:
    out: dict[str, dict[str, FloatArray]] = {}
    for c, trials in groups.items():
        rows = [summaries(f) for f in trials]
        out[c] = {k: np.array([r[k] for r in rows]) for k in rows[0]}
    return out


def test_synthetic_movements_are_nearest_their_real_counterparts(
    real: dict[str, list[FloatArray]], synthetic: tuple[list[FloatArray], list[str]]
) -> None:
    windows, labels = synthetic
    syn = _table(
        {c: [w for w, lab in zip(windows, labels, strict=True) if lab == c] for c in KG_CLASSES}
    )
    rea = _table(real)
    keys = list(next(iter(rea.values())))
    # robust scale of each summary over all real trials
    pooled = {k: np.concatenate([rea[c][k] for c in rea]) for k in keys}
    scale = {k: float(np.subtract(*np.percentile(pooled[k], [75, 25]))) or 1.0 for k in keys}
    print("\nper-trial summaries, median [10th–90th percentile]: real (Kinder-Gator) vs synthetic")
    for c in KG_CLASSES:
        print(f"  {c} (real n={len(real[c])}, synthetic n={len(syn[c][keys[0]])})")
        for k in keys:
            print(f"    {k:38s} real {_spread(rea[c][k])}   synthetic {_spread(syn[c][k])}")
    # distance between a synthetic class and a real class: mean over the summaries of the
    # 1-Wasserstein distance between their distributions, in units of the real IQR
    from scipy.stats import wasserstein_distance

    dist = {
        (s, r): float(
            np.mean([wasserstein_distance(syn[s][k], rea[r][k]) / scale[k] for k in keys])
        )
        for s in KG_CLASSES
        for r in KG_CLASSES
    }
    print("  distance synthetic (rows) → real (columns):")
    print("    " + " " * 14 + "".join(f"{r:>15s}" for r in KG_CLASSES))
    for s in KG_CLASSES:
        print(f"    {s:14s}" + "".join(f"{dist[s, r]:15.2f}" for r in KG_CLASSES))
    for s in KG_CLASSES:
        row = {r: dist[s, r] for r in KG_CLASSES}
        nearest = min(row, key=row.__getitem__)
        assert nearest == s, f"synthetic {s} is nearest real {nearest}: {row}"


# --------------------------------------------------------------------------- 2. recognition


def test_a_classifier_trained_on_synthetic_users_recognises_real_people(
    real: dict[str, list[FloatArray]],
    raise_hand: list[FloatArray],
    synthetic: tuple[list[FloatArray], list[str]],
) -> None:
    """The project's classifier (the daemon's default method, DBMM over SVM and NB),
    trained on the synthetic performances only, labels the real trials.

    Two numbers: the best class among the eight (closed set — how well the synthetic
    movements transfer), and the answer with the classifier's "unknown" rule on (open
    set — what the robot would say; a real person farther from every synthetic example
    than the synthetic examples are from each other is called unknown).
    Augmentation is off to keep the test fast (the daemon's default, 4 variants per
    example, measured 84 % closed / 44 % open on this data)."""
    from models.recognition import MovementClassifier

    windows, labels = synthetic
    clf = MovementClassifier(method="dbmm", random_state=0, n_augment=0).fit(windows, labels)
    closed: dict[str, float] = {}
    opened: dict[str, float] = {}
    total = hits_closed = hits_open = 0
    print(
        f"\nMovementClassifier(dbmm) trained on {len(windows)} synthetic performances of "
        f"{len(LIBRARY_MOVEMENTS)} movements, tested on real Kinder-Gator trials:"
    )
    for c, trials in real.items():
        answers = [clf.classify(t) for t in trials]
        best = [str(a[1]) for a in answers]
        said = [str(a[0]) for a in answers]
        closed[c] = sum(b == c for b in best) / len(trials)
        opened[c] = sum(x == c for x in said) / len(trials)
        total += len(trials)
        hits_closed += sum(b == c for b in best)
        hits_open += sum(x == c for x in said)
        top = Counter(best).most_common(3)
        print(
            f"  {c:14s} n={len(trials):2d}  best class {closed[c]:4.0%} {top}"
            f"   answer {opened[c]:4.0%} ({said.count('None')} unknown)"
        )
    acc_closed, acc_open = hits_closed / total, hits_open / total
    print(
        f"  accuracy: best class {acc_closed:.1%}, answer with unknown {acc_open:.1%}; "
        f"chance {CHANCE:.1%}"
    )
    other = Counter(str(clf.classify(t)[1]) for t in raise_hand).most_common(3)
    print(f"  Raise-your-hand (one arm, not used above) → best class {other}")
    assert acc_closed >= 4 * CHANCE, closed
    for c, acc in closed.items():
        assert acc >= 2 * CHANCE, f"{c}: {acc:.0%} is not far above chance ({CHANCE:.0%})"
    assert acc_open >= 2 * CHANCE, opened
