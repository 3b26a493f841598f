"""The store: round trip, validation, event log, schema/corruption errors, concurrency."""

from __future__ import annotations

import inspect
import json
import os
import sqlite3
import subprocess
import sys
import textwrap
import threading
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from numpy.typing import NDArray

from app.store import (
    APPLICATION_ID,
    SCHEMA_VERSION,
    CorruptStoreError,
    MovementExistsError,
    MovementNotFoundError,
    SchemaTooNewError,
    Store,
    StoredMovement,
    StoreError,
    StoreNotFoundError,
    read_movement_file,
    write_movement_file,
)
from fsm.commands import normalise_name, validate_name

REPO = Path(__file__).resolve().parent.parent
COLS = [f"c{i}" for i in range(6)]


def signature(t_len: int = 20, d: int = 6, seed: int = 0) -> dict[str, NDArray[Any]]:
    rng = np.random.default_rng(seed)
    return {
        "trajectory": rng.normal(size=(t_len, d)),
        "variance": rng.random((t_len, d)),
        "times": np.arange(t_len) / 30.0,
        "basis": rng.normal(size=(2, d)).astype(np.float32),
        "n_components": np.asarray(2, np.int64),
    }


def demos(n: int = 3, d: int = 6, seed: int = 0) -> list[NDArray[Any]]:
    rng = np.random.default_rng(seed + 100)
    return [rng.normal(size=(15 + 3 * i, d)) for i in range(n)]


@pytest.fixture
def store(tmp_path: Path) -> Iterator[Store]:
    s = Store(tmp_path / "naomi.db")
    s.setup()
    yield s
    s.close()


def save(store: Store, name: str = "wave", seed: int = 0, **kw: Any) -> Any:
    args: dict[str, Any] = {
        "source": "kinect", "space": "body", "columns": COLS, "rate_hz": 30.0,
        "signature": signature(seed=seed), "demos": demos(seed=seed),
    }
    args.update(kw)
    return store.save_movement(name, **args)


def assert_same_arrays(a: NDArray[Any], b: NDArray[Any]) -> None:
    assert a.dtype == b.dtype
    assert a.shape == b.shape
    assert a.tobytes() == b.tobytes()  # bit-exact, NaN included


# --------------------------------------------------------------------------- round trip


def test_round_trip_is_bit_exact_with_metadata(tmp_path: Path) -> None:
    sig = signature()
    sig["big_endian"] = np.arange(5, dtype=">f8")
    sig["fortran"] = np.asfortranarray(np.arange(12.0).reshape(3, 4))
    sig["mask"] = np.array([True, False, True])
    sig["counts"] = np.array([1, 2, 3], dtype=np.uint16)
    ds = demos()
    ds[0][3, 2] = np.nan  # a missing joint
    prov = {"user": "child_07", "session": 3, "confidence": np.float32(0.5), "tags": ("a", "b")}
    s = Store(tmp_path / "s.db")
    s.setup()
    saved = s.save_movement(
        "wave", source="kinect", space="body", columns=COLS, rate_hz=30,
        signature=sig, demos=ds, provenance=prov,
    )
    s.close()

    s2 = Store(tmp_path / "s.db")
    s2.setup()
    got = s2.get("wave")
    s2.close()
    assert got is not None
    assert (got.name, got.source, got.space, got.columns, got.rate_hz) == (
        "wave", "kinect", "body", tuple(COLS), 30.0
    )
    assert got.created == pytest.approx(saved.created)
    assert got.provenance == {
        "user": "child_07", "session": 3, "confidence": 0.5, "tags": ["a", "b"]
    }
    assert list(got.signature) == list(sig)  # order kept
    for key, arr in sig.items():
        assert_same_arrays(got.signature[key], arr)
    assert len(got.demos) == len(ds)
    for a, b in zip(got.demos, ds, strict=True):
        assert_same_arrays(a, b)
    assert got.frames == 20
    assert got.duration == pytest.approx(19 / 30)


def test_returned_arrays_are_read_only_copies(store: Store) -> None:
    sig = signature()
    ds = demos()
    saved = save(store, signature=sig, demos=ds)
    sig["trajectory"][:] = 0.0  # the caller reuses its buffers
    ds[0][:] = 0.0
    got = store.get("wave")
    assert got is not None
    assert np.any(got.signature["trajectory"] != 0.0)
    assert np.any(got.demos[0] != 0.0)
    assert np.any(saved.signature["trajectory"] != 0.0)
    with pytest.raises(ValueError, match="read-only"):
        got.signature["trajectory"][0, 0] = 1.0
    with pytest.raises(ValueError, match="read-only"):
        saved.demos[0][0, 0] = 1.0


def test_real_signature_round_trip(store: Store) -> None:
    gen = pytest.importorskip("models.generalize")
    t = np.linspace(0, 2 * np.pi, 60)
    base = np.stack([np.sin(t), np.cos(t), 0.5 * np.sin(2 * t)], axis=1)
    rng = np.random.default_rng(1)
    ds = [base + 0.01 * rng.normal(size=base.shape) for _ in range(3)]
    sig = gen.generalize(ds, rate_hz=30.0)
    store.save_movement(
        "circle", source="kinect", space="body", columns=["x", "y", "z"], rate_hz=30.0,
        signature=sig.to_arrays(), demos=ds,
    )
    got = store.get("circle")
    assert got is not None
    back = gen.Signature.from_arrays(got.signature)
    for key, arr in sig.to_arrays().items():
        assert_same_arrays(back.to_arrays()[key], arr)


def test_names_delete_and_replace(store: Store) -> None:
    save(store, "wave")
    save(store, "clap")
    assert store.names() == ["clap", "wave"]
    assert [s.name for s in store.summaries()] == ["clap", "wave"]
    assert store.summaries()[1].n_demos == 3
    with pytest.raises(MovementExistsError, match="wave"):
        save(store, "wave", seed=5)
    old = store.get("wave")
    assert old is not None
    assert_same_arrays(old.signature["trajectory"], signature(seed=0)["trajectory"])

    save(store, "wave", seed=5, demos=demos(1, seed=5), replace=True)
    new = store.get("wave")
    assert new is not None
    assert len(new.demos) == 1  # nothing left of the old version
    assert_same_arrays(new.signature["trajectory"], signature(seed=5)["trajectory"])

    assert store.delete("wave") is True
    assert store.delete("wave") is False
    assert store.get("wave") is None
    assert store.names() == ["clap"]
    assert store.integrity_check() == []


def test_rename(store: Store) -> None:
    saved = save(store, "movement_1", provenance={"user": "u"})
    save(store, "clap", seed=3)
    store.rename("movement_1", "big_wave")
    assert store.names() == ["big_wave", "clap"]
    got = store.get("big_wave")
    assert got is not None
    assert got.created == saved.created
    assert got.provenance == {"user": "u", "renamed_from": "movement_1"}
    for key, arr in saved.signature.items():
        assert_same_arrays(got.signature[key], arr)
    assert [d.tobytes() for d in got.demos] == [d.tobytes() for d in saved.demos]
    with pytest.raises(MovementExistsError, match="clap"):
        store.rename("big_wave", "clap")
    with pytest.raises(MovementNotFoundError, match="nothing"):
        store.rename("nothing", "other")
    with pytest.raises(ValueError, match="movement name"):
        store.rename("big_wave", "Big Wave")
    store.rename("big_wave", "clap", replace=True)
    assert store.names() == ["clap"]
    clap = store.get("clap")
    assert clap is not None
    assert_same_arrays(clap.signature["trajectory"], saved.signature["trajectory"])
    assert store.integrity_check() == []


def test_movement_without_demos(store: Store) -> None:
    save(store, "builtin_wave", source="builtin", demos=[])
    got = store.get("builtin_wave")
    assert got is not None
    assert got.demos == []
    assert store.integrity_check() == []


def test_joint_space_columns_must_be_nao_joints(store: Store) -> None:
    cols = ["LShoulderPitch", "LShoulderRoll", "LElbowYaw", "LElbowRoll", "LHand", "RHand"]
    save(store, "touch", source="kinesthetic", space="joint", columns=cols)
    with pytest.raises(ValueError, match=r"NAO joint names.*LeftElbow"):
        save(store, "bad", source="kinesthetic", space="joint", columns=[*cols[:5], "LeftElbow"])
    assert store.names() == ["touch"]


# --------------------------------------------------------------------------- names


BAD_NAMES = [
    ("", "empty"),
    ("../etc/passwd", "contains '.'"),
    ("a/b", "contains '/'"),
    ("a\\b", "contains"),
    (".hidden", "contains '.'"),
    ("Wave", "contains 'W'"),
    ("big wave", "contains ' '"),
    ("olá mundo", "contains ' '"),
    ("Avião", "contains 'A'"),
    ("wave\x00", "contains"),
    ("💃", "contains"),
    ("wave'; DROP TABLE movements; --", "contains"),
    ("_wave", "start with a letter or a digit"),
    ("a" * 49, "49 characters"),
]


@pytest.mark.parametrize(("name", "why"), BAD_NAMES)
def test_bad_names_are_rejected_with_a_reason(store: Store, name: str, why: str) -> None:
    with pytest.raises(ValueError, match="movement name") as err:
        save(store, name)
    assert why in str(err.value)
    with pytest.raises(ValueError, match="movement name"):
        store.get(name)
    with pytest.raises(ValueError, match="movement name"):
        store.delete(name)
    assert store.names() == []


@pytest.mark.parametrize(
    "name", ["a", "0", "wave_2", "a" * 48, "9_lives", "avião", "onda_grande", "coração"]
)
def test_good_names(store: Store, name: str) -> None:
    assert validate_name(name) == name
    save(store, name)
    assert store.names() == [name]


@pytest.mark.parametrize(
    ("text", "name"),
    [
        ("Big Wave", "big_wave"),
        ("  Olá   Mundo ", "olá_mundo"),
        ("bye-bye", "bye_bye"),
        ("Coração", "coração"),
        ("ACENAR", "acenar"),
        ("wave_2", "wave_2"),
    ],
)
def test_free_text_becomes_a_name_the_store_takes(store: Store, text: str, name: str) -> None:
    """One name rule: what the grammar makes of a spoken name is a valid stored name."""
    assert normalise_name(text) == name
    save(store, name)
    assert store.names() == [name]
    assert store.get(name) is not None


@pytest.mark.parametrize("text", ["", "   ", "💃", "x" * 49, "-_-"])
def test_free_text_without_a_name_is_rejected(text: str) -> None:
    with pytest.raises(ValueError, match="name"):
        normalise_name(text)


# --------------------------------------------------------------------------- arguments


def _bad_sig(**changes: Any) -> dict[str, Any]:
    sig: dict[str, Any] = signature()
    sig.update(changes)
    return sig


BAD_ARGS: list[tuple[dict[str, Any], str]] = [
    ({"source": "webcam"}, "source must be one of"),
    ({"space": "latent"}, "space must be one of"),
    ({"columns": "abcdef"}, "not a string"),
    ({"columns": []}, "at least one column"),
    ({"columns": ["a", "a", "b", "c", "d", "e"]}, "unique"),
    ({"rate_hz": 0.0}, "rate_hz"),
    ({"rate_hz": float("nan")}, "rate_hz"),
    ({"rate_hz": True}, "rate_hz"),
    ({"signature": {}}, "non-empty mapping"),
    ({"signature": _bad_sig(extra=np.array([object()], dtype=object))}, "numeric dtype"),
    ({"signature": _bad_sig(label=np.array(["wave"]))}, "numeric dtype"),
    ({"signature": _bad_sig(extra=[1.0, 2.0])}, "numpy array"),
    ({"signature": _bad_sig(**{"../x": np.zeros(2)})}, "signature key"),
    ({"signature": {"trajectory": np.zeros((3, 6)), "times": np.arange(3.0)}}, "lacks"),
    ({"signature": _bad_sig(trajectory=np.zeros((20, 5)))}, r"shape \(T, 6\)"),
    ({"signature": _bad_sig(variance=np.zeros((19, 6)))}, "variance"),
    ({"signature": _bad_sig(times=np.zeros(20))}, "strictly increasing"),
    ({"signature": _bad_sig(times=np.arange(21.0))}, "times"),
    ({"signature": _bad_sig(trajectory=np.full((20, 6), np.nan))}, "NaN or infinite"),
    ({"demos": [np.zeros((10, 5))]}, r"demos\[0\] must have shape \(T, 6\)"),
    ({"demos": [np.zeros((10, 6)), np.zeros((0, 6))]}, r"demos\[1\]"),
    ({"demos": [np.full((10, 6), np.inf)]}, "infinite"),
    ({"demos": np.zeros((2, 10, 6))}, "sequence"),
    ({"provenance": {"x": float("nan")}}, "non-finite"),
    ({"provenance": {"x": object()}}, "cannot be stored as JSON"),
    ({"provenance": ["not", "a", "mapping"]}, "mapping"),
]


@pytest.mark.parametrize(("changes", "match"), BAD_ARGS)
def test_bad_arguments_store_nothing(store: Store, changes: dict[str, Any], match: str) -> None:
    with pytest.raises(ValueError, match=match):
        save(store, "wave", **changes)
    assert store.names() == []
    assert store.integrity_check() == []


# --------------------------------------------------------------------------- event log


def test_event_log_and_sessions(store: Store) -> None:
    sid = store.begin_session({"robot_id": "nao", "version": "0.1"}, t=100.0)
    store.log_event(101.0, "recognized", {"movement": "wave", "confidence": np.float64(0.9)})
    store.log_event(102.0, "unknown", {"best": "clap", "confidence": float("nan")})
    store.log_event(103.0, "error", {"reason": ValueError("boom"), "values": np.arange(3)})
    events = store.events()
    assert [e.kind for e in events] == ["recognized", "unknown", "error"]
    assert all(e.session == sid for e in events)
    assert events[0].fields == {"movement": "wave", "confidence": 0.9}
    assert events[1].fields["confidence"] is None  # NaN is not JSON: logged as null
    assert events[2].fields == {"reason": "boom", "values": [0, 1, 2]}
    assert [e.kind for e in store.events(since=102.0)] == ["unknown", "error"]
    assert [e.kind for e in store.events(limit=2)] == ["unknown", "error"]  # the latest two
    assert [e.kind for e in store.events(kind="error")] == ["error"]
    with pytest.raises(ValueError, match="event kind"):
        store.log_event(104.0, "", {})
    with pytest.raises(ValueError, match="finite"):
        store.log_event(float("inf"), "x", {})
    with pytest.raises(ValueError, match="limit"):
        store.events(limit=0)
    path = store.path
    store.close()  # ends the session
    s2 = Store(path)
    s2.setup()
    [session] = s2.sessions()
    assert session.id == sid
    assert session.started == 100.0
    assert session.stopped is not None
    assert session.info == {"robot_id": "nao", "version": "0.1"}
    assert len(s2.events()) == 3
    s2.close()


# --------------------------------------------------------------------------- open errors


def test_readonly_store_never_creates_or_writes(tmp_path: Path) -> None:
    path = tmp_path / "sub" / "none.db"
    with pytest.raises(StoreNotFoundError, match="no movement store"):
        Store(path, readonly=True).setup()
    assert not path.exists()
    assert not path.parent.exists()

    w = Store(path)
    w.setup()
    save(w, "wave")
    r = Store(path, readonly=True)
    r.setup()
    assert r.names() == ["wave"]  # reads while the writer is open
    with pytest.raises(StoreError, match="read-only"):
        r.delete("wave")
    with pytest.raises(StoreError, match="read-only"):
        save(r, "clap")
    r.close()
    w.close()


def test_newer_schema_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "s.db"
    Store(path).setup()
    with sqlite3.connect(path) as conn:
        conn.execute(f"PRAGMA user_version = {SCHEMA_VERSION + 1}")
    with pytest.raises(SchemaTooNewError, match="newer naomi"):
        Store(path).setup()
    with pytest.raises(SchemaTooNewError, match=f"schema version {SCHEMA_VERSION + 1}"):
        Store(path, readonly=True).setup()


def test_other_sqlite_file_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "other.db"
    with sqlite3.connect(path) as conn:
        conn.execute("CREATE TABLE t (x)")
    with pytest.raises(CorruptStoreError, match="another program"):
        Store(path).setup()
    with sqlite3.connect(path) as conn:
        assert conn.execute("PRAGMA application_id").fetchone()[0] != APPLICATION_ID
        assert [r[0] for r in conn.execute("SELECT name FROM sqlite_master")] == ["t"]


@pytest.mark.parametrize("content", [b"", b"hello, I am not a database" * 300, os.urandom(8192)])
def test_garbage_file_gives_a_clear_error(tmp_path: Path, content: bytes) -> None:
    path = tmp_path / "bad.db"
    path.write_bytes(content)
    if not content:  # an empty file is a new, empty database: created, not refused
        with pytest.raises(StoreNotFoundError, match="empty file"):
            Store(path, readonly=True).setup()
        with Store(path) as s:
            assert s.names() == []
        with Store(path, readonly=True) as r:
            assert r.integrity_check() == []
        return
    with pytest.raises(CorruptStoreError, match=r"bad\.db.*damaged or not a naomi store"):
        Store(path).setup()
    assert path.read_bytes() == content  # left untouched


def test_damaged_array_is_detected(tmp_path: Path) -> None:
    path = tmp_path / "s.db"
    s = Store(path)
    s.setup()
    marker = np.full((40, 6), 1234.5678)
    save(s, "clap")
    save(s, "wave", demos=[marker])
    s.close()  # checkpoints the WAL into the main file
    raw = bytearray(path.read_bytes())
    at = raw.find(marker.tobytes()[:64])
    assert at > 0
    raw[at + 10] ^= 0xFF  # one flipped byte inside wave's demonstration
    path.write_bytes(bytes(raw))

    s = Store(path)
    s.setup()
    damaged = r"movement 'wave' is damaged: demos\[0\].*checksum"
    with pytest.raises(CorruptStoreError, match=damaged):
        s.get("wave")
    assert s.get("clap") is not None  # the rest is still readable
    problems = s.integrity_check()
    assert len(problems) == 1
    assert "wave" in problems[0]
    assert "checksum" in problems[0]
    s.close()


def test_truncated_file_is_reported(tmp_path: Path) -> None:
    path = tmp_path / "s.db"
    s = Store(path)
    s.setup()
    for i in range(4):
        save(s, f"m{i}", demos=[*demos(3, seed=i), np.ones((2000, 6))])
    s.close()
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    s = Store(path)
    try:
        s.setup()
    except CorruptStoreError:
        return  # refused at open: fine, clear error
    problems = s.integrity_check()
    assert problems, "a file cut in half must not pass the integrity check"
    s.close()


def test_closed_store_is_an_error(tmp_path: Path) -> None:
    s = Store(tmp_path / "s.db")
    with pytest.raises(StoreError, match="setup"):
        s.names()
    s.setup()
    s.close()
    with pytest.raises(StoreError, match="not open"):
        s.names()


# --------------------------------------------------------------------------- exchange file


def test_exchange_file_round_trip(store: Store, tmp_path: Path) -> None:
    ds = demos()
    ds[1][0, 0] = np.nan
    saved = save(store, "wave", demos=ds, provenance={"user": "u1"})
    out = write_movement_file(saved, tmp_path / "wave.zip")
    back = read_movement_file(out)
    assert (back.name, back.source, back.space, back.columns, back.rate_hz) == (
        "wave", "kinect", "body", tuple(COLS), 30.0
    )
    assert back.provenance == {"user": "u1"}
    for key, arr in saved.signature.items():
        assert_same_arrays(back.signature[key], arr)
    for a, b in zip(back.demos, ds, strict=True):
        assert_same_arrays(a, b)
    # The file holds a StoredMovement, read-only like one read from the store.
    assert isinstance(back, StoredMovement)
    assert not any(a.flags.writeable for a in (*back.signature.values(), *back.demos))
    # Readable by plain numpy, without naomi.
    with np.load(out, allow_pickle=False) as npz:
        assert_same_arrays(npz["signature/trajectory.npy"], saved.signature["trajectory"])


# --------------------------------------------------------------------------- concurrency


def _version_of(m: Any) -> int:
    """Every array of a movement written by _write_version encodes the same version."""
    versions = {int(m.provenance["version"])}
    versions |= {int(v) for v in np.unique(m.signature["trajectory"])}
    for d in m.demos:
        versions |= {int(v) for v in np.unique(d)}
    versions.add(len(m.demos) - 1)
    assert len(versions) == 1, f"a read mixed versions {sorted(versions)}"
    return versions.pop()


def _write_version(store: Store, name: str, k: int) -> None:
    sig = {
        "trajectory": np.full((50, 6), float(k)),
        "variance": np.ones((50, 6)),
        "times": np.arange(50) / 30.0,
    }
    ds = [np.full((200 + i, 6), float(k)) for i in range(k % 5 + 1)]
    store.save_movement(
        name, source="kinect", space="body", columns=COLS, rate_hz=30.0, signature=sig,
        demos=ds, provenance={"version": k % 5}, replace=True,
    )


def test_concurrent_reads_in_threads_see_whole_movements(store: Store) -> None:
    """Readers in other threads never see a half-written or half-replaced movement."""

    # versions are k % 5, each encoded in the values, the demo count and provenance
    def write() -> None:
        for k in range(150):
            _write_version(store, "hot", k % 5)
            if k % 10 == 0:
                _write_version(store, f"new_{k}", k % 5)

    stop = threading.Event()
    seen: list[set[int]] = []
    errors: list[BaseException] = []

    def read() -> None:
        versions: set[int] = set()
        try:
            while not stop.is_set():
                for name in ["hot", *store.names()[:2]]:
                    m = store.get(name)
                    assert m is not None, f"{name} listed but not readable"
                    versions.add(_version_of(m))
        except BaseException as err:
            errors.append(err)
        seen.append(versions)

    _write_version(store, "hot", 0)
    readers = [threading.Thread(target=read) for _ in range(3)]
    for t in readers:
        t.start()
    try:
        write()
    finally:
        stop.set()
        for t in readers:
            t.join(timeout=60)
    assert not errors, errors[0]
    assert len(seen) == 3
    assert all(len(v) >= 2 for v in seen), seen  # they did read during the writes
    assert store.integrity_check() == []


def _reap(proc: subprocess.Popen[str]) -> None:
    """Kill ``proc`` if it still runs and close its pipes."""
    if proc.poll() is None:
        proc.kill()
    proc.communicate(timeout=60)


_READER = textwrap.dedent(
    """
    import json, select, sys
    from typing import Any
    import numpy as np
    from app.store import Store
    VERSION_OF
    s = Store(sys.argv[1], readonly=True)
    s.setup()
    print("ready", flush=True)
    reads, versions, errors = 0, set(), []
    while not select.select([sys.stdin], [], [], 0)[0]:
        try:
            for name in s.names():
                m = s.get(name)
                assert m is not None, name + " listed but not readable"
                versions.add(_version_of(m))
                reads += 1
        except Exception as err:
            errors.append(repr(err))
            break
    s.close()
    print(json.dumps({"reads": reads, "versions": sorted(versions), "errors": errors}))
    """
)


def test_concurrent_reads_from_another_process(store: Store) -> None:
    _write_version(store, "hot", 0)
    reader = _READER.replace("VERSION_OF", inspect.getsource(_version_of))
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    proc = subprocess.Popen(
        [sys.executable, "-c", reader, str(store.path)],
        stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        env=env, cwd=REPO,
    )
    try:
        assert proc.stdout is not None
        assert proc.stdin is not None
        assert proc.stdout.readline().strip() == "ready", proc.stderr.read() if proc.stderr else ""
        for k in range(1, 40):
            _write_version(store, "hot", k % 5)
            _write_version(store, f"n{k}", k % 5)
        proc.stdin.write("stop\n")
        proc.stdin.flush()
        out, err = proc.communicate(timeout=60)
    finally:
        _reap(proc)
    assert proc.returncode == 0, err
    result = json.loads(out.strip().splitlines()[-1])
    assert result["errors"] == []
    assert result["reads"] > 0
    assert len(result["versions"]) >= 2  # it read while this process wrote


_WRITER = textwrap.dedent(
    """
    import sys
    import numpy as np
    from app.store import Store
    s = Store(sys.argv[1])
    s.setup()
    print("ready", flush=True)
    sys.stdin.readline()
    cols = [f"c{i}" for i in range(6)]
    for i in range(25):
        sig = {"trajectory": np.zeros((30, 6)), "variance": np.zeros((30, 6)),
               "times": np.arange(30) / 30.0}
        s.save_movement(f"child_{i}", source="kinect", space="body", columns=cols,
                        rate_hz=30.0, signature=sig, demos=[np.ones((500, 6))] * 3)
        s.log_event(float(i), "saved", {"i": i})
    s.close()
    """
)


def test_two_processes_write_at_once(store: Store) -> None:
    """A second writer (the CLI importing while the daemon learns) waits its turn."""
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    proc = subprocess.Popen(
        [sys.executable, "-c", _WRITER, str(store.path)],
        stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        env=env, cwd=REPO,
    )
    try:
        assert proc.stdout is not None
        assert proc.stdin is not None
        assert proc.stdout.readline().strip() == "ready"
        proc.stdin.write("go\n")
        proc.stdin.flush()
        for i in range(25):
            _write_version(store, f"parent_{i}", i % 5)
            store.log_event(float(i), "saved", {"i": i})
        _, err = proc.communicate(timeout=60)
    finally:
        _reap(proc)
    assert proc.returncode == 0, err
    names = store.names()
    assert sorted(n for n in names if n.startswith("child_")) == sorted(
        f"child_{i}" for i in range(25)
    )
    assert sorted(n for n in names if n.startswith("parent_")) == sorted(
        f"parent_{i}" for i in range(25)
    )
    assert len(store.events(limit=100)) == 50
    assert store.integrity_check() == []
