"""The wire keys for children, sessions and reports, as the page uses them.

Agreed in the contract for the therapist's side (children, sessions, progress report,
copy-me game); the daemon implements them with models of its own in
:mod:`adapters.messages`. The page validates what it sends with the models below — or,
where :data:`adapters.messages.PAYLOADS` has the daemon's model for the key, with that
one (:meth:`app.web.link.WireLink.publish`) — and reads answers leniently: unknown
fields are ignored, so a newer daemon does not break an older page.
"""

from __future__ import annotations

from typing import Any, Final, Literal

from pydantic import BaseModel, ConfigDict, Field

from adapters.messages import Message, Time

SUFFIX_CHILDREN: Final = "children"
SUFFIX_SESSIONS: Final = "sessions"
SUFFIX_REPORT: Final = "report"
SUFFIX_SET_CHILD: Final = "control/child"
SUFFIX_ADD_CHILD: Final = "control/child/add"

#: A child's id as the page accepts it (the daemon has the last word).
CHILD_ID = r"^[A-Za-z0-9][A-Za-z0-9_.\-]{0,63}$"


class SetChild(Message):
    """``control/child``: the child of the session that starts now."""

    t: Time
    child: str = Field(pattern=CHILD_ID)


class AddChild(Message):
    """``control/child/add``: create a child's profile."""

    t: Time
    id: str = Field(pattern=CHILD_ID)
    display_name: str | None = Field(default=None, max_length=100)
    birth_year: int | None = Field(default=None, ge=1900, le=2100)
    dominant_arm: Literal["left", "right"] | None = None
    notes: str | None = Field(default=None, max_length=2000)


class _Answer(BaseModel):
    model_config = ConfigDict(extra="ignore", frozen=True)


class ChildSummary(_Answer):
    id: str
    display_name: str | None = None
    birth_year: int | None = None
    dominant_arm: str | None = None
    notes: str | None = None
    sessions: int = 0
    last_session: float | None = None


class ChildList(_Answer):
    children: list[ChildSummary]


class SessionSummary(_Answer):
    id: int
    child: str | None = None
    started: float
    ended: float | None = None
    events: int = 0
    recognised: int = 0
    asked: int = 0
    taught: int = 0
    reproduced: int = 0
    games: int = 0


class SessionList(_Answer):
    sessions: list[SessionSummary]


class ChildDetail(_Answer):
    child: ChildSummary
    sessions: list[SessionSummary] = []


class SessionDetail(_Answer):
    session: SessionSummary
    measures: dict[str, Any] = {}
    game_scores: list[Any] = []


class Report(_Answer):
    child: str
    html: str = Field(max_length=50_000_000)
