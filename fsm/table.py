"""The interaction state machine as data (ARCHITECTURE.md §4).

Everything the machine decides is here: which trigger leads from which state where,
under which conditions, and what is done on the way (``before``/``after`` callbacks;
``dest: None`` marks an internal transition, which stays in the state). The daemon's
machine (:class:`fsm.machine.Interaction`) and the diagram (``naomi fsm --mermaid``) are
both built from :data:`TRANSITIONS`; the controller only turns inputs into triggers.
Conditions and callbacks are methods of :class:`~fsm.machine.Interaction`, checked to
exist by the tests. Destinations that depend on whether a user is tracked come in
pairs: ``imitate`` when ``user_present``, else ``idle``.

Besides the transitions, three small tables say what a state does continuously or
says when a command does not apply:

* :data:`MIRRORING` / :data:`RECORDING`: states in which skeleton frames are mirrored to
  the robot / recorded into the window (per-frame work, outside ``transitions``);
  :data:`FRAME_TRIGGERS`: triggers tried on every frame in the states that have them;
* :data:`TIMED`: states whose timeout starts when they are entered;
* :data:`HINTS`: the spoken hint for a command that is ignored in a state.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Final

from adapters.messages import INTENTS, STATES

#: States that wait for something and therefore carry a timeout (all but idle,
#: imitate and stopped). ``record`` ends with its own window timer.
WAITING: Final[tuple[str, ...]] = (
    "classify",
    "confirm",
    "reproduce",
    "listen",
    "record_demo",
    "learn",
    "kinesthetic",
)
#: The copy-me game's states: the robot shows a movement (``game_show``, timed like
#: ``reproduce``), the child copies it (``game_copy``, its own window), the copy is
#: scored (``game_score``, timed).
GAME: Final[tuple[str, ...]] = ("game_show", "game_copy", "game_score")
#: Waiting states whose timeout starts on entry (``reproduce`` and ``game_show`` arm
#: their own: the motion's duration plus the timeout).
TIMED: Final[frozenset[str]] = (frozenset(WAITING) - {"reproduce"}) | {"game_score"}
#: States in which the robot mirrors the user's arms, frame by frame.
MIRRORING: Final[frozenset[str]] = frozenset(
    {"imitate", "record", "confirm", "listen", "record_demo", "game_copy"}
)
#: States in which skeleton frames are recorded (the query window, a demonstration,
#: a copy).
RECORDING: Final[frozenset[str]] = frozenset({"record", "record_demo", "game_copy"})
#: Triggers tried on every skeleton frame (their conditions look at the frame).
FRAME_TRIGGERS: Final[tuple[str, ...]] = ("calibrated",)

#: Every trigger that is not an intent: internal events of the controller.
INTERNAL_TRIGGERS: Final[tuple[str, ...]] = (
    "user_found",
    "user_lost",
    "calibrated",
    "window_done",
    "known",
    "ask",
    "unknown",
    "nothing_seen",
    "bare_name",
    "learned",
    "learn_failed",
    "name_timeout",
    "motion_done",
    "scored",
    "robot_lost",
    "robot_back",
    "timeout",
    "fault",
)

Transition = dict[str, Any]


def _left_out(source: str, demo: str) -> list[Transition]:
    """A take unlike the others, in ``source`` (``demo``: "window" or "touch"): learn
    from the others when leaving the odd one out leaves enough (``stop``) or the lesson
    is over (``done``); the robot says which one it left out."""
    left_out = ["drop_disagreeing_demo", "say_demo_left_out"]
    return [
        {
            "trigger": "stop",
            "source": source,
            "dest": "learn",
            "conditions": f"{demo}_demo_odd_left_out_completes",
            "before": list(left_out),
        },
        {
            "trigger": "done",
            "source": source,
            "dest": "learn",
            "unless": f"{demo}_demo_agrees",
            "before": list(left_out),
        },
    ]


def _back(
    trigger: str | list[str], source: str | list[str], *, safe_posture: bool = True,
    **extra: Any,
) -> list[Transition]:
    """``trigger`` from ``source`` back to ``imitate`` (user tracked) or ``idle`` (then
    the robot goes to its safe posture, unless ``safe_posture`` is false)."""
    conditions = extra.pop("conditions", [])
    conditions = [conditions] if isinstance(conditions, str) else list(conditions)
    after = extra.pop("after", [])
    after = [after] if isinstance(after, str) else list(after)
    return [
        {
            "trigger": trigger,
            "source": source,
            "dest": "imitate",
            "conditions": [*conditions, "user_present"],
            **({"after": after} if after else {}),
            **extra,
        },
        {
            "trigger": trigger,
            "source": source,
            "dest": "idle",
            **({"conditions": conditions} if conditions else {}),
            "after": [*after, "go_safe_posture"] if safe_posture else after,
            **extra,
        },
    ]


_NOT_STOPPED: Final[list[str]] = [s for s in STATES if s != "stopped"]
#: Everything but stopped and the game (whose rows also end the game).
_NOT_STOPPED_OR_GAME: Final[list[str]] = [s for s in _NOT_STOPPED if s not in GAME]
#: States that take a name for the movement being taught.
_TEACHING: Final[list[str]] = ["listen", "record_demo", "kinesthetic"]
#: States in which a just-learned movement may still be (re)named.
_AFTER_LEARNING: Final[list[str]] = ["idle", "imitate", "reproduce"]

TRANSITIONS: Final[list[Transition]] = [
    # 1. a user comes and goes; the robot must be there to play
    {
        "trigger": "user_found",
        "source": "idle",
        "dest": "imitate",
        "conditions": "robot_ready",
        "unless": "calibration_required",
        "after": "say_greet",
    },
    {
        "trigger": "user_found",
        "source": "idle",
        "dest": None,
        "unless": "robot_ready",
        "after": "say_robot_missing",
    },
    {
        "trigger": "calibrated",
        "source": "idle",
        "dest": "imitate",
        "conditions": ["calibration_required", "calibration_pose_held", "robot_ready"],
        "after": "say_greet",
    },
    {
        "trigger": "user_lost",
        # classify and confirm too: their answer would ask an empty room to teach it;
        # learn, reproduce and kinesthetic finish what they do (then idle)
        "source": ["imitate", "record", "classify", "confirm", "listen", "record_demo"],
        "dest": "idle",
        "after": ["say_user_lost", "go_safe_posture"],
    },
    {
        "trigger": "user_lost",
        "source": list(GAME),
        "dest": "idle",
        "after": ["end_game", "say_user_lost", "go_safe_posture"],
    },
    # 2. "do you know this movement?"
    {"trigger": "query", "source": "imitate", "dest": "record"},
    {"trigger": "window_done", "source": "record", "dest": "classify"},
    {"trigger": "known", "source": "classify", "dest": "reproduce", "before": "play_recognized"},
    {"trigger": "ask", "source": "classify", "dest": "confirm", "after": "ask_confirmation"},
    {
        "trigger": "unknown",
        "source": "classify",
        "dest": "listen",
        "before": "begin_lesson_from_query",
        "after": "say_unknown",
    },
    *_back("nothing_seen", "classify", after="say_nothing_seen"),
    # 2b. "Is it goodbye?" (a plausible answer): yes → reproduce it, no → teach it
    {"trigger": "yes", "source": "confirm", "dest": "reproduce", "before": "play_confirmed"},
    {
        "trigger": "no",
        "source": "confirm",
        "dest": "listen",
        "before": "begin_lesson_from_query",
        "after": "say_confirm_no",
    },
    # 3. teaching by demonstration
    {
        "trigger": "teach",
        "source": "imitate",
        "dest": "listen",
        "before": "forget_lesson",
        "after": "say_teach_intro",
    },
    {"trigger": "yes", "source": "listen", "dest": None, "after": "say_teach_intro"},
    *_back("no", "listen", after="say_cancelled"),
    {"trigger": "start", "source": "listen", "dest": "record_demo"},
    # a demonstration unlike the others is dropped and another asked for; when the odd
    # one was a kept one and enough are left without it, or the lesson is "done", the
    # others are learned
    *_left_out("record_demo", "window"),
    {
        "trigger": "stop",
        "source": "record_demo",
        "dest": "listen",
        "unless": "window_demo_agrees",
        "before": "drop_disagreeing_demo",
        "after": "say_demo_disagrees",
    },
    {
        "trigger": "stop",
        "source": "record_demo",
        "dest": "learn",
        "conditions": "demos_complete_with_window",
        "before": "keep_window_demo",
    },
    {
        "trigger": "stop",
        "source": "record_demo",
        "dest": "listen",
        "before": "keep_window_demo",
        "after": "say_demo_stop",
    },
    {
        "trigger": "done",
        "source": "record_demo",
        "dest": "learn",
        "conditions": "has_demos_with_window",
        "before": "keep_window_demo",
    },
    {"trigger": "done", "source": "listen", "dest": "learn", "conditions": "has_demos"},
    # 4. kinesthetic teaching: the robot's arms are moved by hand
    {
        "trigger": "teach_by_touch",
        "source": ["idle", "imitate"],
        "dest": "kinesthetic",
        "conditions": "robot_ready",
        "before": "forget_lesson",
    },
    {
        "trigger": "teach_by_touch",
        "source": "listen",  # keeps a name already given, not skeleton demonstrations
        "dest": "kinesthetic",
        "conditions": "robot_ready",
        "before": "forget_demos",
    },
    *_left_out("kinesthetic", "touch"),
    {
        "trigger": "stop",
        "source": "kinesthetic",
        "dest": None,
        "unless": "touch_demo_agrees",
        "after": ["drop_disagreeing_demo", "say_demo_disagrees"],
    },
    {
        "trigger": "stop",
        "source": "kinesthetic",
        "dest": "learn",
        "conditions": "demos_complete_with_touch",
        "before": "keep_touch_demo",
    },
    {"trigger": "stop", "source": "kinesthetic", "dest": None, "after": "end_touch_demo"},
    {"trigger": "start", "source": "kinesthetic", "dest": None, "after": "begin_touch_demo"},
    {
        "trigger": "done",
        "source": "kinesthetic",
        "dest": "learn",
        "conditions": "has_demos_with_touch",
        "before": "keep_touch_demo",
    },
    # naming: while teaching the name is kept for the lesson
    {"trigger": "name", "source": _TEACHING, "dest": None, "after": "keep_name"},
    # learning ends by announcing the new movement under its name and reproducing it:
    # when learning is done before the name came, wait for it (``name`` timeout)
    {
        "trigger": "learned",
        "source": "learn",
        "dest": "reproduce",
        "conditions": "has_name",
        "before": "play_learned",
    },
    {"trigger": "learned", "source": "learn", "dest": None, "after": "await_name"},
    {
        "trigger": "name",
        "source": "learn",
        "dest": "reproduce",
        "conditions": "learning_done",
        "before": ["keep_name", "play_learned"],
    },
    {
        "trigger": "bare_name",
        "source": "learn",
        "dest": "reproduce",
        "conditions": ["name_asked", "learning_done"],
        "before": ["keep_name", "play_learned"],
    },
    {"trigger": "name", "source": "learn", "dest": None, "after": "keep_name"},
    {
        "trigger": "bare_name",
        "source": "learn",
        "dest": None,
        "conditions": "name_asked",
        "after": "keep_name",
    },
    {"trigger": "name_timeout", "source": "learn", "dest": "reproduce", "before": "play_learned"},
    *_back("learn_failed", "learn", after="say_error"),
    # a name shortly after learning renames the movement (also while it plays)
    {
        "trigger": "name",
        "source": _AFTER_LEARNING,
        "dest": None,
        "conditions": "naming_open",
        "after": "rename_learned",
    },
    {
        "trigger": "bare_name",
        "source": _AFTER_LEARNING,
        "dest": None,
        "conditions": ["name_asked", "naming_open"],
        "after": "rename_learned",
    },
    # 5. "show me <name>"
    {
        "trigger": "show",
        "source": ["idle", "imitate"],
        "dest": None,
        "unless": "requested_known",
        "after": "say_show_unknown",
    },
    {
        "trigger": "show",
        "source": ["idle", "imitate"],
        "dest": "reproduce",
        "conditions": "robot_ready",
        "before": "play_requested",
    },
    *_back("motion_done", "reproduce", conditions="motion_ok", before="report_reproduced"),
    *_back("motion_done", "reproduce", before="report_reproduced", after="say_motion_failed"),
    # 8. the copy-me game: the robot shows a movement of the library, the child copies
    # it, the copy is scored and praised, the next one; N movements make a round
    {
        "trigger": "play",
        "source": "imitate",
        "dest": "game_show",
        "conditions": ["robot_ready", "game_possible"],
        "before": "begin_game",
    },
    {"trigger": "play", "source": "imitate", "dest": None, "unless": "game_possible",
     "after": "say_game_unavailable"},
    {"trigger": "motion_done", "source": "game_show", "dest": "game_copy",
     "conditions": "motion_ok"},
    *_back("motion_done", "game_show", after=["end_game", "say_motion_failed"]),
    {"trigger": "window_done", "source": "game_copy", "dest": "game_score"},
    # "stop"/"done" while copying: the child has finished, score it now
    {"trigger": ["stop", "done"], "source": "game_copy", "dest": "game_score"},
    {
        "trigger": "scored",
        "source": "game_score",
        "dest": "game_show",
        "conditions": "game_has_next",
        "before": ["report_score", "next_game_movement"],
    },
    *_back("scored", "game_score", before="report_score", after="finish_game"),
    {
        "trigger": "nothing_seen",
        "source": "game_score",
        "dest": "game_show",
        "conditions": "game_has_next",
        "before": ["say_copy_not_seen", "next_game_movement"],
    },
    *_back("nothing_seen", "game_score", before="say_copy_not_seen", after="finish_game"),
    *_back(["stop_game", "cancel"], list(GAME), after=["end_game", "say_game_stopped"]),
    *_back("timeout", list(GAME), after=["end_game", "say_timeout"]),
    {"trigger": "freeze", "source": list(GAME), "dest": "stopped", "before": "end_game",
     "after": "report_estop"},
    {"trigger": "fault", "source": list(GAME), "dest": "stopped", "before": "end_game",
     "after": "say_error"},
    {"trigger": "robot_lost", "source": list(GAME), "dest": "idle",
     "after": ["end_game", "say_robot_lost"]},
    # giving up
    *_back(
        "cancel",
        ["record", "classify", "confirm", "reproduce", "listen", "record_demo", "kinesthetic"],
        after="say_cancelled",
    ),
    *_back("timeout", ["record", *WAITING], after="say_timeout"),
    # 6. safety
    {"trigger": "freeze", "source": _NOT_STOPPED_OR_GAME, "dest": "stopped",
     "after": "report_estop"},
    {"trigger": "fault", "source": _NOT_STOPPED_OR_GAME, "dest": "stopped",
     "after": "say_error"},
    # (resuming without a user: the arms stay where the stop left them)
    *_back("resume", "stopped", safe_posture=False, after="say_resumed"),
    # 7. the robot's link: without it nothing can be played: wait in idle, saying so
    # once (a lesson being learned is stored, not played); stopped stays stopped
    {
        "trigger": "robot_lost",
        "source": [s for s in _NOT_STOPPED_OR_GAME if s != "idle"],
        "dest": "idle",
        "after": "say_robot_lost",
    },
    {"trigger": "robot_lost", "source": ["idle", "stopped"], "dest": None,
     "after": "say_robot_lost"},
    {
        "trigger": "robot_back",
        "source": "idle",
        "dest": "imitate",
        "conditions": "user_present",
        "unless": "calibration_required",
        "after": "say_robot_back",
    },
    {"trigger": "robot_back", "source": ["idle", "stopped"], "dest": None,
     "after": "say_robot_back"},
]

#: Intents that may trigger a transition directly (``name`` carries an argument; the
#: controller turns a bare name into ``bare_name``).
INTENT_TRIGGERS: Final[frozenset[str]] = frozenset(INTENTS)

#: The spoken hint when an intent is ignored: (intent or "*", state or "*") → line id,
#: most specific first; an intent that has no entry is ignored silently. The robot's
#: absence comes before everything (see :data:`ROBOT_HINT`).
HINTS: Final[Mapping[tuple[str, str], str]] = {
    ("*", "stopped"): "hint_stopped",
    ("play", "game_show"): "hint_playing",
    ("play", "game_copy"): "hint_playing",
    ("play", "game_score"): "hint_playing",
    ("*", "game_show"): "hint_game",
    ("*", "game_copy"): "hint_game",
    ("*", "game_score"): "hint_game",
    ("play", "idle"): "hint_no_user",
    ("stop_game", "*"): "hint_no_game",
    ("*", "confirm"): "hint_yes_no",
    ("*", "classify"): "busy",
    ("*", "learn"): "busy",
    ("*", "record"): "busy",
    ("*", "reproduce"): "busy",
    ("query", "idle"): "hint_no_user",
    ("teach", "idle"): "hint_no_user",
    ("name", "*"): "hint_name",
    ("done", "listen"): "hint_show_first",
    ("stop", "listen"): "hint_show_first",
    ("start", "record_demo"): "hint_recording",
    ("start", "*"): "hint_teach_first",
    ("stop", "*"): "hint_teach_first",
    ("done", "*"): "hint_teach_first",
    ("query", "*"): "hint_teaching",
    ("teach", "*"): "hint_teaching",
    ("show", "*"): "hint_teaching",
    ("play", "*"): "hint_teaching",
}
#: Intents ignored without a word wherever they do nothing: freeze (already stopped),
#: resume (nothing to resume), an answer to no question.
SILENT: Final[frozenset[str]] = frozenset({"freeze", "resume", "yes", "no"})
#: Intents that need the robot: ignored while it is away, with this hint.
ROBOT_INTENTS: Final[frozenset[str]] = frozenset(
    {"query", "teach", "teach_by_touch", "show", "play"}
)
ROBOT_HINT: Final = "robot_missing"


def hint(intent: str, state: str) -> str:
    """The line id of the hint for ``intent`` ignored in ``state`` ("" for none)."""
    if intent in SILENT:
        return ""
    for key in ((intent, state), ("*", state), (intent, "*")):
        if key in HINTS:
            return HINTS[key]
    return ""


def _flat(value: Any) -> list[str]:
    if value is None:
        return []
    return [value] if isinstance(value, str) else list(value)


def triggers() -> list[str]:
    """Every trigger name used in the table, in order of first appearance."""
    seen: dict[str, None] = {}
    for t in TRANSITIONS:
        for trig in _flat(t["trigger"]):
            seen.setdefault(trig, None)
    return list(seen)


def expanded() -> list[Transition]:
    """:data:`TRANSITIONS` with one trigger and one source per entry, in table order
    (what ``transitions`` is given; list-valued fields are lists)."""
    out = []
    for t in TRANSITIONS:
        for trig in _flat(t["trigger"]):
            for src in _flat(t["source"]):
                row = {k: v for k, v in t.items() if k not in ("trigger", "source")}
                out.append({"trigger": trig, "source": src, **row})
    return out


def triggers_by_state() -> dict[str, frozenset[str]]:
    """The triggers each state has at least one transition for."""
    out: dict[str, set[str]] = {s: set() for s in STATES}
    for t in expanded():
        out[t["source"]].add(t["trigger"])
    return {s: frozenset(v) for s, v in out.items()}


def callbacks() -> set[str]:
    """Every condition and callback name the table uses (methods of the model)."""
    names: set[str] = set()
    for t in TRANSITIONS:
        for key in ("conditions", "unless", "before", "after", "prepare"):
            names.update(_flat(t.get(key)))
    return names


def taken(previous: str, trigger: str, state: str) -> bool:
    """Whether some transition of the table leads from ``previous`` to ``state`` on
    ``trigger`` (a published state change; internal transitions publish none)."""
    return any(
        t["trigger"] == trigger and t["source"] == previous and t["dest"] == state
        for t in expanded()
    )


def mermaid() -> str:
    """The state diagram in Mermaid syntax, generated from :data:`TRANSITIONS`: every
    transition with its conditions (internal ones as self-loops), and what each state
    does with the skeleton stream as a note."""
    from transitions.extensions import GraphMachine

    class _Model:  # conditions are named, never evaluated here
        pass

    model: Any = _Model()
    GraphMachine(
        model=model,
        states=list(STATES),
        transitions=[
            {k: v for k, v in t.items() if k not in ("before", "after")} for t in expanded()
        ],
        initial="idle",
        auto_transitions=False,
        graph_engine="mermaid",
        show_conditions=True,
        title="naomi interaction",
    )
    text: str = model.get_graph().draw(None)
    notes = []
    for state in STATES:
        does = [w for w, s in (("mirrors the arms", MIRRORING), ("records frames", RECORDING))
                if state in s]
        if state in TIMED or state == "reproduce":
            does.append("times out")
        if does:
            notes.append(f"  note right of {state} : {', '.join(does)}")
    return text.rstrip("\n") + "\n" + "\n".join(notes) + "\n"
