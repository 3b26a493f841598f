"""Running naomi processes in tests: temp configs, daemons on free ports, clients."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import yaml

from tests.conftest import REPO, free_port

NAOMI = [sys.executable, "-m", "app.cli"]


def write_config(tmp: Path, port: int | None = None, **sections: Any) -> Path:
    """A config file in ``tmp``: loopback on a free port, no adapters, no built-in
    library, fast waits — overridden by ``sections``."""
    port = port or free_port()
    data: dict[str, Any] = {
        "robot_id": "nao",
        "zenoh": {
            "mode": "peer",
            "listen": {"endpoints": [f"tcp/127.0.0.1:{port}"]},
            "scouting": {"multicast": {"enabled": False}},
        },
        "skeleton": {"adapter": "none"},
        "speech_in": {"adapter": "none"},
        "speech_out": {"adapter": "log"},
        "robot": {"adapter": "none"},
        "store": {"path": str(tmp / "naomi.db")},
        "library": {"builtin": False, "cache": str(tmp / "cache")},
        "log_level": "INFO",
    }
    for key, value in sections.items():
        if isinstance(value, dict) and isinstance(data.get(key), dict) and "adapter" not in value:
            data[key] = {**data[key], **value}
        else:
            data[key] = value
    if data["robot"].get("adapter") == "none":  # no robot to wait for, unless asked
        data["fsm"] = {"require_robot": False, **data.get("fsm", {})}
    path = tmp / f"config-{port}.yaml"
    path.write_text(yaml.safe_dump(data), encoding="utf-8")
    return path


def env() -> dict[str, str]:
    e = dict(os.environ)
    e["PYTHONPATH"] = str(REPO) + os.pathsep + e.get("PYTHONPATH", "")
    e["PYTHONUNBUFFERED"] = "1"
    return e


class Proc:
    """A naomi subprocess whose output is collected in the background."""

    def __init__(self, args: list[str], cwd: Path | None = None) -> None:
        self.args = args
        self.popen = subprocess.Popen(
            [*NAOMI, *args],
            cwd=str(cwd or REPO),
            env=env(),
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
        )
        self.lines: list[str] = []
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        assert self.popen.stdout is not None
        for line in self.popen.stdout:
            self.lines.append(line.rstrip("\n"))

    def output(self) -> str:
        return "\n".join(self.lines)

    def wait_for(self, predicate: Callable[[str], bool], timeout: float = 60.0) -> None:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if any(predicate(line) for line in list(self.lines)):
                return
            if self.popen.poll() is not None:
                time.sleep(0.2)
                raise AssertionError(
                    f"{self.args} exited {self.popen.returncode}:\n{self.output()}"
                )
            time.sleep(0.05)
        raise AssertionError(f"timeout waiting on {self.args}:\n{self.output()}")

    def stop(self, sig: int = signal.SIGTERM, timeout: float = 30.0) -> int:
        if self.popen.poll() is None:
            self.popen.send_signal(sig)
            try:
                self.popen.wait(timeout)
            except subprocess.TimeoutExpired:
                self.popen.kill()
                self.popen.wait(10)
        self._reader.join(5)
        if self.popen.stdout is not None:
            self.popen.stdout.close()
        return int(self.popen.returncode)

    def kill(self) -> None:
        """SIGKILL (no clean-up: what a crash looks like)."""
        self.stop(signal.SIGKILL)


def run_cli(args: list[str], timeout: float = 60.0) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [*NAOMI, *args],
        cwd=str(REPO),
        env=env(),
        capture_output=True,
        text=True,
        timeout=timeout,
        check=False,
    )


def status(config: Path, timeout: float = 5.0) -> dict[str, Any] | None:
    res = run_cli(["status", "--config", str(config), "--timeout", str(timeout)])
    if res.returncode != 0:
        return None
    parsed: dict[str, Any] = json.loads(res.stdout)
    return parsed


@contextmanager
def daemon(config: Path, timeout: float = 90.0) -> Iterator[Proc]:
    """``naomi run`` in a subprocess, ready (it printed its ready line); stopped after."""
    proc = Proc(["run", "--config", str(config)])
    try:
        proc.wait_for(lambda line: "daemon ready" in line, timeout)
        yield proc
    finally:
        code = proc.stop()
        proc.last_code = code  # type: ignore[attr-defined]
