"""The in-process daemon stops promptly and nothing is published once its bus closed.

A machine that has fallen behind its inputs (a busy CPU, a flood of frames) must not
make the stop wait behind them: :meth:`app.daemon.Daemon.close` stops the FSM thread
before the inputs still queued, then closes the bus; a publish after that is dropped,
never an error in a thread that is still running.
"""

from __future__ import annotations

import json
import threading
import time
from pathlib import Path

import zenoh

from adapters.messages import Event
from app.bus import Bus
from app.config import load_config
from app.daemon import Daemon
from fsm.machine import Frame
from tests.conftest import free_port
from tests.fsm_helpers import standing
from tests.procs import write_config
from tests.scenario_helpers import open_client


def test_close_stops_the_machine_at_once_behind_a_flood_of_frames(tmp_path: Path) -> None:
    d = Daemon(load_config(write_config(tmp_path)))
    assert d.setup()
    machine, thread = d.machine, d._fsm_thread
    assert machine is not None and thread is not None
    joints = standing()
    stamp = time.monotonic()
    for i in range(300_000):  # a backlog of well over a minute of work for the machine
        machine.post(Frame(i / 30.0, joints, stamp))
    asked = time.monotonic()
    d.close()
    took = time.monotonic() - asked
    assert not thread.is_alive(), "the FSM thread still runs after close()"
    assert took < 9.0, f"close() took {took:.1f} s behind the queued frames"


def test_after_close_a_publish_is_dropped_and_nothing_goes_out(tmp_path: Path) -> None:
    port = free_port()
    bus = Bus(load_config(write_config(tmp_path, port)))
    bus.setup()
    heard: list[bytes] = []
    got = threading.Event()

    def on_sample(sample: zenoh.Sample) -> None:
        heard.append(sample.payload.to_bytes())
        got.set()

    listener = open_client(port)
    try:
        sub = listener.declare_subscriber("naomi/nao/events", on_sample)
        deadline = time.monotonic() + 30.0
        while not got.is_set() and time.monotonic() < deadline:  # the route is up
            bus.publish("events", Event(t=0.0, kind="probe"))
            got.wait(0.1)
        assert got.is_set(), "the listener never heard the bus"
        bus.close()
        before = len(heard)
        bus.publish("events", Event(t=1.0, kind="after_close"))  # no error
        time.sleep(0.5)
        assert len(heard) == before
        assert all(json.loads(h)["kind"] == "probe" for h in heard)
        sub.undeclare()
    finally:
        listener.close()
