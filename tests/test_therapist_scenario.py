"""The therapist's side end to end, over the wire (in the daemon, simulated robot): a
session for a child profile, the copy-me game played by a synthetic child, the session's
measures and scores, the children/sessions/report queryables, and choosing or adding a
child over the bus (an unknown one is refused on ``errors``)."""

from __future__ import annotations

import base64
import re
import time
from collections.abc import Iterator
from contextlib import ExitStack
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest

from app.config import load_config
from app.store import Store
from fsm.lines import Lines
from models import copying
from tests.conftest import free_port
from tests.scenario_helpers import Child, WireClient, in_process_daemon, scenario_config

SCALE = 0.25
WAIT = 45.0
GAME = ["raise_arms", "goodbye"]
#: How the synthetic child copies: as a child does, it starts when the robot says it is
#: its turn (the machine enters ``game_copy``, whose window opens then) and is done
#: before the window (``game.copy_seconds``, 6 s) closes; always in the same style
#: (the first style seed, 0) so that a run scores the same copy every time (the styles
#: of a movement differ, and some of them are only a fair copy of its signature).
COPY_SECONDS = 5.0
COPY_STYLE = 0


@dataclass
class World:
    client: WireClient
    child: Child
    daemon: Any


@pytest.fixture(scope="module")
def world(tmp_path_factory: pytest.TempPathFactory, default_library: Path) -> Iterator[World]:
    tmp = tmp_path_factory.mktemp("therapist")
    port = free_port()
    cfg = scenario_config(
        tmp, port, default_library,
        robot={"adapter": "sim"},
        speech_out={"adapter": "log", "print_lines": False},
        fsm={"time_scale": SCALE, "user_lost_seconds": 3.0,
             "timeouts": {"classify": 120.0, "learn": 160.0, "game_score": 60.0}},
        game={"movements_per_round": 2, "movements": GAME},
        sessions={"child": "ana", "flush_seconds": 0.5},
    )
    conf = load_config(cfg)
    with Store(conf.resolve(conf.store.path)) as store:
        store.add_child("ana", display_name="Ana", birth_year=2018, dominant_arm="right")
        store.add_child("bob")
    with ExitStack() as stack:
        d = stack.enter_context(in_process_daemon(cfg))
        client = WireClient(port)
        stack.callback(client.close)
        client.wait_ready(timeout=90, adapters=("robot", "speech_out"))
        child = Child(client, time_scale=SCALE)
        stack.callback(child.close)
        client.wait_state("imitate", WAIT)
        yield World(client, child, d)


def _one(replies: list[Any], what: str) -> dict[str, Any]:
    assert replies, f"no answer to {what}"
    reply = replies[0]
    assert isinstance(reply, dict)
    return reply


def test_the_copy_me_game_over_the_wire(world: World) -> None:
    c, child = world.client, world.child
    status = c.status()
    assert status is not None and status["child"] == "ana"
    session = int(status["session"])
    m = c.mark()
    c.say("let's play copy me")
    started = c.wait_event("game_started", WAIT, m)
    shown = list(started["movements"])
    assert len(shown) == 2 and set(shown) == set(GAME)
    lines = Lines("en")
    for movement in shown:
        k = c.mark()
        c.wait_state("game_copy", WAIT, k)  # after the robot showed it: your turn
        child.perform(movement, COPY_SECONDS, style=COPY_STYLE)
        scored = c.wait_event("game_score", WAIT, k)
        assert scored["movement"] == movement
        assert 0.0 <= scored["score"] <= 100.0
        # the synthetic child copies the very movement: it looks like it
        assert scored["score"] >= copying.GOOD, scored
        assert scored["words"] in lines.variants(f"game_{scored['praise']}")
    ended = c.wait_event("game_ended", WAIT, m)
    assert ended["played"] == 2
    c.wait_state("imitate", WAIT, m)
    path = [s["state"] for s in c.states.since(m["states"])]
    assert path == ["game_show", "game_copy", "game_score"] * 2 + ["imitate"]
    said = c.lines_said(m)
    assert said[0] == "game_intro" and said[-1] == "game_over"
    # the scores are in the session, with the measures of the child's arms
    detail = _one(c.get(f"sessions/{session}", timeout=30), "sessions/<id>")
    assert [g["movement"] for g in detail["game_scores"]] == shown
    assert detail["session"]["games"] >= 1 and detail["session"]["child"] == "ana"
    rom = detail["measures"]["rom"]
    assert set(rom) == {"left", "right"}
    # raise_arms lifts both arms well above the shoulders
    for side in ("left", "right"):
        assert rom[side]["shoulder_abduction"]["deg"] or rom[side]["shoulder_flexion"]["deg"]
        top = max(rom[side][m]["deg"] or 0 for m in ("shoulder_flexion", "shoulder_abduction"))
        assert top > 100, rom[side]
    assert detail["measures"]["activity"]["seconds_moving"] > 1.0
    kinds = {x["kind"] for x in detail["measures"]["similarity"]}
    assert "game" in kinds


def test_children_sessions_and_the_report_are_queryable(world: World) -> None:
    c = world.client
    kids = _one(c.get("children"), "children")["children"]
    assert {k["id"] for k in kids} == {"ana", "bob"}
    ana = next(k for k in kids if k["id"] == "ana")
    assert ana["display_name"] == "Ana" and ana["sessions"] >= 1
    detail = _one(c.get("children/ana"), "children/ana")
    assert detail["child"]["id"] == "ana" and detail["sessions"]
    assert "error" in _one(c.get("children/nobody"), "children/nobody")
    listed = _one(c.get("sessions?child=ana"), "sessions?child=ana")["sessions"]
    assert listed and all(s["child"] == "ana" for s in listed)
    ids = [s["id"] for s in listed]
    assert ids == sorted(ids, reverse=True)  # newest first
    assert "error" in _one(c.get("sessions/999999"), "sessions/999999")
    asked = time.monotonic()
    report = _one(c.get("report/ana", timeout=60), "report/ana")
    # answered off Zenoh's thread, the query still ends with its answer (not at timeout)
    assert time.monotonic() - asked < 30
    assert report["child"] == "ana"
    html = report["html"]
    assert "Progress report" in html and "Ana" in html
    images = re.findall(r'src="data:image/png;base64,([^"]+)"', html)
    assert images
    assert all(base64.b64decode(i)[:8] == b"\x89PNG\r\n\x1a\n" for i in images)
    assert "error" in _one(c.get("report/nobody"), "report/nobody")


def test_choosing_and_adding_children_over_the_bus(world: World) -> None:
    c = world.client
    before = c.status()
    assert before is not None
    m = c.mark()
    err_mark = len(c.errors.since(0))
    c.put("control/child", {"t": 0.0, "child": "nobody"})
    c.errors.wait(lambda e: "nobody" in str(e.get("reason")), WAIT, err_mark,
                  "the unknown child refused on errors")
    c.put("control/child", {"t": 0.0, "child": "Not An Id"})
    c.errors.wait(lambda e: "child id" in str(e.get("reason")), WAIT, err_mark,
                  "an invalid id refused by the schema")
    status = c.status()
    assert status is not None and status["session"] == before["session"]
    c.put("control/child/add", {"t": 0.0, "id": "cai", "birth_year": 2019})
    c.wait_event("child_added", WAIT, m, child="cai")
    c.put("control/child/add", {"t": 0.0, "id": "cai"})
    c.errors.wait(lambda e: "already exists" in str(e.get("reason")), WAIT, err_mark,
                  "a second profile cai refused")
    c.put("control/child", {"t": 0.0, "child": "cai"})
    changed = c.wait_event("child", WAIT, m, child="cai")
    assert changed["session"] != before["session"]
    status = c.status()
    assert status is not None and status["child"] == "cai"
    assert status["session"] == changed["session"]
    c.put("control/child", {"t": 0.0, "child": "ana"})
    c.wait_event("child", WAIT, m, child="ana")
