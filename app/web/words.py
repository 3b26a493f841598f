"""What the page says: the machine's states, the commands and the events in words a
therapist understands (plain English, no state names). Pure functions and tables."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Final

from fsm.commands import PHRASES, SLOT, display_name

#: Each state: (what the robot is doing, what can be done now).
STATE_WORDS: Final[Mapping[str, tuple[str, str]]] = {
    "starting": ("Getting ready", "naomi is starting; this takes a few seconds."),
    "idle": ("Waiting for the child", "Nobody is in front of the camera."),
    "imitate": ("Watching and copying", "The robot mirrors the child's arms."),
    "record": ("Recording the movement", "The child shows the movement now."),
    "classify": ("Thinking", "Does the robot know this movement?"),
    "confirm": ("Asking: is it this one?", "Answer yes or no."),
    "reproduce": ("Showing the movement", "The robot performs a movement."),
    "listen": ("Waiting for a demonstration", "Press Start, then the child shows the movement."),
    "record_demo": ("Recording a demonstration", "Press End demonstration when it is over."),
    "learn": ("Learning the new movement", "This takes a moment."),
    "kinesthetic": ("Learning by touch", "Move the robot's arms, then press End demonstration."),
    "stopped": ("Stopped", "The robot does not move. Press Resume to go on."),
    "game_show": ("Copy me: the robot shows", "Watch the robot's movement."),
    "game_copy": ("Copy me: the child copies", "The child copies the movement now."),
    "game_score": ("Copy me: scoring", "How close was the copy?"),
}


@dataclass(frozen=True)
class Command:
    """One command button: the intent it sends, its label, and what it needs
    (``movement``: a stored movement chosen; ``name``: a new name typed)."""

    intent: str
    label: str
    needs: str | None = None


#: The buttons, in the order shown. Intents the grammar does not have are left out.
COMMANDS: Final[tuple[Command, ...]] = (
    Command("query", "Do you know this movement?"),
    Command("teach", "Learn a new movement"),
    Command("teach_by_touch", "Learn by touch"),
    Command("start", "Start demonstration"),
    Command("stop", "End demonstration"),
    Command("done", "Done teaching"),
    Command("name", "Name it", "name"),
    Command("yes", "Yes"),
    Command("no", "No"),
    Command("cancel", "Cancel"),
    Command("show", "Show me", "movement"),
    Command("play", "Play copy me"),
    Command("stop_game", "Stop the game"),
)
#: Intents with a button of their own (beside the stop button) or none (freeze is the
#: stop button itself, which sends ``control/estop``).
RESUME: Final = "resume"


def available_commands(lang: str) -> list[Command]:
    """The buttons the grammar of ``lang`` has a phrase for (e.g. ``play`` only where
    the copy-me game exists)."""
    table = PHRASES.get(lang, PHRASES["en"])
    return [c for c in COMMANDS if c.intent in table]


def utterance(intent: str, lang: str, argument: str | None = None) -> str:
    """The canonical phrase of ``intent`` in ``lang`` ("show me {name}" with the
    argument filled in, ``big_wave`` spoken as "big wave"). Raises ValueError for an
    unknown intent or a missing argument."""
    table = PHRASES.get(lang)
    if table is None or intent not in table:
        raise ValueError(f"unknown command {intent!r}")
    phrase = table[intent][0]
    if SLOT in phrase:
        if not argument:
            raise ValueError(f"the command {intent!r} needs a name")
        return phrase.replace(SLOT, display_name(argument))
    return phrase


def describe_state(state: str, *, demos: int = 0, asking: str | None = None) -> tuple[str, str]:
    """(title, hint) for ``state``; ``demos`` demonstrations recorded in this lesson,
    ``asking`` the movement the robot asks about (state ``confirm``)."""
    if state == "listen" and demos == 0:
        return "Waiting for the first demonstration", STATE_WORDS["listen"][1]
    if state == "listen":
        return (f"Waiting for demonstration {demos + 1}",
                "Press Start for another one, or Done teaching.")
    if state == "record_demo":
        return f"Recording demonstration {demos + 1}", STATE_WORDS["record_demo"][1]
    if state == "confirm" and asking:
        return f"Asking: is it {display_name(asking)}?", "Answer yes or no."
    if state in STATE_WORDS:
        return STATE_WORDS[state]
    return state.replace("_", " ").capitalize(), ""


def percent(confidence: Any) -> str:
    """0.873 → "87 %" (empty when not a number)."""
    if isinstance(confidence, bool) or not isinstance(confidence, int | float):
        return ""
    return f"{round(100 * max(0.0, min(1.0, float(confidence))))} %"


def _name(value: Any) -> str:
    return display_name(str(value)) if value else "?"


def describe_recognition(kind: str, fields: Mapping[str, Any]) -> str | None:
    """The last recognition in words, from an ``events`` message (None: not one)."""
    conf = percent(fields.get("confidence"))
    sure = f" (confidence {conf})" if conf else ""
    if kind == "recognized":
        how = ", confirmed" if fields.get("confirmed") else ""
        return f"Recognised {_name(fields.get('movement'))}{sure}{how}"
    if kind == "confirm":
        return f"Not sure: is it {_name(fields.get('movement'))}?{sure}"
    if kind == "unknown":
        best = fields.get("best")
        closest = f" — closest: {_name(best)}{f' ({conf})' if conf else ''}" if best else ""
        return f"A movement it does not know{closest}"
    return None


def describe_event(kind: str, fields: Mapping[str, Any]) -> str | None:
    """One line of the page's log for an ``events`` message (None: not worth a line)."""
    recognition = describe_recognition(kind, fields)
    if recognition is not None:
        return recognition
    movement = _name(fields.get("movement"))
    texts: dict[str, str] = {
        "demo_recorded": f"Demonstration {fields.get('n', '?')} recorded",
        "demo_rejected": f"Demonstration {fields.get('n', '?')} looked different: left out",
        "learned": f"Learned a new movement from {fields.get('demos', '?')} demonstrations",
        "named": (f"Renamed {_name(fields.get('previous'))} to {movement}"
                  if fields.get("previous") else f"Named it {movement}"),
        "reproduced": f"Showed {movement}",
        "cancelled": "Cancelled",
        "timeout": "Nobody answered: back to copying",
        "user_found": "The child is in view",
        "user_lost": "The child left the camera's view",
        "estop": "STOPPED (emergency stop)",
        "resumed": "Resumed",
        "deleted": f"Deleted {movement}",
        "imported": f"Imported {movement}",
        "robot_link": ("The robot is connected" if fields.get("up")
                       else "The robot is not connected"),
        "child": f"Session for {fields.get('child') or 'no child'}",
        "child_added": f"Added the child {fields.get('child', '?')}",
        "game_started": "Copy me: the game started",
        "game_score": (f"Copy me: {movement} — {percent(fields.get('score'))}"
                       f"{' · ' + str(fields['words']) if fields.get('words') else ''}"),
        "game_ended": (f"Copy me: game over, {fields.get('played', '?')} played, "
                       f"mean {percent(fields.get('mean_score'))}"),
    }
    if kind == "error":
        return f"Problem: {fields.get('reason', 'unknown')}"
    return texts.get(kind)


#: Intents the table takes in a state only shortly after something happened (a name
#: just after learning): not suggested there.
NOT_SUGGESTED: Final[frozenset[tuple[str, str]]] = frozenset(
    {("idle", "name"), ("imitate", "name"), ("reproduce", "name")})


def suggested(state: str, by_state: Mapping[str, frozenset[str]],
              intents: Sequence[str]) -> list[str]:
    """The intents among ``intents`` that do something in ``state`` (from the table)."""
    there = by_state.get(state, frozenset())
    return [i for i in intents if i in there and (state, i) not in NOT_SUGGESTED]
