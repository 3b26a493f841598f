"""The web page's server without a browser or a daemon: security, bad requests, the API.

The server runs on Starlette's test client over a fake link (:class:`FakeLink`, a
public test double of :class:`app.web.link.Link`): it records what the page would put on
the wire and answers queries and events as a daemon would. What must hold:

* loopback: the page is open, but every change is a POST with the page's secret in
  ``X-Naomi-Token``; a GET, a missing header, another site's ``Origin`` or a Host that is
  not loopback (DNS rebinding) changes nothing;
* another address: every HTTP request and the websocket need the access token (cookie
  from the login, or a bearer header);
* bad requests (not JSON, wrong type, too big, unknown command, bad name, unknown
  movement) get a 4xx with a reason and publish nothing;
* the commands' phrases are understood by the grammar as the intent they stand for;
* the library's rename/delete wait for the daemon's answer; children/sessions/report
  degrade to "not available" without a daemon that keeps sessions; file paths never
  reach the page.
"""

from __future__ import annotations

import json
import os
import stat
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest

pytest.importorskip("starlette")
pytest.importorskip("starlette.testclient")  # httpx2 or httpx

from starlette.testclient import TestClient
from starlette.websockets import WebSocketDisconnect

from adapters.messages import STATES, EStop, Message, Utterance
from app.config import AppConfig, config_from_dict
from app.web import words
from app.web.hub import scrub
from app.web.link import Reply, Sink
from app.web.poses import child_figure, robot_figure
from app.web.security import Guard, load_or_create_token
from app.web.server import NO_SESSIONS, WebApp, WebServer
from fsm.commands import PHRASES, parse

LOOPBACK = "http://127.0.0.1:8080"
STATUS = {"state": "imitate", "robot_id": "nao", "movements": ["bolt", "goodbye"],
          "adapters": {"robot": {"alive": True, "connected": True,
                                 "detail": "NAO at /secret/path/robot.sock"}},
          "estop": False}


class FakeLink:
    """A :class:`app.web.link.Link` without Zenoh: records publications, answers queries
    from ``answers`` (suffix → replies) and calls ``on_publish`` hooks (suffix → a
    function of the message returning events to deliver, as a daemon would)."""

    def __init__(self) -> None:
        self.sink: Sink | None = None
        self.published: list[tuple[str, Message]] = []
        self.queries: list[tuple[str, dict[str, Any]]] = []
        self.answers: dict[str, list[Reply]] = {}
        self.on_publish: dict[str, Callable[[Message], list[dict[str, Any]]]] = {}

    def start(self, sink: Sink) -> None:
        self.sink = sink
        sink.on_online(True, STATUS)

    def close(self) -> None:
        pass

    def publish(self, suffix: str, message: Message) -> None:
        self.published.append((suffix, message))
        hook = self.on_publish.get(suffix)
        if hook is not None and self.sink is not None:
            for event in hook(message):
                self.sink.on_message("events", event)

    def query(self, suffix: str, *, timeout: float = 5.0, payload: bytes | None = None,
              parameters: dict[str, str] | None = None) -> list[Reply]:
        self.queries.append((suffix, {"payload": payload, "parameters": parameters}))
        return self.answers.get(suffix, [])


def ok(data: Any) -> list[Reply]:
    return [Reply(True, json.dumps(data).encode(), "application/json")]


def config(tmp: Path, **web: Any) -> AppConfig:
    return config_from_dict({"web": {"previews": False, "token_file": str(tmp / "token"),
                                     **web}})


def app_for(cfg: AppConfig, link: FakeLink, secret: str = "s" * 24) -> Any:
    webapp = WebApp(cfg, link, secret=secret, token_required=not cfg.web.loopback,
                    previews=None)
    return Guard(webapp.starlette(), secret=secret, token_required=not cfg.web.loopback,
                 loopback=cfg.web.loopback, login_page=lambda: b"<p>login</p>")


@pytest.fixture
def link() -> FakeLink:
    return FakeLink()


@pytest.fixture
def client(tmp_path: Path, link: FakeLink) -> Iterator[TestClient]:
    with TestClient(app_for(config(tmp_path), link), base_url=LOOPBACK) as c:
        yield c


SECRET = {"X-Naomi-Token": "s" * 24}
HOST = {"Host": "127.0.0.1:8080"}  # the test client's websockets do not take base_url


def post(c: TestClient, path: str, body: Any = None, **headers: str) -> Any:
    return c.post(path, json=body if body is not None else {}, headers={**SECRET, **headers})


def published(link: FakeLink, suffix: str) -> list[Message]:
    return [m for s, m in link.published if s == suffix]


# --------------------------------------------------------------------------- loopback


def test_the_page_is_served_with_its_secret_and_a_strict_policy(client: TestClient) -> None:
    r = client.get("/")
    assert r.status_code == 200
    assert 'content="' + "s" * 24 + '"' in r.text
    assert "frame-ancestors 'none'" in r.headers["content-security-policy"]
    assert client.get("/static/app.js").status_code == 200
    info = client.get("/api/info").json()
    intents = [c["intent"] for c in info["commands"]]
    assert {"query", "teach", "start", "stop", "done", "cancel", "yes", "no", "show",
            "name"} <= set(intents)


def test_a_change_needs_a_post_with_the_secret(client: TestClient, link: FakeLink) -> None:
    assert client.get("/api/estop").status_code == 405
    assert client.post("/api/estop", json={}).status_code == 403  # no X-Naomi-Token
    wrong = {"X-Naomi-Token": "x" * 24}
    assert client.post("/api/estop", json={}, headers=wrong).status_code == 403
    r = post(client, "/api/estop", Origin="http://evil.example")
    assert r.status_code == 403 and "another site" in r.json()["error"]
    assert link.published == []
    r = post(client, "/api/estop", Origin=LOOPBACK)
    assert r.status_code == 200
    [stop] = published(link, "control/estop")
    assert isinstance(stop, EStop) and stop.reason and "web" in stop.reason


def test_a_foreign_host_header_is_refused_on_loopback(client: TestClient, link: FakeLink) -> None:
    r = client.get("/", headers={"Host": "attacker.example:8080"})
    assert r.status_code == 400
    r = post(client, "/api/estop", Host="attacker.example:8080")
    assert r.status_code == 400 and link.published == []
    assert client.get("/", headers={"Host": "localhost:8080"}).status_code == 200


@pytest.mark.parametrize(("body", "status", "words_"), [
    ({"intent": "dance"}, 400, "unknown command"),
    ({"intent": "freeze"}, 400, "unknown command"),  # the stop button is control/estop
    ({}, 400, "unknown command"),
    ({"intent": "name"}, 400, "expected a movement name"),
    ({"intent": "name", "argument": "!!!"}, 400, "no letters"),
    ({"intent": "name", "argument": 7}, 400, "expected a movement name"),
    ({"intent": "show", "argument": "moonwalk"}, 404, "no movement named 'moonwalk'"),
])
def test_bad_commands_are_refused_and_change_nothing(
    client: TestClient, link: FakeLink, body: dict[str, Any], status: int, words_: str
) -> None:
    r = post(client, "/api/say", body)
    assert r.status_code == status, r.text
    assert words_ in r.json()["error"]
    assert link.published == []


def test_bad_bodies_get_clear_errors(client: TestClient, link: FakeLink) -> None:
    r = client.post("/api/say", content=b"{not json", headers={
        **SECRET, "Content-Type": "application/json"})
    assert r.status_code == 400 and "not valid JSON" in r.json()["error"]
    r = client.post("/api/say", content=b"intent=query", headers={
        **SECRET, "Content-Type": "application/x-www-form-urlencoded"})
    assert r.status_code == 415
    r = client.post("/api/say", content=b"[1, 2]", headers={
        **SECRET, "Content-Type": "application/json"})
    assert r.status_code == 400 and "JSON object" in r.json()["error"]
    r = client.post("/api/say", content=b"{" + b" " * 70_000 + b"}", headers={
        **SECRET, "Content-Type": "application/json"})
    assert r.status_code == 413
    assert link.published == []


def test_commands_go_out_as_phrases_the_robot_understands(
    client: TestClient, link: FakeLink
) -> None:
    for body in ({"intent": "query"}, {"intent": "show", "argument": "goodbye"},
                 {"intent": "name", "argument": "Big Wave"}, {"intent": "resume"},
                 {"intent": "yes"}):
        assert post(client, "/api/say", body).status_code == 200
    said = published(link, "speech/heard")
    assert all(isinstance(m, Utterance) and m.source == "web" for m in said)
    understood = [parse(m.text) for m in said if isinstance(m, Utterance)]
    assert [(i.name, i.argument) if i else None for i in understood] == [
        ("query", None), ("show", "goodbye"), ("name", "big wave"), ("resume", None),
        ("yes", None)]


@pytest.mark.parametrize("lang", sorted(PHRASES))
def test_every_button_is_a_phrase_of_its_intent(lang: str) -> None:
    for command in words.available_commands(lang):
        arg = "big_wave" if command.needs else None
        heard = parse(words.utterance(command.intent, lang, arg), [lang])
        assert heard is not None and heard.name == command.intent, (lang, command)
        if arg:
            assert heard.argument == "big wave"


def test_every_state_has_words_without_state_names() -> None:
    for state in (*STATES, "starting"):
        assert state in words.STATE_WORDS, state
        title, hint = words.describe_state(state)
        assert title and hint and "_" not in title + hint
    assert words.describe_state("listen", demos=0)[0] == "Waiting for the first demonstration"
    assert words.describe_state("listen", demos=2)[0] == "Waiting for demonstration 3"
    assert words.describe_state("confirm", asking="big_wave")[0] == "Asking: is it big wave?"


# --------------------------------------------------------------------------- the token


@pytest.fixture
def guarded(tmp_path: Path, link: FakeLink) -> Iterator[TestClient]:
    cfg = config(tmp_path, host="0.0.0.0")
    with TestClient(app_for(cfg, link, secret="t" * 32), base_url="http://192.0.2.10:8080") as c:
        yield c


def test_another_address_needs_the_token_everywhere(guarded: TestClient, link: FakeLink) -> None:
    token = "t" * 32
    r = guarded.get("/")
    assert r.status_code == 401 and b"login" in r.content
    for path in ("/api/info", "/api/children", "/static/app.js", "/report/ana"):
        assert guarded.get(path).status_code == 401, path
    r = guarded.post("/api/estop", json={}, headers={"X-Naomi-Token": "wrong" * 8})
    assert r.status_code == 401
    with pytest.raises(WebSocketDisconnect) as refused, guarded.websocket_connect("/ws") as ws:
        ws.receive_text()
    assert "token" in refused.value.reason
    assert link.published == []
    # the login page and its assets are public; a wrong token is refused
    assert guarded.get("/login").status_code == 200
    assert guarded.get("/static/login.js").status_code == 200
    assert guarded.post("/login", json={"token": "nope"}).status_code == 401
    # a bearer token, or the cookie set by the login
    assert guarded.get("/api/info", headers={"Authorization": f"Bearer {token}"}).status_code == 200
    r = guarded.post("/login", json={"token": token})
    assert r.status_code == 200
    cookie = r.headers["set-cookie"]
    assert "HttpOnly" in cookie and "SameSite=strict" in cookie.replace("Strict", "strict")
    assert guarded.get("/").status_code == 200
    with guarded.websocket_connect("/ws", headers={"Cookie": f"naomi_token={token}"}) as ws:
        assert json.loads(ws.receive_text())["type"] == "live"
    # the cookie alone does not make a change: the header is needed too (no CSRF)
    assert guarded.post("/api/estop", json={}).status_code == 403
    assert guarded.post("/api/estop", json={}, headers={"X-Naomi-Token": token}).status_code == 200
    assert len(published(link, "control/estop")) == 1


def test_a_websocket_from_another_site_is_refused(client: TestClient) -> None:
    with client.websocket_connect("/ws", headers=HOST) as ws:  # from the page itself
        assert json.loads(ws.receive_text())["type"] == "live"
    with pytest.raises(WebSocketDisconnect) as refused, client.websocket_connect(
        "/ws", headers={"Origin": "http://evil.example", **HOST}
    ) as ws:
        ws.receive_text()
    assert "another site" in refused.value.reason


def test_a_generated_token_is_kept_private_and_printed_once(tmp_path: Path) -> None:
    cfg = config(tmp_path, host="0.0.0.0", port=0)
    first = WebServer(cfg, FakeLink())
    try:
        lines = "\n".join(first.announce())
        assert first.token_created and first.secret in lines
        mode = stat.S_IMODE(os.stat(tmp_path / "token").st_mode)
        assert mode == 0o600
    finally:
        first.sock.close()
    again = WebServer(cfg, FakeLink())
    try:
        assert again.secret == first.secret and not again.token_created
        assert again.secret not in "\n".join(again.announce())
    finally:
        again.sock.close()
    token, created = load_or_create_token(tmp_path / "token")
    assert token == first.secret and not created


def test_a_busy_port_is_a_clear_error(tmp_path: Path) -> None:
    from adapters.base import NaomiError

    cfg = config(tmp_path, port=0)
    first = WebServer(cfg, FakeLink())
    try:
        busy = config(tmp_path, port=first.port)
        with pytest.raises(NaomiError, match="cannot listen"):
            WebServer(busy, FakeLink())
    finally:
        first.sock.close()


# --------------------------------------------------------------------------- the library


def test_rename_waits_for_the_daemon(client: TestClient, link: FakeLink) -> None:
    link.on_publish["control/movement/rename"] = lambda m: [
        {"t": 1.0, "kind": "named", "movement": "lightning", "previous": "bolt"}]
    r = post(client, "/api/movements/rename", {"old": "bolt", "new": "Lightning"})
    assert r.status_code == 200 and r.json() == {"movement": "lightning", "previous": "bolt"}
    [msg] = published(link, "control/movement/rename")
    assert msg.model_dump(exclude={"t"}) == {"old": "bolt", "new": "lightning"}


def test_rename_refused_by_the_daemon_says_why(client: TestClient, link: FakeLink) -> None:
    link.on_publish["control/movement/rename"] = lambda m: [
        {"t": 1.0, "kind": "error", "request": "rename", "movement": "bolt",
         "reason": "the robot is busy (learn); the store at /home/x/var/naomi.db is fine"}]
    r = post(client, "/api/movements/rename", {"old": "bolt", "new": "zap"})
    assert r.status_code == 409
    assert "busy" in r.json()["error"] and "/home/x" not in r.json()["error"]


@pytest.mark.parametrize(("body", "status"), [
    ({"old": "moonwalk", "new": "x"}, 404),
    ({"old": "bolt", "new": "goodbye"}, 409),
    ({"old": "bolt", "new": "../.."}, 400),
    ({"old": "bolt"}, 400),
])
def test_bad_renames_change_nothing(client: TestClient, link: FakeLink, body: dict[str, Any],
                                    status: int) -> None:
    assert post(client, "/api/movements/rename", body).status_code == status
    assert link.published == []


def test_delete_waits_for_the_daemon(client: TestClient, link: FakeLink) -> None:
    link.on_publish["control/movement/delete"] = lambda m: [
        {"t": 1.0, "kind": "deleted", "movement": "bolt"}]
    assert post(client, "/api/movements/delete", {"name": "moonwalk"}).status_code == 404
    assert link.published == []
    r = post(client, "/api/movements/delete", {"name": "bolt"})
    assert r.status_code == 200 and r.json() == {"deleted": "bolt"}
    assert client.get("/api/movements").json() == {"movements": ["goodbye"]}


def test_import_and_export_go_through_the_daemons_queryables(
    client: TestClient, link: FakeLink
) -> None:
    link.answers["control/movement/import"] = ok({"imported": "wave2"})
    r = client.post("/api/movements/import?name=Wave%202", content=b"PK-zip-bytes",
                    headers={**SECRET, "Content-Type": "application/octet-stream"})
    assert r.status_code == 200 and r.json() == {"imported": "wave2"}
    suffix, sent = link.queries[-1]
    assert suffix == "control/movement/import" and sent["payload"] == b"PK-zip-bytes"
    assert sent["parameters"] == {"name": "wave_2"}
    link.answers["control/movement/import"] = [
        Reply(False, b'{"error": "/tmp/naomi-import-1/movement.zip: not a ZIP"}', "")]
    r = client.post("/api/movements/import", content=b"x", headers={
        **SECRET, "Content-Type": "application/octet-stream"})
    assert r.status_code == 400 and r.json() == {"error": "movement.zip: not a ZIP"}
    link.answers["movements/bolt/file"] = [Reply(True, b"PK\x03\x04zip", "application/zip")]
    r = client.get("/api/movements/bolt/export")
    assert r.status_code == 200 and r.content == b"PK\x03\x04zip"
    assert 'filename="bolt.naomi.zip"' in r.headers["content-disposition"]
    assert client.get("/api/movements/nope/export").status_code == 504  # nobody answered


# --------------------------------------------------------------------------- children, reports


def test_without_a_daemon_that_keeps_sessions_the_page_says_so(client: TestClient) -> None:
    assert client.get("/api/children").json() == {
        "available": False, "reason": NO_SESSIONS}
    assert client.get("/api/sessions").json()["available"] is False
    r = client.get("/report/ana")
    assert r.status_code == 503 and "does not keep children and sessions" in r.text


def test_children_sessions_and_reports_with_a_daemon_that_keeps_them(
    client: TestClient, link: FakeLink
) -> None:
    link.answers["children"] = ok({"children": [
        {"id": "ana", "display_name": "Ana", "sessions": 2, "last_session": 1.7e9,
         "future_field": 1}]})
    link.answers["sessions"] = ok({"sessions": [
        {"id": 3, "child": "ana", "started": 1.7e9, "ended": 1.7e9 + 600, "events": 40,
         "recognised": 5, "asked": 6, "taught": 1, "reproduced": 5, "games": 0}]})
    link.answers["report/ana"] = ok({"child": "ana", "html": "<h1>Ana</h1><script>x()</script>"})
    kids = client.get("/api/children").json()
    assert kids["available"] and kids["children"][0]["display_name"] == "Ana"
    sessions = client.get("/api/sessions?child=ana").json()
    assert sessions["sessions"][0]["recognised"] == 5
    assert link.queries[-1] == ("sessions", {"payload": None, "parameters": {"child": "ana"}})
    r = client.get("/report/ana")
    assert r.status_code == 200 and "<h1>Ana</h1>" in r.text
    assert r.headers["content-security-policy"].startswith("sandbox")  # its scripts never run
    assert client.get("/report/..%2Fetc").status_code in (400, 404)
    assert client.get("/api/sessions?child=a/b").status_code == 400
    known = {"ana", "joão-2"}

    def choose(msg: Any) -> list[dict[str, Any]]:  # as the daemon answers control/child
        if msg.child in known:
            return [{"kind": "child", "child": msg.child, "session": 8}]
        return [{"kind": "error", "reason": f"no child profile {msg.child!r}"}]

    link.on_publish["control/child"] = choose
    r = post(client, "/api/children/select", {"child": "ana"})
    assert r.status_code == 200 and r.json() == {"child": "ana", "session": 8}
    assert post(client, "/api/children/select", {"child": "joão-2"}).status_code == 200
    r = post(client, "/api/children/select", {"child": "bea"})
    assert r.status_code == 409 and "no child profile 'bea'" in r.json()["error"]
    def busy_then_choose(msg: Any) -> list[dict[str, Any]]:  # someone else's error first
        return [{"kind": "error", "reason": "a movement named 'ana_wave' exists already"},
                {"kind": "child", "child": msg.child, "session": 9}]

    link.on_publish["control/child"] = busy_then_choose
    r = post(client, "/api/children/select", {"child": "ana"})
    assert r.status_code == 200 and r.json()["session"] == 9
    link.on_publish["control/child"] = choose
    for bad in ("a b/c", "Ana", "-ana", "x" * 33, ""):
        r = post(client, "/api/children/select", {"child": bad})
        assert r.status_code == 400 and r.json()["error"].startswith("child"), (bad, r.text)
    assert [m.model_dump(exclude={"t"}) for m in published(link, "control/child")] == [
        {"child": "ana"}, {"child": "joão-2"}, {"child": "bea"}, {"child": "ana"}]


def test_adding_a_child_waits_for_the_daemon(client: TestClient, link: FakeLink) -> None:
    def add(msg: Any) -> list[dict[str, Any]]:
        if msg.id == "ana":
            return [{"kind": "error", "reason": "a child profile 'ana' exists already"}]
        return [{"kind": "child_added", "child": msg.id}]

    link.on_publish["control/child/add"] = add
    body = {"id": "bea", "display_name": "Bea", "birth_year": 2017, "dominant_arm": "left"}
    r = post(client, "/api/children/add", body)
    assert r.status_code == 200 and r.json() == {"added": "bea"}
    [added] = published(link, "control/child/add")
    assert added.model_dump(exclude={"t"}) == {**body, "notes": None}
    r = post(client, "/api/children/add", {"id": "ana"})
    assert r.status_code == 409 and "exists already" in r.json()["error"]
    for bad in ({"id": "Bea"}, {"id": "bea", "birth_year": 1800},
                {"id": "bea", "dominant_arm": "both"}, {"id": "bea", "display_name": "x" * 65},
                {"id": "bea", "colour": "red"}):
        assert post(client, "/api/children/add", bad).status_code == 400, bad
    assert len(published(link, "control/child/add")) == 2  # the bad ones were never sent


# --------------------------------------------------------------------------- the live view


def test_the_live_view_gets_state_words_and_both_figures(
    client: TestClient, link: FakeLink
) -> None:
    with client.websocket_connect("/ws", headers={"Origin": LOOPBACK, **HOST}) as ws:
        live = json.loads(ws.receive_text())
        assert live["type"] == "live" and live["online"]
        assert live["title"] == "Watching and copying"
        assert live["robot"] == {"alive": True, "connected": True}  # no detail, no path
        assert link.sink is not None
        link.sink.on_message("skeleton", {"t": 1.0, "joints": {
            "torso": [0.0, 1.0, 2.0], "neck": [0.0, 1.3, 2.0], "head": [0.0, 1.45, 2.0],
            "right_hand": [0.4, 1.6, 2.0], "left_hand": [-0.4, 0.8, 2.0]}})
        link.sink.on_message("robot/state", {"t": 1.0, "names": ["RShoulderPitch"],
                                             "angles": [1.4]})
        link.sink.on_message("events", {"t": 2.0, "kind": "confirm", "movement": "big_wave",
                                        "confidence": 0.61})
        link.sink.on_message("fsm/state", {"t": 2.0, "state": "confirm",
                                           "previous": "classify", "trigger": "ask"})
        link.sink.on_message("events", {"t": 3.0, "kind": "error",
                                        "reason": "cannot open /var/lib/naomi/x.db"})
        seen: dict[str, dict[str, Any]] = {}
        while "pose" not in seen or seen.get("live", {}).get("state") != "confirm" or not seen[
                "live"]["log"] or seen["pose"]["child"] is None:
            msg = json.loads(ws.receive_text())
            seen[msg["type"]] = msg
    live, pose = seen["live"], seen["pose"]
    assert live["title"] == "Asking: is it big wave?"
    assert live["recognition"]["text"] == "Not sure: is it big wave? (confidence 61 %)"
    assert {"yes", "no"} <= set(live["suggested"])
    assert "/var/lib" not in json.dumps(live) and "x.db" in live["log"][0]["text"]
    assert pose["child"]["right_hand"] == [0.4, 0.6]  # in a mirror: the right hand on the right
    assert pose["robot"]["right_hand"][0] < 0 < pose["robot"]["left_hand"][0]


def test_figures_put_copied_arms_on_the_same_side() -> None:
    joints = {"torso": (0.0, 1.0, 2.0), "right_hand": (0.3, 1.5, 2.0)}
    mirrored, camera = child_figure(joints, mirror=True), child_figure(joints, mirror=False)
    assert mirrored is not None and camera is not None
    assert mirrored["right_hand"][0] > 0 > camera["right_hand"][0]
    assert child_figure({"head": (0, 1, 2)}) is None
    down = robot_figure({"LShoulderPitch": 1.5, "RShoulderPitch": 1.5})
    up = robot_figure({"LShoulderPitch": -1.5, "RShoulderPitch": -1.5})
    for side in ("left", "right"):
        assert down[f"{side}_hand"][1] < down[f"{side}_shoulder"][1] < up[f"{side}_hand"][1]
    # a mirroring robot raises its left arm when the child raises her right: both on the
    # right of the screen
    assert up["left_hand"][0] > 0


def test_paths_are_scrubbed() -> None:
    assert scrub("cannot open /var/lib/naomi/naomi.db: locked") == "cannot open naomi.db: locked"
    assert scrub(r"C:\Users\x\naomi.db broken") == "naomi.db broken"
    assert scrub("tcp/127.0.0.1:7447 down") == "tcp/127.0.0.1:7447 down"


def test_starlette_and_uvicorn_stay_inside_app_web() -> None:
    from tests.test_dependencies import imports, sources

    bad = [
        (str(p), m)
        for pkg in ("app", "fsm", "adapters", "models")
        for p in sources(pkg)
        for m, top in imports(p)
        if top and m.split(".")[0] in ("starlette", "uvicorn", "websockets")
        and "web" not in p.parts
    ]
    assert bad == []
    lazy = [m for m, top in imports(Path("app/daemon.py").resolve()) if not top]
    assert "app.web.server" in lazy
