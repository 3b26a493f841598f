"""Sessions: the keeper records the skeleton and the robot at a reduced rate, begins a
session when the child changes, refuses an unknown child; and what the daemon
acknowledged survives a ``kill -9`` in the middle of a session and a restart."""

from __future__ import annotations

import threading
import time
from pathlib import Path
from typing import Any

import numpy as np

from adapters.messages import AddChild, SetChild
from app.sessions import SessionKeeper
from app.store import Store
from tests.conftest import free_port
from tests.procs import Proc, write_config
from tests.scenario_helpers import WireClient, wait_until

JOINTS = {"torso": (0.0, 0.0, 2.0), "neck": (0.0, 0.3, 2.0), "left_shoulder": (-0.2, 0.3, 2.0),
          "right_shoulder": (0.2, 0.3, 2.0)}


class Recorder:
    def __init__(self) -> None:
        self.events: list[tuple[str, dict[str, Any]]] = []
        self.rejected: list[tuple[str, str]] = []
        self.children: list[str | None] = []
        self.cond = threading.Condition()

    def emit(self, kind: str, **fields: Any) -> None:
        with self.cond:
            self.events.append((kind, fields))
            self.cond.notify_all()

    def reject(self, suffix: str, reason: str) -> None:
        self.rejected.append((suffix, reason))

    def wait(self, kind: str, timeout: float = 10.0) -> dict[str, Any]:
        with self.cond:
            ok = self.cond.wait_for(lambda: any(k == kind for k, _ in self.events), timeout)
            assert ok, f"no {kind} event: {self.events}"
            return next(f for k, f in self.events if k == kind)


def test_the_keeper_records_at_the_reduced_rate_and_changes_sessions(tmp_path: Path) -> None:
    rec = Recorder()
    with Store(tmp_path / "n.db") as store:
        store.add_child("ana")
        store.add_child("bob")
        keeper = SessionKeeper(store, emit=rec.emit, reject=rec.reject,
                               on_child=rec.children.append, skeleton_hz=10.0,
                               robot_hz=5.0, flush_seconds=0.1)
        first = keeper.begin("ana")
        assert rec.children == ["ana"]
        for i in range(90):  # 3 s of a 30 Hz stream (the sender's clock)
            keeper.frame(i / 30.0, JOINTS)
        for _ in range(20):
            keeper.robot_state({"HeadYaw": 0.1, "LShoulderPitch": 1.2})
            time.sleep(0.02)
        keeper.request_child(SetChild(child="nobody"))
        keeper.request_child(SetChild(child="bob"))
        info = rec.wait("child")
        assert info["child"] == "bob" and info["session"] != first
        assert rec.rejected and rec.rejected[0][0] == "control/child"
        assert "no child profile 'nobody'" in rec.rejected[0][1]
        assert ("error", {"reason": rec.rejected[0][1]}) in rec.events
        for i in range(90, 120):
            keeper.frame(i / 30.0, JOINTS)
        keeper.request_add(AddChild(id="cai", birth_year=2019))
        keeper.request_add(AddChild(id="cai"))
        rec.wait("child_added")
        keeper.close()
        assert rec.children == ["ana", "bob"]
        a = store.skeleton(first)
        b = store.skeleton(int(info["session"]))
    assert 29 <= len(a.frames) <= 31  # 3 s at 10 Hz
    assert np.allclose(np.diff(a.src_times), 0.1, atol=0.02)
    assert np.allclose(a.frames[0, 2], JOINTS["torso"])
    assert np.isnan(a.frames[0, 0]).all()  # the head was not in the frames
    assert 9 <= len(b.frames) <= 11
    assert any("already exists" in r for _, r in rec.rejected)


def test_a_restarted_sender_clock_is_followed(tmp_path: Path) -> None:
    with Store(tmp_path / "n.db") as store:
        keeper = SessionKeeper(store, flush_seconds=0.05)
        sid = keeper.begin(None)
        for i in range(30):
            keeper.frame(100 + i / 30.0, JOINTS)
        for i in range(30):  # a replay that loops: the clock starts again at 0
            keeper.frame(i / 30.0, JOINTS)
        keeper.close()
        n = len(store.skeleton(sid).frames)
    assert 18 <= n <= 22


# --------------------------------------------------------------------------- kill -9


def _config(tmp: Path, port: int) -> Path:
    return write_config(
        tmp, port,
        skeleton={"adapter": "synthetic", "behaviour": "free"},
        sessions={"child": "ana", "flush_seconds": 0.5},
        fsm={"require_robot": False},
    )


def test_what_was_acknowledged_survives_kill_9_and_a_restart(tmp_path: Path) -> None:
    with Store(tmp_path / "naomi.db") as store:
        store.add_child("ana")
        store.add_child("bob")
    port = free_port()
    cfg = _config(tmp_path, port)
    proc = Proc(["run", "--config", str(cfg)])
    client: WireClient | None = None
    try:
        proc.wait_for(lambda line: "daemon ready" in line, 90)
        client = WireClient(port)
        status = client.wait_ready(30)
        assert status["child"] == "ana"
        first = int(status["session"])
        wait_until("the synthetic child is tracked", lambda: client is not None
                   and client.current_state() == "imitate", 30)
        m = client.mark()
        client.put("control/child", {"t": time.time(), "child": "bob"})
        changed = client.wait_event("child", 30, m)
        second = int(changed["session"])
        assert changed["child"] == "bob" and second != first
        client.say("do you know this movement")  # answered: heard, states, …
        client.wait_event("heard", 30, m)
        t_changed = changed["t"]
        wait_until("3 s of bob's session", lambda: time.time() > t_changed + 3.0, 30)
        seen = [(e["kind"], e["t"]) for e in client.events.since(0)]
        killed_at = time.time()
        proc.kill()
    finally:
        if client is not None:
            client.close()
        proc.stop()
    with Store(tmp_path / "naomi.db", readonly=True) as store:
        logged = {(e.kind, e.t) for s in (first, second) for e in store.session_events(s)}
        missing = [e for e in seen if e not in logged]
        assert missing == [], f"published but not in the store: {missing}"
        a, b = store.session_record(first), store.session_record(second)
        assert a is not None and a.child == "ana" and a.stopped is not None
        assert b is not None and b.child == "bob" and b.stopped is None  # killed
        stream = store.skeleton(second)
        assert len(stream.frames) > 0
        # written every 0.5 s: at most that (and a little) was lost at the kill
        assert stream.times[-1] > killed_at - 1.5
        span = stream.times[-1] - stream.times[0]
        assert len(stream.frames) >= 0.7 * 10 * span
        assert [c.id for c in store.children()] == ["ana", "bob"]
        assert store.integrity_check() == []
    # the restarted daemon begins a new session; the profiles and the old ones are kept
    proc = Proc(["run", "--config", str(cfg)])
    try:
        proc.wait_for(lambda line: "daemon ready" in line, 90)
    finally:
        assert proc.stop() == 0
    with Store(tmp_path / "naomi.db", readonly=True) as store:
        sessions = store.sessions()
        assert [s.id for s in sessions][:2] == [first, second]
        third = sessions[-1]
        assert third.id > second and third.child == "ana" and third.stopped is not None
        assert [c.id for c in store.children()] == ["ana", "bob"]
