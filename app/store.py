"""The store: known movements and the session log, in one SQLite file (WAL mode).

One :class:`Store` per process. The daemon writes from its FSM thread; any thread may
read (each thread gets its own connection); other processes (the CLI) may read and
write the same file at the same time: SQLite's WAL mode gives readers a consistent
snapshot while a writer works, and ``busy_timeout`` makes a second writer wait its turn.

Guarantees:

- **All or nothing.** :meth:`Store.save_movement` writes a movement, its signature
  arrays and its demonstrations in one transaction: a reader (this process or another)
  sees the whole movement or none of it, never a half one, and a crash or ``kill -9``
  in the middle of the write leaves the previous state. Every read of a movement is one
  read transaction, so it never mixes two versions of a replaced movement.
- **Durable once acknowledged.** ``synchronous=FULL``: when ``save_movement`` returns,
  the movement survives a crash, a ``kill -9`` or a power cut (so the daemon publishes
  ``learned`` only after it returns).
- **No pickle.** Arrays are stored as ``.npy`` bytes (``numpy.save``/``numpy.load`` with
  ``allow_pickle=False``), each with its SHA-256 so that a damaged file is detected.
  Only numeric arrays (bool, int, uint, float) are accepted.
- **Validated names.** A movement name follows the system's one rule,
  :func:`fsm.commands.validate_name` (lower-case letters of any alphabet with their
  accents, digits and ``_``: ``big_wave``, ``avião``); :func:`fsm.commands.normalise_name`
  turns spoken or typed text into one ("Big Wave" → ``big_wave``).
- **Versioned schema.** ``PRAGMA user_version`` holds the schema version and
  ``PRAGMA application_id`` marks the file as a naomi store; a file from a newer naomi,
  another program, or a damaged file fails with a :class:`StoreError` that says so.

Lifecycle (as every component): ``Store(path)`` stores the configuration only;
:meth:`Store.setup` opens or creates the file; :meth:`Store.close` ends the session (if
one was begun) and closes every connection. ``Store(path, readonly=True)`` never
creates or changes anything (the CLI's ``list``/``show``/``export``).

Schema (version 2; a version-1 file is upgraded in place when opened for writing)::

    movements(name PK, source, space, columns JSON, rate_hz, created, provenance JSON,
              signature_keys JSON, frames, n_demos)
    signature_arrays(movement → movements.name, key, npy, sha256)   PK (movement, key)
    demos(movement → movements.name, idx 0.., frames, npy, sha256)  PK (movement, idx)
    sessions(id, started, stopped NULL while running or after a crash, info JSON,
             child → children.id NULL)
    events(id, session → sessions.id NULL, t, kind, fields JSON)    index on t, session
    -- version 2: children and what is recorded of their sessions
    children(id PK, display_name, birth_year, dominant_arm 'left'|'right', notes, created)
    skeleton_chunks(id, session → sessions.id, t0, t1, n, times npy (n,) float64,
                    src_times npy (n,) float64, frames npy (n, 15, 3) float32)
    robot_chunks(id, session → sessions.id, t0, t1, n, names JSON, times npy (n,),
                 angles npy (n, len(names)) float32)
    adaptations(id, child → children.id, movement, t (confirmed, Unix s),
                frames npy (T, 15, 3) float32, times npy (T,) float64 NULL)

A child's sessions hold the events, the skeleton stream at a reduced rate (about
10 Hz, written in chunks of about a second by :class:`app.sessions.SessionKeeper`) and
the robot's joint states; a movement taught by a child names them in its provenance
(``"child": id``). :meth:`Store.delete_child` removes all of it in one transaction.

This module also defines the movement **exchange file** (``naomi movements
export/import``): see :func:`write_movement_file`.
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import json
import math
import os
import re
import sqlite3
import threading
import time
import weakref
import zipfile
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Final, Literal, cast

import numpy as np
from numpy.typing import NDArray

from adapters.base import NaomiError
from adapters.messages import validate_child_id
from fsm.commands import validate_name
from models.nao import JOINTS as NAO_JOINTS
from models.npy import load_npy

# --------------------------------------------------------------------------- constants

#: Schema version written to ``PRAGMA user_version``.
SCHEMA_VERSION: Final[int] = 2
#: ``PRAGMA application_id`` of a naomi store (ASCII "naom").
APPLICATION_ID: Final[int] = 0x6E616F6D

SOURCES: Final[tuple[str, ...]] = ("kinect", "kinesthetic", "builtin")
SPACES: Final[tuple[str, ...]] = ("body", "joint")
Source = Literal["kinect", "kinesthetic", "builtin"]
Space = Literal["body", "joint"]

#: Signature keys (also used as file names inside an exchange file).
KEY_RE: Final[re.Pattern[str]] = re.compile(r"^[A-Za-z_][A-Za-z0-9_]{0,63}$")
#: Event kinds (``recognized``, ``state``, ``input_rejected``, ...).
KIND_RE: Final[re.Pattern[str]] = re.compile(r"^[A-Za-z][A-Za-z0-9_.:/-]{0,63}$")
#: Signature keys every movement must have, with shapes (T, D), (T, D), (T,).
REQUIRED_SIGNATURE_KEYS: Final[tuple[str, ...]] = ("trajectory", "variance", "times")
#: Largest single array accepted (bytes); a guard against absurd input.
MAX_ARRAY_BYTES: Final[int] = 256 * 1024 * 1024
#: dtype kinds accepted: bool, signed and unsigned integers, floats.
NUMERIC_KINDS: Final[str] = "biuf"

BUSY_TIMEOUT_MS: Final[int] = 15_000

FloatArray = NDArray[np.float64]


# --------------------------------------------------------------------------- errors


class StoreError(NaomiError):
    """The store cannot do what was asked (the message names the file and why)."""


class StoreNotFoundError(StoreError):
    """A read-only store was opened on a file that does not exist."""


class CorruptStoreError(StoreError):
    """The file is not a naomi store, or its content is damaged."""


class SchemaTooNewError(StoreError):
    """The file was written by a newer naomi (a higher schema version)."""


class MovementExistsError(StoreError):
    """``save_movement``/``rename`` to a name that is already stored (without ``replace``)."""


class MovementNotFoundError(StoreError):
    """``rename`` of a movement that is not stored."""


class ChildExistsError(StoreError):
    """``add_child``/``rename_child`` to an id that is already a profile."""


class ChildNotFoundError(StoreError):
    """A child id that has no profile."""


# --------------------------------------------------------------------------- records


@dataclass(frozen=True, eq=False)
class StoredMovement:
    """A movement as stored. Arrays are read-only.

    ``columns`` names the D columns of ``signature["trajectory"]`` (T, D) and of every
    demonstration (T_i, D): NAO joint names in joint space, the body's columns in body
    space. ``created`` is a Unix time (seconds). ``signature`` is the mapping of
    :meth:`models.generalize.Signature.to_arrays`; ``demos`` the demonstrations it was
    learned from (possibly none, e.g. for built-in movements).
    """

    name: str
    source: Source
    space: Space
    columns: tuple[str, ...]
    rate_hz: float
    created: float
    provenance: dict[str, Any]
    signature: dict[str, NDArray[Any]]
    demos: list[NDArray[Any]]

    @property
    def frames(self) -> int:
        """T, the number of samples of the signature."""
        return int(self.signature["trajectory"].shape[0])

    @property
    def duration(self) -> float:
        """Seconds from the first to the last sample of the signature."""
        times = self.signature["times"]
        return float(times[-1] - times[0]) if times.size else 0.0


@dataclass(frozen=True)
class MovementSummary:
    """A movement's metadata without its arrays (cheap to list)."""

    name: str
    source: Source
    space: Space
    columns: tuple[str, ...]
    rate_hz: float
    created: float
    frames: int
    n_demos: int


@dataclass(frozen=True)
class LoggedEvent:
    """One entry of the session log."""

    id: int
    session: int | None
    t: float
    kind: str
    fields: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class SessionRecord:
    """One daemon session; ``stopped`` is None while it runs (or if it crashed);
    ``child`` the profile it belongs to (None: no child was chosen)."""

    id: int
    started: float
    stopped: float | None
    info: dict[str, Any] = field(default_factory=dict)
    child: str | None = None


@dataclass(frozen=True)
class ChildRecord:
    """A child profile: a short id (or nickname) and, optionally, a display name, the
    birth year, the dominant arm and free notes; ``sessions`` and ``last_session``
    (the start of the newest, Unix seconds) are counted from the session log."""

    id: str
    display_name: str | None
    birth_year: int | None
    dominant_arm: Literal["left", "right"] | None
    notes: str | None
    created: float
    sessions: int = 0
    last_session: float | None = None


@dataclass(frozen=True)
class ChildFootprint:
    """What the store holds of one child (what :meth:`Store.delete_child` removes)."""

    sessions: int
    events: int
    skeleton_frames: int
    robot_states: int
    adaptations: int
    movements: tuple[str, ...]


@dataclass(frozen=True, eq=False)
class Adaptation:
    """A window that ``child`` confirmed to be ``movement`` (recognition adapts to the
    child from these): ``frames`` (T, 15, 3) float32 metres (NaN = not tracked), ``t``
    when it was confirmed (Unix seconds); ``times`` (T,) the frames' own seconds if
    they were given (else None); ``id`` its row in the store."""

    child: str
    movement: str
    frames: NDArray[np.float32]
    t: float
    times: NDArray[np.float64] | None = None
    id: int = 0


@dataclass(frozen=True, eq=False)
class SkeletonStream:
    """A session's recorded skeleton: ``frames`` (N, 15, 3) float32 metres (NaN = not
    tracked), ``times`` (N,) wall-clock arrival (Unix seconds, the clock of the
    events), ``src_times`` (N,) the sender's ``t``."""

    frames: NDArray[np.float32]
    times: NDArray[np.float64]
    src_times: NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class RobotStream:
    """A session's recorded robot joint states: ``angles`` (N, len(names)) float32
    radians (NaN where a chunk did not carry a joint) at ``times`` (N,) Unix seconds."""

    names: tuple[str, ...]
    times: NDArray[np.float64]
    angles: NDArray[np.float32]


# --------------------------------------------------------------------------- arrays


def encode_array(arr: NDArray[Any]) -> bytes:
    """An array → ``.npy`` bytes (no pickle)."""
    buf = io.BytesIO()
    np.save(buf, arr, allow_pickle=False)
    return buf.getvalue()


def decode_array(blob: bytes, what: str = "array") -> NDArray[Any]:
    """``.npy`` bytes → a read-only numeric array; ValueError naming ``what`` if the
    bytes are not a numeric ``.npy`` (pickled objects are refused)."""
    if not isinstance(blob, bytes | bytearray | memoryview):
        raise ValueError(f"{what}: expected .npy bytes, got {type(blob).__name__}")
    data = bytes(blob)
    if not data.startswith(b"\x93NUMPY"):
        raise ValueError(f"{what}: not .npy data")
    try:
        arr = load_npy(data)
    except (ValueError, OSError, EOFError) as err:
        raise ValueError(f"{what}: cannot decode .npy data ({err})") from err
    if not isinstance(arr, np.ndarray):
        raise ValueError(f"{what}: not a single .npy array")
    if arr.dtype.kind not in NUMERIC_KINDS:
        raise ValueError(f"{what}: dtype {arr.dtype} is not numeric")
    arr.setflags(write=False)
    return arr


def _sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def _numeric(value: object, what: str) -> NDArray[Any]:
    if not isinstance(value, np.ndarray):
        raise ValueError(f"{what} must be a numpy array, got {type(value).__name__}")
    if value.dtype.kind not in NUMERIC_KINDS:
        raise ValueError(
            f"{what} must have a numeric dtype (bool, int, uint, float), got {value.dtype}"
        )
    if value.nbytes > MAX_ARRAY_BYTES:
        raise ValueError(f"{what} is {value.nbytes} bytes; at most {MAX_ARRAY_BYTES} allowed")
    return value


def check_signature(signature: Mapping[str, Any], n_cols: int) -> int:
    """Check a signature mapping; return T. Raises ValueError naming the bad key.

    Every value a numeric ndarray with a key matching ``KEY_RE``; ``trajectory`` (T, D)
    with D = ``n_cols`` and T ≥ 1, ``variance`` (T, D), ``times`` (T,) strictly
    increasing; these three finite.
    """
    if not isinstance(signature, Mapping) or not signature:
        raise ValueError("signature must be a non-empty mapping of name → numpy array")
    for key, value in signature.items():
        if not isinstance(key, str) or not KEY_RE.fullmatch(key):
            raise ValueError(f"signature key {key!r} must match {KEY_RE.pattern}")
        _numeric(value, f"signature[{key!r}]")
    missing = [k for k in REQUIRED_SIGNATURE_KEYS if k not in signature]
    if missing:
        raise ValueError(
            f"signature lacks the keys {missing} (needs {list(REQUIRED_SIGNATURE_KEYS)})"
        )
    traj = signature["trajectory"]
    if traj.ndim != 2 or traj.shape[1] != n_cols or traj.shape[0] < 1:
        raise ValueError(
            f"signature['trajectory'] must have shape (T, {n_cols}) with T >= 1 "
            f"(one column per entry of columns), got {traj.shape}"
        )
    t_len = int(traj.shape[0])
    if signature["variance"].shape != traj.shape:
        raise ValueError(
            f"signature['variance'] must have shape {traj.shape} like the trajectory, "
            f"got {signature['variance'].shape}"
        )
    times = signature["times"]
    if times.shape != (t_len,):
        raise ValueError(f"signature['times'] must have shape ({t_len},), got {times.shape}")
    for key in REQUIRED_SIGNATURE_KEYS:
        if not np.all(np.isfinite(signature[key])):
            raise ValueError(f"signature[{key!r}] holds NaN or infinite values")
    if t_len > 1 and not np.all(np.diff(times.astype(np.float64)) > 0):
        raise ValueError("signature['times'] must be strictly increasing")
    return t_len


def check_demo(demo: object, n_cols: int, what: str) -> NDArray[Any]:
    """A demonstration: numeric (T_i, D), T_i ≥ 1, no infinities (NaN = missing joint)."""
    arr = _numeric(demo, what)
    if arr.ndim != 2 or arr.shape[1] != n_cols or arr.shape[0] < 1:
        raise ValueError(
            f"{what} must have shape (T, {n_cols}) with T >= 1 (one column per entry of "
            f"columns), got {arr.shape}"
        )
    if arr.dtype.kind == "f" and np.any(np.isinf(arr)):
        raise ValueError(f"{what} holds infinite values")
    return arr


def check_columns(columns: object, space: str) -> tuple[str, ...]:
    if isinstance(columns, str) or not isinstance(columns, Sequence):
        raise ValueError("columns must be a sequence of column names (not a string)")
    cols = tuple(columns)
    if not cols:
        raise ValueError("columns must name at least one column")
    for c in cols:
        if not isinstance(c, str) or not c or len(c) > 64 or not c.isprintable():
            raise ValueError(f"column name {c!r} must be a printable string of 1-64 characters")
    if len(set(cols)) != len(cols):
        dup = sorted({c for c in cols if cols.count(c) > 1})
        raise ValueError(f"columns must be unique, repeated: {dup}")
    if space == "joint":
        unknown = [c for c in cols if c not in NAO_JOINTS]
        if unknown:
            raise ValueError(
                f"joint-space columns must be NAO joint names (models.nao.JOINTS), "
                f"unknown: {unknown}"
            )
    return cols


def _to_json(value: Any, what: str, *, lenient: bool = False) -> str:
    """JSON text. Numpy scalars/arrays become numbers/lists. Strict mode (provenance)
    raises ValueError on anything else and on NaN/inf; lenient mode (the event log,
    which must never fail the caller) writes non-finite floats as null and unknown
    objects as their ``str``."""

    def clean(v: Any) -> Any:
        if isinstance(v, np.generic | np.ndarray):
            v = v.tolist()
        if isinstance(v, float):
            if math.isfinite(v):
                return v
            if lenient:
                return None
            raise ValueError(f"{what} holds a non-finite number ({v})")
        if v is None or isinstance(v, bool | int | str):
            return v
        if isinstance(v, Mapping):
            out = {}
            for k, x in v.items():
                if not isinstance(k, str) and not lenient:
                    raise ValueError(f"{what}: keys must be strings, got {k!r}")
                out[str(k)] = clean(x)
            return out
        if isinstance(v, list | tuple):
            return [clean(x) for x in v]
        if lenient:
            return str(v)
        raise ValueError(f"{what}: {type(v).__name__} values cannot be stored as JSON")

    return json.dumps(clean(value), ensure_ascii=False, allow_nan=False, separators=(",", ":"))


# --------------------------------------------------------------------------- schema

_SCHEMA_V1: Final[str] = """
CREATE TABLE movements (
    name            TEXT PRIMARY KEY,
    source          TEXT NOT NULL CHECK (source IN ('kinect', 'kinesthetic', 'builtin')),
    space           TEXT NOT NULL CHECK (space IN ('body', 'joint')),
    columns         TEXT NOT NULL,
    rate_hz         REAL NOT NULL CHECK (rate_hz > 0),
    created         REAL NOT NULL,
    provenance      TEXT NOT NULL,
    signature_keys  TEXT NOT NULL,
    frames          INTEGER NOT NULL CHECK (frames >= 1),
    n_demos         INTEGER NOT NULL CHECK (n_demos >= 0)
) STRICT;
CREATE TABLE signature_arrays (
    movement  TEXT NOT NULL REFERENCES movements(name) ON DELETE CASCADE,
    key       TEXT NOT NULL,
    npy       BLOB NOT NULL,
    sha256    TEXT NOT NULL,
    PRIMARY KEY (movement, key)
) STRICT;
CREATE TABLE demos (
    movement  TEXT NOT NULL REFERENCES movements(name) ON DELETE CASCADE,
    idx       INTEGER NOT NULL CHECK (idx >= 0),
    frames    INTEGER NOT NULL,
    npy       BLOB NOT NULL,
    sha256    TEXT NOT NULL,
    PRIMARY KEY (movement, idx)
) STRICT;
CREATE TABLE sessions (
    id       INTEGER PRIMARY KEY,
    started  REAL NOT NULL,
    stopped  REAL,
    info     TEXT NOT NULL
) STRICT;
CREATE TABLE events (
    id       INTEGER PRIMARY KEY,
    session  INTEGER REFERENCES sessions(id),
    t        REAL NOT NULL,
    kind     TEXT NOT NULL,
    fields   TEXT NOT NULL
) STRICT;
CREATE INDEX events_by_time ON events(t, id);
"""

#: What version 2 adds to version 1 (applied on creation and when upgrading a v1 file).
_SCHEMA_V2_ADD: Final[str] = """
CREATE TABLE children (
    id            TEXT PRIMARY KEY,
    display_name  TEXT,
    birth_year    INTEGER,
    dominant_arm  TEXT CHECK (dominant_arm IN ('left', 'right')),
    notes         TEXT,
    created       REAL NOT NULL
) STRICT;
ALTER TABLE sessions ADD COLUMN child TEXT REFERENCES children(id);
CREATE INDEX sessions_by_child ON sessions(child, id);
CREATE INDEX events_by_session ON events(session, id);
CREATE TABLE skeleton_chunks (
    id         INTEGER PRIMARY KEY,
    session    INTEGER NOT NULL REFERENCES sessions(id),
    t0         REAL NOT NULL,
    t1         REAL NOT NULL,
    n          INTEGER NOT NULL CHECK (n >= 1),
    times      BLOB NOT NULL,
    src_times  BLOB NOT NULL,
    frames     BLOB NOT NULL
) STRICT;
CREATE INDEX skeleton_by_session ON skeleton_chunks(session, t0);
CREATE TABLE robot_chunks (
    id       INTEGER PRIMARY KEY,
    session  INTEGER NOT NULL REFERENCES sessions(id),
    t0       REAL NOT NULL,
    t1       REAL NOT NULL,
    n        INTEGER NOT NULL CHECK (n >= 1),
    names    TEXT NOT NULL,
    times    BLOB NOT NULL,
    angles   BLOB NOT NULL
) STRICT;
CREATE INDEX robot_by_session ON robot_chunks(session, t0);
CREATE TABLE adaptations (
    id        INTEGER PRIMARY KEY,
    child     TEXT NOT NULL REFERENCES children(id),
    movement  TEXT NOT NULL,
    t         REAL NOT NULL,
    frames    BLOB NOT NULL,
    times     BLOB
) STRICT;
CREATE INDEX adaptations_by_child ON adaptations(child, id);
"""

_CORRUPT_HINT: Final[str] = (
    "it is damaged or not a naomi store; move it aside (the daemon then creates a new "
    "one) or restore a backup"
)


# --------------------------------------------------------------------------- the store


class Store:
    """Movements and the session log in one SQLite file. See the module docstring.

    ``readonly=True`` opens an existing file without ever writing to it (no creation,
    no schema change; writes raise :class:`StoreError`).
    """

    def __init__(self, path: str | Path, *, readonly: bool = False) -> None:
        self.path = Path(path)
        self.readonly = readonly
        self._lock = threading.Lock()
        self._local = threading.local()
        self._conns: list[tuple[weakref.ref[threading.Thread], sqlite3.Connection]] = []
        self._open = False
        self._session: int | None = None
        #: The schema version of the open file (a read-only v1 file stays v1).
        self._version = SCHEMA_VERSION

    # ---------------------------------------------------------------- lifecycle

    def setup(self) -> None:
        """Open the file (creating it and its schema unless read-only) and verify it.

        Raises :class:`StoreNotFoundError` (read-only, no file), :class:`CorruptStoreError` (not
        a naomi store, damaged), :class:`SchemaTooNewError`, :class:`StoreError` (other).
        Idempotent.
        """
        if self._open:
            return
        if self.readonly and not self.path.exists():
            raise StoreNotFoundError(
                f"{self.path}: no movement store here yet (the daemon creates it on first "
                "start; `naomi movements reset` builds the default library)"
            )
        if not self.readonly:
            try:
                self.path.parent.mkdir(parents=True, exist_ok=True)
            except OSError as err:
                raise StoreError(f"{self.path}: cannot create its folder ({err})") from err
        self._local = threading.local()
        self._open = True
        try:
            conn = self._conn()
            self._check_or_create(conn)
        except BaseException:
            self._close_all()
            raise

    def close(self) -> None:
        """End the session if one is open, then close every connection (call it once
        the other threads have stopped using the store). Idempotent."""
        if not self._open:
            return
        try:
            if self._session is not None and not self.readonly:
                self.end_session()
        finally:
            self._close_all()

    def __enter__(self) -> Store:
        self.setup()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _close_all(self) -> None:
        with self._lock:
            conns, self._conns = self._conns, []
            self._open = False
            self._local = threading.local()
            self._session = None
        for _, c in conns:
            with contextlib.suppress(sqlite3.Error):
                c.close()

    def _connect(self) -> sqlite3.Connection:
        try:
            if self.readonly:
                uri = self.path.resolve().as_uri() + "?mode=ro"
                conn = sqlite3.connect(
                    uri, uri=True, timeout=BUSY_TIMEOUT_MS / 1000, isolation_level=None,
                    check_same_thread=False,
                )
            else:
                conn = sqlite3.connect(
                    self.path, timeout=BUSY_TIMEOUT_MS / 1000, isolation_level=None,
                    check_same_thread=False,
                )
        except sqlite3.Error as err:
            raise StoreError(f"{self.path}: cannot open the store ({err})") from err
        try:
            conn.execute(f"PRAGMA busy_timeout = {BUSY_TIMEOUT_MS}")
            conn.execute("PRAGMA foreign_keys = ON")
            conn.execute("PRAGMA synchronous = FULL")
        except sqlite3.DatabaseError as err:
            conn.close()
            raise self._translate(err, "open") from err
        return conn

    def _conn(self) -> sqlite3.Connection:
        """This thread's connection (created on first use)."""
        if not self._open:
            raise StoreError(f"{self.path}: the store is not open (call setup() first)")
        conn = cast("sqlite3.Connection | None", getattr(self._local, "conn", None))
        if conn is not None:
            return conn
        conn = self._connect()
        me = threading.current_thread()
        with self._lock:
            if not self._is_open():  # closed meanwhile
                conn.close()
                raise StoreError(f"{self.path}: the store is closed")
            # Close the connections of threads that have ended.
            alive = []
            for ref, c in self._conns:
                t = ref()
                if t is None or not t.is_alive():
                    c.close()
                else:
                    alive.append((ref, c))
            alive.append((weakref.ref(me), conn))
            self._conns = alive
        self._local.conn = conn
        return conn

    def _check_or_create(self, conn: sqlite3.Connection) -> None:
        with self._errors("open"):
            version = int(conn.execute("PRAGMA user_version").fetchone()[0])
            app_id = int(conn.execute("PRAGMA application_id").fetchone()[0])
            n_objects = int(conn.execute("SELECT count(*) FROM sqlite_master").fetchone()[0])
            if version == 0 and app_id == 0 and n_objects == 0:
                if self.readonly:
                    raise StoreNotFoundError(
                        f"{self.path}: an empty file, no movement store in it yet"
                    )
                self._create_schema(conn)
                return
            self._check_header(version, app_id)
            self._version = version
            if not self.readonly:
                mode = conn.execute("PRAGMA journal_mode = WAL").fetchone()[0]
                if str(mode).lower() != "wal":
                    raise StoreError(f"{self.path}: cannot switch to WAL mode (got {mode})")
                if version < SCHEMA_VERSION:
                    self._upgrade(conn)

    def _upgrade(self, conn: sqlite3.Connection) -> None:
        """Upgrade a version-1 file to version 2 in one transaction (another process
        may have done it meanwhile)."""
        conn.execute("BEGIN IMMEDIATE")
        try:
            version = int(conn.execute("PRAGMA user_version").fetchone()[0])
            if version == 1:
                for stmt in _SCHEMA_V2_ADD.split(";"):
                    if stmt.strip():
                        conn.execute(stmt)
                conn.execute(f"PRAGMA user_version = {SCHEMA_VERSION}")
            conn.execute("COMMIT")
        except BaseException:
            if conn.in_transaction:
                conn.execute("ROLLBACK")
            raise
        self._version = SCHEMA_VERSION

    def _check_header(self, version: int, app_id: int) -> None:
        if app_id != APPLICATION_ID:
            raise CorruptStoreError(
                f"{self.path}: an SQLite file of another program (application_id "
                f"{app_id:#x}), not a naomi store"
            )
        if version > SCHEMA_VERSION:
            raise SchemaTooNewError(
                f"{self.path}: written by a newer naomi (schema version {version}; this "
                f"version reads up to {SCHEMA_VERSION}): upgrade naomi or use another store.path"
            )
        if version < 1:
            raise CorruptStoreError(
                f"{self.path}: naomi store without a schema version; {_CORRUPT_HINT}"
            )
        # version == SCHEMA_VERSION; migrations from older versions go here.

    def _create_schema(self, conn: sqlite3.Connection) -> None:
        mode = conn.execute("PRAGMA journal_mode = WAL").fetchone()[0]
        if str(mode).lower() != "wal":
            raise StoreError(f"{self.path}: cannot switch to WAL mode (got {mode})")
        conn.execute("BEGIN IMMEDIATE")
        try:
            # Another process may have created it while we waited for the lock.
            version = int(conn.execute("PRAGMA user_version").fetchone()[0])
            if version != 0:
                conn.execute("ROLLBACK")
                app_id = int(conn.execute("PRAGMA application_id").fetchone()[0])
                self._check_header(version, app_id)
                return
            for stmt in (_SCHEMA_V1 + _SCHEMA_V2_ADD).split(";"):
                if stmt.strip():
                    conn.execute(stmt)
            conn.execute(f"PRAGMA application_id = {APPLICATION_ID}")
            conn.execute(f"PRAGMA user_version = {SCHEMA_VERSION}")
            conn.execute("COMMIT")
        except BaseException:
            if conn.in_transaction:
                conn.execute("ROLLBACK")
            raise

    def _is_open(self) -> bool:
        return self._open

    # ---------------------------------------------------------------- error translation

    def _translate(self, err: sqlite3.Error, what: str) -> StoreError:
        text = str(err)
        low = text.lower()
        if "not a database" in low or "malformed" in low or "corrupt" in low:
            return CorruptStoreError(f"{self.path}: cannot {what}: {text}; {_CORRUPT_HINT}")
        if "locked" in low or "busy" in low:
            return StoreError(
                f"{self.path}: cannot {what}: the store stayed busy for "
                f"{BUSY_TIMEOUT_MS / 1000:.0f} s (another process holds a write lock)"
            )
        if "readonly" in low or "read-only" in low:
            return StoreError(f"{self.path}: cannot {what}: the store is read-only ({text})")
        return StoreError(f"{self.path}: cannot {what}: {text}")

    @contextmanager
    def _errors(self, what: str) -> Iterator[None]:
        try:
            yield
        except sqlite3.Error as err:
            raise self._translate(err, what) from err

    @contextmanager
    def _read(self, what: str) -> Iterator[sqlite3.Connection]:
        """One read transaction (a consistent snapshot across several SELECTs)."""
        conn = self._conn()
        with self._errors(what):
            conn.execute("BEGIN")
            try:
                yield conn
            finally:
                if conn.in_transaction:
                    conn.execute("COMMIT")

    @contextmanager
    def _write(self, what: str) -> Iterator[sqlite3.Connection]:
        """One write transaction: committed if the block ends normally, else rolled back."""
        if self.readonly:
            raise StoreError(f"{self.path}: cannot {what}: the store was opened read-only")
        conn = self._conn()
        with self._errors(what):
            conn.execute("BEGIN IMMEDIATE")
            try:
                yield conn
            except BaseException:
                if conn.in_transaction:
                    conn.execute("ROLLBACK")
                raise
            conn.execute("COMMIT")

    # ---------------------------------------------------------------- movements

    def save_movement(
        self,
        name: str,
        *,
        source: str,
        space: str,
        columns: Sequence[str],
        rate_hz: float,
        signature: Mapping[str, NDArray[Any]],
        demos: Sequence[NDArray[Any]],
        provenance: Mapping[str, Any] | None = None,
        replace: bool = False,
    ) -> StoredMovement:
        """Store a movement with its signature and demonstrations in one transaction.

        ``columns`` (D names), ``signature`` (see :func:`check_signature`: at least
        ``trajectory`` (T, D), ``variance`` (T, D), ``times`` (T,)), ``demos`` (each
        (T_i, D), numeric; NaN allowed for missing joints), ``provenance`` (a
        JSON-serialisable mapping). Raises ValueError naming the bad argument,
        :class:`MovementExistsError` if the name is taken and ``replace`` is false. When it
        returns, the movement is committed durably.
        """
        name = validate_name(name)
        if source not in SOURCES:
            raise ValueError(f"source must be one of {list(SOURCES)}, got {source!r}")
        if space not in SPACES:
            raise ValueError(f"space must be one of {list(SPACES)}, got {space!r}")
        cols = check_columns(columns, space)
        if not _is_finite_number(rate_hz) or float(rate_hz) <= 0:
            raise ValueError(f"rate_hz must be a positive finite number, got {rate_hz!r}")
        t_len = check_signature(signature, len(cols))
        demos_obj: object = demos
        if isinstance(demos_obj, np.ndarray) or not isinstance(demos_obj, Sequence):
            raise ValueError("demos must be a sequence (list) of arrays (T_i, D)")
        demo_arrays = [check_demo(d, len(cols), f"demos[{i}]") for i, d in enumerate(demos)]
        if provenance is not None and not isinstance(provenance, Mapping):
            raise ValueError("provenance must be a mapping (JSON object) or None")
        prov_json = _to_json(dict(provenance or {}), "provenance")
        prov: dict[str, Any] = json.loads(prov_json)

        # Copies (the caller may change its arrays later); encoded outside the lock.
        sig = {k: _readonly_copy(v) for k, v in signature.items()}
        dem = [_readonly_copy(d) for d in demo_arrays]
        sig_rows = [(k, encode_array(v)) for k, v in sig.items()]
        demo_rows = [encode_array(d) for d in dem]
        created = time.time()

        with self._write(f"save movement {name!r}") as conn:
            exists = conn.execute("SELECT 1 FROM movements WHERE name = ?", (name,)).fetchone()
            if exists:
                if not replace:
                    raise MovementExistsError(f"a movement named {name!r} already exists")
                _delete_rows(conn, name)
            conn.execute(
                "INSERT INTO movements (name, source, space, columns, rate_hz, created, "
                "provenance, signature_keys, frames, n_demos) VALUES (?,?,?,?,?,?,?,?,?,?)",
                (
                    name, source, space, json.dumps(list(cols)), float(rate_hz), created,
                    prov_json, json.dumps([k for k, _ in sig_rows]), t_len, len(demo_rows),
                ),
            )
            conn.executemany(
                "INSERT INTO signature_arrays (movement, key, npy, sha256) VALUES (?,?,?,?)",
                [(name, k, b, _sha256(b)) for k, b in sig_rows],
            )
            conn.executemany(
                "INSERT INTO demos (movement, idx, frames, npy, sha256) VALUES (?,?,?,?,?)",
                [
                    (name, i, int(d.shape[0]), b, _sha256(b))
                    for i, (d, b) in enumerate(zip(dem, demo_rows, strict=True))
                ],
            )
        return StoredMovement(
            name=name, source=cast(Source, source), space=cast(Space, space), columns=cols,
            rate_hz=float(rate_hz), created=created, provenance=prov, signature=sig, demos=dem,
        )

    def get(self, name: str) -> StoredMovement | None:
        """The movement ``name`` (one consistent snapshot), or None if there is none.

        Raises ValueError for an invalid name and :class:`CorruptStoreError` if its stored
        arrays are damaged.
        """
        name = validate_name(name)
        with self._read(f"read movement {name!r}") as conn:
            row = conn.execute(
                "SELECT name, source, space, columns, rate_hz, created, provenance, "
                "signature_keys, frames, n_demos FROM movements WHERE name = ?",
                (name,),
            ).fetchone()
            if row is None:
                return None
            sig_rows = conn.execute(
                "SELECT key, npy, sha256 FROM signature_arrays WHERE movement = ?", (name,)
            ).fetchall()
            demo_rows = conn.execute(
                "SELECT idx, npy, sha256 FROM demos WHERE movement = ? ORDER BY idx", (name,)
            ).fetchall()
        try:
            return _build(row, sig_rows, demo_rows)
        except ValueError as err:
            raise CorruptStoreError(f"{self.path}: movement {name!r} is damaged: {err}") from err

    def names(self) -> list[str]:
        """Every movement name, sorted."""
        with self._read("list movements") as conn:
            return [r[0] for r in conn.execute("SELECT name FROM movements ORDER BY name")]

    def summaries(self) -> list[MovementSummary]:
        """Every movement's metadata (no arrays decoded), sorted by name."""
        with self._read("list movements") as conn:
            rows = conn.execute(
                "SELECT name, source, space, columns, rate_hz, created, frames, n_demos "
                "FROM movements ORDER BY name"
            ).fetchall()
        out = []
        for name, source, space, columns, rate_hz, created, frames, n_demos in rows:
            try:
                cols = tuple(json.loads(columns))
            except ValueError as err:
                msg = f"{self.path}: movement {name!r} is damaged: {err}"
                raise CorruptStoreError(msg) from err
            out.append(
                MovementSummary(name, source, space, cols, rate_hz, created, frames, n_demos)
            )
        return out

    def delete(self, name: str) -> bool:
        """Delete ``name`` with its arrays and every child's confirmed windows of it;
        False if there was no such movement."""
        name = validate_name(name)
        with self._write(f"delete movement {name!r}") as conn:
            return _delete_rows(conn, name)

    def rename(self, old: str, new: str, *, replace: bool = False) -> None:
        """Rename ``old`` to ``new`` in one transaction (its arrays, ``created``, the
        children's confirmed windows of it and provenance kept;
        ``provenance["renamed_from"]`` records the old name).

        Raises ValueError for an invalid name, :class:`MovementNotFoundError` if ``old``
        is not stored, :class:`MovementExistsError` if ``new`` is and ``replace`` is false.
        """
        old = validate_name(old)
        new = validate_name(new)
        with self._write(f"rename movement {old!r} to {new!r}") as conn:
            row = conn.execute("SELECT provenance FROM movements WHERE name = ?", (old,)).fetchone()
            if row is None:
                raise MovementNotFoundError(f"no movement named {old!r}")
            if new == old:
                return
            if conn.execute("SELECT 1 FROM movements WHERE name = ?", (new,)).fetchone():
                if not replace:
                    raise MovementExistsError(f"a movement named {new!r} already exists")
                _delete_rows(conn, new)
            try:
                prov = json.loads(row[0])
            except ValueError:
                prov = {}
            if isinstance(prov, dict):
                prov["renamed_from"] = old
            conn.execute(
                "INSERT INTO movements (name, source, space, columns, rate_hz, created, "
                "provenance, signature_keys, frames, n_demos) SELECT ?, source, space, "
                "columns, rate_hz, created, ?, signature_keys, frames, n_demos "
                "FROM movements WHERE name = ?",
                (new, _to_json(prov, "provenance", lenient=True), old),
            )
            conn.execute("UPDATE signature_arrays SET movement = ? WHERE movement = ?", (new, old))
            conn.execute("UPDATE demos SET movement = ? WHERE movement = ?", (new, old))
            conn.execute("UPDATE adaptations SET movement = ? WHERE movement = ?", (new, old))
            conn.execute("DELETE FROM movements WHERE name = ?", (old,))

    # ---------------------------------------------------------------- session log

    def begin_session(
        self,
        info: Mapping[str, Any] | None = None,
        t: float | None = None,
        *,
        child: str | None = None,
    ) -> int:
        """Start a session (the daemon calls this at start, and again when the child
        changes: :meth:`switch_session`); later events carry its id. Returns the id.
        ``info``: JSON-serialisable (config digest, version…); ``child``: the profile it
        belongs to (:class:`ChildNotFoundError` if there is none)."""
        started = time.time() if t is None else float(t)
        info_json = _to_json(dict(info or {}), "session info", lenient=True)
        if child is not None:
            child = validate_child_id(child)
        with self._write("begin a session") as conn:
            if child is not None:
                self._require_child(conn, child)
                cur = conn.execute(
                    "INSERT INTO sessions (started, stopped, info, child) VALUES (?, NULL, ?, ?)",
                    (started, info_json, child),
                )
            else:
                cur = conn.execute(
                    "INSERT INTO sessions (started, stopped, info) VALUES (?, NULL, ?)",
                    (started, info_json),
                )
            sid = int(cast(int, cur.lastrowid))
        self._session = sid
        return sid

    def switch_session(
        self, info: Mapping[str, Any] | None = None, *, child: str | None = None
    ) -> int:
        """End the current session and begin one for ``child`` in one transaction (no
        event falls between the two); returns the new id."""
        if child is not None:
            child = validate_child_id(child)
        now = time.time()
        info_json = _to_json(dict(info or {}), "session info", lenient=True)
        with self._write("change the session") as conn:
            if child is not None:
                self._require_child(conn, child)
            if self._session is not None:
                conn.execute("UPDATE sessions SET stopped = ? WHERE id = ?", (now, self._session))
            cur = conn.execute(
                "INSERT INTO sessions (started, stopped, info, child) VALUES (?, NULL, ?, ?)",
                (now, info_json, child),
            )
            sid = int(cast(int, cur.lastrowid))
        self._session = sid
        return sid

    def end_session(self, t: float | None = None) -> None:
        """Mark the current session stopped (:meth:`close` does it too). No-op without one."""
        sid = self._session
        if sid is None:
            return
        stopped = time.time() if t is None else float(t)
        with self._write("end the session") as conn:
            conn.execute("UPDATE sessions SET stopped = ? WHERE id = ?", (stopped, sid))
        self._session = None

    @property
    def session(self) -> int | None:
        """The id of the session begun by this Store, if any."""
        return self._session

    def log_event(self, t: float, kind: str, fields: Mapping[str, Any]) -> None:
        """Append an event to the log (committed when it returns).

        ``t``: seconds (finite); ``kind``: a short identifier (``recognized``,
        ``state``…); ``fields``: a mapping, stored as JSON (numpy values converted,
        NaN/inf as null, other objects as their text: logging never fails on content).
        """
        if not _is_finite_number(t):
            raise ValueError(f"t must be a finite number of seconds, got {t!r}")
        if not isinstance(kind, str) or not KIND_RE.fullmatch(kind):
            raise ValueError(f"event kind {kind!r} must match {KIND_RE.pattern}")
        if not isinstance(fields, Mapping):
            raise ValueError(f"fields must be a mapping, got {type(fields).__name__}")
        text = _to_json(dict(fields), "event fields", lenient=True)
        with self._write(f"log event {kind!r}") as conn:
            conn.execute(
                "INSERT INTO events (session, t, kind, fields) VALUES (?,?,?,?)",
                (self._session, float(t), kind, text),
            )

    def events(
        self, since: float | None = None, limit: int = 1000, *, kind: str | None = None
    ) -> list[LoggedEvent]:
        """The most recent ``limit`` events with ``t >= since`` (all if None), optionally
        of one ``kind``, oldest first."""
        if isinstance(limit, bool) or not isinstance(limit, int) or limit < 1:
            raise ValueError(f"limit must be a positive integer, got {limit!r}")
        where: list[str] = []
        params: list[Any] = []
        if since is not None:
            where.append("t >= ?")
            params.append(float(since))
        if kind is not None:
            where.append("kind = ?")
            params.append(kind)
        sql = "SELECT id, session, t, kind, fields FROM events"
        if where:
            sql += " WHERE " + " AND ".join(where)
        sql += " ORDER BY t DESC, id DESC LIMIT ?"
        with self._read("read the event log") as conn:
            rows = conn.execute(sql, (*params, limit)).fetchall()
        out = []
        for eid, session, t, k, text in reversed(rows):
            try:
                f = json.loads(text)
            except ValueError:
                f = {"_unreadable": text}
            out.append(LoggedEvent(eid, session, t, k, f if isinstance(f, dict) else {"value": f}))
        return out

    def sessions(
        self, limit: int = 100, *, child: str | None = None
    ) -> list[SessionRecord]:
        """The most recent ``limit`` sessions (of ``child`` only, if given), oldest first."""
        child_col = "child" if self._version >= 2 else "NULL"
        sql = f"SELECT id, started, stopped, info, {child_col} FROM sessions"
        params: list[Any] = []
        if child is not None:
            if self._version < 2:
                return []
            sql += " WHERE child = ?"
            params.append(child)
        sql += " ORDER BY id DESC LIMIT ?"
        with self._read("read the sessions") as conn:
            rows = conn.execute(sql, (*params, int(limit))).fetchall()
        return [_session_record(r) for r in reversed(rows)]

    def session_record(self, session: int) -> SessionRecord | None:
        """One session by id (None if there is none)."""
        child_col = "child" if self._version >= 2 else "NULL"
        with self._read("read a session") as conn:
            row = conn.execute(
                f"SELECT id, started, stopped, info, {child_col} FROM sessions WHERE id = ?",
                (int(session),),
            ).fetchone()
        return _session_record(row) if row is not None else None

    def session_events(self, session: int, *, kind: str | None = None) -> list[LoggedEvent]:
        """Every event of one session (of one ``kind``, if given), in order."""
        sql = "SELECT id, session, t, kind, fields FROM events WHERE session = ?"
        params: list[Any] = [int(session)]
        if kind is not None:
            sql += " AND kind = ?"
            params.append(kind)
        with self._read("read a session's events") as conn:
            rows = conn.execute(sql + " ORDER BY id", params).fetchall()
        return [_logged_event(r) for r in rows]

    def event_counts(self, sessions: Sequence[int]) -> dict[int, dict[str, int]]:
        """For each session id: how many events of each kind it has."""
        out: dict[int, dict[str, int]] = {int(s): {} for s in sessions}
        if not out:
            return out
        marks = ",".join("?" * len(out))
        with self._read("count a session's events") as conn:
            for sid, kind, n in conn.execute(
                f"SELECT session, kind, count(*) FROM events WHERE session IN ({marks}) "
                "GROUP BY session, kind",
                list(out),
            ):
                out[int(sid)][str(kind)] = int(n)
        return out

    # ---------------------------------------------------------------- children

    def _require_child(self, conn: sqlite3.Connection, child: str) -> None:
        if conn.execute("SELECT 1 FROM children WHERE id = ?", (child,)).fetchone() is None:
            raise ChildNotFoundError(
                f"no child profile {child!r} (add it with `naomi children add {child}`)"
            )

    def add_child(
        self,
        child: str,
        *,
        display_name: str | None = None,
        birth_year: int | None = None,
        dominant_arm: str | None = None,
        notes: str | None = None,
    ) -> ChildRecord:
        """Create a child profile. ``child``: the id (:func:`adapters.messages.
        validate_child_id`); the rest optional. Raises ValueError naming a bad field,
        :class:`ChildExistsError` if the id is taken."""
        child = validate_child_id(child)
        display_name = _optional_text(display_name, "display_name", 64)
        notes = _optional_text(notes, "notes", 2000)
        if birth_year is not None and (
            isinstance(birth_year, bool) or not isinstance(birth_year, int)
            or not 1900 <= birth_year <= 2100
        ):
            raise ValueError(f"birth_year must be a year between 1900 and 2100, got {birth_year!r}")
        if dominant_arm not in (None, "left", "right"):
            raise ValueError(f"dominant_arm must be 'left' or 'right', got {dominant_arm!r}")
        created = time.time()
        with self._write(f"add child {child!r}") as conn:
            if conn.execute("SELECT 1 FROM children WHERE id = ?", (child,)).fetchone():
                raise ChildExistsError(f"a child profile {child!r} already exists")
            conn.execute(
                "INSERT INTO children (id, display_name, birth_year, dominant_arm, notes, "
                "created) VALUES (?,?,?,?,?,?)",
                (child, display_name, birth_year, dominant_arm, notes, created),
            )
        return ChildRecord(child, display_name, birth_year,
                           cast("Literal['left', 'right'] | None", dominant_arm), notes, created)

    def child(self, child: str) -> ChildRecord | None:
        """The profile ``child`` (None if there is none)."""
        found = self.children(only=child)
        return found[0] if found else None

    def children(self, *, only: str | None = None) -> list[ChildRecord]:
        """Every child profile (or only ``only``), sorted by id, with session counts."""
        if self._version < 2:
            return []
        sql = (
            "SELECT c.id, c.display_name, c.birth_year, c.dominant_arm, c.notes, c.created, "
            "count(s.id), max(s.started) FROM children c LEFT JOIN sessions s ON s.child = c.id"
        )
        params: list[Any] = []
        if only is not None:
            sql += " WHERE c.id = ?"
            params.append(only)
        sql += " GROUP BY c.id ORDER BY c.id"
        with self._read("list the children") as conn:
            rows = conn.execute(sql, params).fetchall()
        return [
            ChildRecord(r[0], r[1], r[2], r[3], r[4], float(r[5]), int(r[6]),
                        None if r[7] is None else float(r[7]))
            for r in rows
        ]

    def rename_child(self, old: str, new: str) -> None:
        """Give the profile ``old`` the id ``new``: its sessions, adaptations and the
        movements it taught follow (one transaction). Raises
        :class:`ChildNotFoundError` / :class:`ChildExistsError`."""
        old = validate_child_id(old)
        new = validate_child_id(new)
        with self._write(f"rename child {old!r} to {new!r}") as conn:
            self._require_child(conn, old)
            if old == new:
                return
            if conn.execute("SELECT 1 FROM children WHERE id = ?", (new,)).fetchone():
                raise ChildExistsError(f"a child profile {new!r} already exists")
            conn.execute(
                "INSERT INTO children (id, display_name, birth_year, dominant_arm, notes, "
                "created) SELECT ?, display_name, birth_year, dominant_arm, notes, created "
                "FROM children WHERE id = ?",
                (new, old),
            )
            conn.execute("UPDATE sessions SET child = ? WHERE child = ?", (new, old))
            conn.execute("UPDATE adaptations SET child = ? WHERE child = ?", (new, old))
            conn.execute(
                "UPDATE movements SET provenance = json_set(provenance, '$.child', ?) "
                "WHERE json_extract(provenance, '$.child') = ?",
                (new, old),
            )
            conn.execute("DELETE FROM children WHERE id = ?", (old,))

    def child_movements(self, child: str) -> list[str]:
        """The movements taught by ``child`` (their provenance names the child)."""
        with self._read("list a child's movements") as conn:
            return [
                r[0]
                for r in conn.execute(
                    "SELECT name FROM movements WHERE json_extract(provenance, '$.child') = ? "
                    "ORDER BY name",
                    (child,),
                )
            ]

    def child_footprint(self, child: str) -> ChildFootprint:
        """How much the store holds of ``child`` (:class:`ChildNotFoundError` if none)."""
        child = validate_child_id(child)
        with self._read(f"count what is stored of child {child!r}") as conn:
            self._require_child(conn, child)
            return _footprint(conn, child)

    def delete_child(self, child: str) -> ChildFootprint:
        """Delete the profile ``child`` and everything of it, in one transaction: its
        sessions with their events, skeleton and robot recordings, its adaptation data
        and the movements it taught (with their demonstrations). Returns what was
        deleted. Raises :class:`ChildNotFoundError`.

        The deleted content is overwritten in the file (``secure_delete``) and the
        write-ahead log is checkpointed and truncated, so the child's data does not
        linger in free pages (unless another process holds an old snapshot open at
        that moment: then the log is emptied by a later checkpoint)."""
        child = validate_child_id(child)
        conn = self._conn()
        with self._errors("delete a child"):
            previous = int(conn.execute("PRAGMA secure_delete").fetchone()[0])
            conn.execute("PRAGMA secure_delete = ON")
        try:
            gone = self._delete_child_rows(child)
            with self._errors("checkpoint after deleting a child"):
                conn.execute("PRAGMA wal_checkpoint(TRUNCATE)").fetchone()
        finally:
            with self._errors("delete a child"):
                conn.execute(f"PRAGMA secure_delete = {previous}")
        if self._session is not None and self.session_record(self._session) is None:
            self._session = None  # this process's session was the child's
        return gone

    def _delete_child_rows(self, child: str) -> ChildFootprint:
        with self._write(f"delete child {child!r}") as conn:
            self._require_child(conn, child)
            gone = _footprint(conn, child)
            sessions = "SELECT id FROM sessions WHERE child = ?"
            for table in ("events", "skeleton_chunks", "robot_chunks"):
                conn.execute(f"DELETE FROM {table} WHERE session IN ({sessions})", (child,))
            conn.execute("DELETE FROM sessions WHERE child = ?", (child,))
            conn.execute("DELETE FROM adaptations WHERE child = ?", (child,))
            for name in gone.movements:
                _delete_rows(conn, name)
            conn.execute("DELETE FROM children WHERE id = ?", (child,))
        return gone

    # ---------------------------------------------------------------- recordings

    def append_skeleton(
        self,
        session: int,
        times: NDArray[Any],
        src_times: NDArray[Any],
        frames: NDArray[Any],
    ) -> None:
        """Append a chunk of a session's skeleton stream: ``frames`` (n, 15, 3) metres
        (NaN = not tracked; stored as float32), ``times`` (n,) arrival Unix seconds,
        ``src_times`` (n,) the sender's clock. Committed when it returns."""
        t = np.asarray(times, dtype=np.float64)
        src = np.asarray(src_times, dtype=np.float64)
        f = np.asarray(frames, dtype=np.float32)
        n = t.shape[0] if t.ndim == 1 else -1
        if n < 1 or src.shape != (n,) or f.shape != (n, 15, 3):
            raise ValueError(
                f"a skeleton chunk needs times (n,), src_times (n,) and frames (n, 15, 3) "
                f"with n >= 1; got {t.shape}, {src.shape}, {f.shape}"
            )
        if not (np.isfinite(t).all() and np.isfinite(src).all()):
            raise ValueError("skeleton chunk times must be finite")
        with self._write("record the skeleton") as conn:
            conn.execute(
                "INSERT INTO skeleton_chunks (session, t0, t1, n, times, src_times, frames) "
                "VALUES (?,?,?,?,?,?,?)",
                (int(session), float(t[0]), float(t[-1]), n, encode_array(t), encode_array(src),
                 encode_array(f)),
            )

    def skeleton(self, session: int) -> SkeletonStream:
        """A session's recorded skeleton stream, in time order (possibly empty)."""
        if self._version < 2:
            return _empty_skeleton()
        with self._read("read a session's skeleton") as conn:
            rows = conn.execute(
                "SELECT times, src_times, frames FROM skeleton_chunks WHERE session = ? "
                "ORDER BY t0, id",
                (int(session),),
            ).fetchall()
        if not rows:
            return _empty_skeleton()
        try:
            times = np.concatenate([decode_array(r[0], "skeleton times") for r in rows])
            src = np.concatenate([decode_array(r[1], "skeleton src_times") for r in rows])
            frames = np.concatenate([decode_array(r[2], "skeleton frames") for r in rows])
        except ValueError as err:
            raise CorruptStoreError(f"{self.path}: session {session}'s skeleton: {err}") from err
        return SkeletonStream(frames.astype(np.float32), times.astype(np.float64),
                              src.astype(np.float64))

    def append_robot_states(
        self, session: int, names: Sequence[str], times: NDArray[Any], angles: NDArray[Any]
    ) -> None:
        """Append a chunk of a session's robot joint states: ``angles`` (n, len(names))
        radians at ``times`` (n,) Unix seconds. Committed when it returns."""
        cols = check_columns(names, "joint")
        t = np.asarray(times, dtype=np.float64)
        a = np.asarray(angles, dtype=np.float32)
        n = t.shape[0] if t.ndim == 1 else -1
        if n < 1 or a.shape != (n, len(cols)) or not np.isfinite(t).all():
            raise ValueError(
                f"a robot chunk needs finite times (n,) and angles (n, {len(cols)}) with "
                f"n >= 1; got {t.shape} and {a.shape}"
            )
        with self._write("record the robot's joint states") as conn:
            conn.execute(
                "INSERT INTO robot_chunks (session, t0, t1, n, names, times, angles) "
                "VALUES (?,?,?,?,?,?,?)",
                (int(session), float(t[0]), float(t[-1]), n, json.dumps(list(cols)),
                 encode_array(t), encode_array(a)),
            )

    def robot_states(self, session: int) -> RobotStream:
        """A session's recorded robot joint states (the union of the joints every chunk
        carried; NaN where one did not), in time order."""
        if self._version < 2:
            return RobotStream((), np.zeros(0), np.zeros((0, 0), np.float32))
        with self._read("read a session's robot states") as conn:
            rows = conn.execute(
                "SELECT names, times, angles FROM robot_chunks WHERE session = ? "
                "ORDER BY t0, id",
                (int(session),),
            ).fetchall()
        names: list[str] = []
        chunks = []
        try:
            for raw, t_blob, a_blob in rows:
                cols = json.loads(raw)
                for c in cols:
                    if c not in names:
                        names.append(c)
                chunks.append((cols, decode_array(t_blob, "robot times"),
                               decode_array(a_blob, "robot angles")))
        except ValueError as err:
            raise CorruptStoreError(f"{self.path}: session {session}'s robot states: {err}") \
                from err
        index = {n: i for i, n in enumerate(names)}
        total = sum(len(t) for _, t, _ in chunks)
        times = np.zeros(total)
        angles = np.full((total, len(names)), np.nan, dtype=np.float32)
        at = 0
        for cols, t, a in chunks:
            times[at : at + len(t)] = t
            for j, c in enumerate(cols):
                angles[at : at + len(t), index[c]] = a[:, j]
            at += len(t)
        return RobotStream(tuple(names), times, angles)

    # ---------------------------------------------------------------- adaptation data

    def save_adaptation(
        self,
        child: str,
        movement: str,
        frames: NDArray[Any],
        t: float | None = None,
        *,
        times: NDArray[Any] | None = None,
    ) -> int:
        """Keep a window ``frames`` (T, 15, 3) metres that ``child`` confirmed to be
        ``movement`` at ``t`` (Unix seconds; now if None); ``times`` (T,) the frames'
        own seconds, optional. Returns its id; committed when it returns. Raises
        :class:`ChildNotFoundError` for a child without a profile, ``ValueError`` for a
        bad shape or name."""
        child = validate_child_id(child)
        movement = validate_name(movement)
        f = np.asarray(frames, dtype=np.float32)
        if f.ndim != 3 or f.shape[1:] != (15, 3) or f.shape[0] < 1:
            raise ValueError(f"an adaptation needs frames (T, 15, 3) with T >= 1; got {f.shape}")
        if np.isinf(f).any():
            raise ValueError("adaptation frames hold infinite values")
        when = time.time() if t is None else float(t)
        if not math.isfinite(when):
            raise ValueError(f"adaptation time t must be finite, got {t}")
        times_blob: bytes | None = None
        if times is not None:
            ts = np.asarray(times, dtype=np.float64)
            if ts.shape != (f.shape[0],) or not np.isfinite(ts).all():
                raise ValueError(
                    f"adaptation times must be finite with shape ({f.shape[0]},) like the "
                    f"frames; got {ts.shape}"
                )
            times_blob = encode_array(ts)
        with self._write(f"keep an adaptation of {child!r}") as conn:
            self._require_child(conn, child)
            cur = conn.execute(
                "INSERT INTO adaptations (child, movement, t, frames, times) "
                "VALUES (?,?,?,?,?)",
                (child, movement, when, encode_array(f), times_blob),
            )
            return int(cast(int, cur.lastrowid))

    def adaptations(self, child: str) -> list[Adaptation]:
        """Every adaptation window of ``child``, oldest first (empty for a child
        without a profile or any window)."""
        if self._version < 2:
            return []
        with self._read(f"read the adaptations of {child!r}") as conn:
            rows = conn.execute(
                "SELECT id, child, movement, t, frames, times FROM adaptations "
                "WHERE child = ? ORDER BY id",
                (child,),
            ).fetchall()
        try:
            return [
                Adaptation(
                    child=r[1], movement=r[2],
                    frames=decode_array(r[4], "adaptation frames").astype(np.float32),
                    t=float(r[3]),
                    times=None if r[5] is None
                    else decode_array(r[5], "adaptation times").astype(np.float64),
                    id=int(r[0]),
                )
                for r in rows
            ]
        except ValueError as err:
            raise CorruptStoreError(f"{self.path}: adaptations of {child!r}: {err}") from err

    # ---------------------------------------------------------------- integrity

    def integrity_check(self) -> list[str]:
        """Problems found (empty list: the store is sound).

        SQLite's ``PRAGMA integrity_check`` and ``foreign_key_check``, then for every
        movement: valid name, source, space, JSON metadata; every signature array and
        demonstration present, matching its SHA-256, decodable as a numeric ``.npy``
        and of a shape consistent with the columns; no orphan arrays; the event log's
        JSON readable.
        """
        problems: list[str] = []
        try:
            with self._read("check integrity") as conn:
                rows = [r[0] for r in conn.execute("PRAGMA integrity_check")]
                if rows != ["ok"]:
                    problems.extend(f"sqlite: {r}" for r in rows)
                for table, rowid, parent, _ in conn.execute("PRAGMA foreign_key_check"):
                    problems.append(f"{table} row {rowid}: no matching row in {parent}")
                for table in ("signature_arrays", "demos"):
                    for (m,) in conn.execute(
                        f"SELECT DISTINCT movement FROM {table} WHERE movement NOT IN "
                        "(SELECT name FROM movements)"
                    ):
                        problems.append(f"{table}: arrays of {m!r} without a movement")
                movements = conn.execute(
                    "SELECT name, source, space, columns, rate_hz, created, provenance, "
                    "signature_keys, frames, n_demos FROM movements ORDER BY name"
                ).fetchall()
                for row in movements:
                    name = row[0]
                    sig_rows = conn.execute(
                        "SELECT key, npy, sha256 FROM signature_arrays WHERE movement = ?",
                        (name,),
                    ).fetchall()
                    demo_rows = conn.execute(
                        "SELECT idx, npy, sha256 FROM demos WHERE movement = ? ORDER BY idx",
                        (name,),
                    ).fetchall()
                    try:
                        validate_name(name)
                        _build(row, sig_rows, demo_rows)
                    except ValueError as err:
                        problems.append(f"movement {name!r}: {err}")
                bad = conn.execute(
                    "SELECT count(*) FROM events WHERE json_valid(fields) = 0"
                ).fetchone()[0]
                if bad:
                    problems.append(f"events: {bad} entries with unreadable fields")
        except CorruptStoreError as err:
            problems.append(str(err))
        return problems


# --------------------------------------------------------------------------- helpers


def _is_finite_number(x: object) -> bool:
    return (
        not isinstance(x, bool)
        and isinstance(x, int | float | np.floating | np.integer)
        and math.isfinite(float(x))
    )


def _session_record(row: Sequence[Any]) -> SessionRecord:
    sid, started, stopped, info, child = row
    try:
        d = json.loads(info)
    except ValueError:
        d = {"_unreadable": info}
    return SessionRecord(sid, started, stopped, d if isinstance(d, dict) else {}, child)


def _logged_event(row: Sequence[Any]) -> LoggedEvent:
    eid, session, t, k, text = row
    try:
        f = json.loads(text)
    except ValueError:
        f = {"_unreadable": text}
    return LoggedEvent(eid, session, t, k, f if isinstance(f, dict) else {"value": f})


def _empty_skeleton() -> SkeletonStream:
    return SkeletonStream(np.zeros((0, 15, 3), np.float32), np.zeros(0), np.zeros(0))


def _optional_text(value: object, what: str, limit: int) -> str | None:
    if value is None:
        return None
    if not isinstance(value, str):
        raise ValueError(f"{what} must be text, got {type(value).__name__}")
    text = value.strip()
    if len(text) > limit:
        raise ValueError(f"{what} is {len(text)} characters long; at most {limit}")
    return text or None


def _footprint(conn: sqlite3.Connection, child: str) -> ChildFootprint:
    sessions = "SELECT id FROM sessions WHERE child = ?"

    def one(sql: str) -> int:
        return int(conn.execute(sql, (child,)).fetchone()[0] or 0)

    movements = tuple(
        r[0]
        for r in conn.execute(
            "SELECT name FROM movements WHERE json_extract(provenance, '$.child') = ? "
            "ORDER BY name",
            (child,),
        )
    )
    return ChildFootprint(
        sessions=one("SELECT count(*) FROM sessions WHERE child = ?"),
        events=one(f"SELECT count(*) FROM events WHERE session IN ({sessions})"),
        skeleton_frames=one(f"SELECT sum(n) FROM skeleton_chunks WHERE session IN ({sessions})"),
        robot_states=one(f"SELECT sum(n) FROM robot_chunks WHERE session IN ({sessions})"),
        adaptations=one("SELECT count(*) FROM adaptations WHERE child = ?"),
        movements=movements,
    )


def _readonly_copy(arr: NDArray[Any]) -> NDArray[Any]:
    out = np.array(arr, copy=True)
    out.setflags(write=False)
    return out


def _delete_rows(conn: sqlite3.Connection, name: str) -> bool:
    # a writable store has the current schema (upgraded when opened): adaptations exist
    conn.execute("DELETE FROM adaptations WHERE movement = ?", (name,))
    conn.execute("DELETE FROM signature_arrays WHERE movement = ?", (name,))
    conn.execute("DELETE FROM demos WHERE movement = ?", (name,))
    cur = conn.execute("DELETE FROM movements WHERE name = ?", (name,))
    return cur.rowcount > 0


def _build(
    row: Sequence[Any], sig_rows: Sequence[Sequence[Any]], demo_rows: Sequence[Sequence[Any]]
) -> StoredMovement:
    """Rows → a checked StoredMovement; ValueError describing the first problem."""
    name, source, space, columns, rate_hz, created, provenance, sig_keys, frames, n_demos = row
    if source not in SOURCES:
        raise ValueError(f"unknown source {source!r}")
    if space not in SPACES:
        raise ValueError(f"unknown space {space!r}")
    try:
        cols = json.loads(columns)
        prov = json.loads(provenance)
        keys = json.loads(sig_keys)
    except ValueError as err:
        raise ValueError(f"unreadable metadata ({err})") from err
    if not isinstance(cols, list) or not all(isinstance(c, str) for c in cols) or not cols:
        raise ValueError("columns is not a list of names")
    if not isinstance(prov, dict):
        raise ValueError("provenance is not a JSON object")
    decoded: dict[str, NDArray[Any]] = {}
    for key, blob, digest in sig_rows:
        if _sha256(bytes(blob)) != digest:
            raise ValueError(f"signature[{key!r}] does not match its checksum")
        decoded[key] = decode_array(blob, f"signature[{key!r}]")
    if not isinstance(keys, list) or not all(isinstance(k, str) for k in keys):
        raise ValueError("signature_keys is not a list of names")
    # In the order the caller gave them.
    sig = {k: decoded[k] for k in keys if k in decoded}
    if sorted(keys) != sorted(decoded):
        missing = sorted(set(keys) - set(decoded))
        raise ValueError(
            f"signature arrays missing: {missing}" if missing else "extra signature arrays"
        )
    t_len = check_signature(sig, len(cols))
    if t_len != frames:
        raise ValueError(f"signature has {t_len} frames, metadata says {frames}")
    if [r[0] for r in demo_rows] != list(range(n_demos)):
        found = [r[0] for r in demo_rows]
        raise ValueError(f"expected demonstrations 0..{n_demos - 1}, found {found}")
    demos = []
    for idx, blob, digest in demo_rows:
        if _sha256(bytes(blob)) != digest:
            raise ValueError(f"demos[{idx}] does not match its checksum")
        demos.append(check_demo(decode_array(blob, f"demos[{idx}]"), len(cols), f"demos[{idx}]"))
    return StoredMovement(
        name=name, source=source, space=space, columns=tuple(cols), rate_hz=float(rate_hz),
        created=float(created), provenance=prov, signature=sig, demos=demos,
    )


# --------------------------------------------------------------------------- exchange file

#: ``format`` value of an exchange file's manifest.
FILE_FORMAT: Final[str] = "naomi-movement"
FILE_VERSION: Final[int] = 1
#: Largest exchange file member or total accepted on import (bytes, uncompressed).
MAX_FILE_BYTES: Final[int] = 1024 * 1024 * 1024


def write_movement_file(movement: StoredMovement, path: str | Path) -> Path:
    """Write ``movement`` as an exchange file (atomically: a temporary file renamed).

    The format is a ZIP archive (deflate) holding::

        manifest.json          {"format": "naomi-movement", "version": 1, "name",
                                "source", "space", "columns", "rate_hz", "created",
                                "provenance", "signature": {key: member},
                                "demos": [member, ...], "sha256": {member: hex}}
        signature/<key>.npy    one .npy per signature array (numpy format, no pickle)
        demos/<i>.npy          one .npy per demonstration (T_i, D)

    ``.npy`` members keep the dtype, the shape and the bits exactly (NaN included),
    and any tool can read them (``numpy.load(zipfile.ZipFile(f).open(m))``; the
    archive is also a valid ``.npz`` for the array members).
    """
    out = Path(path)
    manifest: dict[str, Any] = {
        "format": FILE_FORMAT,
        "version": FILE_VERSION,
        "name": movement.name,
        "source": movement.source,
        "space": movement.space,
        "columns": list(movement.columns),
        "rate_hz": movement.rate_hz,
        "created": movement.created,
        "provenance": movement.provenance,
        "signature": {},
        "demos": [],
        "sha256": {},
    }
    members: dict[str, bytes] = {}
    for key, arr in movement.signature.items():
        member = f"signature/{key}.npy"
        members[member] = encode_array(arr)
        manifest["signature"][key] = member
    for i, demo in enumerate(movement.demos):
        member = f"demos/{i:03d}.npy"
        members[member] = encode_array(demo)
        manifest["demos"].append(member)
    manifest["sha256"] = {m: _sha256(b) for m, b in members.items()}
    tmp = out.with_name(f".{out.name}.{os.getpid()}.tmp")
    try:
        with zipfile.ZipFile(tmp, "w", compression=zipfile.ZIP_DEFLATED) as zf:
            zf.writestr("manifest.json", json.dumps(manifest, indent=2, ensure_ascii=False))
            for member, data in members.items():
                zf.writestr(member, data)
        os.replace(tmp, out)
    except OSError as err:
        tmp.unlink(missing_ok=True)
        raise StoreError(f"{out}: cannot write the movement file ({err.strerror or err})") from err
    return out


def read_movement_file(path: str | Path) -> StoredMovement:
    """Read and validate an exchange file (see :func:`write_movement_file`): the
    movement it holds, its arrays read-only as those of :meth:`Store.movement`.

    Raises ValueError with ``<file>: <what is wrong>`` for anything that is not a valid
    exchange file: not a ZIP, no or bad manifest, wrong format/version, missing or
    unexpected members, checksum mismatch, non-``.npy`` or non-numeric arrays, shapes
    that do not fit the columns, an invalid name. Nothing is extracted to disk.
    """
    p = Path(path)

    def bad(msg: str) -> ValueError:
        return ValueError(f"{p}: not a valid naomi movement file: {msg}")

    try:
        zf = zipfile.ZipFile(p)
    except FileNotFoundError:
        raise ValueError(f"{p}: no such file") from None
    except (zipfile.BadZipFile, OSError) as err:
        raise bad(f"not a ZIP archive ({err})") from None
    with zf:
        infos = {i.filename: i for i in zf.infolist()}
        total = sum(i.file_size for i in infos.values())
        if total > MAX_FILE_BYTES:
            raise bad(f"{total} bytes uncompressed; at most {MAX_FILE_BYTES} accepted")

        def read(member: str) -> bytes:
            if member not in infos:
                raise bad(f"member {member!r} is missing")
            try:
                return zf.read(member)
            except (zipfile.BadZipFile, OSError, ValueError, EOFError) as err:
                raise bad(f"member {member!r} is damaged ({err})") from None

        if not infos:
            raise bad("the archive is empty (expected manifest.json and .npy members, as "
                      "`naomi movements export` writes them)")
        if "manifest.json" not in infos:
            raise bad(f"member 'manifest.json' is missing (the archive holds "
                      f"{', '.join(sorted(infos)[:5])}{', …' if len(infos) > 5 else ''})")
        raw = read("manifest.json")
        try:
            manifest = json.loads(raw.decode("utf-8"))
        except (ValueError, UnicodeDecodeError) as err:
            raise bad(f"manifest.json is not JSON ({err})") from None
        if not isinstance(manifest, dict):
            raise bad("manifest.json is not a JSON object")
        if manifest.get("format") != FILE_FORMAT:
            raise bad(f"manifest format must be {FILE_FORMAT!r}, got {manifest.get('format')!r}")
        version = manifest.get("version")
        if version != FILE_VERSION:
            raise bad(
                f"format version {version!r} is not supported (this naomi reads version "
                f"{FILE_VERSION}; a newer naomi wrote it?)"
            )
        expected: dict[str, type | tuple[type, ...]] = {
            "name": str, "source": str, "space": str, "columns": list, "rate_hz": (int, float),
            "created": (int, float), "provenance": dict, "signature": dict, "demos": list,
            "sha256": dict,
        }
        for key, typ in expected.items():
            if key not in manifest:
                raise bad(f"manifest lacks {key!r}")
            if isinstance(manifest[key], bool) or not isinstance(manifest[key], typ):
                raise bad(f"manifest {key!r} has the wrong type ({type(manifest[key]).__name__})")
        sums: dict[str, Any] = manifest["sha256"]
        listed: list[str] = ["manifest.json"]

        def load(member: object, what: str) -> NDArray[Any]:
            if not isinstance(member, str):
                raise bad(f"{what}: member name must be a string")
            listed.append(member)
            data = read(member)
            if sums.get(member) != _sha256(data):
                raise bad(f"{what} ({member}) does not match its checksum")
            try:
                return decode_array(data, what)
            except ValueError as err:
                raise bad(str(err)) from None

        signature = {}
        for key, member in manifest["signature"].items():
            if not isinstance(key, str) or not KEY_RE.fullmatch(key):
                raise bad(f"signature key {key!r} must match {KEY_RE.pattern}")
            signature[key] = load(member, f"signature[{key!r}]")
        demos = [load(m, f"demos[{i}]") for i, m in enumerate(manifest["demos"])]
        extra = sorted(set(infos) - set(listed))
        if extra:
            raise bad(f"unexpected members {extra}")
        try:
            name = validate_name(manifest["name"])
            source, space = manifest["source"], manifest["space"]
            if source not in SOURCES:
                raise ValueError(f"source must be one of {list(SOURCES)}, got {source!r}")
            if space not in SPACES:
                raise ValueError(f"space must be one of {list(SPACES)}, got {space!r}")
            cols = check_columns(manifest["columns"], manifest["space"])
            rate = float(manifest["rate_hz"])
            if not math.isfinite(rate) or rate <= 0:
                raise ValueError(f"rate_hz must be positive, got {rate}")
            check_signature(signature, len(cols))
            for i, d in enumerate(demos):
                check_demo(d, len(cols), f"demos[{i}]")
        except ValueError as err:
            raise bad(str(err)) from None
        for arr in (*signature.values(), *demos):
            arr.flags.writeable = False  # decoded afresh: no other owner to copy from
        return StoredMovement(
            name=name, source=source, space=space, columns=cols, rate_hz=rate,
            created=float(manifest["created"]), provenance=manifest["provenance"],
            signature=signature, demos=demos,
        )
