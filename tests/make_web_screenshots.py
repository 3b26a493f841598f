"""Screenshots of the therapist's page for the README (``docs/web-*.png``).

Usage: python tests/make_web_screenshots.py [--out docs] [--extra]

The same deployment as the browser tests (tests/test_web_browser.py): a daemon with the
simulated robot and the default library, a synthetic child streamed from outside, the
page's server in this process and headless Chromium. Three states: the robot copying
the child (``web-live.png``), the robot asking "is it …?" (``web-asking.png``: a wave;
the library does not answer "ask" by itself yet, so the scenario tests' double turns
its sure answer into "ask"; the confidence shown is the classifier's own) and the
library with its animated previews (``web-library.png``). ``--extra`` also writes
``web-offline.png`` (no daemon to talk to) and ``web-stopped.png`` (after the stop
button).
"""

from __future__ import annotations

import argparse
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
from tests.test_scenarios import WAIT, asking, deploy, settled, wave_and_ask  # noqa: E402
from tests.web_helpers import (  # noqa: E402
    browser,
    local_url,
    new_page,
    wait_page,
    web_config,
    web_server,
)

SHOW = 30_000  # ms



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
            with asking(world):
                m = wave_and_ask(world)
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
