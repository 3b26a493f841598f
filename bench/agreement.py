"""Choose and check the demonstration-agreement thresholds of :mod:`models.agreement`.

Synthetic lessons (:mod:`models.human`): a person (height 1.0-1.85 m, one style per
person and movement) repeats a movement three times (each repetition its own sensor
noise and ±10 % speed and amplitude) — pairs of the *same* movement — and does two
different movements in a row — pairs of *different* movements. The dissimilarity of
every pair is computed in body space and, retargeted to NAO's arm angles, in joint
space. On the calibration people (seeds 0-…) the threshold with the smallest balanced
error is chosen; on held-out people (other seeds) the error rates of the shipped
thresholds are measured.

    .venv/bin/python bench/agreement.py            # one result line
    .venv/bin/python bench/agreement.py --verbose  # distributions and the chosen values

Prints ONE line: the shipped thresholds and their held-out error rates.
"""

from __future__ import annotations

import argparse
import sys
import time
import zlib
from collections.abc import Iterator
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from models import agreement
from models.body import JOINTS
from models.human import ALL_MOVEMENTS, Body, perform
from models.nao import KINESTHETIC_JOINTS
from models.retarget import Retargeter

#: Movements a child may demonstrate (not the behaviours "still"/"random").
TAUGHT = tuple(m for m in ALL_MOVEMENTS if m not in ("still", "random"))


def lesson(movement: str, person: int, rep: int, style: int, height: float) -> np.ndarray:
    """One demonstration (T, 15, 3) of ``movement`` by ``person`` (repetition ``rep``)."""
    g = np.random.default_rng(10_000 * person + 100 * rep + zlib.crc32(movement.encode()) % 97)
    _, frames = perform(
        movement,
        Body.from_height(height),
        duration_s=float(g.uniform(5.0, 7.0)),
        style=style,
        speed=float(g.uniform(0.9, 1.1)),
        amplitude=float(g.uniform(0.9, 1.1)),
        rng=int(g.integers(1 << 30)),
    )
    return frames


def joint_space(frames: np.ndarray) -> np.ndarray:
    """What kinesthetic teaching would record for the same arm motion: NAO's arm
    angles (the retargeted imitation joints; wrist and hand held)."""
    rt = Retargeter(mirror=False)
    rows = []
    for i, f in enumerate(frames):
        joints = {name: f[k] for k, name in enumerate(JOINTS) if np.isfinite(f[k]).all()}
        angles = rt.update(joints, i / 30.0)
        rows.append([angles.get(n, 0.0) for n in KINESTHETIC_JOINTS])
    return np.asarray(rows, dtype=np.float64)


def pairs(people: range) -> Iterator[tuple[bool, np.ndarray, np.ndarray]]:
    """(same movement?, demo a, demo b) for every person in ``people``."""
    for person in people:
        g = np.random.default_rng(person)
        height = float(g.uniform(1.0, 1.85))
        moves = list(g.permutation(TAUGHT))
        demos = {}
        for m in moves[:4]:
            style = int(g.integers(1 << 20))
            demos[m] = [lesson(m, person, rep, style, height) for rep in range(3)]
        for reps in demos.values():
            yield True, reps[0], reps[1]
            yield True, reps[1], reps[2]
        names = list(demos)
        for i in range(len(names)):
            for j in range(i + 1, len(names)):
                yield False, demos[names[i]][0], demos[names[j]][1]


def scores(people: range) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    out: dict[str, tuple[list[float], list[float]]] = {"body": ([], []), "joint": ([], [])}
    for same, a, b in pairs(people):
        for space in ("body", "joint"):
            if space == "body":
                d = agreement.dissimilarity(a, b)
            else:
                d = agreement.dissimilarity(
                    joint_space(a), joint_space(b), columns=KINESTHETIC_JOINTS
                )
            out[space][0 if same else 1].append(d)
    return {k: (np.asarray(s), np.asarray(d)) for k, (s, d) in out.items()}


def best_threshold(same: np.ndarray, diff: np.ndarray) -> tuple[float, float]:
    """The threshold with the smallest balanced error (ties: the middle of the best
    range), and that error."""
    cands = np.unique(np.concatenate([same, diff]))
    mids = np.concatenate([[cands[0] - 1e-6], (cands[:-1] + cands[1:]) / 2, [cands[-1] + 1e-6]])
    errs = np.array([0.5 * (np.mean(same > t) + np.mean(diff <= t)) for t in mids])
    best = np.flatnonzero(errs == errs.min())
    return float(np.median(mids[best])), float(errs.min())


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--calibration", type=int, default=24, help="people to choose on")
    p.add_argument("--held-out", type=int, default=24, help="people to check on")
    p.add_argument("--verbose", action="store_true")
    args = p.parse_args()
    t0 = time.perf_counter()
    cal = scores(range(args.calibration))
    held = scores(range(1000, 1000 + args.held_out))
    parts = []
    for space, shipped in (("body", agreement.BODY_THRESHOLD),
                           ("joint", agreement.ARM_THRESHOLD)):
        same, diff = cal[space]
        chosen, err = best_threshold(same, diff)
        hs, hd = held[space]
        frr, far = float(np.mean(hs > shipped)), float(np.mean(hd <= shipped))
        if args.verbose:
            q = [5, 25, 50, 75, 95]
            print(f"{space}: same pairs n={len(same)} percentiles {q}: "
                  f"{np.round(np.percentile(same, q), 3).tolist()}")
            print(f"{space}: different pairs n={len(diff)} percentiles {q}: "
                  f"{np.round(np.percentile(diff, q), 3).tolist()}")
            print(f"{space}: calibration threshold {chosen:.3f} (balanced error {err:.3f}); "
                  f"shipped {shipped}")
        parts.append(f"{space} threshold {shipped} (calibration best {chosen:.2f}): held-out "
                     f"same rejected {100 * frr:.1f} % of {len(hs)}, different accepted "
                     f"{100 * far:.1f} % of {len(hd)}")
    print("agreement: " + "; ".join(parts) + f" ({time.perf_counter() - t0:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
