"""The therapist's side on the wire: the answers of the ``children``, ``sessions`` and
``report`` queryables (contract: ``/work/notes/contract_15_16.md``, README "For
therapists"), built from the store. An unknown id is answered ``{"error": "..."}``.
"""

from __future__ import annotations

import datetime as _dt
from typing import Any

from adapters.messages import (
    ChildDetail,
    ChildList,
    ChildSummary,
    Report,
    SessionDetail,
    SessionList,
    validate_child_id,
)
from app import measures
from app.store import ChildRecord, Store

#: Most sessions one ``sessions`` answer lists (newest first).
MAX_SESSIONS = 200


def child_summary(rec: ChildRecord) -> ChildSummary:
    return ChildSummary(
        id=rec.id, display_name=rec.display_name, birth_year=rec.birth_year,
        dominant_arm=rec.dominant_arm, notes=rec.notes, sessions=rec.sessions,
        last_session=rec.last_session,
    )


def child_list(store: Store) -> ChildList:
    """``children``: every profile."""
    return ChildList(children=[child_summary(c) for c in store.children()])


def _error(text: str) -> dict[str, str]:
    return {"error": text}


def child_detail(store: Store, child: str) -> ChildDetail | dict[str, str]:
    """``children/<id>``: the profile and its sessions (newest first)."""
    try:
        validate_child_id(child)
    except ValueError as err:
        return _error(str(err))
    rec = store.child(child)
    if rec is None:
        return _error(f"no child profile {child!r}")
    records = store.sessions(MAX_SESSIONS, child=child)
    return ChildDetail(
        child=child_summary(rec),
        sessions=list(reversed(measures.summaries(store, records))),
    )


def session_list(store: Store, child: str | None = None) -> SessionList | dict[str, str]:
    """``sessions`` (``?child=ID``): newest first, at most :data:`MAX_SESSIONS`."""
    if child:
        try:
            validate_child_id(child)
        except ValueError as err:
            return _error(str(err))
    records = store.sessions(MAX_SESSIONS, child=child or None)
    return SessionList(sessions=list(reversed(measures.summaries(store, records))))


def session_detail(store: Store, session: str) -> SessionDetail | dict[str, str]:
    """``sessions/<id>``: summary, measures, copy-me scores."""
    try:
        sid = int(session)
    except ValueError:
        return _error(f"session id must be a number, got {session!r}")
    detail = measures.session_detail(store, sid)
    return detail if detail is not None else _error(f"no session {sid}")


def parse_date(text: str | None) -> float | None:
    """``YYYY-MM-DD`` (local midnight) → Unix seconds; None for None/empty. Raises
    ``ValueError`` naming the expected form."""
    if not text:
        return None
    try:
        day = _dt.date.fromisoformat(text)
    except ValueError:
        raise ValueError(f"date {text!r} must be written YYYY-MM-DD, e.g. 2026-03-01") from None
    return _dt.datetime(day.year, day.month, day.day).timestamp()


def report(store: Store, child: str, since: str | None = None) -> Report | dict[str, Any]:
    """``report/<child>`` (``?from=YYYY-MM-DD``): the progress report, one HTML page."""
    from app.report import build_report, render_html

    try:
        validate_child_id(child)
        start = parse_date(since)
    except ValueError as err:
        return _error(str(err))
    if store.child(child) is None:
        return _error(f"no child profile {child!r}")
    return Report(child=child, html=render_html(build_report(store, child, since=start)))
