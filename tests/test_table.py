"""The machine as data (fsm/table.py): everything it names exists, the diagram shows all
of it, and the check of the transitions the tests take can fail."""

from __future__ import annotations

import inspect
import re

import pytest

from adapters.messages import INTENTS, STATES
from fsm.lines import Lines
from fsm.machine import Interaction
from fsm.table import (
    HINTS,
    INTERNAL_TRIGGERS,
    MIRRORING,
    RECORDING,
    ROBOT_HINT,
    TIMED,
    TRANSITIONS,
    callbacks,
    expanded,
    hint,
    mermaid,
    taken,
    triggers,
    triggers_by_state,
)
from tests import transitions_seen
from tests.fsm_helpers import rig


def test_every_condition_and_callback_of_the_table_exists_on_the_model() -> None:
    model = rig().machine
    missing = sorted(name for name in callbacks() if not hasattr(model, name))
    assert missing == [], f"named in fsm/table.py but not on Interaction: {missing}"
    for name in callbacks():
        value = getattr(model, name)
        assert callable(value) or isinstance(value, bool), name


def test_state_callbacks_name_real_states() -> None:
    hooks = [n for n, _ in inspect.getmembers(Interaction) if re.match(r"on_(enter|exit)_", n)]
    assert hooks
    for name in hooks:
        assert name.split("_", 2)[2] in STATES, name


def test_the_table_names_only_contract_states_intents_and_internal_triggers() -> None:
    for t in expanded():
        assert t["source"] in STATES
        assert t["dest"] is None or t["dest"] in STATES
        assert t["trigger"] in set(INTENTS) | set(INTERNAL_TRIGGERS), t
    assert set(INTERNAL_TRIGGERS) <= set(triggers())  # none is dead
    assert set(STATES) >= MIRRORING | RECORDING | TIMED
    assert "confirm" in STATES and "confirm" in TIMED


def test_the_diagram_shows_every_transition_internal_ones_included() -> None:
    text = mermaid()
    for t in expanded():
        dest = t["dest"] or t["source"]
        edge = re.search(rf"^\s*{t['source']} --> {dest}: (.*)$", text, re.MULTILINE)
        assert edge is not None, (t["source"], dest)
        assert t["trigger"] in edge.group(1), t
        for cond in [*_names(t.get("conditions")), *_names(t.get("unless"))]:
            assert cond in edge.group(1), (t, cond)
    assert "note right of imitate : mirrors the arms" in text


def _names(value: object) -> list[str]:
    if value is None:
        return []
    return [value] if isinstance(value, str) else list(value)  # type: ignore[call-overload]


def test_hints_name_lines_of_both_languages() -> None:
    for lang in ("en", "pt"):
        lines = Lines(lang)
        for line in [*HINTS.values(), ROBOT_HINT]:
            if line:
                assert line in lines.ids(), (lang, line)
    for intent, state in HINTS:
        assert intent == "*" or intent in INTENTS
        assert state == "*" or state in STATES
    assert hint("show", "stopped") == "hint_stopped"
    assert hint("freeze", "stopped") == ""
    assert hint("cancel", "imitate") == ""


def test_a_command_with_a_transition_has_no_hint_needed_and_the_rest_mostly_do() -> None:
    """Where an intent has no transition at all in a state, the child hears why (or it
    is one of the few that need no word: freeze, resume, cancel, yes/no, name)."""
    by_state = triggers_by_state()
    quiet = {"freeze", "resume", "cancel", "yes", "no", "teach_by_touch"}
    silent = [
        (intent, state)
        for state in STATES
        for intent in INTENTS
        if intent not in by_state[state] and intent not in quiet and not hint(intent, state)
    ]
    assert silent == [], silent


def test_the_check_of_taken_transitions_catches_one_not_in_the_table() -> None:
    assert taken("imitate", "query", "record")
    assert not taken("imitate", "query", "reproduce")
    assert transitions_seen.not_in_table(
        [("imitate", "query", "record"), ("idle", "query", "record")]
    ) == [("idle", "query", "record")]


def test_machine_and_table_agree_on_the_triggers_of_each_state() -> None:
    r = rig()
    machine = r.machine.machine
    for state in STATES:
        from_machine = {
            name for name, event in machine.events.items() if event.transitions.get(state)
        }
        assert from_machine == set(triggers_by_state()[state]), state


@pytest.mark.parametrize("row", range(len(TRANSITIONS)))
def test_table_rows_are_well_formed(row: int) -> None:
    t = TRANSITIONS[row]
    assert set(t) <= {"trigger", "source", "dest", "conditions", "unless", "before", "after"}
    assert "dest" in t
