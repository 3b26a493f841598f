"""``naomi report --child ID [--from DATE] -o report.html``: a child's progress report.

One self-contained HTML page with its figures embedded (``.pdf``: printed from it by a
headless Chromium, offline): sessions over time, range of motion per arm over the
sessions with both arms compared, movements learned and played, copy-me scores, and what
the measures mean (``app.report``).
"""

from __future__ import annotations

import argparse

from adapters.base import NaomiError

NAME = "report"
HELP = "write a child's progress report (HTML with figures, or PDF)"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--child", required=True, metavar="ID", help="the child profile")
    p.add_argument("--from", dest="since", default=None, metavar="DATE",
                   help="only sessions from this day on (YYYY-MM-DD)")
    p.add_argument("-o", "--output", required=True, metavar="FILE",
                   help="report.html or report.pdf")


def run(args: argparse.Namespace) -> int:
    from app.commands.children import require_child
    from app.commands.common import config_from_args
    from app.report import build_report, write_report
    from app.store import Store
    from app.therapy import parse_date

    cfg = config_from_args(args)
    try:
        since = parse_date(args.since)
    except ValueError as err:
        raise NaomiError(str(err)) from None
    if not str(args.output).lower().endswith((".html", ".htm", ".pdf")):
        raise NaomiError(f"{args.output}: the report is written as .html or .pdf")
    with Store(cfg.resolve(cfg.store.path), readonly=True) as store:
        rec = require_child(store, args.child)
        data = build_report(store, rec.id, since=since)
    out = write_report(data, args.output)
    print(f"wrote {out} ({len(data.sessions)} session(s) of {rec.id})")
    return 0
