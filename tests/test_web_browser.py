"""The therapist's page in a real browser (headless Chromium), against real daemons.

Started and stopped by the tests: a daemon with the simulated robot and a copy of the
default library (the scenario tests' ``in_daemon`` deployment, with a synthetic child
streamed from outside), the page's server in this process as a client of that daemon's
bus, and Chromium driven by Playwright (:mod:`tests.web_helpers`). What a therapist
does, the test does with the mouse and the keyboard; what the robot does, an outside
client on the wire (:class:`tests.scenario_helpers.WireClient`) checks:

* the page loads and shows the live state while a scenario runs (the state in words,
  both figures updating, what the robot said, the recognition), in two browsers at
  once; a command button moves the machine;
* the stop button (a click, then the Escape key) halts the simulated robot — the arms
  stay within the e-stop scenario test's bound (:func:`tests.test_scenarios.assert_halted`)
  — and Resume lets it move again;
* a rename in the library shows in ``naomi movements list``; export, delete (with its
  confirmation) and import of the file work from the page;
* children and sessions: "not available from this daemon" with a daemon that keeps
  none (a fake older daemon: ``status`` only); with a small fake responder of the
  agreed keys, the list, the choice of the child (``control/child``), the sessions
  and the report; with the real daemon once it keeps children (branch ``therapist``;
  skipped before), adding a child, choosing it, its running session and its report;
* a daemon that is not running, stops and starts again: "robot offline", then
  connected again by itself; the daemon's own page (``web.enabled``) shows the same;
* bound to a non-loopback address (``naomi web --host 0.0.0.0``), the page, its API and
  its websocket refuse a browser without the token, and work once it logged in.
"""

from __future__ import annotations

import contextlib
import io
import json
import re
import threading
import time
from collections.abc import Iterator
from contextlib import ExitStack
from pathlib import Path
from typing import Any

import pytest
import zenoh

from app.config import load_config
from tests.conftest import free_port
from tests.procs import Proc, write_config
from tests.scenario_helpers import now, wait_until
from tests.test_scenarios import (
    WAIT,
    Deployment,
    assert_halted,
    deploy,
    robot_moving,
    settled,
)
from tests.web_helpers import chromium_path, local_url, new_page, web_config, web_server

pytest.importorskip("starlette")
playwright = pytest.importorskip("playwright.sync_api")

if chromium_path() is None:
    pytest.skip("chromium is not installed (make test installs it when run as root)",
                allow_module_level=True)

#: Seconds (wall) the page may take to show what happened on the wire.
SHOW = 20_000  # ms, Playwright's unit


@pytest.fixture(scope="module")
def world(tmp_path_factory: pytest.TempPathFactory, default_library: Path
          ) -> Iterator[Deployment]:
    with deploy("in_daemon", tmp_path_factory.mktemp("web"), default_library) as d:
        yield d


@pytest.fixture(scope="module")
def page_server(world: Deployment) -> Iterator[Any]:
    with web_server(web_config(world.inproc.cfg)) as server:
        yield server


@pytest.fixture(scope="module")
def browser() -> Iterator[Any]:
    from tests.web_helpers import browser as launch

    with launch() as b:
        yield b


@pytest.fixture
def page(browser: Any, page_server: Any, world: Deployment) -> Iterator[Any]:
    """The page, connected, with the machine in ``imitate`` and the child in view."""
    c, child = world.client, world.child
    child.show()
    child.still()
    state = c.current_state()
    if state == "stopped":
        c.say("resume")
    elif state not in ("imitate", "idle"):
        c.say("cancel")
    wait_until("imitate before the test", lambda: settled(c, "imitate"), WAIT)
    p = new_page(browser, accept_downloads=True)
    errors: list[str] = []
    p.on("pageerror", lambda e: errors.append(str(e)))
    p.goto(local_url(page_server))
    p.wait_for_function("window.__naomi.online === true", timeout=SHOW)
    yield p
    p.context.close()
    assert errors == [], f"errors in the page: {errors}"


def title(page: Any) -> str:
    return str(page.inner_text("#state-title"))


def wait_title(page: Any, pattern: str) -> None:
    page.wait_for_function(
        "p => new RegExp(p).test(document.getElementById('state-title').textContent)",
        arg=pattern, timeout=SHOW)


# --------------------------------------------------------------------------- live view


def test_the_page_shows_the_live_scenario_and_a_button_moves_the_machine(
    page: Any, browser: Any, page_server: Any, world: Deployment
) -> None:
    c, child = world.client, world.child
    assert title(page) == "Watching and copying"
    assert page.inner_text("#conn") == "Connected"
    # both figures are drawn as the skeleton and the robot's state stream in
    n0 = page.evaluate("window.__naomi.poses")
    page.wait_for_function(f"window.__naomi.poses > {n0 + 20}", timeout=SHOW)
    # a second browser sees the same state
    other = new_page(browser)
    other.goto(local_url(page_server))
    other.wait_for_function("window.__naomi.online === true", timeout=SHOW)
    # the child waves; the therapist presses "Do you know this movement?"
    child.perform("goodbye", 12.0, settle=False)
    m = c.mark()
    page.click("button.cmd[data-intent=query]")
    c.wait_state("record", WAIT, m)
    for p in (page, other):
        wait_title(p, "^(Recording the movement|Thinking|Showing the movement|Asking)")
    result = c.wait_event({"recognized", "confirm", "unknown"}, WAIT, m)
    page.wait_for_function(
        "document.getElementById('recognition').textContent !== '—'", timeout=SHOW)
    shown = page.inner_text("#recognition")
    if result["kind"] == "recognized":
        assert shown.startswith(f"Recognised {result['movement'].replace('_', ' ')}"), shown
        c.wait_state("reproduce", WAIT, m)
        wait_title(other, "^Showing the movement$")
    else:  # the classifier was unsure or did not know it: the page says what it said
        assert result["kind"] in shown or "Not sure" in shown or "does not know" in shown
    c.says.wait(lambda s: True, WAIT, m["says"], "the robot speaking")

    def shows_last_line() -> bool:
        last = c.says.since(m["says"])[-1]["text"]
        return bool(page.inner_text("#said") == f"“{last}”")

    wait_until("the page showing what the robot said", shows_last_line, WAIT)
    assert c.state_path(m)[:2] == ["record", "classify"]
    other.context.close()


def test_the_stop_button_halts_the_robot_and_resume_lets_it_move(
    page: Any, world: Deployment
) -> None:
    c, child = world.client, world.child
    child.perform("random", 60.0, settle=False)
    wait_until("the robot mirroring the moving child", lambda: robot_moving(c), WAIT)
    m = c.mark()
    clicked = now()
    page.click("#estop")
    stop = c.events.wait(lambda e: e.get("kind") == "estop", WAIT, m["events"], "the e-stop")
    c.wait_state("stopped", WAIT, m)
    wait_title(page, "^Stopped$")
    assert_halted(c)  # the child goes on moving meanwhile
    print(f"click → estop event {stop['_at'] - clicked:.3f} s")
    status = c.status()
    assert status is not None and status["estop"] is True
    assert "stopped" in (page.get_attribute("#state-card", "class") or "")
    line = page.locator("#log li.kind-estop").first  # a line of the log, not a 2nd button
    assert "STOPPED" in line.inner_text()
    box = line.bounding_box()
    assert box is not None and box["height"] < 60, box
    # Resume beside it: mirroring again
    k = c.mark()
    page.click("#resume")
    c.wait_state("imitate", WAIT, k)
    wait_title(page, "^Watching and copying$")
    wait_until("mirroring after resume", lambda: robot_moving(c), WAIT)
    # the key does it too
    k = c.mark()
    page.keyboard.press("Escape")
    c.wait_state("stopped", WAIT, k)
    assert_halted(c, 0.5)
    page.click("#resume")
    c.wait_state("imitate", WAIT, k)
    child.still()


# --------------------------------------------------------------------------- the library


def movements_list(config: Path) -> list[str]:
    from app.cli import main

    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert main(["movements", "list", "--config", str(config)]) == 0
    return out.getvalue().split()


def card(page: Any, name: str) -> Any:
    return page.locator(f"li.movement[data-movement='{name}']")


def confirm_dialog(page: Any, text: str | None = None) -> None:
    dialog = page.locator("#dialog")
    dialog.wait_for(state="visible", timeout=SHOW)
    if text is not None:
        page.fill("#dialog-input", text)
    page.click("#dialog-ok")


def test_the_library_renames_exports_deletes_and_imports(
    page: Any, world: Deployment, tmp_path: Path
) -> None:
    config = next(Path(world.inproc.cfg.base_dir).glob("config-*.yaml"))
    page.click("[data-tab=library]")
    card(page, "bolt").wait_for(timeout=SHOW)
    # rename
    card(page, "bolt").locator("text=Rename").click()
    confirm_dialog(page, "Lightning Bolt")
    card(page, "lightning_bolt").wait_for(timeout=SHOW)
    names = movements_list(config)
    assert "lightning_bolt" in names and "bolt" not in names
    assert "lightning_bolt" in world.client.movements()
    # export, then delete (confirmed), then import the file back
    with page.expect_download() as download:
        card(page, "lightning_bolt").locator("text=Export").click()
    saved = tmp_path / "lightning_bolt.naomi.zip"
    download.value.save_as(saved)
    assert saved.read_bytes()[:2] == b"PK"
    card(page, "lightning_bolt").locator("text=Delete").click()
    page.locator("#dialog").wait_for(state="visible", timeout=SHOW)
    page.click("#dialog button[value=cancel]")  # a second thought: nothing happens
    assert "lightning_bolt" in movements_list(config)
    card(page, "lightning_bolt").locator("text=Delete").click()
    confirm_dialog(page)
    card(page, "lightning_bolt").wait_for(state="detached", timeout=SHOW)
    assert "lightning_bolt" not in movements_list(config)
    page.fill("#import-name", "bolt")
    page.set_input_files("#import-file", str(saved))
    card(page, "bolt").wait_for(timeout=SHOW)
    assert "bolt" in movements_list(config)
    # a rename to a name that is taken says why and changes nothing
    card(page, "bolt").locator("text=Rename").click()
    confirm_dialog(page, "goodbye")
    page.wait_for_function(
        "document.getElementById('toast').textContent.includes('already exists')",
        timeout=SHOW)
    assert {"bolt", "goodbye"} <= set(movements_list(config))


# --------------------------------------------------------------------------- children


class FakeOldDaemon:
    """A daemon that keeps no children or sessions (before branch ``therapist``), for
    robot ``robot_id``: it answers ``status`` only."""

    def __init__(self, session: zenoh.Session, robot_id: str) -> None:
        status = {"state": "imitate", "robot_id": robot_id, "movements": ["goodbye"],
                  "adapters": {}, "estop": False}
        self._q = session.declare_queryable(
            f"naomi/{robot_id}/status",
            lambda q: q.reply(str(q.key_expr), json.dumps(status)))

    def close(self) -> None:
        with contextlib.suppress(Exception):
            self._q.undeclare()


def test_without_children_on_the_daemon_the_page_says_so(
    browser: Any, world: Deployment
) -> None:
    cfg = world.inproc.cfg.model_copy(update={"robot_id": "older"})
    old = FakeOldDaemon(world.client.session, "older")
    try:
        with web_server(web_config(cfg)) as server:
            p = new_page(browser)
            p.goto(local_url(server))
            p.wait_for_function("window.__naomi.online === true", timeout=SHOW)
            p.click("[data-tab=children]")
            p.wait_for_function("document.body.innerText.includes("
                                "'not available from this daemon')", timeout=SHOW)
            assert p.inner_text("#child-select") == "not available"
            assert p.is_enabled("#estop")
            report = p.context.new_page()
            response = report.goto(local_url(server, "/report/ana"))
            assert response is not None and response.status == 503
            assert "does not keep children and sessions" in report.inner_text("body")
            p.context.close()
    finally:
        old.close()


class FakeTherapistSide:
    """The agreed children/sessions/report keys answered as a daemon that keeps
    sessions would, for robot ``robot_id`` (no daemon of that id runs): queryables on a
    plain Zenoh session; the ``control/child`` publications it receives are kept and
    answered with the ``child`` event of a new session."""

    def __init__(self, session: zenoh.Session, robot_id: str) -> None:
        base = f"naomi/{robot_id}"
        self.chosen: list[dict[str, Any]] = []
        child = {"id": "ana", "display_name": "Ana", "birth_year": 2018,
                 "dominant_arm": "left", "sessions": 1, "last_session": 1.7e9}
        session_row = {"id": 7, "child": "ana", "started": 1.7e9, "ended": 1.7e9 + 900,
                       "events": 80, "recognised": 6, "asked": 7, "taught": 1,
                       "reproduced": 6, "games": 1}
        answers = {
            "children": {"children": [child]},
            "sessions": {"sessions": [session_row]},
            "sessions/7": {"session": session_row, "measures": {"left_arm_rom_deg": 95.0},
                           "game_scores": [0.8]},
            "report/ana": {"child": "ana", "html": "<h1>Progress of Ana</h1>"},
        }

        def answer(query: zenoh.Query) -> None:
            rel = str(query.key_expr)[len(base) + 1:]
            if rel in answers:
                query.reply(str(query.key_expr), json.dumps(answers[rel]))

        self._res: list[Any] = [
            session.declare_queryable(f"{base}/{k}", answer) for k in answers]
        events = session.declare_publisher(f"{base}/events")

        def new_session(chosen: dict[str, Any]) -> None:
            events.put(json.dumps({"t": time.time(), "kind": "child",
                                   "child": chosen["child"], "session": 8}))

        def on_choice(sample: zenoh.Sample) -> None:  # answered off the callback
            chosen = json.loads(sample.payload.to_bytes())
            self.chosen.append(chosen)
            threading.Thread(target=new_session, args=(chosen,), daemon=True).start()

        self._res.append(session.declare_subscriber(f"{base}/control/child", on_choice))
        self._res.append(events)

    def close(self) -> None:
        for r in self._res:
            with contextlib.suppress(Exception):
                r.undeclare()


def test_children_sessions_and_report_from_a_daemon_that_keeps_them(
    browser: Any, world: Deployment
) -> None:
    cfg = world.inproc.cfg.model_copy(update={"robot_id": "therapy"})
    fake = FakeTherapistSide(world.client.session, "therapy")
    try:
        with web_server(web_config(cfg)) as server:
            p = new_page(browser)
            p.goto(local_url(server))
            p.click("[data-tab=children]")
            p.locator("#children tr[data-child=ana]").wait_for(timeout=SHOW)
            assert "Ana" in p.inner_text("#children")
            p.locator("#sessions td", has_text="15 min").wait_for(timeout=SHOW)
            p.locator("#children tr[data-child=ana] >> text=Choose").click()
            wait_until("control/child", lambda: bool(fake.chosen), 10)
            assert fake.chosen[0]["child"] == "ana"
            p.wait_for_function(  # the page shows the daemon's answer: the new session
                "document.getElementById('toast').textContent.includes('Session 8 for ana')",
                timeout=SHOW)
            p.locator("#sessions >> text=Details").click()
            p.locator("#session-detail", has_text="left arm rom deg").wait_for(timeout=SHOW)
            report = p.context.new_page()
            report.goto(local_url(server, "/report/ana"))
            assert report.inner_text("h1") == "Progress of Ana"
            p.context.close()
    finally:
        fake.close()


def daemon_keeps_children(world: Deployment) -> bool:
    base = "naomi/nao"
    replies = list(world.client.session.get(f"{base}/children", timeout=3.0))
    return any(r.ok is not None for r in replies)


def test_children_and_sessions_with_the_real_daemon(page: Any, world: Deployment) -> None:
    """With a daemon that keeps children (branch ``therapist``): add a child on the page,
    choose it, see its running session and its details, open its report."""
    if not daemon_keeps_children(world):
        pytest.skip("this daemon does not answer `children` (it keeps no sessions); "
                    "the fake of the agreed keys is tested above")
    c = world.client
    page.click("[data-tab=children]")
    form = page.locator("#add-child")
    form.locator("[name=id]").fill("ana")
    form.locator("[name=display_name]").fill("Ana")
    form.locator("[name=birth_year]").fill("2018")
    form.locator("[name=dominant_arm]").select_option("left")
    form.locator("button[type=submit]").click()
    row = page.locator("#children tr[data-child=ana]")
    row.wait_for(timeout=SHOW)
    row.locator("text=Choose").click()
    wait_until("the daemon's session for ana",
               lambda: (c.status() or {}).get("child") == "ana", WAIT)
    page.wait_for_function("document.getElementById('child-select').value === 'ana'",
                           timeout=SHOW)
    assert re.fullmatch(r"session \d+", page.inner_text("#session-info"))
    row.locator("text=Sessions").click()
    running = page.locator("#sessions tr", has_text="running")
    running.wait_for(timeout=SHOW)
    assert "ana" in running.inner_text()
    running.locator("text=Details").click()
    page.locator("#session-detail h3", has_text="Session").wait_for(timeout=SHOW)
    report = page.context.new_page()
    response = report.goto(local_url_of(page, "/report/ana"), timeout=90_000)
    assert response is not None and response.status == 200, response and response.status
    assert "Ana" in report.inner_text("body") or "ana" in report.inner_text("body")


def local_url_of(page: Any, path: str) -> str:
    origin = page.evaluate("location.origin")
    return f"{origin}{path}"


# --------------------------------------------------------------------------- robustness


def test_a_daemon_that_is_away_shows_offline_and_the_page_reconnects(
    browser: Any, tmp_path: Path
) -> None:
    port = free_port()
    config = write_config(tmp_path, port)
    cfg = load_config(config)
    with ExitStack() as stack, web_server(web_config(cfg)) as server:
        p = new_page(browser)
        stack.callback(p.context.close)
        p.goto(local_url(server))
        wait_title(p, "^Robot offline$")  # no daemon yet
        assert "offline" in p.inner_text("#conn")
        d1 = Proc(["run", "--config", str(config)])
        stack.callback(d1.stop)
        d1.wait_for(lambda line: "daemon ready" in line, 90)
        p.wait_for_function("window.__naomi.online === true", timeout=SHOW)
        wait_title(p, "^(Waiting for the child|Watching and copying)$")
        t0 = now()
        d1.stop()
        p.wait_for_function("window.__naomi.online === false", timeout=SHOW)
        print(f"offline shown {now() - t0:.2f} s after the daemon was stopped")
        # the daemon comes back, serving a page of its own too (web.enabled)
        own_port = free_port()
        d2 = Proc(["run", "--config", str(config), "--set", "web.enabled=true",
                   "--set", f"web.port={own_port}", "--set", "web.previews=false"])
        stack.callback(d2.stop)
        d2.wait_for(lambda line: "daemon ready" in line, 90)
        t1 = now()
        p.wait_for_function("window.__naomi.online === true", timeout=SHOW)
        print(f"online again {now() - t1:.2f} s after the daemon was ready")
        assert p.inner_text("#conn") == "Connected"
        own = p.context.new_page()
        own.goto(f"http://127.0.0.1:{own_port}/")
        own.wait_for_function("window.__naomi.online === true", timeout=SHOW)
        # both pages follow the same daemon: they agree once its start-up states settle
        for pg in (p, own):
            wait_title(pg, "^(Waiting for the child|Watching and copying)$")
        deadline = now() + SHOW / 1000.0
        while own.inner_text("#state-title") != p.inner_text("#state-title"):
            assert now() < deadline, (own.inner_text("#state-title"), p.inner_text("#state-title"))
            time.sleep(0.1)
        assert d2.stop() == 0, d2.output()[-3000:]
        assert "Traceback" not in d2.output(), d2.output()[-3000:]


def test_off_loopback_the_token_is_required(browser: Any, tmp_path: Path) -> None:
    config = write_config(tmp_path, free_port())
    web_port = free_port()
    web = Proc(["web", "--config", str(config), "--host", "0.0.0.0", "--port",
                str(web_port), "--set", f"web.token_file={tmp_path / 'token'}",
                "--no-previews"])
    try:
        web.wait_for(lambda line: "access token" in line, 60)
        token = re.search(r"access token \(kept in .*\): (\S+)", web.output())
        assert token is not None, web.output()
        secret = token.group(1)
        url = f"http://127.0.0.1:{web_port}/"
        p = new_page(browser)
        response = p.goto(url)
        assert response is not None and response.status == 401
        assert "protected" in p.inner_text("body")
        probes = p.evaluate("""async (secret) => {
            const post = (h) => fetch('/api/estop', {method: 'POST', headers: h,
                                                     body: '{}'}).then(r => r.status);
            const ws = await new Promise((done) => {
                const w = new WebSocket(`ws://${location.host}/ws`);
                w.onopen = () => done('open'); w.onerror = () => done('refused'); });
            return {info: (await fetch('/api/info')).status,
                    bare: await post({'Content-Type': 'application/json'}),
                    wrong: await post({'Content-Type': 'application/json',
                                       'X-Naomi-Token': 'x'.repeat(32)}),
                    ws};
        }""", secret)
        assert probes == {"info": 401, "bare": 401, "wrong": 401, "ws": "refused"}
        # the link printed at first start logs the browser in (cookie), then all works
        p.goto(f"{url}#token={secret}")
        p.wait_for_url(url, timeout=SHOW)
        p.wait_for_function("window.__naomi && window.__naomi.lives > 0", timeout=SHOW)
        assert p.evaluate("document.querySelector('meta[name=naomi-secret]').content") == secret
        assert p.evaluate("fetch('/api/info').then(r => r.status)") == 200
        p.context.close()
    finally:
        assert web.stop() == 0, web.output()
    assert "Traceback" not in web.output(), web.output()
