"""The wire keys for children, sessions and reports, as the page uses them.

The page publishes with the daemon's own models (:mod:`adapters.messages`) and reads
the answers with the lenient copies below: unknown fields are ignored, so that a newer
daemon does not break an older page (the daemon's models forbid unknown fields).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Final

from pydantic import BaseModel, ConfigDict, Field

from adapters import messages

SUFFIX_CHILDREN: Final = messages.SUFFIX_CHILDREN
SUFFIX_SESSIONS: Final = messages.SUFFIX_SESSIONS
SUFFIX_REPORT: Final = messages.SUFFIX_REPORT
SUFFIX_SET_CHILD: Final = messages.SUFFIX_CHILD
SUFFIX_ADD_CHILD: Final = messages.SUFFIX_ADD_CHILD

#: ``child_id(value) -> value`` or ValueError: the daemon's own rule.
child_id: Callable[[object], str] = messages.validate_child_id
#: What the page publishes: the daemon's own models.
SetChild = messages.SetChild
AddChild = messages.AddChild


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
