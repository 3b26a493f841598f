"""Screenshots of the therapist's page for the README (``docs/web-*.png``).

Usage: python tests/make_web_screenshots.py [--out docs] [--extra]

The same deployment as the browser tests (tests/test_web_browser.py): a daemon with the
simulated robot and the default library, a synthetic child streamed from outside, the
page's server in this process and headless Chromium. Three states: the robot copying
the child (``web-live.png``), the robot asking "is it …?" (``web-asking.png``: small,
slow or other-arm waves are tried until the real classifier is unsure; only if it
never is, the scenario tests' unsure double stands in) and the library with its
animated previews (``web-library.png``). ``--extra`` also writes ``web-offline.png``
(no daemon to talk to) and ``web-stopped.png`` (after the stop button).
"""

from __future__ import annotations

import argparse
import contextlib
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from app.config import load_config  # noqa: E402
from tests.procs import write_config  # noqa: E402
from tests.scenario_helpers import library_template, wait_until  # noqa: E402
from tests.test_scenarios import WAIT, asking, deploy, settled  # noqa: E402
from tests.web_helpers import (  # noqa: E402
    browser,
    local_url,
    new_page,
    wait_page,
    web_config,
    web_server,
)

SHOW = 30_000  # ms
#: Waves a child might make that the classifier may be unsure of (small, slow, the
#: other arm), tried in turn for the "is it …?" screenshot.
UNSURE: list[dict[str, Any]] = [
    {"amplitude": 0.45}, {"amplitude": 0.35, "speed": 0.6}, {"amplitude": 0.5,
    "handedness": "left"}, {"amplitude": 0.3}, {"amplitude": 0.6, "speed": 0.45}]


def title_is(page: Any, pattern: str) -> None:
    page.wait_for_function(
        "p => new RegExp(p).test(document.getElementById('state-title').textContent)",
        arg=pattern, timeout=SHOW)


def shoot(page: Any, path: Path) -> None:
    page.screenshot(path=str(path), full_page=True)
    print(f"wrote {path}", flush=True)


def offline(b: Any, tmp: Path, out: Path) -> None:
    from tests.conftest import free_port

    cfg = load_config(write_config(tmp, free_port()))
    with web_server(web_config(cfg)) as server:
        page = new_page(b)
        page.goto(local_url(server))
        title_is(page, "^Robot offline$")
        time.sleep(0.5)
        shoot(page, out / "web-offline.png")
        page.context.close()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", type=Path, default=ROOT / "docs")
    ap.add_argument("--extra", action="store_true")
    args = ap.parse_args()
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix="naomi-shots-"))
    cache = ROOT / ".pytest_cache" / "d" / "naomi-default-library"
    library = library_template(tmp, cache if cache.is_dir() else None)
    with browser() as b:
        if args.extra:
            offline(b, tmp, out)
        with deploy("in_daemon", tmp / "world", library) as world, web_server(web_config(
                world.inproc.cfg, previews=True, preview_cache=str(tmp / "previews"))) as server:
            c, child = world.client, world.child
            page = new_page(b)
            page.goto(local_url(server))
            page.wait_for_function("window.__naomi.online === true", timeout=SHOW)
            # copying: the child moves freely, the robot mirrors
            child.perform("random", 60.0, settle=False)
            title_is(page, "^Watching and copying$")
            time.sleep(3.0)
            shoot(page, out / "web-live.png")
            if args.extra:
                page.click("#estop")
                title_is(page, "^Stopped$")
                time.sleep(1.0)
                shoot(page, out / "web-stopped.png")
                page.click("#resume")
                title_is(page, "^Watching and copying$")
            # asking "is it …?": a wave, the classifier unsure
            child.still()
            wait_until("imitate", lambda: settled(c, "imitate"), WAIT)
            with contextlib.ExitStack() as unsure:
                for i, variation in enumerate([*UNSURE, None]):
                    if variation is None:  # the classifier was sure every time
                        unsure.enter_context(asking(world))
                        print("the classifier was sure of every wave: the screenshot "
                              "uses the scenario tests' unsure double", flush=True)
                    m = c.mark()
                    child.perform("goodbye", 10.0, settle=False, style=i, **(variation or {}))
                    time.sleep(child.wall(0.8))
                    c.say("do you know this movement?")
                    answer = c.wait_event({"recognized", "confirm", "unknown"}, WAIT, m)
                    if answer["kind"] == "confirm":
                        break
                    c.say("cancel")
                    c.wait_state("imitate", WAIT, m)
                    wait_until("the wave over", lambda: not child.busy, WAIT)
                c.wait_state("confirm", WAIT, m)
                title_is(page, "^Asking")
                wait_page(page, "document.getElementById('said').textContent.includes('?')")
                time.sleep(0.5)
                shoot(page, out / "web-asking.png")
                c.say("cancel")
                c.wait_state("imitate", WAIT, m)
            # the library, every preview shown
            page.click("[data-tab=library]")
            n = len(c.movements())
            wait_page(page, f"document.querySelectorAll('#library img').length >= {n}", 300)
            time.sleep(1.0)
            shoot(page, out / "web-library.png")
            page.context.close()


if __name__ == "__main__":
    main()
