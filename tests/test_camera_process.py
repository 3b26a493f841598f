"""The camera source in its own process: started by the daemon, seen in ``naomi
status``, restarted with back-off after a crash; ``naomi record`` of it replays."""

from __future__ import annotations

import os
import re
import signal
import time
from pathlib import Path
from typing import Any

import pytest

pytest.importorskip("mediapipe.python.solutions.pose", reason="the camera extra is not installed")

from adapters.messages import SkeletonFrame
from adapters.skeleton.replay import ReplaySettings, load_events
from tests.camera_helpers import person_video
from tests.procs import daemon, run_cli, status, write_config


def wait_status(config: Path, check: Any, timeout: float = 60.0) -> dict[str, Any]:
    deadline = time.monotonic() + timeout
    last = None
    while time.monotonic() < deadline:
        last = status(config, timeout=2.0)
        if last is not None and check(last):
            return last
        time.sleep(0.3)
    raise AssertionError(f"status never matched; last: {last}")


def skeleton_pid(st: dict[str, Any]) -> int | None:
    detail = st["adapters"].get("skeleton", {}).get("detail") or ""
    m = re.search(r"pid (\d+)", detail)
    return int(m.group(1)) if m else None


def test_camera_process_is_supervised_and_recorded(tmp_path: Path, port: int) -> None:
    video = person_video(tmp_path / "person.avi", seconds=2.0)
    config = write_config(
        tmp_path, port,
        skeleton={"adapter": "camera", "path": str(video), "loop": True, "restart_max_s": 2.0},
    )  # fmt: skip
    with daemon(config) as d:
        st = wait_status(config, lambda s: s["adapters"].get("skeleton", {}).get("alive"))
        pid = skeleton_pid(st)
        assert pid is not None and pid != d.popen.pid
        assert "own process" in st["adapters"]["skeleton"]["detail"]

        # a recording of the camera session replays like any recording
        out = tmp_path / "camera.jsonl"
        rec = run_cli(["record", "--config", str(config), "-o", str(out), "--frames", "15"],
                      timeout=60)  # fmt: skip
        assert rec.returncode == 0, rec.stderr
        events = load_events(ReplaySettings(path=str(out)))
        frames = [e.message for e in events if isinstance(e.message, SkeletonFrame)]
        assert len(frames) == 15 and all(f.user >= 1 for f in frames)
        assert "left_shoulder" in frames[0].joints

        # the pose model's process crashes: the daemon sees it and it comes back
        os.kill(pid, signal.SIGKILL)
        wait_status(config, lambda s: not s["adapters"]["skeleton"]["alive"], timeout=30)
        st = wait_status(
            config,
            lambda s: s["adapters"]["skeleton"]["alive"] and skeleton_pid(s) not in (None, pid),
            timeout=60,
        )
        assert "restarted 1x" in st["adapters"]["skeleton"]["detail"]
        assert "killed by SIGKILL" in st["adapters"]["skeleton"]["detail"]
        assert d.popen.poll() is None  # the daemon itself never stopped
        new_pid = skeleton_pid(st)
    assert new_pid is not None
    deadline = time.monotonic() + 15
    while time.monotonic() < deadline:  # the child is gone with the daemon
        try:
            os.kill(new_pid, 0)
        except ProcessLookupError:
            break
        time.sleep(0.2)
    else:
        os.kill(new_pid, signal.SIGKILL)
        raise AssertionError("the camera process outlived the daemon")


def test_preview_writes_png_and_gif(tmp_path: Path) -> None:
    from PIL import Image

    video = person_video(tmp_path / "person.avi", seconds=1.5)
    png, gif = tmp_path / "p.png", tmp_path / "p.gif"
    res = run_cli(["camera", "preview", "--path", str(video), "-o", str(png)])
    assert res.returncode == 0, res.stderr
    assert "/15 joints" in res.stdout and "legs/feet not seen" in res.stdout
    with Image.open(png) as im:
        assert im.size == (640, 480)
    res = run_cli(["camera", "preview", "--path", str(video), "-o", str(gif), "--seconds", "1"])
    assert res.returncode == 0, res.stderr
    with Image.open(gif) as im:
        assert getattr(im, "n_frames", 1) >= 8
    bad = run_cli(["camera", "preview", "--path", str(video), "-o", str(tmp_path / "p.bmp")])
    assert bad.returncode == 1 and ".png, .jpg or .gif" in bad.stderr


def test_faults_no_restart_can_mend_are_said_once(tmp_path: Path, port: int) -> None:
    """A missing file fails before any process starts; a file that is no video ends the
    process with the fatal status, and it is not started again."""
    from adapters.base import AdapterContext, FatalAdapterError, RecordingBus
    from app.bus import Bus
    from app.config import load_config
    from app.supervisor import AdapterProcess
    from app.wiring import build_adapter

    missing = write_config(tmp_path, port, skeleton={"adapter": "camera", "path": "nope.avi"})
    with pytest.raises(FatalAdapterError, match="no such video file"):
        build_adapter("skeleton", load_config(missing), RecordingBus(), AdapterContext())
    (tmp_path / "text.avi").write_text("not a video")
    config = write_config(tmp_path, port, skeleton={"adapter": "camera", "path": "text.avi"})
    cfg = load_config(config)
    listener = Bus(cfg, role="daemon")  # the child connects to the daemon's endpoint
    listener.setup()
    bus = RecordingBus()
    sup = build_adapter("skeleton", cfg, bus, AdapterContext())
    assert isinstance(sup, AdapterProcess)
    try:
        sup.setup()
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and not bus.messages("events"):
            time.sleep(0.1)
        time.sleep(1.0)  # a restart would come after 0.5 s
        assert sup.restarts == 0 and sup.pid is None
        assert "not restarted" in sup.status_detail
        (event,) = bus.messages("events")
        assert event.model_dump()["kind"] == "adapter"
    finally:
        sup.close()
        listener.close()
