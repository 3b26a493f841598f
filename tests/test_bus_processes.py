"""The bus over real Zenoh sessions on loopback, between processes."""

from __future__ import annotations

import json
import queue
import time
from pathlib import Path
from typing import Any

import pytest
import zenoh

from tests.fsm_helpers import standing
from tests.procs import daemon, run_cli, status, write_config


def raw_session(port: int, mode: str = "peer") -> zenoh.Session:
    """An outside client: plain Zenoh, no naomi code."""
    conf = zenoh.Config()
    conf.insert_json5("mode", json.dumps(mode))
    conf.insert_json5("connect/endpoints", json.dumps([f"tcp/127.0.0.1:{port}"]))
    conf.insert_json5("listen/endpoints", "[]")
    conf.insert_json5("scouting/multicast/enabled", "false")
    return zenoh.open(conf)


def wait_state(
    q: queue.Queue[dict[str, Any]], state: str, timeout: float = 20.0
) -> list[dict[str, Any]]:
    seen = []
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        try:
            change = q.get(timeout=0.2)
        except queue.Empty:
            continue
        seen.append(change)
        if change["state"] == state:
            return seen
    raise AssertionError(f"state {state!r} not reached; saw {seen}")


def test_say_in_one_process_changes_the_daemon_in_another(tmp_path: Path) -> None:
    cfg = write_config(tmp_path)
    with daemon(cfg) as d:
        st = status(cfg)
        assert st is not None and st["state"] == "idle"
        assert st["adapters"]["daemon"]["alive"] is True
        res = run_cli(["say", "learn by touch", "--wait-state", "--config", str(cfg)])
        assert res.returncode == 0, res.stderr
        assert res.stdout.split() == ["kinesthetic"]
        st = status(cfg)
        assert st is not None and st["state"] == "kinesthetic"
        res = run_cli(["say", "cancel", "--wait-state", "--config", str(cfg)])
        assert res.stdout.split() == ["idle"]
    assert d.last_code == 0  # type: ignore[attr-defined]
    assert status(cfg, timeout=1.0) is None  # gone after SIGTERM


def test_an_outside_client_sees_every_transition(tmp_path: Path, port: int) -> None:
    cfg = write_config(tmp_path, port, fsm={"record_seconds": 1.0, "user_lost_seconds": 2.0})
    with daemon(cfg):
        s = raw_session(port)
        try:
            changes: queue.Queue[dict[str, Any]] = queue.Queue()
            errors: list[dict[str, Any]] = []
            commands: list[dict[str, Any]] = []
            subs = [
                s.declare_subscriber(
                    "naomi/nao/fsm/state", lambda x: changes.put(json.loads(x.payload.to_bytes()))
                ),
                s.declare_subscriber(
                    "naomi/nao/errors", lambda x: errors.append(json.loads(x.payload.to_bytes()))
                ),
                s.declare_subscriber(
                    "naomi/nao/robot/command",
                    lambda x: commands.append(json.loads(x.payload.to_bytes())),
                ),
            ]
            # the subscriptions are known to the daemon once a query round trip is done
            assert list(s.get("naomi/nao/status", timeout=5.0))
            skel = s.declare_publisher("naomi/nao/skeleton")
            t = 0.0

            def frames(seconds: float) -> None:
                nonlocal t
                for _ in range(int(seconds * 30)):
                    t += 1 / 30
                    skel.put(json.dumps({"t": t, "joints": standing(t * 6)}))
                    time.sleep(1 / 30)

            frames(0.3)
            wait_state(changes, "imitate")
            assert commands, "mirroring yields robot/command"
            s.put("naomi/nao/speech/heard", "do you know this movement?")
            frames(1.5)
            seen = wait_state(changes, "listen")  # nothing is known: asks to be taught
            s.put("naomi/nao/speech/heard", json.dumps({"text": "cancel", "lang": "en"}))
            seen += wait_state(changes, "imitate")
            path = [c["state"] for c in seen]
            assert path == ["record", "classify", "listen", "imitate"]
            assert [c["previous"] for c in seen] == ["imitate", "record", "classify", "listen"]
            assert [c["trigger"] for c in seen] == ["query", "window_done", "unknown", "cancel"]
            s.put("naomi/nao/skeleton", b"{not json")
            deadline = time.monotonic() + 10
            while not errors and time.monotonic() < deadline:
                time.sleep(0.05)
            assert errors and "not valid JSON" in errors[0]["reason"]
            assert errors[0]["key"] == "naomi/nao/skeleton"
            for sub in subs:
                sub.undeclare()
        finally:
            s.close()


def test_cli_without_a_daemon_says_so(tmp_path: Path) -> None:
    cfg = write_config(tmp_path)
    res = run_cli(["status", "--config", str(cfg), "--timeout", "1"])
    assert res.returncode == 1
    assert "no naomi daemon answers" in res.stderr


def test_config_errors_name_the_file_and_key(tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("robot:\n  adapter: sim\n  guii: true\nfsm:\n  record_seconds: -1\n")
    res = run_cli(["run", "--config", str(bad)])
    assert res.returncode == 2
    assert "Traceback" not in res.stderr
    assert f"{bad}: robot.guii: unknown key" in res.stderr
    assert f"{bad}: fsm.record_seconds: Input should be greater than 0" in res.stderr


@pytest.mark.parametrize("text", ["", "   "])
def test_empty_utterances_do_nothing(tmp_path: Path, text: str) -> None:
    cfg = write_config(tmp_path)
    with daemon(cfg):
        res = run_cli(["say", text, "--config", str(cfg)])
        assert res.returncode == 0
        st = status(cfg)
        assert st is not None and st["state"] == "idle"


def test_state_changes_are_never_dropped_under_congestion_streams_may_be(
    tmp_path: Path, port: int
) -> None:
    """Zenoh may drop a message of a DROP publisher when its send queue is briefly full
    (a loaded machine): the 30–60 Hz streams allow it, every state change blocks."""
    from adapters.messages import (
        SUFFIX_COMMAND,
        SUFFIX_ESTOP,
        SUFFIX_EVENTS,
        SUFFIX_FSM_STATE,
        SUFFIX_HEARD,
        SUFFIX_MOTION,
        SUFFIX_MOTION_DONE,
        SUFFIX_SAY,
        SUFFIX_SKELETON,
        SUFFIX_STATE,
        StateChanged,
        Utterance,
    )
    from app.bus import Bus, congestion_control
    from app.config import load_config

    block, drop = zenoh.CongestionControl.BLOCK, zenoh.CongestionControl.DROP
    for suffix in (SUFFIX_FSM_STATE, SUFFIX_EVENTS, SUFFIX_SAY, SUFFIX_HEARD, SUFFIX_MOTION,
                   SUFFIX_MOTION_DONE, SUFFIX_ESTOP):
        assert congestion_control(suffix) == block, suffix
    for suffix in (SUFFIX_SKELETON, SUFFIX_COMMAND, SUFFIX_STATE):
        assert congestion_control(suffix) == drop, suffix
    # and the publishers the bus declares use it
    with Bus(load_config(write_config(tmp_path, port)), role="daemon") as bus:
        bus.publish(SUFFIX_HEARD, Utterance(text="hello", lang="en", source="test"))
        bus.publish(
            SUFFIX_FSM_STATE,
            StateChanged(t=time.time(), state="imitate", previous="idle", trigger="user_found"),
        )
        assert bus._publishers[SUFFIX_HEARD].congestion_control == block
        assert bus._publishers[SUFFIX_FSM_STATE].congestion_control == block
