"""``naomi children``: the child profiles — list, add, show, rename, delete, export, use.

A profile is a short id or nickname (lower-case letters, digits, ``_`` and ``-``:
``ana``, ``p07``) with, optionally, a display name, the birth year, the dominant arm and
notes; no other personal data is needed. Sessions, the skeleton recordings, the
adaptation of recognition to the child and the movements the child taught belong to the
profile. The command works on the store of the configuration (``store.path``) directly,
also while the daemon runs; ``use`` asks the running daemon to begin a session for a
child (as ``naomi run --child ID`` does at start).
"""

from __future__ import annotations

import argparse
import datetime as _dt
import difflib
import json
import os
import socket
import sys
import time
from typing import TYPE_CHECKING, Any

from adapters.base import NaomiError
from adapters.messages import validate_child_id

if TYPE_CHECKING:
    from app.config import AppConfig
    from app.store import ChildRecord, Store

NAME = "children"
HELP = "the child profiles: list, add, show, rename, delete, export, use"


def add_arguments(p: argparse.ArgumentParser) -> None:
    from app.commands.movements import _action_parsers

    action = _action_parsers(p)

    sp = action("list", "print the child profiles, one per line")
    sp.add_argument("--json", action="store_true", help="a JSON array of profiles")

    sp = action("add", "create a child profile")
    sp.add_argument("id", metavar="ID", help="a short id or nickname, e.g. ana or p07")
    sp.add_argument("--name", dest="display_name", default=None, help="a display name")
    sp.add_argument("--birth-year", type=int, default=None, metavar="YEAR")
    sp.add_argument("--arm", dest="dominant_arm", choices=["left", "right"], default=None,
                    help="the dominant arm")
    sp.add_argument("--notes", default=None, help="free notes (goals, which side is affected)")

    sp = action("show", "print a profile and its sessions")
    sp.add_argument("id", metavar="ID")
    sp.add_argument("--json", action="store_true", help="as JSON")

    sp = action("rename", "give a profile another id (its sessions follow)")
    sp.add_argument("old", metavar="OLD")
    sp.add_argument("new", metavar="NEW")

    sp = action("delete", "delete a profile and everything recorded of the child")
    sp.add_argument("id", metavar="ID")
    sp.add_argument("--yes", action="store_true",
                    help="really delete (without it, only say what would be deleted)")

    sp = action("export", "write everything of a child to a folder of CSV/JSON")
    sp.add_argument("id", metavar="ID")
    sp.add_argument("-o", "--output", required=True, metavar="DIR",
                    help="folder to create (must not exist or be empty)")

    sp = action("use", "tell the running daemon which child plays now (a new session)")
    sp.add_argument("id", metavar="ID")
    sp.add_argument("--timeout", type=float, default=10.0, help="seconds to wait (10)")


# --------------------------------------------------------------------------- helpers


def _config(args: argparse.Namespace) -> AppConfig:
    from app.commands.common import config_from_args

    return config_from_args(args)


def _open(cfg: AppConfig, *, write: bool) -> Store:
    from app.store import Store

    store = Store(cfg.resolve(cfg.store.path), readonly=not write)
    store.setup()
    return store


def child_id(text: str) -> str:
    """A child id from the command line: the id rule, with a suggestion when broken."""
    try:
        return validate_child_id(text)
    except ValueError as err:
        fixed = "_".join(text.strip().lower().split())
        try:
            suggestion = validate_child_id(fixed)
        except ValueError:
            suggestion = ""
        hint = f" (try {suggestion!r})" if suggestion and suggestion != text else ""
        raise NaomiError(f"{err}{hint}") from None


def require_child(store: Store, text: str) -> ChildRecord:
    """The profile ``text`` names, or a NaomiError listing close ids."""
    cid = child_id(text)
    rec = store.child(cid)
    if rec is None:
        known = [c.id for c in store.children()]
        close = difflib.get_close_matches(cid, known, n=3)
        hint = f"; did you mean {', '.join(close)}?" if close else ""
        listing = f" (profiles: {', '.join(known)})" if known and len(known) <= 20 else ""
        raise NaomiError(f"no child profile {cid!r}{hint}{listing}")
    return rec


def _day(t: float | None) -> str:
    return "never" if t is None else _dt.datetime.fromtimestamp(t).strftime("%Y-%m-%d %H:%M")


def profile_dict(rec: ChildRecord) -> dict[str, Any]:
    return {
        "id": rec.id, "display_name": rec.display_name, "birth_year": rec.birth_year,
        "dominant_arm": rec.dominant_arm, "notes": rec.notes, "created": rec.created,
        "sessions": rec.sessions, "last_session": rec.last_session,
    }


# --------------------------------------------------------------------------- actions


def _list(args: argparse.Namespace, cfg: AppConfig) -> int:
    from app.store import StoreNotFoundError

    try:
        store = _open(cfg, write=False)
    except StoreNotFoundError:
        print("[]" if args.json else "no child profiles yet (add one: naomi children add ID)")
        return 0
    with store:
        kids = store.children()
    if args.json:
        print(json.dumps([profile_dict(c) for c in kids], ensure_ascii=False))
        return 0
    if not kids:
        print("no child profiles yet (add one: naomi children add ID)")
        return 0
    for c in kids:
        extra = f" ({c.display_name})" if c.display_name else ""
        print(f"{c.id}{extra}\t{c.sessions} session{'s' if c.sessions != 1 else ''}"
              f"\tlast {_day(c.last_session)}")
    return 0


def _add(args: argparse.Namespace, cfg: AppConfig) -> int:
    from app.store import ChildExistsError

    cid = child_id(args.id)
    with _open(cfg, write=True) as store:
        try:
            store.add_child(cid, display_name=args.display_name, birth_year=args.birth_year,
                            dominant_arm=args.dominant_arm, notes=args.notes)
        except ChildExistsError as err:
            raise NaomiError(str(err)) from None
        except ValueError as err:
            raise NaomiError(str(err)) from None
    print(f"added child profile {cid!r} (start a session: naomi run --child {cid})")
    return 0


def _show(args: argparse.Namespace, cfg: AppConfig) -> int:
    from app import measures

    with _open(cfg, write=False) as store:
        rec = require_child(store, args.id)
        records = store.sessions(10_000, child=rec.id)
        sums = measures.summaries(store, records)
        taught = store.child_movements(rec.id)
        n_adapt = len(store.adaptations(rec.id))
    if args.json:
        out = profile_dict(rec) | {"sessions": [s.model_dump() for s in reversed(sums)],
                                   "movements": taught, "adaptations": n_adapt}
        print(json.dumps(out, indent=2, ensure_ascii=False))
        return 0
    print(f"child {rec.id}" + (f" ({rec.display_name})" if rec.display_name else ""))
    for label, value in (("birth year", rec.birth_year), ("dominant arm", rec.dominant_arm),
                         ("notes", rec.notes)):
        if value:
            print(f"  {label}: {value}")
    print(f"  profile created {_day(rec.created)}; {len(sums)} session(s); "
          f"{n_adapt} adaptation window(s); movements taught: {', '.join(taught) or 'none'}")
    for s in reversed(sums):
        length = f"{(s.ended - s.started) / 60:.1f} min" if s.ended else "open or crashed"
        print(f"  session {s.id}: {_day(s.started)}, {length}; recognised {s.recognised}, "
              f"asked {s.asked}, taught {s.taught}, shown {s.reproduced}, games {s.games}")
    return 0


def _rename(args: argparse.Namespace, cfg: AppConfig) -> int:
    from app.store import ChildExistsError

    new = child_id(args.new)
    with _open(cfg, write=True) as store:
        rec = require_child(store, args.old)
        try:
            store.rename_child(rec.id, new)
        except ChildExistsError as err:
            raise NaomiError(str(err)) from None
    print(f"renamed child profile {rec.id!r} to {new!r}")
    return 0


def running_session(store: Store, child: str) -> int | None:
    """The pid of a daemon on this machine running a session of ``child`` now."""
    for r in store.sessions(50, child=child):
        pid = r.info.get("pid")
        if r.stopped is not None or not isinstance(pid, int):
            continue
        if r.info.get("host") not in (None, socket.gethostname()):
            continue
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            continue  # a crashed session
        except PermissionError:
            pass
        return pid
    return None


def _delete(args: argparse.Namespace, cfg: AppConfig) -> int:
    with _open(cfg, write=True) as store:
        rec = require_child(store, args.id)
        foot = store.child_footprint(rec.id)
        what = (
            f"child profile {rec.id!r}: {foot.sessions} session(s) with {foot.events} "
            f"event(s), {foot.skeleton_frames} skeleton frame(s) and {foot.robot_states} "
            f"robot state(s) recorded, {foot.adaptations} adaptation window(s), and the "
            f"movement(s) the child taught: {', '.join(foot.movements) or 'none'}"
        )
        if not args.yes:
            print(f"naomi: this would delete {what}. Nothing was deleted: run it again with "
                  "--yes to delete (export it first to keep a copy: naomi children export "
                  f"{rec.id} -o DIR).", file=sys.stderr)
            return 1
        pid = running_session(store, rec.id)
        if pid is not None:
            raise NaomiError(
                f"a daemon (process {pid}) is running a session of {rec.id!r} now: choose "
                "another child (naomi children use ID) or stop the daemon first"
            )
        store.delete_child(rec.id)
    print(f"deleted {what}")
    return 0


def _export(args: argparse.Namespace, cfg: AppConfig) -> int:
    from app.export import export_child

    with _open(cfg, write=False) as store:
        rec = require_child(store, args.id)
        try:
            folder = export_child(store, rec.id, args.output)
        except (ValueError, OSError) as err:
            raise NaomiError(str(err)) from None
    print(f"wrote {folder} (format: docs/session-export.md)")
    return 0


def _use(args: argparse.Namespace, cfg: AppConfig) -> int:
    import threading

    from adapters.messages import SUFFIX_CHILD, SUFFIX_EVENTS, Event, SetChild
    from app.bus import client
    from app.commands.common import require_daemon

    cid = child_id(args.id)
    got: list[dict[str, Any]] = []
    done = threading.Event()
    with client(cfg) as bus:

        def on_event(ev: Event) -> None:
            if ev.kind == "child" and ev.field("child") == cid:
                got.append({"session": ev.field("session")})
                done.set()
            elif ev.kind == "error" and cid in str(ev.field("reason") or ""):
                got.append({"error": ev.field("reason")})
                done.set()

        bus.subscribe(SUFFIX_EVENTS, Event, on_event)
        require_daemon(bus, cfg)  # (a round trip: the daemon knows the subscription)
        bus.publish(SUFFIX_CHILD, SetChild(t=time.time(), child=cid))
        if not done.wait(args.timeout):
            raise NaomiError(f"the daemon did not answer within {args.timeout:.0f} s")
    if "error" in got[0]:
        raise NaomiError(str(got[0]["error"]))
    print(f"session {got[0]['session']} begins for child {cid!r}")
    return 0


ACTIONS = {"list": _list, "add": _add, "show": _show, "rename": _rename, "delete": _delete,
           "export": _export, "use": _use}


def run(args: argparse.Namespace) -> int:
    from app.store import StoreNotFoundError

    cfg = _config(args)
    try:
        return ACTIONS[args.action](args, cfg)
    except StoreNotFoundError as err:
        raise NaomiError(f"{err} (no child profiles yet: naomi children add ID)") from None
