"""Choose and check the skeleton agreement threshold of :mod:`models.agreement` on real
repeats: MSR Action3D (``$NAOMI_SHARED_DATA`` or ``../shared/data``), where each of 10
adults performed each of 20 actions two or three times in front of a Kinect.

*Same* pairs: two repetitions of one action by one person (the nearest real stand-in
for two demonstrations of one lesson). *Different* pairs: one person's first
repetitions of two different actions. MSR's actions are chosen to be alike (a high
wave, a horizontal wave, a hammer, a catch, ...), so the different pairs accepted are
an upper bound for a lesson whose odd demonstration is another movement altogether.

On the calibration subjects (1 3 5 7 9) the threshold is the smallest (to 0.01) that
rejects at most :data:`MAX_REJECTED` of the same pairs; on the held-out subjects
(2 4 6 8 10) the error rates of the shipped :data:`models.agreement.BODY_THRESHOLD`
are measured. A sequence without any tracked joint is skipped (MSR has a few).

    .venv/bin/python bench/agreement_real.py            # one result line
    .venv/bin/python bench/agreement_real.py --verbose  # distributions as well
    .venv/bin/python bench/agreement_real.py --quantiles  # other quantiles than the median

``--quantiles`` also scores every pair under each of :data:`QUANTILES` (the
``quantile`` of :func:`models.agreement.dissimilarity`) and prints, for each, the ROC
AUC of same against different pairs on the calibration subjects and on the held-out
ones, with the threshold the rule above would give it. (The median is kept although
the 70th percentile scores higher here: docs/agreement.md.)

Prints ONE line (last): the shipped threshold, the calibration choice, held-out error
rates.
"""

from __future__ import annotations

import argparse
import itertools
import os
import sys
import time
from collections import defaultdict
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from models import agreement  # noqa: E402
from models.datasets import DatasetError, list_msr_action3d, read_msr_action3d  # noqa: E402

#: Largest share of real repeats the threshold may turn down: asking a child with
#: cerebral palsy to repeat a movement that was right costs effort and patience; with
#: three demonstrations, about one lesson in ten then asks for a fourth.
MAX_REJECTED = 0.05
#: The quantiles of the matched frames' distances compared by ``--quantiles``.
QUANTILES = (0.5, 0.6, 0.65, 0.7, 0.75, 0.8, 0.85, 0.9)
CALIBRATION_SUBJECTS = (1, 3, 5, 7, 9)
HELD_OUT_SUBJECTS = (2, 4, 6, 8, 10)


def load(root: Path) -> dict[tuple[int, int], list[np.ndarray]]:
    """Every readable sequence, by (subject, action), in repetition order."""
    out: dict[tuple[int, int], list[np.ndarray]] = defaultdict(list)
    for e in sorted(list_msr_action3d(root, protocol=False), key=lambda e: e.repetition):
        try:
            out[(e.subject, e.action)].append(read_msr_action3d(e.path).frames)
        except DatasetError:
            continue
    return out


def pairs(
    seqs: dict[tuple[int, int], list[np.ndarray]],
    subjects: tuple[int, ...],
    quantile: float = agreement.QUANTILE,
) -> tuple[np.ndarray, np.ndarray]:
    """Dissimilarities (at ``quantile``) of the same pairs and of the different pairs
    of ``subjects``."""
    same, diff = [], []
    for s in subjects:
        actions = sorted(a for q, a in seqs if q == s)
        for a in actions:
            reps = itertools.combinations(seqs[(s, a)], 2)
            same += [agreement.dissimilarity(x, y, quantile=quantile) for x, y in reps]
        for a, b in itertools.combinations(actions, 2):
            x, y = seqs[(s, a)][0], seqs[(s, b)][0]
            diff.append(agreement.dissimilarity(x, y, quantile=quantile))
    return np.array(same), np.array(diff)


def threshold_for(same: np.ndarray) -> float:
    """The smallest threshold (to 0.01) that rejects at most :data:`MAX_REJECTED` of
    the ``same`` pairs."""
    return float(np.ceil(np.quantile(same, 1.0 - MAX_REJECTED) * 100.0) / 100.0)


def auc(same: np.ndarray, diff: np.ndarray) -> float:
    """ROC AUC of the dissimilarity telling different pairs from same pairs."""
    from sklearn.metrics import roc_auc_score

    truth = np.r_[np.zeros(len(same)), np.ones(len(diff))]
    return float(roc_auc_score(truth, np.r_[same, diff]))


def compare_quantiles(seqs: dict[tuple[int, int], list[np.ndarray]]) -> None:
    """Print, for each of :data:`QUANTILES`, the calibration and held-out ROC AUC and
    the threshold the calibration rule gives it."""
    for q in QUANTILES:
        cs, cd = pairs(seqs, CALIBRATION_SUBJECTS, q)
        hs, hd = pairs(seqs, HELD_OUT_SUBJECTS, q)
        t = threshold_for(cs)
        print(
            f"quantile {q:.2f}{' (shipped)' if q == agreement.QUANTILE else ''}: "
            f"calibration AUC {auc(cs, cd):.3f}, held-out AUC {auc(hs, hd):.3f}; "
            f"threshold {t:.2f}: held-out same rejected {100 * np.mean(hs > t):.1f} %, "
            f"different accepted {100 * np.mean(hd <= t):.1f} %"
        )


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--verbose", action="store_true")
    p.add_argument("--quantiles", action="store_true", help="compare the measure's quantiles")
    args = p.parse_args()
    data = Path(os.environ.get("NAOMI_SHARED_DATA", ROOT.parent / "shared" / "data"))
    t0 = time.perf_counter()
    seqs = load(data / "msr-action3d")
    if not seqs:
        print(f"agreement on real repeats: no MSR Action3D sequences under {data}")
        return 1
    cs, cd = pairs(seqs, CALIBRATION_SUBJECTS)
    hs, hd = pairs(seqs, HELD_OUT_SUBJECTS)
    chosen = threshold_for(cs)
    shipped = agreement.BODY_THRESHOLD
    if args.verbose:
        q = [5, 25, 50, 75, 95]
        for name, s, d in (("calibration", cs, cd), ("held-out", hs, hd)):
            print(
                f"{name}: same pairs n={len(s)} percentiles {q}: "
                f"{np.round(np.percentile(s, q), 2).tolist()}"
            )
            print(
                f"{name}: different pairs n={len(d)} percentiles {q}: "
                f"{np.round(np.percentile(d, q), 2).tolist()}"
            )
        for t in sorted({0.72, chosen, shipped, 1.0, 1.2}):
            print(
                f"threshold {t:.2f}: held-out same rejected {100 * np.mean(hs > t):.1f} %, "
                f"different accepted {100 * np.mean(hd <= t):.1f} %"
            )
    if args.quantiles:
        compare_quantiles(seqs)
    print(
        f"agreement on real repeats (MSR Action3D): body threshold {shipped} (calibration "
        f"choice {chosen:.2f}, rejects <= {100 * MAX_REJECTED:.0f} % of {len(cs)} same "
        f"pairs, accepts {100 * np.mean(cd <= chosen):.1f} % of {len(cd)} different): "
        f"held-out same rejected {100 * np.mean(hs > shipped):.1f} % of {len(hs)}, "
        f"different accepted {100 * np.mean(hd <= shipped):.1f} % of {len(hd)} "
        f"({time.perf_counter() - t0:.0f} s)"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
