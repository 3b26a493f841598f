"""Start-up time of ``naomi run`` as a user meets it (issue 17).

Three starts of the daemon in its own process (simulated robot, synthetic child, log
voice, a fresh store and cache in a temporary directory):

1. first start: builds the default library and trains the classifier;
2. warm start: the same store and cache;
3. warm start after three movements were learned (stored with their demonstrations, as
   a lesson stores them).

For each: seconds from the process start to ``status`` answering (the bus is up) and to
the machine imitating the child; for the first, how many progress lines were logged.
Prints ONE line.

    .venv/bin/python bench/startup.py
"""

from __future__ import annotations

import math
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from tests.conftest import free_port
from tests.procs import Proc, write_config
from tests.scenario_helpers import WireClient


def start(tmp: Path, store: Path, cache: Path) -> tuple[float, float, list[str]]:
    """(s to status answering, s to imitate, the daemon's output) of one start."""
    port = free_port()
    cfg = write_config(
        tmp, port, robot={"adapter": "sim"}, skeleton={"adapter": "synthetic"},
        store={"path": str(store)}, library={"builtin": True, "cache": str(cache)},
    )
    t0 = time.monotonic()
    proc = Proc(["run", "--config", str(cfg)])
    answered = imitating = float("nan")
    try:
        client = None
        while client is None:
            try:
                client = WireClient(port)
            except Exception:
                if proc.popen.poll() is not None or time.monotonic() - t0 > 600:
                    raise RuntimeError(proc.output()[-2000:]) from None
                time.sleep(0.05)
        try:
            while time.monotonic() - t0 < 600:
                st = client.status(timeout=1.0)
                if st is not None:
                    if math.isnan(answered):  # the first answer
                        answered = time.monotonic() - t0
                    if st["state"] == "imitate":
                        imitating = time.monotonic() - t0
                        break
                time.sleep(0.05)
        finally:
            client.close()
    finally:
        proc.stop()
    return answered, imitating, proc.lines


def learn_three(store: Path, cache: Path) -> None:
    """Three lessons of synthetic demonstrations, learned as the daemon's library does
    (set up first, as the daemon's is before any lesson: each lesson also updates the
    classifier cache)."""
    from app.config import config_from_dict
    from app.library import MovementLibrary
    from app.store import Store
    from fsm.interfaces import Demo
    from models.human import Body, perform

    cfg = config_from_dict({"store": {"path": str(store)},
                            "library": {"builtin": True, "cache": str(cache)}})
    with Store(store) as s:
        lib = MovementLibrary(cfg, s)
        lib.setup()
        for k, movement in enumerate(("punch", "arm_circles", "swim")):
            demos = []
            for rep in range(3):
                t, frames = perform(movement, Body.from_height(1.3), duration_s=4.0,
                                    style=k, rng=10 * k + rep)
                demos.append(Demo("body", t, frames))
            lib.learn(demos, f"lesson_{movement}")
        lib.wait_updated()


def main() -> int:
    with tempfile.TemporaryDirectory(prefix="naomi-startup-") as d:
        tmp = Path(d)
        store, cache = tmp / "naomi.db", tmp / "cache"
        a1, i1, out = start(tmp, store, cache)
        progress = sum("starting:" in line for line in out)
        a2, i2, _ = start(tmp, store, cache)
        learn_three(store, cache)
        a3, i3, _ = start(tmp, store, cache)
    print(
        f"startup: first start status {a1:.1f} s, imitate {i1:.1f} s ({progress} progress "
        f"lines); warm start status {a2:.1f} s, imitate {i2:.1f} s; after 3 learned "
        f"movements status {a3:.1f} s, imitate {i3:.1f} s"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
