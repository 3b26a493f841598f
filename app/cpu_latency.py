"""A Linux PM QoS CPU latency request, held while the daemon runs.

Between two skeleton frames (33 ms at 30 Hz) the daemon has nothing to do, and the
kernel puts the idle CPUs into an idle state; leaving it again costs more than the
wake-up itself: caches and branch predictors come back cold. Measured on this project's
2-core KVM machine (``haltpoll`` idle driver): validating one skeleton frame takes 9 µs
when frames follow each other, 145 µs (p50) when each comes 33 ms after the last — and
the whole mirroring path is slowed the same way (``bench/imitation_latency.py``: naomi's
own share p50 0.6 ms without a request, 0.1 ms with ``0``).

Writing a 32-bit latency in microseconds to ``/dev/cpu_dma_latency`` and keeping the
file open asks the kernel not to use idle states slower to leave than that (the PM QoS
interface real-time robot controllers and ``tuned``'s latency-performance profile use);
closing the file withdraws the request. ``0`` keeps the CPUs polling when idle: the
lowest latency, and the most power — a choice for a robot workstation during a session,
not for a battery. Only root (or a user given write access to the device) may make the
request; otherwise the daemon says why and runs without it.
"""

from __future__ import annotations

import logging
import os
import struct
from pathlib import Path
from typing import Final

log = logging.getLogger(__name__)

#: The kernel's PM QoS CPU latency device.
DEVICE: Final = Path("/dev/cpu_dma_latency")


class CpuLatencyRequest:
    """``hold()`` makes the request (False, with a warning, when the kernel refuses);
    ``release()`` withdraws it. ``active`` says whether it is held."""

    def __init__(self, microseconds: int, device: Path = DEVICE) -> None:
        if not 0 <= microseconds < 2**31:
            raise ValueError(f"microseconds must be in 0 … 2^31 − 1, got {microseconds}")
        self.microseconds = microseconds
        self.device = device
        self._fd: int | None = None

    @property
    def active(self) -> bool:
        return self._fd is not None

    def hold(self) -> bool:
        if self._fd is not None:
            return True
        try:
            fd = os.open(self.device, os.O_WRONLY)
        except OSError as err:
            log.warning(
                "imitation.cpu_latency_us: cannot request a CPU latency of %d µs (%s: %s); "
                "running without it",
                self.microseconds,
                self.device,
                err.strerror or err,
            )
            return False
        try:
            os.write(fd, struct.pack("=i", self.microseconds))
        except OSError as err:
            os.close(fd)
            log.warning(
                "imitation.cpu_latency_us: %s refused the request (%s); running without it",
                self.device,
                err.strerror or err,
            )
            return False
        self._fd = fd
        log.info("holding a CPU latency request of %d µs (%s)", self.microseconds, self.device)
        return True

    def release(self) -> None:
        fd, self._fd = self._fd, None
        if fd is not None:
            os.close(fd)
