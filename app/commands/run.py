"""``naomi run``: start the daemon on a configuration."""

from __future__ import annotations

import argparse
import logging
import os
import sys

from app.commands.common import config_from_args

NAME = "run"
HELP = "start the naomi daemon (Ctrl-C or SIGTERM stops it cleanly)"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--child", default=None, metavar="ID",
        help="the child profile the session belongs to (naomi children add ID first)",
    )


def run(args: argparse.Namespace) -> int:
    if args.child is not None:
        from adapters.base import NaomiError
        from adapters.messages import validate_child_id

        try:
            validate_child_id(args.child)
        except ValueError as err:
            raise NaomiError(f"--child: {err}") from None
        args.overrides = [*args.overrides, f"sessions.child={args.child}"]
    cfg = config_from_args(args)
    import threading

    from app.daemon import Daemon, install_stop_handlers

    stop = threading.Event()
    install_stop_handlers(stop)  # before start-up: a stop while it trains is clean too
    daemon = Daemon(cfg)
    try:
        if daemon.setup(stop):
            print(
                f"naomi: daemon ready (robot_id={cfg.robot_id}); "
                "type commands if speech_in is console; Ctrl-C stops",
                flush=True,
            )
            daemon.run(stop)
    finally:
        daemon.close()
    if daemon.setup_running:
        # stopped while the library was still being set up: everything else is shut
        # down; its thread cannot be interrupted and must not hold the exit up
        logging.shutdown()
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(0)
    return 0
