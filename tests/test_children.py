"""Child profiles and what belongs to them in the store: created, listed, renamed,
kept across a restart, upgraded from a version-1 file, and deleted with everything of
the child — sessions, events, recordings, adaptation data, the movements they taught."""

from __future__ import annotations

import sqlite3
from pathlib import Path

import numpy as np
import pytest

from app.store import (
    SCHEMA_VERSION,
    ChildExistsError,
    ChildNotFoundError,
    Store,
)

COLS = [f"c{i}" for i in range(45)]


def _movement(store: Store, name: str, child: str | None) -> None:
    sig = {"trajectory": np.zeros((5, 45)), "variance": np.ones((5, 45)),
           "times": np.arange(5) / 30.0}
    store.save_movement(name, source="kinect", space="body", columns=COLS, rate_hz=30.0,
                        signature=sig, demos=[np.zeros((7, 45))],
                        provenance={"demos": 1, **({"child": child} if child else {})})


def _session_with_everything(store: Store, child: str) -> int:
    sid = store.begin_session({"pid": 1}, child=child)
    store.log_event(1.0, "recognized", {"movement": "goodbye"})
    store.log_event(2.0, "game_score", {"movement": "goodbye", "score": 70.0})
    store.append_skeleton(sid, np.arange(4.0), np.arange(4.0), np.zeros((4, 15, 3)))
    store.append_robot_states(sid, ["HeadYaw"], np.arange(3.0), np.zeros((3, 1)))
    store.save_adaptation(child, "goodbye", np.zeros((6, 15, 3)), 3.0)
    store.end_session()
    return sid


def test_profiles_are_created_listed_and_survive_a_restart(tmp_path: Path) -> None:
    path = tmp_path / "n.db"
    with Store(path) as store:
        store.add_child("ana", display_name="Ana", birth_year=2018, dominant_arm="left",
                        notes="right side affected")
        store.add_child("p07")
        with pytest.raises(ChildExistsError, match="already exists"):
            store.add_child("ana")
        sid = store.begin_session({}, child="ana")
        store.log_event(1.0, "learned", {"movement": "wave"})
    with Store(path, readonly=True) as store:
        kids = {c.id: c for c in store.children()}
        assert set(kids) == {"ana", "p07"}
        ana = kids["ana"]
        assert (ana.display_name, ana.birth_year, ana.dominant_arm, ana.notes) == (
            "Ana", 2018, "left", "right side affected")
        assert ana.sessions == 1 and ana.last_session is not None
        assert kids["p07"].sessions == 0
        record = store.session_record(sid)
        assert record is not None and record.child == "ana"
        assert record.stopped is not None  # closed by the store's close
        assert [e.kind for e in store.session_events(sid)] == ["learned"]


@pytest.mark.parametrize(
    ("field", "value", "words"),
    [("child", "Ana", "contains 'A'.*did you mean 'ana'"),
     ("child", "a b", "contains ' '.*did you mean 'a_b'"),
     ("child", "-x", "start with a letter"), ("child", "x" * 33, "at most 32"),
     ("birth_year", 1850, "birth_year"), ("dominant_arm", "both", "dominant_arm"),
     ("notes", "n" * 3000, "notes")],
)
def test_bad_profiles_are_refused_naming_the_problem(
    tmp_path: Path, field: str, value: object, words: str
) -> None:
    with Store(tmp_path / "n.db") as store:
        kwargs: dict[str, object] = {"child": "ok"}
        kwargs[field] = value
        child = kwargs.pop("child")
        with pytest.raises(ValueError, match=words):
            store.add_child(child, **kwargs)  # type: ignore[arg-type]
        assert store.children() == []


def test_a_session_for_an_unknown_child_is_refused(tmp_path: Path) -> None:
    with Store(tmp_path / "n.db") as store:
        with pytest.raises(ChildNotFoundError, match="naomi children add nobody"):
            store.begin_session({}, child="nobody")
        store.add_child("ana")
        first = store.begin_session({})
        with pytest.raises(ChildNotFoundError):
            store.switch_session({}, child="bob")
        assert store.session == first  # unchanged
        second = store.switch_session({}, child="ana")
        assert second != first
        a, b = store.session_record(first), store.session_record(second)
        assert a is not None and a.stopped is not None and a.child is None
        assert b is not None and b.stopped is None and b.child == "ana"


def test_rename_moves_sessions_adaptations_and_taught_movements(tmp_path: Path) -> None:
    with Store(tmp_path / "n.db") as store:
        store.add_child("ana")
        sid = _session_with_everything(store, "ana")
        _movement(store, "big_wave", "ana")
        store.rename_child("ana", "ana_m")
        assert [c.id for c in store.children()] == ["ana_m"]
        record = store.session_record(sid)
        assert record is not None and record.child == "ana_m"
        assert len(store.adaptations("ana_m")) == 1
        assert store.child_movements("ana_m") == ["big_wave"]
        with pytest.raises(ChildNotFoundError):
            store.rename_child("ana", "x")
        store.add_child("bob")
        with pytest.raises(ChildExistsError):
            store.rename_child("bob", "ana_m")
        assert store.integrity_check() == []


def test_delete_removes_everything_of_the_child_and_nothing_else(tmp_path: Path) -> None:
    path = tmp_path / "n.db"
    with Store(path) as store:
        store.add_child("ana", notes="secret-note-of-ana")
        store.add_child("bob")
        ana = _session_with_everything(store, "ana")
        bob = _session_with_everything(store, "bob")
        anon = store.begin_session({})
        store.log_event(3.0, "user_found", {})
        store.end_session()
        _movement(store, "anas_wave", "ana")
        _movement(store, "bobs_wave", "bob")
        _movement(store, "goodbye", None)
        foot = store.child_footprint("ana")
        assert (foot.sessions, foot.events, foot.skeleton_frames, foot.robot_states,
                foot.adaptations, foot.movements) == (1, 2, 4, 3, 1, ("anas_wave",))
        gone = store.delete_child("ana")
        assert gone == foot
    # nothing of ana is left in any table, read straight from the file
    conn = sqlite3.connect(path)
    try:
        assert conn.execute("SELECT count(*) FROM children WHERE id = 'ana'").fetchone()[0] == 0
        assert conn.execute("SELECT count(*) FROM sessions WHERE id = ?", (ana,)).fetchone()[0] == 0
        for table in ("events", "skeleton_chunks", "robot_chunks"):
            n = conn.execute(f"SELECT count(*) FROM {table} WHERE session = ?", (ana,)).fetchone()
            assert n[0] == 0, table
        assert conn.execute("SELECT count(*) FROM adaptations WHERE child = 'ana'"
                            ).fetchone()[0] == 0
        names = {r[0] for r in conn.execute("SELECT name FROM movements")}
        assert names == {"bobs_wave", "goodbye"}
        n_arrays = conn.execute(
            "SELECT count(*) FROM demos WHERE movement = 'anas_wave'").fetchone()[0]
        assert n_arrays == 0
    finally:
        conn.close()
    # nor in the file's free pages or its write-ahead log
    raw = b"".join(p.read_bytes() for p in tmp_path.glob("n.db*"))
    assert b"secret-note-of-ana" not in raw
    assert b"anas_wave" not in raw
    with Store(path, readonly=True) as store:
        assert [c.id for c in store.children()] == ["bob"]
        assert {s.id for s in store.sessions()} == {bob, anon}
        assert len(store.adaptations("bob")) == 1
        assert store.skeleton(bob).frames.shape == (4, 15, 3)
        assert store.integrity_check() == []
        with pytest.raises(ChildNotFoundError):
            store.child_footprint("ana")


def test_a_version_1_store_is_upgraded_and_keeps_its_content(tmp_path: Path) -> None:
    from app import store as store_module

    path = tmp_path / "old.db"
    conn = sqlite3.connect(path)
    for stmt in store_module._SCHEMA_V1.split(";"):
        if stmt.strip():
            conn.execute(stmt)
    conn.execute(f"PRAGMA application_id = {store_module.APPLICATION_ID}")
    conn.execute("PRAGMA user_version = 1")
    conn.execute("INSERT INTO sessions (started, stopped, info) VALUES (1.0, 2.0, '{}')")
    conn.execute("INSERT INTO events (session, t, kind, fields) VALUES (1, 1.5, 'x', '{}')")
    conn.commit()
    conn.close()
    with Store(path, readonly=True) as old:  # read-only: left as it is, still readable
        assert old.children() == [] and [s.id for s in old.sessions()] == [1]
        assert old.sessions(child="ana") == []
    with Store(path) as store:
        assert store.sessions()[0].child is None
        store.add_child("ana")
        store.begin_session({}, child="ana")
    conn = sqlite3.connect(path)
    assert conn.execute("PRAGMA user_version").fetchone()[0] == SCHEMA_VERSION
    conn.close()


def test_adaptations_keep_their_windows(tmp_path: Path) -> None:
    rng = np.random.default_rng(1)
    frames = rng.normal(size=(9, 15, 3))
    frames[2, 5] = np.nan
    path = tmp_path / "n.db"
    with Store(path) as store:
        store.add_child("ana")
        store.add_child("bob")
        store.save_adaptation("ana", "goodbye", frames, 1000.5)
        store.save_adaptation("ana", "airplane", frames[:4], 1001.0, times=np.arange(4) / 30)
        store.save_adaptation("bob", "goodbye", frames[:2], 1002.0)
        with pytest.raises(ValueError, match=r"frames \(T, 15, 3\)"):
            store.save_adaptation("ana", "goodbye", frames[:, :3], 1.0)
        with pytest.raises(ValueError, match="times"):
            store.save_adaptation("ana", "goodbye", frames, 1.0, times=np.arange(3.0))
        with pytest.raises(ValueError, match="movement name"):
            store.save_adaptation("ana", "Not A Name!", frames, 1.0)
        with pytest.raises(ChildNotFoundError):
            store.save_adaptation("cai", "goodbye", frames, 1.0)
    # a restart keeps them, per child, oldest first
    with Store(path) as store:
        a, b = store.adaptations("ana")
        assert (a.child, a.movement, a.t, a.times) == ("ana", "goodbye", 1000.5, None)
        assert a.frames.dtype == np.float32 and a.frames.shape == (9, 15, 3)
        np.testing.assert_allclose(a.frames, frames.astype(np.float32), equal_nan=True)
        assert (b.movement, b.t) == ("airplane", 1001.0)
        assert b.times is not None
        np.testing.assert_allclose(b.times, np.arange(4) / 30)
        assert [x.movement for x in store.adaptations("bob")] == ["goodbye"]
        assert store.adaptations("cai") == []
        # deleting a child deletes its adaptations, not another's
        store.delete_child("ana")
        assert store.adaptations("ana") == []
        assert len(store.adaptations("bob")) == 1
