"""``naomi record -o FILE``: capture the bus's skeleton frames and utterances.

Writes the JSON Lines format of ``docs/recording-format.md`` (replayed by
``skeleton: {adapter: replay, path: FILE}``): a header line, then one line per message
with its arrival time. Runs until Ctrl-C / SIGTERM, ``--duration`` seconds or
``--frames`` skeleton frames, then prints one summary line on standard error.
It connects to the daemon's endpoints like every CLI command, but needs no daemon:
anything that publishes the contract's keys there is recorded.
"""

from __future__ import annotations

import argparse
import queue
import signal
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path
from types import FrameType

from adapters.base import NaomiError, NotReady
from adapters.messages import SUFFIX_HEARD, SUFFIX_SKELETON, Message, SkeletonFrame, Utterance
from app.commands.common import config_from_args

NAME = "record"
HELP = "record the bus's skeleton frames and utterances to a JSON Lines file"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("-o", "--output", required=True, help="file to write (e.g. session.jsonl)")
    p.add_argument("--duration", type=float, default=None, help="stop after this many seconds")
    p.add_argument("--frames", type=int, default=None, help="stop after this many skeleton frames")
    p.add_argument("--no-speech", action="store_true", help="record skeleton frames only")
    p.add_argument("--note", default="", help="free text stored in the file's header")
    p.add_argument("--force", action="store_true", help="overwrite an existing file")


def run(args: argparse.Namespace) -> int:
    cfg = config_from_args(args)
    if args.duration is not None and not args.duration > 0:
        raise NaomiError(f"--duration must be > 0 seconds, got {args.duration}")
    if args.frames is not None and args.frames < 1:
        raise NaomiError(f"--frames must be >= 1, got {args.frames}")
    from adapters.skeleton.recording import RecordingWriter
    from app.bus import Bus

    keys = (SUFFIX_SKELETON,) if args.no_speech else (SUFFIX_SKELETON, SUFFIX_HEARD)
    out = Path(args.output)
    if out.exists() and not args.force:
        raise NaomiError(f"{out} exists (use --force to overwrite it)")
    bus = Bus(cfg, role="client")
    try:
        bus.setup()  # before the file: a failure leaves nothing behind
    except NotReady as err:
        raise NaomiError(f"cannot record: {err}") from err
    try:
        writer = RecordingWriter(
            out,
            robot_id=cfg.robot_id,
            prefix=cfg.prefix,
            keys=keys,
            note=args.note,
            overwrite=args.force,
        )
    except FileExistsError as err:
        bus.close()
        raise NaomiError(f"{err} (use --force)") from err
    except OSError as err:
        bus.close()
        raise NaomiError(f"{out}: cannot write ({err.strerror or err})") from err

    # Bus callbacks must not block: they stamp the arrival time and enqueue.
    inbox: queue.SimpleQueue[tuple[float, str, Message] | None] = queue.SimpleQueue()
    mono0 = time.monotonic()
    stop = threading.Event()

    def on(key: str) -> Callable[[Message], None]:
        def callback(msg: Message) -> None:
            inbox.put((time.monotonic() - mono0, key, msg))

        return callback

    def handler(signum: int, frame: FrameType | None) -> None:
        stop.set()
        inbox.put(None)

    signal.signal(signal.SIGTERM, handler)
    signal.signal(signal.SIGINT, handler)
    frames = 0
    try:
        bus.subscribe(SUFFIX_SKELETON, SkeletonFrame, on(SUFFIX_SKELETON))
        if not args.no_speech:
            bus.subscribe(SUFFIX_HEARD, Utterance, on(SUFFIX_HEARD))
        print(f"naomi: recording to {out} (Ctrl-C to stop)", file=sys.stderr, flush=True)
        deadline = None if args.duration is None else mono0 + args.duration
        while not stop.is_set():
            timeout = 0.5 if deadline is None else min(0.5, deadline - time.monotonic())
            if timeout <= 0:
                break
            try:
                item = inbox.get(timeout=timeout)
            except queue.Empty:
                continue
            if item is None:
                break
            t, key, msg = item
            writer.write(key, msg, t=t)
            if key == SUFFIX_SKELETON:
                frames += 1
                if args.frames is not None and frames >= args.frames:
                    break
    finally:
        bus.close()
        # what arrived before the session closed is still written
        while True:
            try:
                item = inbox.get_nowait()
            except queue.Empty:
                break
            if item is not None and (args.frames is None or frames < args.frames):
                writer.write(item[1], item[2], t=item[0])
                frames += item[1] == SUFFIX_SKELETON
        writer.close()
    counts = writer.counts
    print(
        f"naomi: recorded {counts.get(SUFFIX_SKELETON, 0)} skeleton frames and "
        f"{counts.get(SUFFIX_HEARD, 0)} utterances in {time.monotonic() - mono0:.1f} s "
        f"to {out}",
        file=sys.stderr,
        flush=True,
    )
    if not any(counts.values()):
        endpoints = cfg.zenoh.get("connect", {}).get("endpoints", []) or cfg.zenoh.get(
            "listen", {}
        ).get("endpoints", [])
        out.unlink(missing_ok=True)  # a header alone is no recording, and blocks a retry
        print(
            f"naomi: nothing arrived for robot_id {cfg.robot_id!r} at {endpoints} (is a "
            f"daemon or a skeleton source running with this config?); {out} not written",
            file=sys.stderr,
            flush=True,
        )
        return 1
    return 0
