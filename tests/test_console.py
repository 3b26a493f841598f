"""The console as a person uses it (issue 17): help grouped by command, and every robot
line and transition shown once on the terminal."""

from __future__ import annotations

import io
import os
import pty
import select
import signal
import subprocess
import time
from pathlib import Path

from adapters.base import RecordingBus
from adapters.speech.console import ConsoleSettings, ConsoleSpeechIn
from app.config import config_from_dict
from app.wiring import adapter_context
from fsm.commands import PHRASES
from tests.conftest import REPO, free_port
from tests.procs import NAOMI, env, write_config


def wait_until(predicate: object, timeout: float = 10.0) -> None:
    deadline = time.monotonic() + timeout
    while not predicate():  # type: ignore[operator]
        assert time.monotonic() < deadline, "timed out"
        time.sleep(0.01)


def test_help_shows_each_command_once_and_help_all_every_phrasing() -> None:
    ctx = adapter_context(config_from_dict({}))
    stdout = io.StringIO()
    stdin = io.StringIO("?\n? all\n")
    adapter = ConsoleSpeechIn(ConsoleSettings(hint=False), RecordingBus(), ctx,
                              stdin=stdin, stdout=stdout)
    adapter.setup()
    try:
        wait_until(adapter.eof.is_set)
        wait_until(lambda: stdout.getvalue().count("naomi:") >= 2)
    finally:
        adapter.close()
    short, every = stdout.getvalue().split("naomi: every way to say each command:")
    rows = [line for line in short.splitlines() if line.startswith("  ")]
    assert [r.split()[0] for r in rows] == list(PHRASES["en"])  # one row per command
    assert all(len(r) <= 100 for r in rows), rows
    assert "  query           do you know this movement / conheces este movimento" in rows
    assert "show me <name>" in short and "what am i doing" not in short
    assert "what am i doing" in every and "adivinha este movimento" in every


def test_a_terminal_shows_each_line_and_transition_once(tmp_path: Path) -> None:
    cfg = write_config(tmp_path, free_port(), speech_in={"adapter": "console"},
                       speech_out={"adapter": "log", "words_per_minute": 600})
    master, slave = pty.openpty()
    proc = subprocess.Popen([*NAOMI, "run", "--config", str(cfg)], cwd=str(REPO), env=env(),
                            stdin=slave, stdout=slave, stderr=slave)
    os.close(slave)
    out = b""

    def read_until(text: bytes, timeout: float = 60.0) -> None:
        nonlocal out
        deadline = time.monotonic() + timeout
        while text not in out:
            assert time.monotonic() < deadline, out.decode(errors="replace")[-2000:]
            ready, _, _ = select.select([master], [], [], 0.2)
            if ready:
                try:
                    out += os.read(master, 65536)
                except OSError:  # the child closed the terminal
                    break

    try:
        read_until(b"daemon ready")
        os.write(master, b"learn by touch\n")
        read_until(b"[idle -> kinesthetic (teach_by_touch)]")
        read_until(b"My arms are soft now")
        time.sleep(1.0)  # anything repeated would be there by now
        read_until(b"")
    finally:
        proc.send_signal(signal.SIGTERM)
        code = proc.wait(30)
        os.close(master)
    text = out.decode(errors="replace")
    assert text.count("My arms are soft now") == 1, text[-3000:]
    assert text.count("idle -> kinesthetic") == 1, text[-3000:]
    assert "naomi: My arms are soft now" in text  # the console's own print
    assert code == 0
