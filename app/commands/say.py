"""``naomi say TEXT``: publish an utterance, as if the robot had heard it.

With ``--wait-state`` the states that follow are printed on standard output, one per
line, until the machine rests; what the daemon understood (its ``heard`` event) and
what the robot said go to standard error. A text that is no command, or a command that
does nothing in the current state, ends it at once with exit status 1.
"""

from __future__ import annotations

import argparse
import queue
import sys
import time

from adapters.messages import (
    SUFFIX_EVENTS,
    SUFFIX_FSM_STATE,
    SUFFIX_HEARD,
    SUFFIX_SAY,
    Event,
    Message,
    Say,
    StateChanged,
    Utterance,
)
from app.commands.common import config_from_args, require_daemon

NAME = "say"
HELP = "publish an utterance to the daemon (--wait-state prints the states that follow)"

#: States in which the machine waits for the user (or a command): --wait-state stops there.
RESTING = frozenset(
    {"idle", "imitate", "listen", "record_demo", "kinesthetic", "stopped", "confirm"}
)
#: How long to wait for state changes still in flight after the ``heard`` event, s.
SETTLE_S = 0.3


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("text", help='what was said, e.g. "do you know this movement"')
    p.add_argument("--lang", default=None, help="language of the utterance (en, pt)")
    p.add_argument(
        "--wait-state",
        action="store_true",
        help="print the states that follow, one per line, until the machine rests (what "
        "was understood and said goes to standard error)",
    )
    p.add_argument(
        "--timeout", type=float, default=20.0, help="seconds to wait for states (default 20)"
    )


def _err(text: str) -> None:
    print(f"naomi: {text}", file=sys.stderr, flush=True)


def run(args: argparse.Namespace) -> int:
    cfg = config_from_args(args)
    from app.bus import client

    with client(cfg) as bus:
        require_daemon(bus, cfg)
        inbox: queue.SimpleQueue[Message] = queue.SimpleQueue()
        if args.wait_state:
            bus.subscribe(SUFFIX_FSM_STATE, StateChanged, inbox.put)
            bus.subscribe(SUFFIX_EVENTS, Event, inbox.put)
            bus.subscribe(SUFFIX_SAY, Say, inbox.put)
            require_daemon(bus, cfg)  # round trip: the subscriptions are known before we speak
        bus.publish(SUFFIX_HEARD, Utterance(text=args.text, lang=args.lang, source="cli"))
        if not args.wait_state:
            time.sleep(0.1)  # let the sample leave before the session closes
            return 0
        return _follow(inbox, args.text, args.timeout)


def _follow(inbox: queue.SimpleQueue[Message], text: str, timeout: float) -> int:
    """Print until the machine rests (0) or the utterance did nothing (1)."""
    deadline = time.monotonic() + timeout
    heard_at: float | None = None  # the daemon's ``heard`` event for this text
    rested_at: float | None = None  # a resting state reached
    changed = False
    while True:
        now = time.monotonic()
        ends = [(deadline, 1)]
        if heard_at is not None and not changed:  # taken without a state change (yet)
            ends.append((heard_at + SETTLE_S, 0))
        if rested_at is not None:  # resting: wait a moment for the heard event and lines
            ends.append((rested_at + (0.0 if heard_at is not None else SETTLE_S), 0))
        end, code = min(ends)
        if end <= now:
            if code:
                _err("no further state change before the timeout")
            else:
                _drain_lines(inbox)
            return code
        try:
            msg = inbox.get(timeout=end - now)
        except queue.Empty:
            continue
        if isinstance(msg, StateChanged):
            changed = True
            print(msg.state, flush=True)
            if msg.state in RESTING:
                rested_at = time.monotonic()
        elif isinstance(msg, Say):
            _err(f"robot says: {msg.text}")
        elif isinstance(msg, Event) and msg.kind == "heard" and msg.field("text") == text[:200]:
            heard_at = time.monotonic()
            intent, argument = msg.field("intent"), msg.field("argument")
            handled = bool(msg.field("handled"))
            if intent is None:
                _err(f"heard {text!r}: not a command"
                     + ("" if handled else " (and no name was asked for)"))
            else:
                _err(f"heard {text!r}: {intent}" + (f" {argument!r}" if argument else ""))
            if not handled:
                if intent is not None:
                    _err(f"{intent!r} does nothing in state {msg.field('state')}")
                _drain_lines(inbox)
                return 1


def _drain_lines(inbox: queue.SimpleQueue[Message], wait: float = SETTLE_S) -> None:
    """Print the robot's lines that arrive within ``wait`` s (a hint, a greeting)."""
    end = time.monotonic() + wait
    while (left := end - time.monotonic()) > 0:
        try:
            msg = inbox.get(timeout=left)
        except queue.Empty:
            return
        if isinstance(msg, Say):
            _err(f"robot says: {msg.text}")
