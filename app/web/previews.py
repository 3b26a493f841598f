"""Animated previews of the stored movements: the simulated NAO performing each one.

A preview is rendered from what the daemon answers on ``movements/<name>`` (the
signature's times and trajectory; body space retargeted to NAO's arms as the daemon
does for "show me", joint space as stored) by the GIF renderer of ``naomi movements
render`` (:func:`adapters.robot.render.render_motion`, pybullet's software renderer),
in a child process at low priority so that the page and the robot never wait for it.
Previews are cached on disk by a hash of what they show, so a renamed movement keeps
its preview and a re-taught one gets a new one.

Run as a module it renders one job: ``python -m app.web.previews JOB.json OUT.gif``.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import queue
import subprocess
import sys
import threading
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

log = logging.getLogger(__name__)

#: Bumped when the look of the previews changes (invalidates the cache).
PREVIEW_VERSION = 2
#: Frames per second and size (pixels) of a preview.
FPS = 10.0
SIZE = (240, 200)
#: Seconds the robot gets to reach the first pose (as the daemon's reproductions).
LEAD_IN_S = 0.8
#: Longest a rendering may take before it is given up, s.
RENDER_TIMEOUT_S = 120.0


def motion_of(info: Mapping[str, Any], *, mirror: bool) -> tuple[list[str], list[float],
                                                                 list[list[float]]]:
    """A ``movements/<name>`` answer → the robot's motion (names, times (T,), angles
    (T, len(names))). Raises ValueError when the answer has no usable signature."""
    try:
        space = info["space"]
        columns = [str(c) for c in info["columns"]]
        times = np.asarray(info["times"], dtype=np.float64)
        traj = np.asarray(info["trajectory"], dtype=np.float64)
    except (KeyError, TypeError, ValueError) as err:
        raise ValueError(f"the movement's answer has no usable signature ({err})") from None
    if traj.ndim != 2 or traj.shape != (times.size, len(columns)) or times.size < 2:
        raise ValueError(f"the signature's shape {traj.shape} does not fit its "
                         f"{times.size} times and {len(columns)} columns")
    if not (np.isfinite(traj).all() and np.isfinite(times).all()):
        raise ValueError("the signature holds values that are not finite")
    times = times - times[0] + LEAD_IN_S
    if space == "joint":
        return columns, times.tolist(), traj.tolist()
    from models.body import JOINTS, N_JOINTS
    from models.nao import IMITATION_JOINTS
    from models.retarget import Retargeter

    if traj.shape[1] != 3 * N_JOINTS:
        raise ValueError(f"a body-space signature has {3 * N_JOINTS} columns, not {traj.shape[1]}")
    retarget = Retargeter(mirror=mirror)
    rows = []
    for frame, t in zip(traj.reshape(-1, N_JOINTS, 3), times, strict=True):
        rows.append(retarget.update({j: frame[i] for i, j in enumerate(JOINTS)}, float(t)))
    names = [n for n in IMITATION_JOINTS if all(n in r for r in rows)]
    return names, times.tolist(), [[float(r[n]) for n in names] for r in rows]


def preview_key(info: Mapping[str, Any], mirror: bool) -> str:
    """The cache key of a movement's preview: a hash of what it shows."""
    h = hashlib.sha256()
    what = {k: info.get(k) for k in ("space", "columns", "times", "trajectory")}
    h.update(json.dumps({"v": PREVIEW_VERSION, "mirror": mirror, **what},
                        sort_keys=True).encode())
    return h.hexdigest()[:32]


class Previews:
    """The preview cache in ``directory`` and one background renderer.

    :meth:`lookup` returns the GIF's path when it is ready; otherwise it queues the
    rendering (once) and returns None. :meth:`failed` says whether a preview could not
    be made (e.g. no pybullet installed)."""

    def __init__(self, directory: Path, *, mirror: bool) -> None:
        self.directory = directory
        self.mirror = mirror
        self._queue: queue.SimpleQueue[tuple[str, Mapping[str, Any]] | None] = (
            queue.SimpleQueue())
        self._pending: set[str] = set()
        self._failed: dict[str, str] = {}
        self._lock = threading.Lock()
        self._thread: threading.Thread | None = None
        self._proc: subprocess.Popen[bytes] | None = None
        self._closed = False

    def path(self, key: str) -> Path:
        return self.directory / f"{key}.gif"

    def lookup(self, info: Mapping[str, Any]) -> tuple[str, Path | None]:
        """(key, path of the ready GIF or None while it is being made)."""
        key = preview_key(info, self.mirror)
        out = self.path(key)
        if out.is_file():
            return key, out
        with self._lock:
            if key in self._failed or key in self._pending or self._closed:
                return key, None
            self._pending.add(key)
            if self._thread is None:
                self._thread = threading.Thread(target=self._work, name="naomi-web-previews",
                                                daemon=True)
                self._thread.start()
        self._queue.put((key, info))
        return key, None

    def failed(self, key: str) -> str | None:
        with self._lock:
            return self._failed.get(key)

    def close(self) -> None:
        with self._lock:
            self._closed = True
            proc = self._proc
        self._queue.put(None)
        if proc is not None and proc.poll() is None:
            proc.kill()
        if self._thread is not None:
            self._thread.join(timeout=10)

    def _work(self) -> None:
        while True:
            item = self._queue.get()
            if item is None:
                return
            key, info = item
            try:
                self._render(key, info)
            except Exception as err:
                log.warning("preview %s could not be made: %s", key, err)
                with self._lock:
                    self._failed[key] = str(err)
            finally:
                with self._lock:
                    self._pending.discard(key)

    def _render(self, key: str, info: Mapping[str, Any]) -> None:
        names, times, angles = motion_of(info, mirror=self.mirror)
        self.directory.mkdir(parents=True, exist_ok=True)
        job = self.directory / f".{key}.job.json"
        tmp = self.directory / f".{key}.{os.getpid()}.gif"
        job.write_text(json.dumps({"names": names, "times": times, "angles": angles}))
        try:
            with self._lock:
                if self._closed:
                    return
                self._proc = subprocess.Popen(
                    [sys.executable, "-m", "app.web.previews", str(job), str(tmp)],
                    stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                )
                proc = self._proc
            _, err = proc.communicate(timeout=RENDER_TIMEOUT_S)
            if proc.returncode != 0:
                last = err.decode("utf-8", "replace").strip().splitlines()[-1:] or ["?"]
                raise RuntimeError(f"the renderer failed ({last[0][:200]})")
            os.replace(tmp, self.path(key))
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
            raise RuntimeError("the renderer took too long") from None
        finally:
            with self._lock:
                self._proc = None
            job.unlink(missing_ok=True)
            tmp.unlink(missing_ok=True)


def render_job(job: Path, out: Path) -> None:
    """Render one job file (``{names, times, angles}``) to the GIF ``out``."""
    from adapters.robot.render import Camera, render_motion

    data = json.loads(job.read_text())
    render_motion(data["names"], data["times"], data["angles"], out, fps=FPS, size=SIZE,
                  camera=Camera(distance=0.8, yaw=90.0, pitch=-6.0, target=(0.0, 0.0, 0.35)))


def main(argv: Sequence[str] | None = None) -> int:
    args = list(sys.argv[1:] if argv is None else argv)
    if len(args) != 2:
        print("usage: python -m app.web.previews JOB.json OUT.gif", file=sys.stderr)
        return 2
    if hasattr(os, "nice"):
        os.nice(10)  # the page and the robot come first
    render_job(Path(args[0]), Path(args[1]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
