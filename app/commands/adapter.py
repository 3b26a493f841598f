"""``naomi adapter FAMILY``: run one adapter as its own process.

It reads the same configuration as the daemon and connects to the daemon's endpoints;
the daemon cannot tell it from an in-process adapter. Give the daemon ``adapter: none``
for that part (or ``--set robot.adapter=none``) so that only this process handles it.
"""

from __future__ import annotations

import argparse
import logging
import signal
import sys
import threading
from types import FrameType
from typing import TYPE_CHECKING

from adapters.base import ConfigError, FatalAdapterError, NotReady
from app.commands.common import config_from_args
from app.config import AppConfig

if TYPE_CHECKING:
    from app.bus import Bus

log = logging.getLogger(__name__)

#: Exit status of ``--child`` when the adapter can never work with this configuration.
FATAL_EXIT = 3

NAME = "adapter"
HELP = "run one adapter (robot, skeleton, speech-in, speech-out) as its own process"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("family", choices=["robot", "skeleton", "speech-in", "speech-out"])
    p.add_argument(
        "--adapter", default=None, help="implementation (default: the config's), e.g. sim"
    )
    p.add_argument(
        "--child",
        action="store_true",
        help="run the adapter in this process even when its settings say isolate: true "
        "(what the supervisor starts); ends when standard input closes",
    )
    p.add_argument(
        "--stdin",
        action="store_true",
        help="speech-in: read raw 16 kHz S16_LE mono PCM from standard input",
    )


def run(args: argparse.Namespace) -> int:
    from app.wiring import FAMILIES

    section = FAMILIES[args.family]
    overrides = list(args.overrides)
    if args.adapter:
        overrides.insert(0, f"{section}.adapter={args.adapter}")
    if args.stdin:
        if args.family != "speech-in":
            raise ConfigError("--stdin is only for speech-in")
        overrides.insert(1 if args.adapter else 0, "speech_in.adapter=pocketsphinx")
        overrides.append("speech_in.source=stdin")
    args.overrides = overrides
    cfg = config_from_args(args)
    from app.wiring import adapter_context, build_adapter

    stop = threading.Event()

    def handler(signum: int, frame: FrameType | None) -> None:
        stop.set()

    signal.signal(signal.SIGTERM, handler)
    signal.signal(signal.SIGINT, handler)
    bus = _connect(cfg, stop)
    if bus is None:
        return 0
    adapter = None
    try:
        adapter = build_adapter(
            section, cfg, bus, adapter_context(cfg, _known_names(cfg)), isolate=not args.child
        )
        if adapter is None:
            raise ConfigError(
                f"{section}.adapter is {getattr(cfg, section).adapter!r}: nothing to run "
                "(choose one with --adapter)"
            )
        try:
            adapter.setup()
        except FatalAdapterError as err:
            if not args.child:
                raise
            log.error("%s adapter cannot work: %s", args.family, err)
            return FATAL_EXIT  # the supervisor does not start it again
        print(f"naomi: {args.family} adapter {getattr(cfg, section).adapter} ready", flush=True)
        if args.child:
            _stop_on_eof(stop)
        while not stop.wait(0.5):
            failed = getattr(adapter, "failed", None)
            if failed:  # e.g. the camera was lost: end, the supervisor starts a new one
                log.error("%s adapter failed: %s", args.family, failed)
                return 1
    finally:
        if adapter is not None:
            adapter.close()
        bus.close()
    return 0


def _stop_on_eof(stop: threading.Event) -> None:
    """Set ``stop`` when standard input reaches its end (the supervising process died
    or closed the pipe)."""

    def watch() -> None:
        try:
            while sys.stdin.buffer.read(4096):
                pass
        except (OSError, ValueError):
            pass
        stop.set()

    threading.Thread(target=watch, name="naomi-stdin-watch", daemon=True).start()


def _connect(cfg: AppConfig, stop: threading.Event) -> Bus | None:
    """Connect to the daemon's session, waiting (with back-off) until it is up."""
    from app.bus import Bus

    delay = 0.2
    while not stop.is_set():
        bus = Bus(cfg, role="client")
        try:
            bus.setup()
        except NotReady as err:
            log.warning("daemon not reachable yet (%s); retrying in %.1f s", err, delay)
            stop.wait(delay)
            delay = min(delay * 2, 5.0)
            continue
        return bus
    return None


def _known_names(cfg: AppConfig) -> list[str]:
    """Movement names from the store (read-only), for the recogniser's name slot."""
    from app.store import Store, StoreError

    path = cfg.resolve(cfg.store.path)
    if not path.is_file():
        return []
    try:
        with Store(path, readonly=True) as store:
            return store.names()
    except StoreError as err:
        log.warning("could not read movement names from %s: %s", path, err)
        return []
