"""Managing the stored movements over the wire: rename, delete, import, export.

What ``naomi movements`` does on the store file, for clients that reach the daemon only
through Zenoh (the therapist's web page, on this machine or another):

* ``control/movement/rename`` :class:`~adapters.messages.RenameMovement` → ``events``
  ``named {movement, previous}`` or ``error {reason, movement, request: "rename"}``;
* ``control/movement/delete`` :class:`~adapters.messages.DeleteMovement` → ``events``
  ``deleted {movement}`` or ``error {reason, movement, request: "delete"}``;
* queryable ``control/movement/import``: the query's payload is an exchange file
  (:func:`app.store.write_movement_file`), parameters ``name`` and ``replace``; answered
  ``{"imported": name}`` (and an ``events`` ``imported {movement}``) or ``{"error":
  reason}`` as an error reply;
* queryable ``movements/<name>/file``: the exchange file of a stored movement (ZIP
  bytes) or an error reply ``{"error": reason}``.

The library (:class:`app.library.MovementLibrary`) does the work, so the running daemon
knows at once what changed (names, "show me", recognition of imported movements). The
machine is left alone while it teaches, classifies or plays: the changes are accepted
in ``idle``, ``imitate`` and ``stopped`` only. Bus callbacks only enqueue; one thread of
this class does the store work and answers. Errors name the movement, never a file path.
"""

from __future__ import annotations

import json
import logging
import queue
import tempfile
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import zenoh

from adapters.messages import (
    MOVEMENT_FILE,
    SUFFIX_MOVEMENT_DELETE,
    SUFFIX_MOVEMENT_IMPORT,
    SUFFIX_MOVEMENT_RENAME,
    SUFFIX_MOVEMENTS,
    DeleteMovement,
    RenameMovement,
)
from app.bus import Bus
from app.library import MovementLibrary
from app.store import MovementExistsError, StoreError, read_movement_file, write_movement_file
from fsm.commands import normalise_name

log = logging.getLogger(__name__)

#: States in which the library may be changed from outside (nothing uses a movement).
QUIET_STATES = frozenset({"idle", "imitate", "stopped"})
#: Largest exchange file accepted by the import queryable, bytes.
MAX_IMPORT_BYTES = 16 * 1024 * 1024

Emit = Callable[..., None]


class LibraryControl:
    """The rename/delete subscriptions and the import/export queryables of one daemon.

    ``emit(kind, **fields)`` publishes an ``events`` message (the daemon's emitter);
    ``state()`` is the machine's current state. Lifecycle: ``setup()`` → ``close()``.
    """

    def __init__(
        self, bus: Bus, library: MovementLibrary, emit: Emit, state: Callable[[], str]
    ) -> None:
        self.bus = bus
        self.library = library
        self.emit = emit
        self.state = state
        self._jobs: queue.SimpleQueue[tuple[str, Any] | None] = queue.SimpleQueue()
        self._thread: threading.Thread | None = None
        self._queryables: list[Any] = []

    def setup(self) -> None:
        self._thread = threading.Thread(target=self._work, name="naomi-library-control",
                                        daemon=True)
        self._thread.start()
        self.bus.subscribe(SUFFIX_MOVEMENT_RENAME, RenameMovement,
                           lambda m: self._jobs.put(("rename", m)))
        self.bus.subscribe(SUFFIX_MOVEMENT_DELETE, DeleteMovement,
                           lambda m: self._jobs.put(("delete", m)))
        session = self.bus.session
        self._queryables = [
            session.declare_queryable(self.bus.key(SUFFIX_MOVEMENT_IMPORT),
                                      lambda q: self._jobs.put(("import", q))),
            session.declare_queryable(self.bus.key(f"{SUFFIX_MOVEMENTS}/*/{MOVEMENT_FILE}"),
                                      lambda q: self._jobs.put(("export", q))),
        ]

    def close(self) -> None:
        for q in self._queryables:
            try:
                q.undeclare()
            except Exception:
                log.debug("undeclare failed", exc_info=True)
        self._queryables = []
        if self._thread is not None:
            self._jobs.put(None)
            self._thread.join(timeout=10)
            self._thread = None

    # the worker ----------------------------------------------------------------------

    def _work(self) -> None:
        while True:
            job = self._jobs.get()
            if job is None:
                return
            kind, item = job
            try:
                if kind == "rename":
                    self.rename(item)
                elif kind == "delete":
                    self.delete(item)
                elif kind == "import":
                    with item:
                        self._answer_import(item)
                else:
                    with item:
                        self._answer_export(item)
            except Exception:  # the daemon runs on; the asker gets no answer
                log.exception("library control: %s failed", kind)

    def _busy(self) -> str | None:
        state = self.state()
        if state in QUIET_STATES:
            return None
        return (f"the robot is busy ({state}); change the library when it is copying, "
                "waiting or stopped")

    def rename(self, msg: RenameMovement) -> None:
        try:
            old, new = normalise_name(msg.old), normalise_name(msg.new)
        except ValueError as err:
            self._error("rename", msg.old, str(err))
            return
        busy = self._busy()
        if busy:
            self._error("rename", old, busy)
            return
        if old not in self.library.names():
            self._error("rename", old, f"no movement named {old!r}")
            return
        if new == old:
            self.emit("named", movement=new, previous=old)
            return
        try:
            final = self.library.rename(old, new)
        except (MovementExistsError, ValueError) as err:
            self._error("rename", old, str(err))
            return
        except StoreError as err:
            self._error("rename", old, f"the store could not rename it ({type(err).__name__})")
            return
        log.info("movement %r renamed to %r (over the wire)", old, final)
        self.emit("named", movement=final, previous=old)

    def delete(self, msg: DeleteMovement) -> None:
        try:
            name = normalise_name(msg.name)
        except ValueError as err:
            self._error("delete", msg.name, str(err))
            return
        busy = self._busy()
        if busy:
            self._error("delete", name, busy)
            return
        try:
            done = self.library.delete(name)
        except StoreError as err:
            self._error("delete", name, f"the store could not delete it ({type(err).__name__})")
            return
        if not done:
            self._error("delete", name, f"no movement named {name!r}")
            return
        log.info("movement %r deleted (over the wire)", name)
        self.emit("deleted", movement=name)

    def _error(self, request: str, movement: str, reason: str) -> None:
        log.warning("library control: %s %r refused: %s", request, movement, reason)
        self.emit("error", reason=reason, movement=movement[:64], request=request)

    # queryables ----------------------------------------------------------------------

    def _answer_import(self, query: zenoh.Query) -> None:
        try:
            name = self.import_file(
                query.payload.to_bytes() if query.payload is not None else b"",
                query.parameters.get("name"),
                (query.parameters.get("replace") or "").lower() in ("1", "true", "yes"),
            )
        except ValueError as err:
            query.reply_err(json.dumps({"error": str(err)}))
            return
        query.reply(self.bus.key(SUFFIX_MOVEMENT_IMPORT), json.dumps({"imported": name}),
                    encoding=zenoh.Encoding("application/json"))

    def import_file(self, data: bytes, name: str | None, replace: bool) -> str:
        """Store the exchange file ``data`` (under ``name`` if given); the stored name.
        Raises ValueError saying what is wrong (without any file path)."""
        if not data:
            raise ValueError("no file came with the import request")
        if len(data) > MAX_IMPORT_BYTES:
            raise ValueError(f"the file is {len(data)} bytes; at most "
                             f"{MAX_IMPORT_BYTES // (1024 * 1024)} MiB are accepted")
        busy = self._busy()
        if busy:
            raise ValueError(busy)
        with tempfile.TemporaryDirectory(prefix="naomi-import-") as tmp:
            path = Path(tmp) / "movement.zip"
            path.write_bytes(data)
            try:
                movement = read_movement_file(path)
            except ValueError as err:
                raise ValueError(str(err).replace(str(path), "the file")) from None
        final = normalise_name(name) if name else movement.name
        provenance = dict(movement.provenance)
        provenance["imported"] = {"name": movement.name, "created": movement.created,
                                  "via": "wire", "at": time.time()}
        try:
            self.library.store.save_movement(
                final, source=movement.source, space=movement.space,
                columns=movement.columns, rate_hz=movement.rate_hz,
                signature=movement.signature, demos=movement.demos,
                provenance=provenance, replace=replace,
            )
        except MovementExistsError:
            raise ValueError(f"a movement named {final!r} already exists: import it under "
                             "another name or replace it") from None
        except StoreError as err:
            raise ValueError(f"the store could not save it ({type(err).__name__})") from None
        self.library.stored(final)
        log.info("movement %r imported (over the wire)", final)
        self.emit("imported", movement=final)
        return final

    def _answer_export(self, query: zenoh.Query) -> None:
        requested = str(query.key_expr)
        base = self.bus.key(f"{SUFFIX_MOVEMENTS}/")
        name = requested[len(base):].rsplit("/", 1)[0] if requested.startswith(base) else ""
        if not name or "*" in name or "$" in name:
            return  # a wildcard query: every file is too much to answer
        try:
            data = self.export_file(name)
        except ValueError as err:
            query.reply_err(json.dumps({"error": str(err)}))
            return
        query.reply(requested, data, encoding=zenoh.Encoding("application/zip"))

    def export_file(self, name: str) -> bytes:
        """The exchange file of the stored movement ``name`` (ValueError if none)."""
        stored = self.library.store.get(normalise_name(name))
        if stored is None:
            raise ValueError(f"no movement named {name!r}")
        with tempfile.TemporaryDirectory(prefix="naomi-export-") as tmp:
            path = write_movement_file(stored, Path(tmp) / f"{stored.name}.zip")
            return path.read_bytes()
