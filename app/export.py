"""Research export: a session, or everything of a child, as a folder of CSV and JSON.

``naomi sessions export ID -o DIR`` and ``naomi children export ID -o DIR``; the format
is described in ``docs/session-export.md``. Plain files any tool opens (pandas,
R, a spreadsheet): times are Unix seconds, lengths metres, angles radians (the robot)
or degrees (the measures); an empty cell is a joint that was not tracked.

A session folder ``session-<id>/``::

    session.json      {"format": "naomi-session", "version": 1, id, child, started,
                       ended, info, summary, measures, files, units}
    events.csv        t, time (ISO 8601, local), kind, fields (JSON object)
    skeleton.csv      t, src_t, <joint>_x, <joint>_y, <joint>_z for the 15 joints
    robot_states.csv  t, <NAO joint> … (the joints the robot reported)
    game_scores.csv   t, round, movement, score, praise, mirrored

A child folder ``child-<id>/``: ``child.json`` (the profile, its sessions), one
``session-<id>/`` per session, ``adaptations/`` (``index.json`` and one
``<n>.csv`` per confirmed window, as ``skeleton.csv`` without ``src_t``) and
``movements/`` (the movements the child taught, as ``naomi movements export``
exchange files).
"""

from __future__ import annotations

import csv
import datetime as _dt
import json
import math
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from app import measures
from app.store import Store, write_movement_file
from models.body import JOINTS

FORMAT = "naomi-session"
VERSION = 1
SKELETON_COLUMNS = tuple(f"{j}_{a}" for j in JOINTS for a in "xyz")


def _iso(t: float) -> str:
    return _dt.datetime.fromtimestamp(t).isoformat(timespec="milliseconds")


def _num(v: float) -> str:
    return "" if not math.isfinite(v) else f"{v:.6g}"


def _write_csv(path: Path, header: Sequence[str], rows: Iterable[Sequence[object]]) -> int:
    n = 0
    with path.open("w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(header)
        for row in rows:
            w.writerow(row)
            n += 1
    return n


def _fresh(folder: Path) -> Path:
    if folder.exists() and any(folder.iterdir()):
        raise ValueError(f"{folder}: the folder exists and is not empty (choose another)")
    folder.mkdir(parents=True, exist_ok=True)
    return folder


def export_session(store: Store, session: int, out: str | Path) -> Path:
    """Write session ``session`` to the folder ``out`` (created; must be empty).
    Raises ``ValueError`` for an unknown session or a folder in use."""
    record = store.session_record(session)
    if record is None:
        raise ValueError(f"no session {session}")
    folder = _fresh(Path(out))
    events = store.session_events(session)
    n_events = _write_csv(
        folder / "events.csv", ("t", "time", "kind", "fields"),
        ((f"{e.t:.3f}", _iso(e.t), e.kind, json.dumps(e.fields, ensure_ascii=False))
         for e in events),
    )
    stream = store.skeleton(session)
    flat = stream.frames.reshape(len(stream.frames), -1).astype(np.float64)
    n_frames = _write_csv(
        folder / "skeleton.csv", ("t", "src_t", *SKELETON_COLUMNS),
        ((f"{t:.3f}", f"{s:.4f}", *(_num(v) for v in row))
         for t, s, row in zip(stream.times, stream.src_times, flat, strict=True)),
    )
    robot = store.robot_states(session)
    n_states = _write_csv(
        folder / "robot_states.csv", ("t", *robot.names),
        ((f"{t:.3f}", *(_num(float(v)) for v in row))
         for t, row in zip(robot.times, robot.angles, strict=True)),
    )
    scores = measures.game_scores(events)
    _write_csv(
        folder / "game_scores.csv", ("t", "round", "movement", "score", "praise", "mirrored"),
        ((f"{g['t']:.3f}", g["round"], g["movement"], g["score"], g["praise"],
          int(g["mirrored"])) for g in scores),
    )
    summary = measures.summaries(store, [record])[0]
    manifest: dict[str, Any] = {
        "format": FORMAT,
        "version": VERSION,
        "id": record.id,
        "child": record.child,
        "started": record.started,
        "ended": record.stopped,
        "info": record.info,
        "summary": summary.model_dump(),
        "measures": measures.session_measures(store, session, events),
        "files": {
            "events.csv": {"rows": n_events, "columns": ["t", "time", "kind", "fields"]},
            "skeleton.csv": {"rows": n_frames, "columns": ["t", "src_t", *SKELETON_COLUMNS]},
            "robot_states.csv": {"rows": n_states, "columns": ["t", *robot.names]},
            "game_scores.csv": {"rows": len(scores)},
        },
        "units": {
            "t": "Unix seconds (arrival at the daemon; the clock of the events)",
            "src_t": "seconds, the skeleton sender's own clock",
            "skeleton": "metres, Kinect/OpenNI skeleton space (y up, z from the sensor "
                        "toward the user, x to the sensor's left); empty = not tracked",
            "robot_states": "radians (LHand/RHand: opening 0-1)",
            "measures": "degrees and seconds; camera estimates, not goniometry",
        },
    }
    (folder / "session.json").write_text(json.dumps(manifest, indent=2, ensure_ascii=False),
                                         encoding="utf-8")
    return folder


def export_child(store: Store, child: str, out: str | Path) -> Path:
    """Write everything of ``child`` to the folder ``out`` (created; must be empty)."""
    rec = store.child(child)
    if rec is None:
        raise ValueError(f"no child profile {child!r}")
    folder = _fresh(Path(out))
    records = store.sessions(100_000, child=child)
    for r in records:
        export_session(store, r.id, folder / f"session-{r.id}")
    adapt = store.adaptations(child)
    if adapt:
        (folder / "adaptations").mkdir()
        index = []
        for a in adapt:
            flat = a.frames.reshape(len(a.frames), -1).astype(np.float64)
            frame_t = a.times if a.times is not None else np.arange(len(flat), dtype=float)
            _write_csv(folder / "adaptations" / f"{a.id}.csv", ("t", *SKELETON_COLUMNS),
                       ((f"{t:.4f}", *(_num(v) for v in row))
                        for t, row in zip(frame_t, flat, strict=True)))
            index.append({"id": a.id, "movement": a.movement, "t": a.t,
                          "frames": len(a.frames), "file": f"{a.id}.csv"})
        (folder / "adaptations" / "index.json").write_text(json.dumps(index, indent=2),
                                                          encoding="utf-8")
    taught = store.child_movements(child)
    if taught:
        (folder / "movements").mkdir()
        for name in taught:
            stored = store.get(name)
            if stored is not None:
                write_movement_file(stored, folder / "movements" / f"{name}.zip")
    profile = {
        "format": "naomi-child",
        "version": VERSION,
        "id": rec.id,
        "display_name": rec.display_name,
        "birth_year": rec.birth_year,
        "dominant_arm": rec.dominant_arm,
        "notes": rec.notes,
        "created": rec.created,
        "sessions": [s.model_dump() for s in measures.summaries(store, records)],
        "adaptations": len(adapt),
        "movements": taught,
    }
    (folder / "child.json").write_text(json.dumps(profile, indent=2, ensure_ascii=False),
                                       encoding="utf-8")
    return folder
