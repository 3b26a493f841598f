"""``naomi sessions``: the recorded sessions — list, show (with the measures), export.

A session is the daemon's run for one child (or for nobody); see ``app.sessions``. The
measures are camera estimates, not clinical goniometry (README, "For therapists").
"""

from __future__ import annotations

import argparse
import datetime as _dt
import json
from typing import Any

from adapters.base import NaomiError

NAME = "sessions"
HELP = "the recorded sessions: list, show (measures), export (CSV/JSON for research)"


def add_arguments(p: argparse.ArgumentParser) -> None:
    from app.commands.movements import _action_parsers

    action = _action_parsers(p)

    sp = action("list", "print the sessions, newest first")
    sp.add_argument("--child", default=None, metavar="ID", help="only this child's")
    sp.add_argument("--limit", type=int, default=50, help="at most this many (50)")
    sp.add_argument("--json", action="store_true", help="as JSON")

    sp = action("show", "print a session's summary and measures")
    sp.add_argument("id", metavar="ID", type=int)
    sp.add_argument("--json", action="store_true", help="as JSON")

    sp = action("export", "write a session to a folder of CSV/JSON (docs/session-export.md)")
    sp.add_argument("id", metavar="ID", type=int)
    sp.add_argument("-o", "--output", required=True, metavar="DIR",
                    help="folder to create (must not exist or be empty)")


def _day(t: float | None) -> str:
    return "–" if t is None else _dt.datetime.fromtimestamp(t).strftime("%Y-%m-%d %H:%M")


def _deg(m: dict[str, Any] | None) -> str:
    if not m or m.get("deg") is None:
        return "–"
    return f"{m['deg']:.0f}° ({m['reliability']}, {m['seconds']:.0f} s)"


def run(args: argparse.Namespace) -> int:
    from app import measures
    from app.commands.children import child_id
    from app.commands.common import config_from_args
    from app.store import Store, StoreNotFoundError

    cfg = config_from_args(args)
    try:
        store = Store(cfg.resolve(cfg.store.path), readonly=True)
        store.setup()
    except StoreNotFoundError as err:
        if args.action == "list":
            print("[]" if args.json else "no sessions yet")
            return 0
        raise NaomiError(str(err)) from None
    with store:
        if args.action == "list":
            child = child_id(args.child) if args.child else None
            if child is not None and store.child(child) is None:
                raise NaomiError(f"no child profile {child!r}")
            sums = list(reversed(measures.summaries(
                store, store.sessions(max(1, args.limit), child=child))))
            if args.json:
                print(json.dumps([s.model_dump() for s in sums]))
            elif not sums:
                print("no sessions yet")
            for s in sums if not args.json else []:
                length = f"{(s.ended - s.started) / 60:5.1f} min" if s.ended else "     open"
                print(f"{s.id}\t{_day(s.started)}\t{length}\tchild {s.child or '-'}\t"
                      f"recognised {s.recognised}, asked {s.asked}, taught {s.taught}, "
                      f"shown {s.reproduced}, games {s.games}")
            return 0
        if args.action == "export":
            from app.export import export_session

            try:
                folder = export_session(store, args.id, args.output)
            except (ValueError, OSError) as err:
                raise NaomiError(str(err)) from None
            print(f"wrote {folder} (format: docs/session-export.md)")
            return 0
        detail = measures.session_detail(store, args.id)
    if detail is None:
        raise NaomiError(f"no session {args.id}")
    if args.json:
        print(detail.model_dump_json(indent=2))
        return 0
    s, m = detail.session, detail.measures
    print(f"session {s.id}: child {s.child or '-'}, {_day(s.started)} to {_day(s.ended)}")
    print(f"  events {s.events}; recognised {s.recognised}, asked {s.asked}, taught "
          f"{s.taught}, shown {s.reproduced}, games {s.games}")
    act = m.get("activity") or {}
    if act:
        arms = act.get("seconds_moving_by_arm", {})
        print(f"  in view {act.get('seconds_seen', 0):.0f} s, moving "
              f"{act.get('seconds_moving', 0):.0f} s (left arm {arms.get('left', 0):.0f} s, "
              f"right arm {arms.get('right', 0):.0f} s), "
              f"{act.get('bouts', 0)} movement bouts; {m.get('movements_performed', 0)} "
              f"movements performed for the robot")
    for side in ("left", "right"):
        arm = (m.get("rom") or {}).get(side)
        if not arm:
            continue
        print(f"  {side} arm: shoulder flexion {_deg(arm.get('shoulder_flexion'))}, abduction "
              f"{_deg(arm.get('shoulder_abduction'))}; elbow flexion "
              f"{_deg(arm.get('elbow_flexion'))}, extension {_deg(arm.get('elbow_extension'))}")
    for g in detail.game_scores:
        print(f"  copy-me: {g['movement']} {g['score']:.0f} ({g['praise']})")
    for x in m.get("similarity", []):
        if x["kind"] != "game":
            print(f"  {x['kind']}: {x['movement']} followed its signature with score "
                  f"{x['score']:.0f}")
    print(f"  ({m.get('note')})")
    return 0
