"""Scripted therapy sessions of one synthetic child, written to a store as the daemon
writes them (for the report's tests and the example report in ``docs/``).

Each session holds what a session of the daemon holds (:mod:`app.sessions`): a child
profile, the events (state changes, recognitions, a lesson, a copy-me round with its
scores) and the skeleton stream at 10 Hz. The skeleton is a synthetic child
(:mod:`tests.rom_people`: one body over all sessions) doing a range-of-motion routine
with a hemiplegic arm whose range grows from session to session, then copying the
game's movements (:func:`models.human.perform`). The copy-me scores are computed by
the game's own scorer (:func:`models.copying.copy_score`) from those copies against the
noise-free movement. Nothing here comes from a real child.

    python -m tests.therapy_sessions -o docs/therapist-report   # the example report
"""

from __future__ import annotations

import argparse
import datetime as _dt
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from app.library import BODY_COLUMNS
from app.store import Store
from models import copying
from models.body import INDEX
from models.human import Body, perform
from models.rom import trunk_frame
from tests.rom_people import synthetic_session

#: The game's movements in these sessions (movements of the default library).
GAME = ("goodbye", "raise_arms", "airplane")
WEEK = 7 * 86400.0


def _reference(movement: str) -> np.ndarray:
    """The noise-free movement by an average adult: what the robot shows."""
    _, frames = perform(movement, Body.random(0, (1.7, 1.7), placement=False),
                        jitter_m=0.0, drift_m=0.0, rng=0, style=0)
    return frames


def limit_arm(frames: np.ndarray, side: str, cap_deg: float) -> np.ndarray:
    """``frames`` (T, 15, 3) with the ``side`` arm never raised above ``cap_deg`` (the
    upper arm's angle from hanging, in the trunk frame): where it is higher, the whole
    arm turns down about the shoulder to the cap (a hemiplegic arm's reach)."""
    out = np.array(frames, dtype=np.float64, copy=True)
    up, _, _ = trunk_frame(out)
    s, e, h = (INDEX[f"{side}_{j}"] for j in ("shoulder", "elbow", "hand"))
    down = -up
    upper = out[:, e] - out[:, s]
    cos = np.sum(upper * down, axis=1) / np.linalg.norm(upper, axis=1)
    elevation = np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))
    for i in np.flatnonzero(np.nan_to_num(elevation) > cap_deg):
        axis = np.cross(upper[i], down[i])
        axis /= np.linalg.norm(axis)
        turn = Rotation.from_rotvec(axis * np.radians(elevation[i] - cap_deg))
        for j in (e, h):
            out[i, j] = out[i, s] + turn.apply(out[i, j] - out[i, s])
    return out


def scripted_child(
    store: Store,
    child: str = "ana",
    *,
    sessions: int = 6,
    start: float | None = None,
    limited_side: str = "left",
    first_limit: float = 0.45,
    last_limit: float = 0.75,
    seed: int = 10,
) -> list[int]:
    """Add ``child`` (if missing) and write ``sessions`` weekly sessions from ``start``
    (Unix seconds; six weeks ago at 10:00 when None); returns their ids. The limited
    arm's range grows linearly from ``first_limit`` to ``last_limit`` of the full
    range."""
    if store.child(child) is None:
        store.add_child(child, display_name=child.capitalize(), birth_year=2018,
                        dominant_arm="right" if limited_side == "left" else "left",
                        notes=f"hemiplegia, {limited_side} side (synthetic example)")
    if start is None:
        today = _dt.date.today() - _dt.timedelta(days=7 * sessions)
        start = _dt.datetime(today.year, today.month, today.day, 10).timestamp()
    rng = np.random.default_rng(seed)
    body = Body.random(seed, (1.15, 1.15))
    refs = {m: _reference(m) for m in GAME}
    ids = []
    for k in range(sessions):
        limit = first_limit + (last_limit - first_limit) * k / max(1, sessions - 1)
        t0 = start + k * WEEK
        sid = store.begin_session({"robot_id": "nao", "scripted": True}, t=t0, child=child)
        ids.append(sid)
        parts_t: list[np.ndarray] = []
        parts_f: list[np.ndarray] = []

        def state(t: float, name: str, previous: str, trigger: str) -> None:
            store.log_event(t, "state", {"state": name, "previous": previous,
                                         "trigger": trigger})

        state(t0 + 1, "imitate", "idle", "user_found")
        # the range-of-motion routine, mirrored by the robot
        # (the same routine every week, only the limited arm's reach changes)
        routine = synthetic_session(seed, body=body, limited_side=limited_side, limit=limit)
        at = t0 + 2.0
        parts_t.append(at + routine.times)
        parts_f.append(routine.frames)
        at += float(routine.times[-1]) + 2.0
        # "do you know this movement?" — goodbye, recognised and shown
        state(at, "record", "imitate", "query")
        cap = 180.0 * limit  # the limited arm's highest reach, degrees
        times, frames = perform("goodbye", body, rng=int(rng.integers(1 << 30)))
        frames = limit_arm(frames, limited_side, cap)
        parts_t.append(at + times)
        parts_f.append(frames)
        at += float(times[-1])
        state(at, "classify", "record", "window_done")
        store.log_event(at + 0.3, "recognized", {"movement": "goodbye", "confidence": 0.9})
        store.log_event(at + 4.0, "reproduced", {"movement": "goodbye"})
        at += 6.0
        if k == 1:  # a lesson: the child teaches a movement of their own
            store.save_movement(
                f"{child}_wave", source="kinect", space="body", columns=BODY_COLUMNS,
                rate_hz=30.0,
                signature={"trajectory": refs["goodbye"].reshape(-1, 45),
                           "variance": np.full((len(refs["goodbye"]), 45), 1e-4),
                           "times": np.arange(len(refs["goodbye"])) / 30.0},
                demos=[perform("goodbye", body, rng=i)[1].reshape(-1, 45) for i in range(3)],
                provenance={"child": child, "demos": 3}, replace=True,
            )
            store.log_event(at, "learned", {"movement": f"{child}_wave", "demos": 3})
            at += 5.0
        # a copy-me round: the robot shows, the child copies, the copy is scored
        order = [GAME[(k + i) % len(GAME)] for i in range(len(GAME))]
        store.log_event(at, "game_started", {"movements": order})
        scores = []
        for i, movement in enumerate(order):
            state(at, "game_show", "imitate" if i == 0 else "game_score", "play")
            at += 4.0
            state(at, "game_copy", "game_show", "motion_done")
            # the limited arm reaches only so high (higher week by week)
            times, frames = perform(movement, body, rng=int(rng.integers(1 << 30)))
            frames = limit_arm(frames, limited_side, cap)
            parts_t.append(at + times)
            parts_f.append(frames)
            at += float(times[-1])
            state(at, "game_score", "game_copy", "window_done")
            result = copying.copy_score(frames, refs[movement])
            praise = copying.praise(result.score)
            store.log_event(at + 0.2, "game_score", {
                "movement": movement, "score": round(result.score, 1), "praise": praise,
                "words": praise, "mirrored": result.mirrored})
            scores.append(result.score)
            at += 1.0
        store.log_event(at, "game_ended", {"played": len(scores),
                                           "mean_score": round(float(np.mean(scores)), 1)})
        state(at, "imitate", "game_score", "scored")
        t = np.concatenate(parts_t)
        f = np.concatenate(parts_f)
        keep = np.concatenate([[True], np.diff(t) > 0])
        idx = np.flatnonzero(keep)[::3]  # 30 Hz → 10 Hz, as the keeper keeps it
        store.append_skeleton(sid, t[idx], t[idx], f[idx])
        store.end_session(t=at + 5.0)
    return ids


def main() -> None:
    ap = argparse.ArgumentParser(description="the example progress report")
    ap.add_argument("-o", "--output", type=Path, required=True, help="folder")
    args = ap.parse_args()
    from app.report import build_report, html_to_png, write_report

    out: Path = args.output
    out.mkdir(parents=True, exist_ok=True)
    db = out / "example.db"
    db.unlink(missing_ok=True)
    with Store(db) as store:
        scripted_child(store, "ana", sessions=6)
        data = build_report(store, "ana")
    page = write_report(data, out / "report.html")
    html_to_png(page, out / "report.png", width=1000, height=4200)
    for p in db.parent.glob("example.db*"):
        p.unlink()
    print(f"wrote {page} and {out / 'report.png'}")


if __name__ == "__main__":
    main()
