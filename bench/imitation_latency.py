"""Imitation latency: skeleton frames from one process → ``robot/command`` seen by another.

A sender process publishes skeleton frames at 30 Hz to a daemon (``naomi run``, its own
process), each right after a raw Zenoh ping to this process. Both the sender and this
process are Zenoh clients of the daemon's session (as stand-alone adapters and outside
clients are), so the ping travels the same route as the frame — sender → the daemon's
Zenoh runtime → this process — without naomi's code on the way. The ping goes first:
the daemon's Zenoh runtime handles one link's messages in order, and a ping sent after
the frame would wait for naomi's subscriber callback and hide that time in the hop.
Per frame:

- path = command arrival − ping send (the route + naomi's own work);
- hop  = ping arrival − ping send (the same route, raw Zenoh, measured in the same run);
- own  = path − hop (naomi's share: validation, queue, retargeting, publishing).

Two runs: the daemon holding a CPU latency request of 0 µs (``imitation.cpu_latency_us:
0``, :mod:`app.cpu_latency`: idle CPUs poll instead of sleeping, so a frame's work
does not start on cold caches), then without a request (the default). Prints one line:
p50/p99 of path, hop and own for both (target: own p99 < 1 ms, with the request; the
run stops with an error when the daemon cannot make it — it needs root).
Usage: python bench/imitation_latency.py [--seconds 30]
"""

from __future__ import annotations

import argparse
import bisect
import json
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np
import zenoh

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from tests.conftest import free_port  # noqa: E402
from tests.procs import Proc, write_config  # noqa: E402
from tests.test_bus_processes import raw_session  # noqa: E402

SENDER = r"""
import json, math, sys, time
import zenoh
port, seconds = int(sys.argv[1]), float(sys.argv[2])
conf = zenoh.Config()
conf.insert_json5("mode", '"client"')
conf.insert_json5("connect/endpoints", json.dumps([f"tcp/127.0.0.1:{port}"]))
conf.insert_json5("listen/endpoints", "[]")
conf.insert_json5("scouting/multicast/enabled", "false")
s = zenoh.open(conf)
skel = s.declare_publisher("naomi/nao/skeleton")
ping = s.declare_publisher("bench/ping")
time.sleep(1.0)
z = 2.2
def frame(t):
    w = 0.15 * math.sin(6 * t)
    return {"head": (0, 0.65, z), "neck": (0, 0.45, z), "torso": (0, 0.2, z),
            "left_shoulder": (-0.18, 0.42, z), "left_elbow": (-0.22, 0.15, z),
            "left_hand": (-0.24, -0.1, z), "right_shoulder": (0.18, 0.42, z),
            "right_elbow": (0.35, 0.55, z), "right_hand": (0.35 + w, 0.85, z - 0.05),
            "left_hip": (-0.1, -0.05, z), "right_hip": (0.1, -0.05, z)}
start = time.monotonic()
n = 0
while time.monotonic() - start < seconds:
    n += 1
    payload = json.dumps({"t": n / 30.0, "joints": frame(n / 30.0)})
    sent = time.time()
    ping.put(json.dumps({"sent": sent}))  # first: its forwarding never waits for naomi's
    skel.put(payload)
    nxt = start + n / 30.0
    time.sleep(max(0.0, nxt - time.monotonic()))
print("sent", n, flush=True)
s.close()
"""


def measure(seconds: float, cpu_latency_us: int | None) -> tuple[int, dict[str, list[float]]]:
    """One run: frames sent, and the path/hop/own delays (seconds) of each command."""
    tmp = Path(tempfile.mkdtemp(prefix="naomi-bench-"))
    port = free_port()
    cfg = write_config(
        tmp, port, log_level="WARNING", imitation={"cpu_latency_us": cpu_latency_us}
    )
    daemon = Proc(["run", "--config", str(cfg)])
    try:
        daemon.wait_for(lambda line: "daemon ready" in line, 120)
        if any("imitation.cpu_latency_us" in line for line in daemon.lines):
            raise SystemExit(
                "imitation_latency: the daemon could not hold the CPU latency request "
                "(needs write access to /dev/cpu_dma_latency)"
            )
        s = raw_session(port, mode="client")
        lock = threading.Lock()
        pings: list[tuple[float, float]] = []  # (sent, arrived)
        commands: list[float] = []

        def on_ping(sample: zenoh.Sample) -> None:
            now = time.time()
            sent = json.loads(sample.payload.to_bytes())["sent"]
            with lock:
                pings.append((sent, now))

        def on_command(sample: zenoh.Sample) -> None:
            now = time.time()
            with lock:
                commands.append(now)

        subs = [
            s.declare_subscriber("bench/ping", on_ping),
            s.declare_subscriber("naomi/nao/robot/command", on_command),
        ]
        list(s.get("naomi/nao/status", timeout=5.0))
        sender = subprocess.run(
            [sys.executable, "-c", SENDER, str(port), str(seconds)],
            capture_output=True, text=True, timeout=seconds + 60, check=True,
        )
        time.sleep(0.5)
        for sub in subs:
            sub.undeclare()
        s.close()
    finally:
        daemon.stop()
    n_sent = int(sender.stdout.split()[-1])
    pings.sort()
    sent_times = [p[0] for p in pings]
    out: dict[str, list[float]] = {"path": [], "hop": [], "own": []}
    for arrived in commands:
        i = bisect.bisect_right(sent_times, arrived) - 1
        if i < 0:
            continue
        sent, ping_arrival = pings[i]
        d_path, d_hop = arrived - sent, ping_arrival - sent
        if d_path > 1.0 / 30.0:
            continue  # not this frame's command (only when frames are dropped)
        out["path"].append(d_path)
        out["hop"].append(d_hop)
        out["own"].append(d_path - d_hop)
    return n_sent, out


def _ms(xs: list[float], q: float) -> float:
    return float(np.percentile(np.asarray(xs) * 1000.0, q)) if xs else float("nan")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seconds", type=float, default=30.0)
    args = ap.parse_args()
    parts = []
    verdict = "NOT met"
    for label, request in (("CPU latency request 0 us", 0), ("no request", None)):
        n_sent, d = measure(args.seconds, request)
        if request == 0 and d["own"] and _ms(d["own"], 99) < 1.0:
            verdict = "met"
        parts.append(
            f"{label}: {len(d['path'])}/{n_sent} frames -> robot/command, "
            f"path p50 {_ms(d['path'], 50):.3f} p99 {_ms(d['path'], 99):.3f} ms, "
            f"raw zenoh hop p50 {_ms(d['hop'], 50):.3f} p99 {_ms(d['hop'], 99):.3f} ms, "
            f"naomi's own share p50 {_ms(d['own'], 50):.3f} p99 {_ms(d['own'], 99):.3f} ms"
        )
    print(
        "imitation_latency: " + "; ".join(parts)
        + f" (target own p99 < 1 ms with imitation.cpu_latency_us: 0: {verdict})"
    )


if __name__ == "__main__":
    main()
