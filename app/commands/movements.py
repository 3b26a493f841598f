"""``naomi movements``: list, inspect, exchange, delete, plot and render stored movements.

The command works on the store file of the configuration (``store.path``) directly,
also while the daemon runs: ``list``/``show``/``export``/``plot``/``render`` open it
read-only; ``import``/``delete``/``reset`` write through SQLite's locking (WAL, busy
timeout), so they wait for the daemon's write to finish rather than corrupt it. A
running daemon keeps what it loaded at start (its classifier) until it reloads.

Names given on the command line are normalised as the robot does ("Big Wave" →
``big_wave``). An unknown movement is an error (exit status 1) that lists the close
matches.

Exchange file (``export``/``import``): a ZIP archive of ``manifest.json`` (metadata,
provenance, member list, SHA-256 of every member) and one ``.npy`` per signature array
and per demonstration — see :func:`app.store.write_movement_file`. Chosen over JSON
with nested lists because ``.npy`` keeps the dtype, the shape and every bit (NaN for a
missing joint included; JSON has no NaN and turns float32 into decimal text), it is a
fraction of the size, and it is still pickle-free and readable by any numpy
(``numpy.load`` on a member, or on the whole archive as an ``.npz``).
"""

from __future__ import annotations

import argparse
import datetime as _dt
import difflib
import json
import sys
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from adapters.base import NaomiError
from app.store import (
    MovementExistsError,
    MovementNotFoundError,
    Store,
    StoredMovement,
    StoreNotFoundError,
    read_movement_file,
    write_movement_file,
)
from fsm.commands import normalise_name

if TYPE_CHECKING:
    from app.config import AppConfig

NAME = "movements"
HELP = "list, show, export, import, delete, plot or render the stored movements"


# --------------------------------------------------------------------------- parser


def _common_options() -> argparse.ArgumentParser:
    """The options every command takes (``--config``, ``--set``, ``--log-level``),
    also accepted after the action (``naomi movements list --config x.yaml``)."""
    from app.cli import add_common

    parent = argparse.ArgumentParser(add_help=False)
    add_common(parent)
    for action in parent._actions:
        action.default = argparse.SUPPRESS  # do not overwrite values given before the action
    return parent


def _action_parsers(p: argparse.ArgumentParser) -> Callable[[str, str], argparse.ArgumentParser]:
    """``action(name, help)``: adds the action ``name`` to ``p`` (its required ``ACTION``
    argument) and returns its parser, which takes the common options too."""
    common = _common_options()
    sub = p.add_subparsers(dest="action", metavar="ACTION", required=True)

    def action(name: str, help_: str) -> argparse.ArgumentParser:
        return sub.add_parser(name, help=help_, description=help_, parents=[common])

    return action


def add_arguments(p: argparse.ArgumentParser) -> None:
    action = _action_parsers(p)
    sp = action("list", "print the stored movements, one name per line")
    fmt = sp.add_mutually_exclusive_group()
    fmt.add_argument("--json", action="store_true", help="a JSON array of names")
    fmt.add_argument(
        "-l", "--long", action="store_true",
        help="one line per movement: name, source, space, frames, duration, demos, created",
    )

    sp = action("show", "print a movement's metadata as JSON (arrays summarised)")
    sp.add_argument("name", metavar="NAME")

    sp = action("export", "write a movement to an exchange file (ZIP of manifest.json + .npy)")
    sp.add_argument("name", metavar="NAME")
    sp.add_argument("-o", "--output", required=True, metavar="FILE", help="file to write")

    sp = action("import", "add a movement from an exchange file (validated)")
    sp.add_argument("file", metavar="FILE")
    sp.add_argument("--name", default=None, metavar="NEW", help="store it under this name")
    sp.add_argument("--replace", action="store_true", help="replace a movement of that name")

    sp = action("delete", "delete a movement and its demonstrations")
    sp.add_argument("name", metavar="NAME")

    sp = action("plot", "plot a movement's signature (trajectory and variance) to an image")
    sp.add_argument("name", metavar="NAME")
    sp.add_argument("-o", "--output", required=True, metavar="FILE", help="image file (.png)")

    sp = action("render", "render the robot performing a movement to an animation")
    sp.add_argument("name", metavar="NAME")
    sp.add_argument("-o", "--output", required=True, metavar="FILE", help="animation (.gif)")

    action("reset", "rebuild the default movement library")


# --------------------------------------------------------------------------- helpers


def _config(args: argparse.Namespace) -> AppConfig:
    from app.commands.common import config_from_args

    return config_from_args(args)


def _open(args: argparse.Namespace, *, write: bool, cfg: AppConfig | None = None) -> Store:
    cfg = cfg or _config(args)
    store = Store(cfg.resolve(cfg.store.path), readonly=not write)
    store.setup()
    return store


def _name(text: str) -> str:
    try:
        return normalise_name(text)
    except ValueError as err:
        raise NaomiError(str(err)) from None


def _require(store: Store, text: str) -> StoredMovement:
    name = _name(text)
    stored = store.get(name)
    if stored is None:
        known = store.names()
        close = difflib.get_close_matches(name, known, n=3)
        hint = f"; did you mean {', '.join(close)}?" if close else ""
        listing = f" (known: {', '.join(known)})" if known and len(known) <= 20 else ""
        raise MovementNotFoundError(f"no movement named {name!r}{hint}{listing}")
    return stored


def _iso(t: float) -> str:
    return _dt.datetime.fromtimestamp(t, tz=_dt.UTC).isoformat(timespec="seconds")


def _summary(arr: NDArray[Any]) -> dict[str, Any]:
    out: dict[str, Any] = {"shape": list(arr.shape), "dtype": str(arr.dtype)}
    if arr.size and arr.dtype.kind in "iuf":
        finite = arr[np.isfinite(arr)] if arr.dtype.kind == "f" else arr
        if finite.size:
            out["min"] = float(np.min(finite))
            out["max"] = float(np.max(finite))
        if finite.size != arr.size:
            out["nan"] = int(arr.size - finite.size)
    if arr.ndim == 0:
        out["value"] = arr.item()
    return out


def describe(stored: StoredMovement) -> dict[str, Any]:
    """What ``show`` prints: metadata, and a summary (shape, dtype, range) per array."""
    return {
        "name": stored.name,
        "source": stored.source,
        "space": stored.space,
        "columns": list(stored.columns),
        "rate_hz": stored.rate_hz,
        "frames": stored.frames,
        "duration_s": round(stored.duration, 6),
        "created": stored.created,
        "created_utc": _iso(stored.created),
        "provenance": stored.provenance,
        "signature": {k: _summary(v) for k, v in stored.signature.items()},
        "demos": [_summary(d) for d in stored.demos],
    }


Motion = tuple[list[str], NDArray[np.float64], NDArray[np.float64]]


def motion_for(stored: StoredMovement, *, mirror: bool = True) -> Motion:
    """The NAO motion of a stored movement: ``(names, times (T,), angles (T, len(names)))``.

    HOOK: the same trajectory the daemon plays for "show me <name>"
    (:func:`app.library.motion_from_signature`: joint space as stored; body space
    retargeted to NAO angles, ``mirror`` as in ``imitation.mirror``; times shifted by the
    lead-in the robot gets to reach the first pose).
    """
    motion_from_signature = _lazy(
        "app.library", "motion_from_signature", "app.library (retargeting of movements)"
    )
    try:
        motion = motion_from_signature(stored, mirror=mirror)
    except ValueError as err:
        msg = f"movement {stored.name!r}: cannot turn it into a robot motion ({err})"
        raise NaomiError(msg) from None
    names = list(motion.names)
    times = np.asarray(motion.times, dtype=np.float64)
    angles = np.asarray(motion.angles, dtype=np.float64).reshape(len(times), len(names))
    return names, times, angles


def _lazy(module: str, attr: str, what: str) -> Any:
    """``module.attr``, imported on use (parts written separately; heavy imports)."""
    import importlib

    try:
        return getattr(importlib.import_module(module), attr)
    except (ImportError, AttributeError) as err:
        raise NaomiError(f"{what} is not available in this installation ({err})") from err


# --------------------------------------------------------------------------- actions


def _list(args: argparse.Namespace) -> int:
    try:
        store = _open(args, write=False)
    except StoreNotFoundError as err:
        print(f"naomi: {err}", file=sys.stderr)
        if args.json:
            print("[]")
        return 0
    with store:
        if args.json:
            print(json.dumps(store.names()))
        elif args.long:
            for s in store.summaries():
                print(
                    f"{s.name}\t{s.source}\t{s.space}\t{s.frames} frames\t"
                    f"{(s.frames - 1) / s.rate_hz:.2f} s\t{s.n_demos} demos\t{_iso(s.created)}"
                )
        else:
            for name in store.names():
                print(name)
    return 0


def _show(args: argparse.Namespace) -> int:
    with _open(args, write=False) as store:
        stored = _require(store, args.name)
    print(json.dumps(describe(stored), indent=2, ensure_ascii=False))
    return 0


def _export(args: argparse.Namespace) -> int:
    with _open(args, write=False) as store:
        stored = _require(store, args.name)
    out = write_movement_file(stored, args.output)
    print(f"exported {stored.name!r} to {out}")
    return 0


def _import(args: argparse.Namespace) -> int:
    try:
        data = read_movement_file(args.file)
    except ValueError as err:
        raise NaomiError(str(err)) from None
    name = _name(args.name) if args.name is not None else data.name
    provenance = dict(data.provenance)
    provenance["imported"] = {
        "file": str(Path(args.file).resolve()),
        "name": data.name,
        "created": data.created,
    }
    with _open(args, write=True) as store:
        try:
            store.save_movement(
                name, source=data.source, space=data.space, columns=data.columns,
                rate_hz=data.rate_hz, signature=data.signature, demos=data.demos,
                provenance=provenance, replace=args.replace,
            )
        except MovementExistsError:
            raise NaomiError(
                f"a movement named {name!r} already exists: use --replace to replace it "
                "or --name NEW to import it under another name"
            ) from None
        except ValueError as err:
            raise NaomiError(f"{args.file}: {err}") from None
    print(f"imported {name!r} from {args.file}")
    return 0


def _delete(args: argparse.Namespace) -> int:
    name = _name(args.name)
    with _open(args, write=True) as store:
        if not store.delete(name):
            _require(store, name)  # raises with the close matches
    print(f"deleted {name!r}")
    return 0


def _plot(args: argparse.Namespace) -> int:
    with _open(args, write=False) as store:
        stored = _require(store, args.name)
    Signature = _lazy("models.generalize", "Signature", "models.generalize (signatures)")
    plot_signature = _lazy("app.plots", "plot_signature", "app.plots (plotting)")
    try:
        sig = Signature.from_arrays(stored.signature)
    except ValueError as err:
        msg = f"movement {stored.name!r}: its signature cannot be read ({err})"
        raise NaomiError(msg) from None
    plot_signature(sig, Path(args.output), columns=list(stored.columns))
    print(f"plotted {stored.name!r} to {args.output}")
    return 0


def _render(args: argparse.Namespace) -> int:
    cfg = _config(args)
    with _open(args, write=False, cfg=cfg) as store:
        stored = _require(store, args.name)
    names, times, angles = motion_for(stored, mirror=cfg.imitation.mirror)
    render_motion = _lazy("adapters.robot.render", "render_motion", "adapters.robot.render")
    render_motion(names, times, angles, Path(args.output))
    print(f"rendered {stored.name!r} to {args.output}")
    return 0


def _reset(args: argparse.Namespace) -> int:
    cfg = _config(args)
    rebuild = _lazy("app.library", "rebuild", "app.library (the default library)")
    result = rebuild(cfg)
    if isinstance(result, list | tuple):
        for name in result:
            print(name)
    return 0


_ACTIONS = {
    "list": _list,
    "show": _show,
    "export": _export,
    "import": _import,
    "delete": _delete,
    "plot": _plot,
    "render": _render,
    "reset": _reset,
}


def run(args: argparse.Namespace) -> int:
    return _ACTIONS[args.action](args)
