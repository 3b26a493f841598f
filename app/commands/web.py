"""``naomi web``: serve the therapist's page (until Ctrl-C or SIGTERM).

The page is a client of the daemon's bus (the configuration's ``zenoh:`` section), so
the daemon may run on this machine or another; it shows "robot offline" until one
answers and reconnects by itself. It listens on ``web.host``/``web.port`` (default
``127.0.0.1:8080``, this machine only); any other address requires an access token
(``web.token``, or one generated at first start, printed and kept in
``web.token_file``). ``naomi run`` serves the same page itself with ``web.enabled``.
"""

from __future__ import annotations

import argparse

from adapters.base import import_optional
from app.commands.common import config_from_args

NAME = "web"
HELP = "serve the therapist's web page for the running robot (loopback by default)"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--host", default=None,
                   help="address to listen on (default web.host, 127.0.0.1; another address "
                   "requires the access token)")
    p.add_argument("--port", type=int, default=None, help="port (default web.port, 8080)")
    p.add_argument("--no-previews", action="store_true",
                   help="no animated previews of the movements")


def run(args: argparse.Namespace) -> int:
    overrides = list(args.overrides)
    if args.host is not None:
        overrides.append(f"web.host={args.host}")
    if args.port is not None:
        overrides.append(f"web.port={args.port}")
    if args.no_previews:
        overrides.append("web.previews=false")
    args.overrides = overrides
    cfg = config_from_args(args)
    import_optional("starlette", "web")
    import_optional("uvicorn", "web")
    from app.web.server import WebServer

    server = WebServer(cfg)
    for line in server.announce():
        print(line, flush=True)
    server.serve_until_signal()
    print("naomi web: stopped", flush=True)
    return 0
