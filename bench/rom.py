"""Range-of-motion error on synthetic people with known arm angles (models.rom).

Each synthetic person (``tests/rom_people.py``: 1.0–1.85 m, placed and turned at random,
Kinect-v1-like sensor noise, one arm often limited as in hemiplegia) goes through a
range-of-motion routine; the estimate from the skeleton at the 10 Hz a session keeps is
compared with the true angles by the same definitions (sectors, sustained extremes).

    .venv/bin/python bench/rom.py [--people 40] [--no-noise]

Prints ONE line: the mean absolute error (and the 95th percentile) in degrees per measure.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from models import rom
from tests.rom_people import synthetic_session, true_rom


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--people", type=int, default=40)
    ap.add_argument("--seed", type=int, default=1000, help="first person's seed")
    ap.add_argument("--no-noise", action="store_true", help="without the sensor model")
    args = ap.parse_args()
    start = time.perf_counter()
    errs: dict[str, list[float]] = {m: [] for m in rom.MEASURES}
    for seed in range(args.seed, args.seed + args.people):
        s = synthetic_session(seed, noise=not args.no_noise)
        idx = np.arange(0, len(s.times), 3)
        t = s.times[idx]
        est = rom.rom(s.frames[idx], t)
        for side in rom.SIDES:
            truth = true_rom(s, side, t, idx)
            for m in rom.MEASURES:
                value = getattr(est[side], m).deg
                if value is not None:
                    errs[m].append(abs(value - truth[m]))
    parts = [
        f"{m} MAE {np.mean(v):.1f} deg (p95 {np.percentile(v, 95):.1f}, n {len(v)})"
        for m, v in errs.items()
    ]
    noise = "no sensor noise" if args.no_noise else "Kinect-v1-like noise"
    print(f"rom on {args.people} synthetic people at 10 Hz, {noise}: " + "; ".join(parts)
          + f" [{time.perf_counter() - start:.0f} s]")


if __name__ == "__main__":
    main()
