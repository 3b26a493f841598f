"""The therapist's page: click on STOP → ``control/estop`` on the bus, and the page's
update rate, in a real browser.

Three processes as in use: a daemon (``naomi run``: the synthetic child at 30 Hz, the
simulated robot), the page's server (``naomi web``, a Zenoh client of the daemon) and
headless Chromium (Debian's ``chromium`` driven by Playwright, in this process). This
process also holds a plain Zenoh session on the daemon that subscribes to
``control/estop`` and ``events``.

- **click → control/estop**: Playwright clicks the stop button; the page notes the time
  of the press (its ``pointerdown`` handler, epoch ms, ``window.__naomi.estops``); the
  latency is the arrival of the ``control/estop`` publication at this process's
  subscriber minus that time (the same machine, the same clock). Also **click → estop
  event**: the daemon's ``events`` kind ``estop`` (its governor latched). Between two
  clicks the page's Resume button lets the robot move again (the daemon's ``resumed``
  event is awaited).
- **update rate**: pose updates the page drew per second (``window.__naomi.poses``,
  one per animation frame that had a new pose) over ``--seconds`` with the child in
  view, against the daemon's 30 Hz skeleton stream and ``web.pose_hz`` (default 20).

Prints one line. Usage: python bench/web.py [--clicks 60] [--seconds 10]
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np
import zenoh

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from tests.conftest import free_port  # noqa: E402
from tests.procs import Proc, write_config  # noqa: E402
from tests.test_bus_processes import raw_session  # noqa: E402
from tests.web_helpers import browser, chromium_path, new_page  # noqa: E402


class Arrivals:
    """Arrival times (epoch s) of ``control/estop`` and of the daemon's estop/resumed
    events, as a plain Zenoh subscriber sees them."""

    def __init__(self, session: zenoh.Session, base: str) -> None:
        self.cond = threading.Condition()
        self.estops: list[float] = []
        self.events: dict[str, list[float]] = {"estop": [], "resumed": []}

        def on_estop(_: zenoh.Sample) -> None:
            now = time.time()
            with self.cond:
                self.estops.append(now)
                self.cond.notify_all()

        def on_event(sample: zenoh.Sample) -> None:
            now = time.time()
            kind = json.loads(sample.payload.to_bytes()).get("kind")
            if kind in self.events:
                with self.cond:
                    self.events[kind].append(now)
                    self.cond.notify_all()

        self.subs = [session.declare_subscriber(f"{base}/control/estop", on_estop),
                     session.declare_subscriber(f"{base}/events", on_event)]

    def wait(self, what: list[float], n: int, timeout: float = 10.0) -> float:
        """The ``n``-th arrival in ``what`` (waiting for it)."""
        with self.cond:
            if not self.cond.wait_for(lambda: len(what) >= n, timeout):
                raise SystemExit(f"web: nothing arrived within {timeout:.0f} s")
            return what[n - 1]

    def close(self) -> None:
        for s in self.subs:
            s.undeclare()


def _ms(xs: list[float], q: float) -> float:
    return float(np.percentile(np.asarray(xs) * 1000.0, q))


def run(clicks: int, seconds: float) -> str:
    tmp = Path(tempfile.mkdtemp(prefix="naomi-bench-web-"))
    port, web_port = free_port(), free_port()
    config = write_config(tmp, port, log_level="WARNING", skeleton={"adapter": "synthetic"},
                          robot={"adapter": "sim"})
    daemon = Proc(["run", "--config", str(config)])
    web: Proc | None = None
    try:
        daemon.wait_for(lambda line: "daemon ready" in line, 120)
        web = Proc(["web", "--config", str(config), "--port", str(web_port), "--no-previews"])
        web.wait_for(lambda line: "the therapist's page is at" in line, 60)
        session = raw_session(port, mode="client")
        arrivals = Arrivals(session, "naomi/nao")
        try:
            with browser() as b:
                page: Any = new_page(b)
                page.goto(f"http://127.0.0.1:{web_port}/")
                page.wait_for_function("window.__naomi.online === true", timeout=30_000)
                page.wait_for_function(
                    "window.__naomi.live && window.__naomi.live.state === 'imitate'",
                    timeout=30_000)
                # the update rate, the child moving in view
                n0, t0 = page.evaluate("window.__naomi.poses"), time.monotonic()
                time.sleep(seconds)
                rate = (page.evaluate("window.__naomi.poses") - n0) / (time.monotonic() - t0)
                to_bus: list[float] = []
                to_event: list[float] = []
                for i in range(1, clicks + 1):
                    page.click("#estop")
                    bus = arrivals.wait(arrivals.estops, i)
                    event = arrivals.wait(arrivals.events["estop"], i)
                    pressed = page.evaluate("window.__naomi.estops")[-1] / 1000.0
                    to_bus.append(bus - pressed)
                    to_event.append(event - pressed)
                    page.click("#resume")
                    arrivals.wait(arrivals.events["resumed"], i)
                    time.sleep(0.3)  # the page takes one press per 250 ms
        finally:
            arrivals.close()
            session.close()
    finally:
        if web is not None:
            web.stop()
        daemon.stop()
    return (f"web: click -> control/estop p50 {_ms(to_bus, 50):.1f} ms p99 "
            f"{_ms(to_bus, 99):.1f} ms, click -> estop event p50 {_ms(to_event, 50):.1f} "
            f"ms p99 {_ms(to_event, 99):.1f} ms ({clicks} clicks); page pose updates "
            f"{rate:.1f} Hz with the daemon's skeleton at 30 Hz (web.pose_hz 20, "
            f"target >= 10 Hz)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--clicks", type=int, default=60)
    ap.add_argument("--seconds", type=float, default=10.0)
    args = ap.parse_args()
    if chromium_path() is None:
        raise SystemExit("web: chromium is not installed (apt-get install chromium)")
    print(run(args.clicks, args.seconds))


if __name__ == "__main__":
    main()
