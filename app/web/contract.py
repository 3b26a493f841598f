"""The wire keys for children, sessions and reports, as the page uses them.

Agreed in the contract for the therapist's side (children, sessions, progress report,
copy-me game); the daemon implements them with models of its own in
:mod:`adapters.messages`. The page validates what it sends with the models below — or,
where :data:`adapters.messages.PAYLOADS` has the daemon's model for the key, with that
one (:meth:`app.web.link.WireLink.publish`) — and reads answers leniently: unknown
fields are ignored, so a newer daemon does not break an older page.
"""

from __future__ import annotations

import unicodedata
from collections.abc import Callable
from typing import Annotated, Any, Final, Literal

from pydantic import AfterValidator, BaseModel, ConfigDict, Field

from adapters import messages
from adapters.messages import Message, Time

SUFFIX_CHILDREN: Final = "children"
SUFFIX_SESSIONS: Final = "sessions"
SUFFIX_REPORT: Final = "report"
SUFFIX_SET_CHILD: Final = "control/child"
SUFFIX_ADD_CHILD: Final = "control/child/add"

#: Longest child id (characters), as agreed.
MAX_CHILD_ID: Final = 32


def _agreed_child_id(value: object) -> str:
    """The agreed rule for a child's id: 1 to 32 characters, each a lower-case letter
    of any alphabet, a digit, ``_`` or ``-``, the first a letter or a digit, in Unicode
    NFC (``ana``, ``joão-2``, ``p07``). Raises ValueError saying why not."""
    if not isinstance(value, str):
        raise ValueError(f"child id must be a string, got {type(value).__name__}")
    if not value:
        raise ValueError("child id is empty")
    if len(value) > MAX_CHILD_ID:
        raise ValueError(f"child id is {len(value)} characters long; at most {MAX_CHILD_ID}")
    for ch in value:
        if not (ch in "_-" or ch.isdigit() or (ch.isalpha() and ch == ch.lower())):
            raise ValueError(f"child id {value!r} contains {ch!r}: an id is lower-case "
                             "letters, digits, '_' and '-' (e.g. ana or p07)")
    if value[0] in "_-":
        raise ValueError(f"child id {value!r} must start with a letter or a digit")
    if unicodedata.normalize("NFC", value) != value:
        raise ValueError(f"child id {value!r} is not in Unicode normal form NFC")
    return value


#: ``child_id(value) -> value`` or ValueError: the daemon's own rule
#: (``adapters.messages.validate_child_id``) where the contract module has it, else the
#: agreed rule above.
child_id: Callable[[object], str] = getattr(messages, "validate_child_id", _agreed_child_id)
ChildId = Annotated[str, AfterValidator(child_id)]


class SetChild(Message):
    """``control/child``: the child of the session that starts now."""

    t: Time
    child: ChildId


class AddChild(Message):
    """``control/child/add``: create a child's profile."""

    t: Time
    id: ChildId
    display_name: str | None = Field(default=None, max_length=64)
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
