"""The state changes the tests see, checked against the table (issue: the diagram must
cover every transition the code can take).

Every :class:`fsm.fakes.RecordingEmitter` a test rig makes and every
:class:`tests.scenario_helpers.WireClient` registers here; after each test the
autouse fixture of ``tests/conftest.py`` checks that each published change
(previous state, trigger, new state) is a transition of :data:`fsm.table.TRANSITIONS`,
and the session summary says how much of the table the tests took.
"""

from __future__ import annotations

import threading
import weakref
from collections.abc import Callable
from typing import Any

Change = tuple[str, str, str]  # (previous, trigger, state)

_lock = threading.Lock()
_sources: list[tuple[weakref.ref[Any], Callable[[Any], list[Change]], list[int]]] = []
#: Every change seen in this session.
SEEN: set[Change] = set()


def register(owner: Any, changes: Callable[[Any], list[Change]]) -> None:
    """Watch ``changes(owner)`` (all published so far, in order) while ``owner`` lives."""
    with _lock:
        _sources.append((weakref.ref(owner), changes, [0]))


def new_changes() -> list[Change]:
    """The changes published since the last call, by every live source."""
    out: list[Change] = []
    with _lock:
        alive = []
        for ref, changes, checked in _sources:
            owner = ref()
            if owner is None:
                continue
            alive.append((ref, changes, checked))
            items = changes(owner)
            out.extend(items[checked[0]:])
            checked[0] = len(items)
        _sources[:] = alive
    SEEN.update(out)
    return out


def not_in_table(changes: list[Change]) -> list[Change]:
    from fsm.table import taken

    return sorted({c for c in changes if not taken(*c)})
