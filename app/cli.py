"""The ``naomi`` command line.

Each subcommand lives in its own module under ``app/commands/`` exposing ``NAME``,
``HELP``, ``add_arguments(parser)`` and ``run(args) -> int``; this module only
assembles them. Heavy imports happen inside ``run`` so that ``--help`` is instant.
Configuration errors print their readable message and exit with status 2.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import os
import sys
from collections.abc import Sequence
from types import ModuleType

from adapters.base import ConfigError, NaomiError

#: Subcommand modules, in the order ``naomi --help`` lists them.
COMMAND_MODULES: tuple[str, ...] = (
    "run",
    "say",
    "status",
    "estop",
    "movements",
    "record",
    "listen",
    "eval",
    "adapter",
    "camera",
    "robot",
    "naoqi_emulator",
    "fsm",
    "router",
    "demo",
    "children",
    "sessions",
    "report",
    "web",
)


def _load(name: str) -> ModuleType | None:
    try:
        return importlib.import_module(f"app.commands.{name}")
    except ModuleNotFoundError as err:
        if err.name == f"app.commands.{name}":
            return None  # not built yet
        raise


def add_common(parser: argparse.ArgumentParser) -> None:
    """Options every subcommand accepts."""
    parser.add_argument(
        "--config", default=None, help="configuration file (default: the repository's config.yaml)"
    )
    parser.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a configuration key, e.g. --set robot.adapter=none (repeatable)",
    )
    parser.add_argument(
        "--log-level",
        default=None,
        choices=["DEBUG", "INFO", "WARNING", "ERROR"],
        help="logging level (default: the config's log_level)",
    )


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="naomi",
        description="naomi: a NAO robot that mirrors, recognises, learns and reproduces "
        "children's movements.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name in COMMAND_MODULES:
        module = _load(name)
        if module is None:
            continue
        p = sub.add_parser(module.NAME, help=module.HELP, description=module.HELP)
        add_common(p)
        module.add_arguments(p)
        p.set_defaults(_run=module.run)
    return parser


def setup_logging(level: str) -> None:
    logging.basicConfig(
        level=getattr(logging, level),
        format="%(asctime)s %(levelname)-7s %(name)s: %(message)s",
        stream=sys.stderr,
    )
    # transitions logs every callback at INFO; its warnings are what matter here
    logging.getLogger("transitions").setLevel(max(logging.WARNING, getattr(logging, level)))


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.log_level:
        setup_logging(args.log_level)
    try:
        code: int = args._run(args)
        sys.stdout.flush()  # a closed pipe shows here, not at exit
    except BrokenPipeError:
        # the reader went away (`naomi status | head -3`): what it wanted was written
        _silence_stdout()
        return 0
    except ConfigError as err:
        print(f"naomi: configuration error:\n{err}", file=sys.stderr)
        return 2
    except NaomiError as err:
        print(f"naomi: {err}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return 130
    return code


def _silence_stdout() -> None:
    """Point standard output at /dev/null, so that the interpreter's last flush does not
    fail again on the closed pipe."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):
        pass


if __name__ == "__main__":
    sys.exit(main())
