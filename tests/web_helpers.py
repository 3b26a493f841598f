"""Helpers for the web page's browser tests, its benchmark and its screenshots.

The browser is Debian's ``chromium`` (installed by ``make test`` when missing and
root), driven by Playwright for Python through ``executable_path``: Playwright never
downloads a browser here. Playwright gives every launch a fresh profile directory of its
own (``--user-data-dir``); the other flags this machine needs are :data:`FLAGS`.
"""

from __future__ import annotations

import shutil
import time
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

from app.config import AppConfig
from app.web.settings import WebSettings

#: What Chromium needs on this machine (headless is Playwright's own flag).
FLAGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--no-first-run",
]
VIEWPORT = {"width": 1280, "height": 860}


def chromium_path() -> str | None:
    return shutil.which("chromium") or shutil.which("chromium-browser")


@contextmanager
def browser() -> Iterator[Any]:
    """A headless Chromium (Playwright's sync API), closed after."""
    from playwright.sync_api import sync_playwright

    path = chromium_path()
    if path is None:
        raise RuntimeError("chromium is not installed (apt-get install chromium)")
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=path, headless=True, args=FLAGS)
        try:
            yield b
        finally:
            b.close()


def new_page(browser: Any, **context: Any) -> Any:
    """A page in a fresh browser context (cookies of its own). Playwright's waits
    evaluate their predicates inside the page, which the page's Content-Security-Policy
    (no ``eval``) refuses: test contexts bypass the policy (its header is checked by
    tests/test_web_server.py)."""
    ctx = browser.new_context(viewport=VIEWPORT, bypass_csp=True, **context)
    return ctx.new_page()


def web_config(cfg: AppConfig, **web: Any) -> AppConfig:
    """``cfg`` with a ``web:`` section on a free loopback port (previews off unless
    asked), for a page in the test's process."""
    settings = {"port": 0, "previews": False, **web}
    return cfg.model_copy(update={"web": WebSettings(**settings)})


@contextmanager
def web_server(cfg: AppConfig) -> Iterator[Any]:
    """:class:`app.web.server.WebServer` on a thread of this process, stopped after."""
    from app.web.server import WebServer

    server = WebServer(cfg)
    server.start()
    try:
        yield server
    finally:
        server.stop()


def local_url(server: Any, path: str = "/") -> str:
    return f"http://127.0.0.1:{server.port}{path}"


def wait_page(page: Any, script: str, timeout: float = 30.0) -> Any:
    """Wait until ``script`` (a JS expression) is truthy in ``page``; its value."""
    handle = page.wait_for_function(script, timeout=timeout * 1000)
    return handle.json_value()


def poses_per_second(page: Any, seconds: float) -> float:
    """Pose updates the page drew per second, counted over ``seconds``."""
    n0 = page.evaluate("window.__naomi.poses")
    t0 = time.monotonic()
    time.sleep(seconds)
    n1 = page.evaluate("window.__naomi.poses")
    return float(n1 - n0) / (time.monotonic() - t0)
