"""The daemon's start-up and its robot link, as processes (issue 17).

* While the movement library trains, ``status`` already answers: state ``starting`` and
  what it is doing; SIGTERM or SIGINT then shuts down cleanly with exit status 0.
* The robot (the NAOqi emulator, the real qi protocol) unreachable at start, started,
  killed and started again: ``status`` reports the link, the machine waits in ``idle``
  and says so once, never invites the child to play without a robot, and resumes when
  the robot is back.
"""

from __future__ import annotations

import re
import shutil
import signal
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import pytest

from tests.conftest import free_port
from tests.procs import Proc, write_config
from tests.scenario_helpers import Child, WireClient, wait_until

EMULATOR_READY = re.compile(r"naoqi-emulator listening on (tcp://\S+)")
WAIT = 60.0


@contextmanager
def client(port: int, timeout: float = WAIT) -> Iterator[WireClient]:
    """A wire client, once the daemon listens on ``port``."""
    deadline = time.monotonic() + timeout
    while True:
        try:
            c = WireClient(port)
            break
        except Exception:  # not listening yet
            if time.monotonic() > deadline:
                raise
            time.sleep(0.1)
    try:
        yield c
    finally:
        c.close()


def status_of(c: WireClient) -> dict[str, Any]:
    st: dict[str, Any] | None = None

    def answered() -> bool:
        nonlocal st
        st = c.status(timeout=1.0)
        return st is not None

    wait_until("a status answer", answered, WAIT)
    assert st is not None
    return st


# --------------------------------------------------------------------------- start-up


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_status_answers_while_training_and_a_signal_then_stops_cleanly(
    tmp_path: Path, default_library: Path, sig: int
) -> None:
    """The default movements are stored, the classifier is not cached: start-up trains
    it (about a minute here), and the signal comes in the middle of it."""
    lib = tmp_path / "lib"
    lib.mkdir()
    for f in default_library.glob("naomi.db*"):
        shutil.copy2(f, lib / f.name)
    port = free_port()
    cfg = write_config(tmp_path, port, store={"path": str(lib / "naomi.db")},
                       library={"builtin": True, "cache": str(lib / "no-cache-yet")})
    proc = Proc(["run", "--config", str(cfg)])
    try:
        with client(port) as c:
            st = status_of(c)
            assert st["state"] == "starting", st
            deadline = time.monotonic() + 60.0  # "not started" until the library begins
            while "classifier" not in (st.get("doing") or "") and time.monotonic() < deadline:
                time.sleep(0.1)
                st = status_of(c)
                assert st["state"] == "starting", st
            assert "classifier" in (st.get("doing") or ""), st
            assert st["movements"] == []
            time.sleep(1.0)  # well inside the training
            assert status_of(c)["state"] == "starting"
        t0 = time.monotonic()
        proc.popen.send_signal(sig)
        code = proc.popen.wait(30)
        stopped_in = time.monotonic() - t0
    finally:
        proc.stop(signal.SIGKILL)
    out = proc.output()
    assert code == 0, out[-3000:]
    assert stopped_in < 15.0, (stopped_in, out[-2000:])
    assert "stopped while starting" in out and "naomi daemon stopped" in out, out[-2000:]
    assert "daemon ready" not in out
    assert "Traceback" not in out, out[-3000:]


# --------------------------------------------------------------------------- robot link


def emulator(port: int) -> Proc:
    proc = Proc(["naoqi-emulator", "--port", str(port), "--speech-cps", "40"])
    proc.wait_for(lambda line: EMULATOR_READY.search(line) is not None, 90)
    return proc


def lines(c: WireClient, after: int = 0) -> list[str]:
    return [str(s.get("id", "")).rsplit("-", 1)[0] for s in c.says.since(after)]


def test_the_robot_link_is_reported_waited_for_and_resumed(tmp_path: Path) -> None:
    pytest.importorskip("qi")
    eport, port = free_port(), free_port()
    cfg = write_config(
        tmp_path, port, robot={"adapter": "naoqi", "url": f"tcp://127.0.0.1:{eport}"},
        speech_out={"adapter": "log"}, fsm={"time_scale": 0.25, "user_lost_seconds": 20.0},
    )
    daemon = Proc(["run", "--config", str(cfg)])
    nao: Proc | None = None
    try:
        daemon.wait_for(lambda line: "daemon ready" in line, 90)
        with client(port) as c:
            child = Child(c, time_scale=0.25)
            try:
                # 1. unreachable at start: reported, retried, the child not invited
                wait_until("the child seen", lambda: any(
                    e["kind"] == "user_found" for e in c.events.since(0)), WAIT)
                wait_until("the robot missing said", lambda: "robot_missing" in lines(c), WAIT)
                st = status_of(c)
                robot = st["adapters"]["robot"]
                assert st["state"] == "idle" and robot["connected"] is False, st
                assert "unreachable" in robot["detail"] and "retrying" in robot["detail"], st
                m = c.mark()
                c.say("do you know this movement")
                c.wait_line("robot_missing", WAIT, m)  # the hint, not a query
                assert c.state_path(m) == []

                # 2. the robot comes: the adapter's retry connects, the game starts
                nao = emulator(eport)
                m = c.mark()
                c.wait_state("imitate", WAIT, m)
                c.wait_line("robot_back", WAIT, m)
                st = status_of(c)
                assert st["adapters"]["robot"]["connected"] is True, st
                assert st["adapters"]["robot"]["alive"] is True, st

                # 3. the robot goes away: wait in idle, said once, reported
                m = c.mark()
                nao.kill()
                nao = None
                idle = c.wait_state("idle", WAIT, m)
                assert idle["trigger"] == "robot_lost", idle
                c.wait_line("robot_lost", WAIT, m)
                st = status_of(c)
                assert st["adapters"]["robot"]["connected"] is False, st
                c.say("learn by touch")  # nothing that needs the robot starts
                c.wait_line("robot_missing", WAIT, m)
                time.sleep(2.0)  # the adapter's reconnection attempts meanwhile
                assert lines(c, m["says"]).count("robot_lost") == 1
                assert c.state_path(m) == ["idle"]

                # 4. back again: the adapter reconnects, the game resumes
                nao = emulator(eport)
                m = c.mark()
                c.wait_state("imitate", WAIT, m)
                c.wait_line("robot_back", WAIT, m)
                assert status_of(c)["adapters"]["robot"]["connected"] is True
            finally:
                child.close()
        assert daemon.stop() == 0
        assert "Traceback" not in daemon.output(), daemon.output()[-3000:]
    finally:
        daemon.stop(signal.SIGKILL)
        if nao is not None:
            nao.stop()
