"""The PM QoS CPU latency request (imitation.cpu_latency_us)."""

from __future__ import annotations

import logging
import os
import struct
from pathlib import Path

import pytest

from adapters.base import ConfigError
from app.config import load_config
from app.cpu_latency import DEVICE, CpuLatencyRequest
from app.daemon import Daemon
from tests.procs import write_config


def _open_fds_to(path: Path) -> int:
    n = 0
    for fd in os.listdir("/proc/self/fd"):
        try:
            if os.readlink(f"/proc/self/fd/{fd}") == str(path):
                n += 1
        except OSError:
            continue
    return n


def _active(req: CpuLatencyRequest) -> bool:
    return req.active  # (a call: mypy would keep the narrowing of an earlier assert)


def test_request_writes_the_value_and_keeps_the_file_open_until_released(
    tmp_path: Path,
) -> None:
    device = tmp_path / "cpu_dma_latency"
    device.write_bytes(b"")
    req = CpuLatencyRequest(25, device)
    assert req.hold() and req.active
    assert struct.unpack("=i", device.read_bytes()) == (25,)
    assert _open_fds_to(device) == 1
    assert req.hold()  # holding twice keeps one request
    assert _open_fds_to(device) == 1
    req.release()
    assert _open_fds_to(device) == 0
    assert not _active(req)
    req.release()  # releasing twice is harmless


def test_a_refused_request_warns_naming_the_device_and_runs_on(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    device = tmp_path / "no-such-dir" / "cpu_dma_latency"
    req = CpuLatencyRequest(0, device)
    with caplog.at_level(logging.WARNING):
        assert not req.hold()
    assert not req.active
    assert "imitation.cpu_latency_us" in caplog.text and str(device) in caplog.text


def test_out_of_range_values_are_refused() -> None:
    with pytest.raises(ValueError, match="microseconds"):
        CpuLatencyRequest(-1)


def test_the_config_refuses_a_negative_latency(tmp_path: Path) -> None:
    path = write_config(tmp_path, imitation={"cpu_latency_us": -5})
    with pytest.raises(ConfigError, match="cpu_latency_us"):
        load_config(path)


@pytest.mark.skipif(
    not os.access(DEVICE, os.W_OK), reason=f"{DEVICE} is not writable here (needs root)"
)
def test_the_daemon_holds_the_request_while_it_runs(tmp_path: Path) -> None:
    daemon = Daemon(load_config(write_config(tmp_path, imitation={"cpu_latency_us": 0})))
    before = _open_fds_to(DEVICE)
    daemon.setup()
    try:
        assert daemon.cpu_latency is not None and daemon.cpu_latency.active
        assert _open_fds_to(DEVICE) == before + 1
    finally:
        daemon.close()
    assert _open_fds_to(DEVICE) == before
