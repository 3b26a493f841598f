"""What a session shows about how a child moved: summaries and measures from the store.

Everything here is computed from what the session recorded (:mod:`app.sessions`): its
events and its skeleton stream (about 10 Hz). The measures (all **camera estimates,
not clinical goniometry**; see :mod:`models.rom` and :mod:`models.copying`):

* ``rom``: per arm, active range of motion — shoulder flexion and abduction, elbow
  flexion and extension — in degrees, each with the seconds of data it rests on and a
  reliability grade; ``asymmetry``: left minus right for each (hemiplegia);
* ``activity``: seconds seen, seconds moving (either arm, and per arm), movement bouts;
* ``movements_performed``: the movements the child performed *for the robot* — the
  windows it watched after "do you know this movement?", the demonstrations of a
  lesson, the copies of the copy-me game (``performed`` gives each);
* ``similarity``: for each robot-shown or taught movement, how closely the child's
  performance followed its signature (the copy-me score, 0–100): copy-me copies
  (``game``), windows it recognised (``recognised``: the child's movement against the
  one the robot named), demonstrations of a movement it learned (``taught``);
* ``learned`` (movements taught this session, by their final names) and ``played``
  (movements the robot showed, with how often).
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from typing import Any

import numpy as np

from adapters.messages import SessionDetail, SessionSummary
from app.store import LoggedEvent, SessionRecord, Store
from models import copying, rom
from models.body import N_JOINTS

#: What the measures are and are not, said with every one of them.
ESTIMATE_NOTE = (
    "Camera estimates from the skeleton a depth camera or a video fit to the child, not "
    "clinical goniometry: compare sessions measured the same way, not with a goniometer."
)


def summarise(record: SessionRecord, counts: dict[str, int]) -> SessionSummary:
    """A session's summary from its record and its event counts by kind."""
    return SessionSummary(
        id=record.id,
        child=record.child,
        started=record.started,
        ended=record.stopped,
        events=sum(n for k, n in counts.items() if k != "state"),
        recognised=counts.get("recognized", 0),
        asked=counts.get("confirm", 0),
        taught=counts.get("learned", 0),
        reproduced=counts.get("reproduced", 0),
        games=counts.get("game_started", 0),
    )


def summaries(store: Store, records: Sequence[SessionRecord]) -> list[SessionSummary]:
    """Summaries of ``records``, in the same order."""
    counts = store.event_counts([r.id for r in records])
    return [summarise(r, counts.get(r.id, {})) for r in records]


def game_scores(events: Sequence[LoggedEvent]) -> list[dict[str, Any]]:
    """The copy-me scores of a session's events: ``{t, round, movement, score, praise,
    words, mirrored}`` in order (``round`` counts the games of the session from 1)."""
    out: list[dict[str, Any]] = []
    round_no = 0
    for e in events:
        if e.kind == "game_started":
            round_no += 1
        elif e.kind == "game_score" and isinstance(e.fields.get("score"), int | float):
            out.append({
                "t": e.t,
                "round": max(round_no, 1),
                "movement": e.fields.get("movement"),
                "score": float(e.fields["score"]),
                "praise": e.fields.get("praise"),
                "words": e.fields.get("words"),
                "mirrored": bool(e.fields.get("mirrored", False)),
            })
    return out


def _final_names(events: Sequence[LoggedEvent]) -> dict[str, str]:
    """Each name a movement had during the session → the name it ended with."""
    renamed: dict[str, str] = {}
    for e in events:
        if e.kind == "named" and e.fields.get("previous") and e.fields.get("movement"):
            renamed[str(e.fields["previous"])] = str(e.fields["movement"])

    def final(name: str) -> str:
        seen = set()
        while name in renamed and name not in seen:
            seen.add(name)
            name = renamed[name]
        return name

    return {k: final(k) for k in renamed}


def _reference(store: Store, movement: str) -> np.ndarray[Any, Any] | None:
    try:
        stored = store.get(movement)
    except ValueError:
        return None
    if stored is None or stored.space != "body":
        return None
    traj = np.asarray(stored.signature["trajectory"], dtype=np.float64)
    return traj.reshape(len(traj), N_JOINTS, 3)


def _windows(events: Sequence[LoggedEvent]) -> list[tuple[float, float, str]]:
    """(start, end, movement) of every query window whose answer named a movement
    (``record`` → ``classify`` → ``recognized``)."""
    out = []
    start: float | None = None
    window: tuple[float, float] | None = None
    for e in events:
        if e.kind == "state" and e.fields.get("state") == "record":
            start = e.t
        elif e.kind == "state" and e.fields.get("state") == "classify" and start is not None:
            window, start = (start, e.t), None
        elif e.kind == "recognized" and window is not None and e.fields.get("movement"):
            out.append((window[0], window[1], str(e.fields["movement"])))
            window = None
    return out


def similarities(store: Store, events: Sequence[LoggedEvent], times: np.ndarray[Any, Any],
                 frames: np.ndarray[Any, Any]) -> list[dict[str, Any]]:
    """``{t, movement, kind, score}`` for every robot-shown or taught movement of the
    session (see the module docstring)."""
    out: list[dict[str, Any]] = []
    finals = _final_names(events)
    for g in game_scores(events):
        out.append({"t": g["t"], "movement": g["movement"], "kind": "game",
                    "score": g["score"]})
    for t0, t1, movement in _windows(events):
        ref = _reference(store, finals.get(movement, movement))
        sel = (times >= t0) & (times <= t1)
        if ref is None or sel.sum() < 5:
            continue
        try:
            result = copying.copy_score(frames[sel], ref)
        except ValueError:
            continue
        out.append({"t": t1, "movement": finals.get(movement, movement),
                    "kind": "recognised", "score": round(result.score, 1)})
    for e in events:
        if e.kind != "learned" or not e.fields.get("movement"):
            continue
        name = finals.get(str(e.fields["movement"]), str(e.fields["movement"]))
        try:
            stored = store.get(name)
        except ValueError:
            continue
        if stored is None or stored.space != "body" or not stored.demos:
            continue
        ref = np.asarray(stored.signature["trajectory"], np.float64).reshape(-1, N_JOINTS, 3)
        scores = []
        for demo in stored.demos:
            try:
                scores.append(copying.copy_score(
                    np.asarray(demo, np.float64).reshape(-1, N_JOINTS, 3), ref).score)
            except ValueError:
                continue
        if scores:
            out.append({"t": e.t, "movement": name, "kind": "taught",
                        "score": round(float(np.mean(scores)), 1)})
    return sorted(out, key=lambda x: float(x["t"]))


def session_measures(store: Store, session: int,
                     events: Sequence[LoggedEvent] | None = None) -> dict[str, Any]:
    """The measures of one session (see the module docstring), JSON-ready."""
    evs = list(events) if events is not None else store.session_events(session)
    stream = store.skeleton(session)
    frames = stream.frames.astype(np.float64)
    # the sender's clock times the movement (a replay at another speed keeps it);
    # arrival times place it among the events
    src = stream.src_times
    ok = np.concatenate([[True], np.diff(src) > 0]) if len(src) else np.zeros(0, bool)
    t_move = src[ok]
    f_move = frames[ok]
    arms = rom.rom(f_move, t_move) if len(f_move) else {}
    rom_out: dict[str, Any] = {side: arms[side].as_dict() for side in arms}
    asymmetry: dict[str, float | None] = {}
    if arms:
        for m in rom.MEASURES:
            a, b = getattr(arms["left"], m).deg, getattr(arms["right"], m).deg
            asymmetry[m] = None if a is None or b is None else round(a - b, 1)
    act = rom.activity(f_move, t_move).as_dict() if len(f_move) else None
    kinds = Counter(e.kind for e in evs)
    finals = _final_names(evs)
    learned = [finals.get(str(e.fields.get("movement")), str(e.fields.get("movement")))
               for e in evs if e.kind == "learned" and e.fields.get("movement")]
    played: Counter[str] = Counter()
    for e in evs:
        if e.kind in ("reproduced", "game_score") and e.fields.get("movement"):
            played[str(e.fields["movement"])] += 1
    questions = sum(1 for e in evs if e.kind == "state" and e.fields.get("state") == "record")
    if not kinds.get("state"):  # a session logged without its state changes
        questions = kinds.get("unknown", 0) + kinds.get("confirm", 0) + sum(
            1 for e in evs if e.kind == "recognized" and not e.fields.get("confirmed"))
    performed = {
        "questions": questions,
        "demonstrations": kinds.get("demo_recorded", 0),
        "game_copies": kinds.get("game_score", 0),
    }
    return {
        "note": ESTIMATE_NOTE,
        "frames": len(frames),
        "seconds_recorded": round(float(src[-1] - src[0]), 1) if len(src) > 1 else 0.0,
        "rom": rom_out,
        "asymmetry": asymmetry,
        "activity": act,
        "movements_performed": int(sum(performed.values())),
        "performed": performed,
        "similarity": similarities(store, evs, stream.times, frames),
        "learned": learned,
        "played": dict(played),
    }


def session_detail(store: Store, session: int) -> SessionDetail | None:
    """``sessions/<id>``: the summary, the measures and the copy-me scores (None for
    an unknown session)."""
    record = store.session_record(session)
    if record is None:
        return None
    events = store.session_events(session)
    counts = Counter(e.kind for e in events)
    return SessionDetail(
        session=summarise(record, dict(counts)),
        measures=session_measures(store, session, events),
        game_scores=game_scores(events),
    )
