"""Console speech input: a person types commands at a terminal.

``speech_in: {adapter: console}``. Every line typed on standard input is published as
``Utterance(text, source="console")`` on ``speech/heard`` (the daemon matches it against
the grammar of every active language, so Portuguese works as well as English); the
robot's lines (``speech/say``) and the state changes (``fsm/state``) are printed, so the
terminal shows the whole conversation — once: while the console prints them on a
terminal, the log records that say the same (the voice's "say …", the daemon's
"state … -> …") are kept off that terminal. Typing ``?`` lists the commands, one
example each; ``? all`` every phrasing.

Standard input that is not a terminal (a pipe, ``/dev/null`` under a service manager)
is read the same way; at its end (EOF) the adapter stops reading — without a busy loop —
and keeps printing. Printing happens on the adapter's own thread, never in a bus
callback.
"""

from __future__ import annotations

import contextlib
import logging
import queue
import sys
import threading
from typing import Literal, TextIO

from pydantic import BaseModel, ConfigDict, Field

from adapters.base import AdapterContext, BusPort
from adapters.messages import (
    SUFFIX_FSM_STATE,
    SUFFIX_HEARD,
    SUFFIX_SAY,
    Say,
    StateChanged,
    Utterance,
)

log = logging.getLogger(__name__)


class ConsoleSettings(BaseModel):
    """``speech_in: {adapter: console}``."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    adapter: Literal["console"] = "console"
    show_states: bool = Field(default=True, description="print every state change")
    show_lines: bool = Field(default=True, description="print what the robot says")
    hint: bool = Field(default=True, description="print a short help line at start")


#: Log records that repeat what the console prints: (logger, message template).
CONVERSATION_RECORDS: frozenset[tuple[str, str]] = frozenset(
    {("adapters.speech.voice", "say [%s] %s"), ("app.machine_outputs", "state %s -> %s (%s)")}
)


class _NotTheConversation(logging.Filter):
    """Drops the log records the console already shows (see the module docstring)."""

    def filter(self, record: logging.LogRecord) -> bool:
        return (record.name, record.msg) not in CONVERSATION_RECORDS


def _terminal_handlers(out: TextIO) -> list[logging.Handler]:
    """Root log handlers that write to the same terminal as ``out``."""
    try:
        if not out.isatty():
            return []
    except (AttributeError, ValueError):
        return []
    handlers = []
    for handler in logging.getLogger().handlers:
        stream = getattr(handler, "stream", None)
        try:
            if stream is not None and stream.isatty():
                handlers.append(handler)
        except (AttributeError, ValueError):
            continue
    return handlers


def help_lines(groups: tuple[tuple[str, tuple[str, ...]], ...], every: bool = False) -> list[str]:
    """The console's help: one line per intent with its first phrasing(s), or (``every``)
    all of them."""
    if not groups:
        return ["naomi: no commands known"]
    width = max(len(intent) for intent, _ in groups)
    lines = ["naomi: every way to say each command:" if every else
             "naomi: commands (one example each; '? all' for every way to say them):"]
    for intent, examples in groups:
        shown = examples if every else examples[:1]
        lines.append(f"  {intent:<{width}}  " + " | ".join(shown).replace("{name}", "<name>"))
    return lines


class ConsoleSpeechIn:
    """Reads typed commands, prints the robot's side of the conversation."""

    def __init__(
        self,
        settings: ConsoleSettings,
        bus: BusPort,
        ctx: AdapterContext,
        *,
        stdin: TextIO | None = None,
        stdout: TextIO | None = None,
    ) -> None:
        self.settings = settings
        self.bus = bus
        self.ctx = ctx
        self._stdin = stdin
        self._stdout = stdout
        self._out: queue.Queue[str | None] = queue.Queue()
        self._stop = threading.Event()
        self._reader: threading.Thread | None = None
        self._printer: threading.Thread | None = None
        self.eof = threading.Event()
        self.sent = 0
        self._filter = _NotTheConversation()
        self._filtered: list[logging.Handler] = []

    # lifecycle -----------------------------------------------------------------

    def setup(self) -> None:
        out = self._stdout if self._stdout is not None else sys.stdout
        if self.settings.show_lines and self.settings.show_states:
            for handler in _terminal_handlers(out):
                handler.addFilter(self._filter)
                self._filtered.append(handler)
        if self.settings.show_lines:
            self.bus.subscribe(SUFFIX_SAY, Say, self._on_say)
        if self.settings.show_states:
            self.bus.subscribe(SUFFIX_FSM_STATE, StateChanged, self._on_state)
        self.bus.declare_alive("speech_in")
        self._printer = threading.Thread(target=self._print_loop, name="naomi-console-out",
                                         daemon=True)
        self._printer.start()
        stdin = self._stdin if self._stdin is not None else sys.stdin
        if stdin is None or stdin.closed:
            log.info("console: no standard input; only printing")
            self.eof.set()
        else:
            self._stdin = stdin
            if self.settings.hint:
                self._out.put("naomi: type a command (e.g. 'do you know this movement?'), "
                              "'?' for the list")
            self._reader = threading.Thread(target=self._read_loop, name="naomi-console-in",
                                            daemon=True)
            self._reader.start()

    def close(self) -> None:
        self._stop.set()
        for handler in self._filtered:
            handler.removeFilter(self._filter)
        self._filtered = []
        self._out.put(None)
        if self._printer is not None:
            self._printer.join(timeout=2.0)
            self._printer = None
        if self._reader is not None:
            # a blocking read of a terminal cannot be interrupted; the thread is a daemon
            self._reader.join(timeout=0.2)
            self._reader = None

    # bus callbacks (never block: hand over to the printer) -----------------------

    def _on_say(self, msg: Say) -> None:
        self._out.put(f"naomi: {msg.text}")

    def _on_state(self, msg: StateChanged) -> None:
        self._out.put(f"[{msg.previous} -> {msg.state} ({msg.trigger})]")

    # threads -------------------------------------------------------------------

    def _print_loop(self) -> None:
        out = self._stdout if self._stdout is not None else sys.stdout
        while True:
            line = self._out.get()
            if line is None:
                return
            try:
                print(line, file=out, flush=True)
            except (OSError, ValueError) as err:  # closed or broken stdout
                log.debug("console: cannot print: %s", err)

    def _read_loop(self) -> None:
        stdin = self._stdin
        assert stdin is not None
        try:
            for raw in stdin:
                if self._stop.is_set():
                    return
                text = raw.strip()
                if not text:
                    continue
                if text in ("?", "help", "? all", "help all"):
                    groups = self.ctx.grammar_help or tuple(
                        (p, (p,)) for p in self.ctx.grammar_phrases
                    )
                    for line in help_lines(groups, every=text.endswith("all")):
                        self._out.put(line)
                    continue
                self._send(text[:1000])
        except (OSError, ValueError, UnicodeDecodeError) as err:
            log.warning("console: standard input failed: %s", err)
        finally:
            if not self._stop.is_set():
                log.info("console: end of standard input; still printing")
            self.eof.set()

    def _send(self, text: str) -> None:
        with contextlib.suppress(ValueError):  # cannot happen after the length cut
            self.bus.publish(SUFFIX_HEARD, Utterance(text=text, source="console"))
            self.sent += 1
