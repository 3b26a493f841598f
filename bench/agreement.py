"""Choose and check the demonstration-agreement thresholds of :mod:`models.agreement`.

Synthetic lessons (:mod:`models.human`): a person (height 1.0-1.85 m, one style per
person and movement) repeats a movement three times — as separate performances (each
repetition its own sensor noise and ±10 % speed and amplitude) and as demonstrations
cut from one continuous stream (starting where the last one ended, stopped a little
early or late) — pairs of the *same* movement — and does two different movements —
pairs of *different* movements. The dissimilarity of every pair is computed in body
space and, retargeted to NAO's arm angles, in joint space. On the calibration people
(seeds 0-…) the threshold is the smallest that rejects at most 1 % of the same pairs
(:data:`MAX_REJECTED`); on held-out people (other seeds) the error rates of the shipped
thresholds are measured. The shipped skeleton threshold itself is chosen on real
repeats (``bench/agreement_real.py``); for it, this bench's choice is information.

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
from models.human import ALL_MOVEMENTS, Body, Performer, Step, perform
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


def streamed_lesson(
    movement: str, person: int, style: int, height: float
) -> list[np.ndarray]:
    """Three demonstrations cut from one continuous stream, as the daemon records them:
    the person starts a little before or after "start", lowers the arms at the end, and
    "stop" comes a little early or late (4-6 s, from a few frames before the end of the
    movement to a few after)."""
    g = np.random.default_rng(20_000 * person + zlib.crc32(movement.encode()) % 97)
    performer = Performer(Body.from_height(height), rate_hz=30.0, rng=int(g.integers(1 << 30)))
    demos = []
    for _ in range(3):
        seconds = float(g.uniform(4.0, 6.0))
        performer.set_steps([Step(movement, duration_s=seconds, style=style,
                                  speed=float(g.uniform(0.9, 1.1)))])
        demos.append(performer.next(int(seconds * 30) + int(g.integers(-10, 15))).frames)
        performer.set_steps([])
        performer.next(int(g.integers(15, 60)))  # "start" again after a pause
    return demos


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
            streamed = streamed_lesson(m, person, style, height)
            yield True, streamed[0], streamed[1]
            yield True, streamed[1], streamed[2]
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


#: Largest share of same-movement pairs the threshold may reject: asking a child with
#: cerebral palsy to repeat a movement that was right costs effort and patience, so a
#: right demonstration should rarely be refused; the price is some different pairs
#: accepted (reported).
MAX_REJECTED = 0.01


def best_threshold(same: np.ndarray, diff: np.ndarray) -> tuple[float, float]:
    """The smallest threshold (to 0.01) that rejects at most :data:`MAX_REJECTED` of the
    same-movement pairs, and the share of different pairs it accepts."""
    t = float(np.ceil(np.quantile(same, 1.0 - MAX_REJECTED) * 100.0) / 100.0)
    return t, float(np.mean(diff <= t))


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
            print(f"{space}: calibration threshold {chosen:.2f} (rejects <= "
                  f"{100 * MAX_REJECTED:.0f} % of same pairs, accepts {100 * err:.1f} % of "
                  f"different ones); shipped {shipped}")
        parts.append(f"{space} threshold {shipped} (calibration best {chosen:.2f}): held-out "
                     f"same rejected {100 * frr:.1f} % of {len(hs)}, different accepted "
                     f"{100 * far:.1f} % of {len(hd)}")
    print("agreement: " + "; ".join(parts) + f" ({time.perf_counter() - t0:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
