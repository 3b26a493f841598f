"""An adapter in a process of its own, restarted with back-off when it ends.

:class:`AdapterProcess` is what the daemon (or ``naomi adapter FAMILY``) builds for an
adapter configured with ``isolate: true`` (the camera skeleton source): instead of
running it in-process it starts ``naomi adapter FAMILY --child`` with the same
configuration (written to a temporary file, relative paths made absolute), so a camera
that disappears, or a pose model that crashes or hangs the interpreter, costs only that
process. The child connects to the daemon's Zenoh endpoints like any stand-alone
adapter and declares its own liveliness token, so the daemon sees its loss and return
(``naomi status``: ``adapters.skeleton.alive``).

When the child ends without being asked, it is started again (unless it ended with
``FATAL_EXIT``: the adapter can never work with this configuration, e.g. an unreadable
video file) after a delay that doubles
from ``min_delay_s`` up to ``max_delay_s`` (and starts from ``min_delay_s`` again after a
run of at least ``stable_s``). Each end is logged and published as an ``events`` kind
``adapter {component, alive: false, reason}``. The child's standard input is a pipe
from this process: if the daemon dies (even by ``kill -9``) the child reads end-of-file
and stops.
"""

from __future__ import annotations

import contextlib
import logging
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

from adapters.base import AdapterContext, BusPort
from adapters.messages import SUFFIX_EVENTS, Event
from app.commands.adapter import FATAL_EXIT
from app.config import AppConfig, dump_config

log = logging.getLogger(__name__)

#: config section → ``naomi adapter`` family.
FAMILY_OF = {"robot": "robot", "skeleton": "skeleton", "speech_in": "speech-in",
             "speech_out": "speech-out"}  # fmt: skip


def child_config(cfg: AppConfig, section: str) -> str:
    """The configuration as YAML for the child: ``isolate`` off for ``section`` (the
    child runs the adapter itself) and every relative path made absolute."""
    settings = getattr(cfg, section)
    update: dict[str, object] = {"isolate": False}
    path = getattr(settings, "path", None)
    if isinstance(path, str):
        update["path"] = str(cfg.resolve(path).resolve())
    child = cfg.model_copy(
        update={
            section: settings.model_copy(update=update),
            "store": cfg.store.model_copy(
                update={"path": str(cfg.resolve(cfg.store.path).resolve())}
            ),
            "library": cfg.library.model_copy(
                update={"cache": str(cfg.resolve(cfg.library.cache).resolve())}
            ),
        }
    )
    return dump_config(child)


class AdapterProcess:
    """Supervises ``naomi adapter FAMILY --child`` (lifecycle: ``__init__`` →
    ``setup()`` → ``close()``); ``restarts`` counts the restarts, ``last_exit`` says how
    the last run ended."""

    def __init__(
        self,
        cfg: AppConfig,
        section: str,
        bus: BusPort,
        ctx: AdapterContext,
        *,
        min_delay_s: float = 0.5,
        max_delay_s: float | None = None,
        stable_s: float = 30.0,
    ) -> None:
        self.cfg = cfg
        self.section = section
        self.family = FAMILY_OF[section]
        self.bus = bus
        self.ctx = ctx
        settings = getattr(cfg, section)
        self.min_delay_s = min_delay_s
        self.max_delay_s = max_delay_s or float(getattr(settings, "restart_max_s", 30.0))
        self.stable_s = stable_s
        self._dir: tempfile.TemporaryDirectory[str] | None = None
        self._proc: subprocess.Popen[bytes] | None = None
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.restarts = 0
        self.last_exit: str | None = None

    # lifecycle ---------------------------------------------------------------

    def setup(self) -> None:
        self._dir = tempfile.TemporaryDirectory(prefix=f"naomi-{self.family}-")
        path = Path(self._dir.name) / "config.yaml"
        path.write_text(child_config(self.cfg, self.section), encoding="utf-8")
        self._config_path = path
        self._spawn()
        self._thread = threading.Thread(
            target=self._watch, name=f"naomi-supervise-{self.family}", daemon=True
        )
        self._thread.start()

    def close(self) -> None:
        self._stop.set()
        with self._lock:
            proc = self._proc
        if proc is not None:
            _stop_process(proc)
        if self._thread is not None:
            self._thread.join(timeout=10.0)
            self._thread = None
        if self._dir is not None:
            self._dir.cleanup()
            self._dir = None

    # queries -----------------------------------------------------------------

    @property
    def pid(self) -> int | None:
        """The running child's process id (None between runs)."""
        with self._lock:
            proc = self._proc
        return proc.pid if proc is not None and proc.poll() is None else None

    @property
    def status_detail(self) -> str:
        """One line for ``naomi status``: process id, restarts, how the last run ended."""
        pid = self.pid
        text = f"own process (pid {pid})" if pid else "own process (not running)"
        if self.restarts:
            text += f", restarted {self.restarts}x"
        if self.last_exit:
            text += f", last: {self.last_exit}"
        return text

    # the child ---------------------------------------------------------------

    def command(self) -> list[str]:
        level = self.cfg.log_level
        return [sys.executable, "-m", "app.cli", "adapter", self.family, "--child",
                "--config", str(self._config_path), "--log-level", level]  # fmt: skip

    def _spawn(self) -> None:
        env = dict(os.environ)
        root = str(Path(__file__).resolve().parent.parent)
        env["PYTHONPATH"] = root + os.pathsep + env.get("PYTHONPATH", "")
        proc = subprocess.Popen(self.command(), stdin=subprocess.PIPE, env=env)
        with self._lock:
            self._proc = proc
        log.info("%s adapter: started in its own process (pid %d)", self.family, proc.pid)

    def _watch(self) -> None:
        delay = self.min_delay_s
        while not self._stop.is_set():
            with self._lock:
                proc = self._proc
            if proc is None:
                return
            started = time.monotonic()
            code = proc.wait()
            if proc.stdin is not None:
                proc.stdin.close()
            if self._stop.is_set():
                return
            ran = time.monotonic() - started
            if ran >= self.stable_s:
                delay = self.min_delay_s
            self.last_exit = _describe(code)
            fatal = code == FATAL_EXIT
            if fatal:
                self.last_exit = "cannot work with this configuration (see its log); not restarted"
            reason = f"{self.family} adapter process ended ({self.last_exit})"
            if not fatal:
                reason += f"; restart in {delay:.1f} s"
            log.error("%s", reason)
            try:
                self.bus.publish(
                    SUFFIX_EVENTS,
                    Event(
                        t=time.time(),
                        kind="adapter",
                        component=self.section,
                        alive=False,
                        reason=reason,
                    ),
                )
            except Exception:
                log.exception("could not publish the adapter event")
            if fatal:
                with self._lock:
                    self._proc = None
                return
            if self._stop.wait(delay):
                return
            delay = min(delay * 2.0, self.max_delay_s)
            try:
                self._spawn()
            except OSError as err:
                log.error("%s adapter: cannot start its process: %s", self.family, err)
                continue
            self.restarts += 1


def _describe(code: int) -> str:
    if code < 0:
        try:
            return f"killed by {signal.Signals(-code).name}"
        except ValueError:
            return f"killed by signal {-code}"
    return f"exit status {code}"


def _stop_process(proc: subprocess.Popen[bytes], timeout: float = 5.0) -> None:
    """SIGTERM, then SIGKILL after ``timeout``; closes the stdin pipe."""
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(timeout)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout)
    if proc.stdin is not None:
        with contextlib.suppress(OSError):
            proc.stdin.close()
