"""The camera skeleton source, whole: 640×480 video → OpenCV → BlazePose → mapping →
``skeleton`` message, with the daemon running.

A 640×480 Motion-JPEG video of a real person (the astronaut photograph of
scikit-image, swaying a few pixels) is played by ``skeleton: {adapter: camera}`` in its
own process, started by the daemon (``naomi run``: simulated robot, imitation — every
frame is retargeted and drives the robot). A client of the daemon's session counts the
``skeleton`` messages.

1. ``realtime: false`` (as fast as possible): frames per second of the whole source
   (target ≥ 25 Hz).
2. ``realtime: true`` (the video's own 30 fps, like a webcam): capture-to-message
   latency = arrival time − the message's ``t`` (the wall-clock time at which its image
   was read), p50 and p99 (target p50 < 50 ms).

Prints one line. Usage: python bench/camera.py [--seconds 20]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from adapters.messages import SUFFIX_SKELETON, SkeletonFrame  # noqa: E402
from app.bus import Bus  # noqa: E402
from app.config import load_config  # noqa: E402
from tests.camera_helpers import person_video  # noqa: E402
from tests.conftest import free_port  # noqa: E402
from tests.procs import daemon, write_config  # noqa: E402


def run(tmp: Path, video: Path, realtime: bool, seconds: float) -> tuple[float, list[float]]:
    """(messages per second, latencies in s) of one daemon run."""
    port = free_port()
    config = write_config(
        tmp,
        port,
        skeleton={"adapter": "camera", "path": str(video), "loop": True, "realtime": realtime},
        robot={"adapter": "sim"},
    )
    arrivals: list[float] = []
    latency: list[float] = []
    lock = threading.Lock()

    def on_frame(msg: SkeletonFrame) -> None:
        now = time.time()
        with lock:
            arrivals.append(time.monotonic())
            latency.append(now - msg.t)

    with daemon(config, timeout=120):
        bus = Bus(load_config(config), role="client")
        bus.setup()
        try:
            bus.subscribe(SUFFIX_SKELETON, SkeletonFrame, on_frame)
            deadline = time.monotonic() + 60
            while time.monotonic() < deadline and len(arrivals) < 30:
                time.sleep(0.1)  # the child loads the model; then warm up
            with lock:
                arrivals.clear()
                latency.clear()
            time.sleep(seconds)
            with lock:
                got, lat = list(arrivals), list(latency)
        finally:
            bus.close()
    if len(got) < 2:
        raise SystemExit(f"camera bench: only {len(got)} skeleton messages arrived")
    fps = (len(got) - 1) / (got[-1] - got[0])
    return fps, lat


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=20.0, help="seconds measured per run")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="naomi-bench-camera-") as d:
        tmp = Path(d)
        video = person_video(tmp / "person.avi", seconds=10.0)
        fast_fps, _ = run(tmp, video, False, args.seconds)
        rt_fps, lat = run(tmp, video, True, args.seconds)
    ms = np.array(lat) * 1000.0
    print(
        f"camera: 640x480 BlazePose full, daemon running (sim robot): as fast as possible "
        f"{fast_fps:.1f} fps (target >= 25); at the video's 30 fps {rt_fps:.1f} fps, "
        f"capture->skeleton p50 {np.percentile(ms, 50):.1f} ms p99 {np.percentile(ms, 99):.1f} "
        f"ms (target p50 < 50)"
    )


if __name__ == "__main__":
    main()
