"""Generation speed of the synthetic human: one 5 s performance (30 Hz, sensor noise
on, as ``synthetic_dataset`` makes them), per movement.

Each movement is performed ``--repeats`` times by random people (:meth:`Body.random`);
the line gives the median over all movements of their median CPU time (process
time: less sensitive than wall time to other work on the machine), the slowest
movement's median, and the median of the library movements alone (the classifier's
training set is ~1000 such windows). The machine's load average is printed too.
Target: well under 20 ms per 5 s performance.

    .venv/bin/python bench/synthetic.py
    .venv/bin/python bench/synthetic.py --repeats 40
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from models.human import (  # noqa: E402
    ALL_MOVEMENTS,
    LIBRARY_MOVEMENTS,
    Body,
    perform,
)

TARGET_MS = 20.0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=20, help="performances per movement")
    args = ap.parse_args()
    perform("goodbye", rng=0)  # imports and caches warm
    per: dict[str, float] = {}
    for m in ALL_MOVEMENTS:
        times = []
        for i in range(args.repeats):
            body = Body.random(i)
            t0 = time.process_time()
            perform(m, body, duration_s=5.0, dropout=0.01, rng=i)
            times.append((time.process_time() - t0) * 1000.0)
        per[m] = statistics.median(times)
    slowest = max(per, key=per.__getitem__)
    overall = statistics.median(per.values())
    library = statistics.median(per[m] for m in LIBRARY_MOVEMENTS)
    load = os.getloadavg()[0]
    print(
        f"synthetic 5 s performance: median {overall:.1f} ms over {len(per)} movements "
        f"(library {library:.1f} ms), slowest {slowest} {per[slowest]:.1f} ms; "
        f"target < {TARGET_MS:.0f} ms; load {load:.1f}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
