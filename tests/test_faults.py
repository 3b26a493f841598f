"""Faults of a running system: adapter processes and the daemon dying under it.

Every part runs as its own process on a free loopback port (never 7447); an outside
client (:class:`tests.scenario_helpers.WireClient`: plain Zenoh + JSON) watches the wire.

* the skeleton adapter's process is killed (SIGKILL) while the machine is in
  ``record`` → the robot says it lost the user and the machine is back in a safe state
  (``idle``, the robot sent to its safe posture) within 3 s of the kill;
* the robot adapter's process is killed and started again → the daemon (never
  restarted) sees it go and come back, ``robot/state`` flows again and the daemon's
  ``robot/command`` reach the new process (its arms follow the user again);
* the daemon is killed with SIGKILL at random moments while it learns and stores a
  movement, then started again, many times → the store opens and passes its integrity
  check, every movement a ``learned`` event announced is there and whole, and the
  restarted daemon settles in ``idle``/``imitate``.

Two bugs these tests found: a user lost while the window was being classified left the
machine in ``listen`` asking an empty room to teach it (fixed: ``user_lost`` leaves
``classify`` too); and a store of body movements learned from one demonstration each
(no built-ins) made the daemon fail to start (fixed: the classifier's cross-validation
takes no more folds than the best-populated class has sources).

What ``tests/test_store_crash.py`` already covers: SIGKILL of a *bare store writer*
(a child process calling :class:`app.store.Store` in a loop) — integrity, no torn
movement, every acknowledged write durable. It does not run the daemon, the learning
path (generaliser → store → classifier), ``learned`` events, the classifier cache, or a
daemon restart; the third test here adds exactly that (a few rounds in CI, many behind
the ``slow`` marker).

Deadlines: the machine is shared with heavy jobs (2 cores), so waits for things that
merely have to happen are generous (:data:`WAIT`); the one latency requirement (3 s to a
safe state) is asserted with a documented slack (:data:`LOADED_SLACK`) on top, and the
measured value is printed.
"""

from __future__ import annotations

import random
import signal
import time
from collections.abc import Iterator
from contextlib import ExitStack, contextmanager
from pathlib import Path
from typing import Any

import pytest

from app.store import Store
from tests.conftest import free_port
from tests.procs import Proc, daemon, write_config
from tests.scenario_helpers import (
    Child,
    WireClient,
    now,
    spread,
    wait_until,
)

#: Wall seconds to wait for something that merely has to happen (shared, loaded CPU).
WAIT = 60.0
#: The requirement: back in a safe state this long after the skeleton source died.
SAFE_WITHIN_S = 3.0
#: Slack on top of :data:`SAFE_WITHIN_S` for a loaded 2-core machine (the FSM thread,
#: the bus and the client all compete with other jobs). The measured value is printed;
#: on an idle machine it is ``user_lost_seconds`` + a few milliseconds.
LOADED_SLACK = 4.0
#: The machine's own threshold for "the user is gone" in these tests: the default is
#: 3 s, which alone would use up the 3 s budget; 2 s leaves 1 s for the rest.
USER_LOST_S = 2.0
#: The robot's speed of a safe-posture command (app.machine_outputs.BusRobot.safe_posture).
SAFE_POSTURE_SPEED = 0.1
#: Joint range (rad) that means the robot's arms clearly moved.
MOVED = 0.3


def adapter_proc(family: str, adapter: str, config: Path, timeout: float = 90.0) -> Proc:
    """``naomi adapter FAMILY --adapter ADAPTER`` in its own process, ready."""
    proc = Proc(["adapter", family, "--adapter", adapter, "--config", str(config)])
    try:
        proc.wait_for(lambda line: f"{family} adapter {adapter} ready" in line, timeout)
    except BaseException:
        proc.kill()
        raise
    return proc


def alive(client: WireClient, component: str) -> bool | None:
    st = client.status(timeout=2.0)
    if st is None:
        return None
    return bool(st.get("adapters", {}).get(component, {}).get("alive"))


def settle(client: WireClient, states: set[str], timeout: float = WAIT) -> str:
    """Wait until the daemon answers ``status`` in one of ``states`` (the transition may
    have been published before this client subscribed)."""
    wait_until(f"state in {sorted(states)}",
               lambda: (client.status(timeout=2.0) or {}).get("state") in states, timeout)
    return client.current_state()


def _with_skeleton_process(
    stack: ExitStack, cfg: Path, port: int
) -> tuple[Proc, Proc, WireClient]:
    """The daemon, a synthetic skeleton adapter in its own process and a wire client,
    cleaned up by ``stack``; returns once the machine imitates the child."""
    d = stack.enter_context(daemon(cfg))
    skel = adapter_proc("skeleton", "synthetic", cfg)
    stack.callback(skel.stop)
    client = WireClient(port)
    stack.callback(client.close)
    client.wait_ready(WAIT, adapters=("skeleton",))
    settle(client, {"imitate"})
    return d, skel, client


def clean_exit(proc: Proc) -> None:
    out = proc.output()
    assert getattr(proc, "last_code", 0) == 0, out[-3000:]
    assert "Traceback" not in out, out[-3000:]


# --------------------------------------------------------------------------- a.


def test_skeleton_adapter_killed_during_record_loses_the_user_safely(tmp_path: Path) -> None:
    port = free_port()
    # record_seconds long enough that the kill lands well inside the window and the
    # user is noticed lost before the window would end (see the docstring of
    # test_skeleton_killed_late_in_the_window for the other case).
    cfg = write_config(
        tmp_path, port,
        skeleton={"adapter": "none"},
        fsm={"record_seconds": 12.0, "user_lost_seconds": USER_LOST_S},
    )
    with ExitStack() as stack:
        d, skel, client = _with_skeleton_process(stack, cfg, port)

        m = client.mark()
        client.say("do you know this movement?")
        client.wait_state("record", WAIT, m)
        client.wait_line("query_watch", WAIT, m)
        time.sleep(0.3)  # a few frames into the window
        k = client.mark()
        t_kill = now()
        skel.kill()
        assert skel.popen.returncode == -signal.SIGKILL

        lost_line = client.wait_line("user_lost", WAIT, k)
        idle = client.wait_state("idle", WAIT, k)
        gone = client.wait_event("adapter", WAIT, k, component="skeleton", alive=False)
        safe = client.commands.wait(
            lambda c: c.get("speed") == SAFE_POSTURE_SPEED, WAIT, k["commands"],
            "the safe posture command",
        )
        said_s = lost_line["_at"] - t_kill
        idle_s = idle["_at"] - t_kill
        print(f"skeleton killed in record: adapter gone after {gone['_at'] - t_kill:.3f} s, "
              f"'user lost' said after {said_s:.3f} s, idle after {idle_s:.3f} s, "
              f"safe posture after {safe['_at'] - t_kill:.3f} s "
              f"(user_lost_seconds {USER_LOST_S})")
        assert idle["previous"] == "record" and idle["trigger"] == "user_lost", idle
        assert client.state_path(k) == ["idle"]
        for what, took in (("'user lost' said", said_s), ("idle", idle_s)):
            assert took < SAFE_WITHIN_S + LOADED_SLACK, f"{what} {took:.2f} s after the kill"
        # the machine waited for the threshold: it did not act on the dying adapter early
        assert idle_s >= USER_LOST_S - 0.3
        # nothing mirrors a user that is not there any more
        time.sleep(1.0)
        after = [c for c in client.commands.since(k["commands"]) if c["_at"] > safe["_at"]]
        assert after == [], f"{len(after)} robot/command after the safe posture"
        st = client.status()
        assert st is not None and st["state"] == "idle"

        # a new skeleton process: the user is found again, the robot mirrors again
        m = client.mark()
        skel2 = adapter_proc("skeleton", "synthetic", cfg)
        stack.callback(skel2.stop)
        client.wait_state("imitate", WAIT, m)
        client.wait_line("greet", WAIT, m)
        stack.close()  # stop the adapter, the client, then the daemon
        clean_exit(d)


def test_skeleton_killed_late_in_the_window(tmp_path: Path) -> None:
    """The kill lands just before the record window ends: the window (with the frames
    it has) is classified first, then the lost user is noticed — the machine must still
    end in a safe state, without waiting for a long timeout of the state it is in.

    No movement library: the classifier answers "unknown" → ``listen``, which a lost
    user leaves at once."""
    port = free_port()
    record_s = 4.0
    cfg = write_config(
        tmp_path, port,
        skeleton={"adapter": "none"},
        fsm={"record_seconds": record_s, "user_lost_seconds": USER_LOST_S,
             "timeouts": {"listen": 120.0, "classify": 120.0}},
    )
    with ExitStack() as stack:
        d, skel, client = _with_skeleton_process(stack, cfg, port)
        m = client.mark()
        client.say("do you know this movement?")
        rec = client.wait_state("record", WAIT, m)
        wait_until("late in the window", lambda: now() > rec["_at"] + record_s - 0.5, WAIT)
        k = client.mark()
        t_kill = now()
        skel.kill()
        client.wait_line("user_lost", WAIT, k)
        idle = client.wait_state("idle", WAIT, k)
        path = client.state_path(k)
        print(f"skeleton killed late in record: path {path}, idle after "
              f"{idle['_at'] - t_kill:.3f} s")
        assert idle["_at"] - t_kill < SAFE_WITHIN_S + LOADED_SLACK, path
        stack.close()
        clean_exit(d)


# --------------------------------------------------------------------------- b.


def _arms_follow(client: WireClient, child: Child) -> float:
    """The child raises the arms; returns how far the robot's shoulders moved (rad)."""
    m = client.mark()
    child.perform("raise_arms", 5.0, settle=False)
    wait_until("the child raising the arms", lambda: not child.busy, WAIT)
    time.sleep(0.5)
    assert len(client.commands.since(m["commands"])) >= 30, "mirroring yields robot/command"
    return spread(client.robot_states.since(m["robot_states"]),
                  ("LShoulderPitch", "RShoulderPitch"))


def test_robot_adapter_killed_and_restarted_comes_back(tmp_path: Path) -> None:
    port = free_port()
    cfg = write_config(tmp_path, port, skeleton={"adapter": "none"}, robot={"adapter": "none"})
    with ExitStack() as stack:
        d = stack.enter_context(daemon(cfg))
        robot = adapter_proc("robot", "sim", cfg)
        stack.callback(robot.stop)
        client = WireClient(port)
        stack.callback(client.close)
        client.wait_ready(WAIT, adapters=("robot",))
        child = Child(client)
        stack.callback(child.close)
        settle(client, {"imitate"})
        before = _arms_follow(client, child)
        assert before > MOVED, f"the robot's shoulders moved {before:.2f} rad"

        k = client.mark()
        t_kill = now()
        robot.kill()
        gone = client.wait_event("adapter", WAIT, k, component="robot", alive=False)
        wait_until("status: robot not alive", lambda: alive(client, "robot") is False, WAIT)
        quiet = client.robot_states.mark()
        time.sleep(0.5)
        assert client.robot_states.since(quiet) == [], "robot/state from a dead adapter"

        m = client.mark()
        t_start = now()
        robot2 = adapter_proc("robot", "sim", cfg)
        stack.callback(robot2.stop)
        back = client.wait_event("adapter", WAIT, m, component="robot", alive=True)
        wait_until("status: robot alive again", lambda: alive(client, "robot") is True, WAIT)
        client.robot_states.wait(lambda s: True, WAIT, m["robot_states"], "robot/state again")
        print(f"robot adapter: gone noticed {gone['_at'] - t_kill:.3f} s after the kill; "
              f"back {back['_at'] - t_start:.3f} s after starting the new process")
        after = _arms_follow(client, child)
        assert after > MOVED, f"after the restart the shoulders moved {after:.2f} rad"
        # the same daemon all along, and the user's interaction went on
        assert d.popen.poll() is None
        assert client.current_state() == "imitate"
        assert all(s["state"] != "stopped" for s in client.states.since(0))
        stack.close()
        clean_exit(d)


# --------------------------------------------------------------------------- c.

#: Teaching in these rounds: three short demonstrations in scaled time. (Three, not
#: one: a store of learned movements of one or two demonstrations each and no built-ins
#: cannot be loaded — see test_daemon_restarts_on_learned_movements_of_one_demo.)
SCALE = 0.25
DEMOS = 3
DEMO_STREAM_S = 1.5


@contextmanager
def _client(port: int) -> Iterator[WireClient]:
    c = WireClient(port)
    try:
        yield c
    finally:
        c.close()


def check_store(path: Path, announced: set[str]) -> list[str]:
    """Open the store as a restarted daemon would; everything announced is there."""
    s = Store(path)
    s.setup()
    try:
        problems = s.integrity_check()
        assert problems == [], problems
        names = s.names()
        missing = announced - set(names)
        assert not missing, f"announced by a learned event but not stored: {missing}"
        for name in names:
            m = s.get(name)
            assert m is not None, name
            assert m.signature and all(v.size > 0 for v in m.signature.values()), name
            assert len(m.demos) >= 1, name
            if name.startswith("crash_"):  # taught in the rounds: all there or not at all
                assert len(m.demos) == DEMOS, (name, len(m.demos))
        return names
    finally:
        s.close()


def learn_and_kill_rounds(tmp_path: Path, rounds: int, rng: random.Random) -> dict[str, Any]:
    store_path = tmp_path / "naomi.db"
    announced: set[str] = set()
    stats: dict[str, Any] = {"rounds": 0, "killed_before_learned": 0,
                             "killed_after_learned": 0, "learn_s": []}
    for r in range(rounds):
        port = free_port()
        cfg = write_config(
            tmp_path, port,
            store={"path": str(store_path)},
            skeleton={"adapter": "synthetic", "behaviour": "free", "seed": r},
            # the free-moving user's demonstrations are unrelated: not compared
            fsm={"time_scale": SCALE, "demos_to_learn": DEMOS, "user_lost_seconds": 20.0,
                 "check_agreement": False,
                 "timeouts": {"listen": 240.0, "record_demo": 240.0, "learn": 400.0}},
        )
        proc = Proc(["run", "--config", str(cfg)])
        try:
            proc.wait_for(lambda line: "daemon ready" in line, 120)
            with _client(port) as c:
                c.wait_ready(WAIT)
                settle(c, {"imitate"})
                # the restarted daemon knows every announced movement
                assert announced <= set(c.movements()), (announced, c.movements())
                name = f"crash_{r}"
                m = c.mark()
                c.say("learn this movement")
                c.wait_state("listen", WAIT, m)
                c.say(f"call it {name.replace('_', ' ')}")
                c.wait_event("named", WAIT, m, movement=name)
                for n in range(1, DEMOS + 1):
                    k = c.mark()
                    c.say("start")
                    rd = c.wait_state("record_demo", WAIT, k)
                    # the demonstration lasts DEMO_STREAM_S of (scaled) stream time
                    time.sleep(max(0.0, rd["_at"] + DEMO_STREAM_S * SCALE - now()) + 0.2)
                    c.say("stop")
                    c.wait_event("demo_recorded", WAIT, k, n=n)
                learn = c.wait_state("learn", WAIT, m)
                # a random moment while it learns and stores (learning takes 0.1-1 s
                # here), refits the classifier, announces, reproduces
                delay = rng.uniform(0.0, 0.4) if rng.random() < 0.6 else rng.uniform(0.4, 3.0)
                time.sleep(delay)
                proc.popen.send_signal(signal.SIGKILL)
                proc.popen.wait(60)
                time.sleep(0.3)  # let the last messages in flight arrive (or not)
                learned = [e for e in c.events.since(m["events"]) if e["kind"] == "learned"]
                for e in learned:
                    announced.add(str(e["movement"]))
                    stats["learn_s"].append(round(e["_at"] - learn["_at"], 3))
                stats["killed_after_learned" if learned else "killed_before_learned"] += 1
        finally:
            proc.stop(signal.SIGKILL)
        assert proc.popen.returncode == -signal.SIGKILL, proc.output()[-3000:]
        check_store(store_path, announced)
        stats["rounds"] += 1
    # the last restart: the daemon comes up on the store the kills left
    port = free_port()
    cfg = write_config(tmp_path, port, store={"path": str(store_path)},
                       skeleton={"adapter": "synthetic", "behaviour": "free"})
    with daemon(cfg, timeout=120) as d, _client(port) as c:
        c.wait_ready(WAIT)
        settle(c, {"idle", "imitate"})
        assert announced <= set(c.movements())
    clean_exit(d)
    stats["announced"] = sorted(announced)
    return stats


def test_daemon_killed_while_learning_keeps_the_store_sound(tmp_path: Path) -> None:
    stats = learn_and_kill_rounds(tmp_path, rounds=3, rng=random.Random(7))
    print(stats)
    assert stats["rounds"] == 3


@pytest.mark.slow
def test_daemon_killed_while_learning_many_times(tmp_path: Path) -> None:
    stats = learn_and_kill_rounds(tmp_path, rounds=25, rng=random.Random(int(time.time())))
    print(stats)
    # the kills landed on both sides of the learned announcement
    assert stats["killed_before_learned"] >= 3 and stats["killed_after_learned"] >= 3, stats


def test_daemon_restarts_on_learned_movements_of_one_demo(tmp_path: Path) -> None:
    """Two movements taught with one demonstration each ("done" after the first demo),
    no built-in library; then the daemon restarts on that store."""
    port = free_port()
    store_path = tmp_path / "naomi.db"
    cfg = write_config(
        tmp_path, port, store={"path": str(store_path)},
        skeleton={"adapter": "synthetic", "behaviour": "free"},
        # no robot plays the learned movement back: ``reproduce`` ends on its timeout
        # (60 s by default, 15 s here at SCALE), shortened to 2 s
        fsm={"time_scale": SCALE,
             "timeouts": {"listen": 240.0, "learn": 400.0, "reproduce": 8.0}},
    )
    with daemon(cfg, timeout=120) as d, _client(port) as c:
        c.wait_ready(WAIT)
        settle(c, {"imitate"})
        for name in ("one_a", "one_b"):
            m = c.mark()
            c.say("learn this movement")
            c.wait_state("listen", WAIT, m)
            c.say(f"call it {name.replace('_', ' ')}")
            c.say("start")
            rd = c.wait_state("record_demo", WAIT, m)
            time.sleep(max(0.0, rd["_at"] + DEMO_STREAM_S * SCALE - now()) + 0.2)
            c.say("done")
            c.wait_event("learned", WAIT, m, movement=name, demos=1)
            c.wait_state("imitate", WAIT, m)
    assert set(check_store(store_path, {"one_a", "one_b"})) == {"one_a", "one_b"}
    port = free_port()
    cfg = write_config(tmp_path, port, store={"path": str(store_path)})
    with daemon(cfg, timeout=120) as d2, _client(port) as c:
        c.wait_ready(WAIT)
        assert {"one_a", "one_b"} <= set(c.movements())
    del d
    clean_exit(d2)


# --------------------------------------------------------------------------- a, in the machine


def test_user_lost_while_classifying_still_ends_in_a_safe_state() -> None:
    """The skeleton source dies just before the record window ends and the classifier
    is slower than the rest of user_lost_seconds (a loaded machine): the window is
    classified "unknown" after the user is already known to be gone."""
    from fsm.fakes import (
        HeldBackground,
        RecordingEmitter,
        RecordingRobot,
        RecordingSpeech,
        ScriptedLibrary,
    )
    from fsm.interfaces import Options
    from fsm.machine import Interaction
    from tests.fsm_helpers import ManualClock, Rig

    clock = ManualClock()
    background = HeldBackground()
    robot, speech, emitter = RecordingRobot(), RecordingSpeech(), RecordingEmitter()
    library = ScriptedLibrary()
    machine = Interaction(
        options=Options(record_seconds=5.0, user_lost_seconds=1.5),
        library=library, robot=robot, speech=speech, emitter=emitter,
        background=background, clock=clock,
    )
    r = Rig(machine, robot, speech, emitter, library, clock)
    r.frames(1.0)
    r.hear("do you know this movement?")
    assert r.state == "record"
    r.frames(4.5)  # … and then the skeleton adapter is killed
    r.wait(1.0)  # the window ends: classify, the classifier still working
    assert r.state == "classify" and background.pending
    r.wait(1.5)  # the lost user is noticed while classifying
    assert "user_lost" in r.emitter.kinds()
    background.run_all()  # "unknown"
    machine.drain()
    r.wait(3.0)
    assert r.state == "idle", r.emitter.path()
