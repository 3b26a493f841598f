"""Every flow of the interaction machine (ARCHITECTURE.md §4), on its public fakes."""

from __future__ import annotations

import itertools
from typing import Any

import pytest

from adapters.messages import STATES
from fsm.commands import display_name
from fsm.fakes import HeldBackground, simple_motion
from fsm.machine import Latched, MotionFinished
from fsm.table import TRANSITIONS, WAITING, mermaid, triggers
from tests.fsm_helpers import Rig, answer, rig


def to_imitate(r: Rig) -> None:
    r.frames(0.2)
    assert r.state == "imitate"


def teach_one_demonstration(r: Rig) -> None:
    """From tracking the user: "learn this movement", one demonstration of 1 s."""
    to_imitate(r)
    r.hear("learn this movement")
    r.hear("start")
    r.frames(1.0)
    r.hear("stop")


def finish_motion(r: Rig, ok: bool = True) -> None:
    play = [c for c in r.robot.calls if c[0] == "play"][-1]
    r.machine.post(MotionFinished(play[1][0], ok))
    r.machine.drain()


# --------------------------------------------------------------------------- tracking


def test_user_found_starts_imitation_and_mirrors_every_frame() -> None:
    r = rig()
    assert r.state == "idle"
    r.frames(1.0)
    assert r.state == "imitate"
    assert r.emitter.states[0] == ("imitate", "idle", "user_found")
    assert "user_found" in r.emitter.kinds()
    assert r.speech.ids()[0] == "greet"
    # every frame after the first (which found the user) is mirrored
    assert len(r.robot.commands) >= r.sent - 1
    assert {"LShoulderPitch", "RShoulderPitch", "RElbowRoll"} <= set(r.robot.commands[-1])


def test_user_lost_goes_back_to_idle_after_the_configured_time() -> None:
    r = rig(user_lost_seconds=1.5)
    to_imitate(r)
    r.wait(1.0)
    assert r.state == "imitate"
    r.wait(1.0)
    assert r.state == "idle"
    assert "user_lost" in r.emitter.kinds()
    assert "user_lost" in r.speech.ids()
    assert ("safe_posture", ()) in r.robot.calls


def test_time_scale_shortens_the_waits() -> None:
    r = rig(user_lost_seconds=2.0, time_scale=0.1)
    to_imitate(r)
    r.wait(0.3)
    assert r.state == "idle"


def test_frames_without_a_torso_are_not_a_user() -> None:
    r = rig()
    from fsm.machine import Frame

    r.machine.post(Frame(0.0, {"head": (0.0, 1.0, 2.0)}, r.clock.now))
    r.machine.drain()
    assert r.state == "idle"


def test_calibration_pose_required_by_config() -> None:
    calls: list[float] = []

    def detector(frame: Any, t: float) -> bool:
        calls.append(t)
        return len(calls) >= 30

    r = rig(require_calibration=True)
    r.machine._detector = detector
    r.frames(0.5)
    assert r.state == "idle"
    assert "user_found" in r.emitter.kinds()  # found, but not calibrated yet
    r.frames(1.0)
    assert r.state == "imitate"
    assert r.emitter.states[-1][2] == "calibrated"


# --------------------------------------------------------------------------- query


def test_query_known_movement_is_reproduced() -> None:
    r = rig(record_seconds=5.0)
    r.library.known["goodbye"] = simple_motion()
    r.library.answer = answer("goodbye", confidence=0.93)
    to_imitate(r)
    r.hear("do you know this movement?")
    assert r.state == "record"
    r.frames(4.9)
    assert r.state == "record"
    r.frames(0.2)
    assert r.state == "reproduce"
    assert r.emitter.path()[-3:] == ["record", "classify", "reproduce"]
    ev = next(e for e in r.emitter.events if e["kind"] == "recognized")
    assert ev["movement"] == "goodbye" and ev["confidence"] == pytest.approx(0.93)
    assert ("recognized", {"movement": "goodbye"}) in r.speech.lines
    assert r.robot.playing is not None
    finish_motion(r)
    assert r.state == "imitate"
    assert any(e["kind"] == "reproduced" and e["movement"] == "goodbye" for e in r.emitter.events)


def test_query_window_is_what_was_recorded_after_the_question() -> None:
    seen: list[Any] = []
    r = rig(record_seconds=2.0)

    def decide(frames: Any) -> Any:
        seen.append(frames)
        return answer(None)(frames)

    r.library.answer = decide
    to_imitate(r)
    r.frames(1.0)  # before the question: not part of the window
    r.hear("do you know this movement")
    r.frames(2.1)
    assert len(seen) == 1
    assert seen[0].shape[1:] == (15, 3)
    assert 55 <= seen[0].shape[0] <= 63  # 2 s at 30 Hz


def test_query_with_nobody_moving_says_nothing_seen() -> None:
    r = rig(record_seconds=1.0, user_lost_seconds=5.0)
    to_imitate(r)
    r.hear("do you know this movement")
    r.wait(1.1)  # no frames during the window
    assert r.state == "imitate"
    assert "nothing_seen" in r.speech.ids()


def test_unknown_movement_asks_to_be_taught_then_learns_three_demos() -> None:
    r = rig(record_seconds=1.0)
    r.library.answer = answer(None, best="goodbye", confidence=0.3)
    to_imitate(r)
    r.hear("do you know this movement")
    r.frames(1.1)
    assert r.state == "listen"
    unknown = next(e for e in r.emitter.events if e["kind"] == "unknown")
    assert unknown["best"] == "goodbye"
    assert "unknown" in r.speech.ids()
    for n in (1, 2, 3):
        r.hear("start")
        assert r.state == "record_demo"
        r.frames(1.5)
        r.hear("stop")
        if n < 3:
            assert r.state == "listen"
            assert ("demo_stop", {"n": n}) in r.speech.lines
    # learning ran inline and is stored; the robot waits for the name it asked for
    assert r.state == "learn"
    assert "ask_name" in r.speech.ids() and "learned" not in r.speech.ids()
    assert [e["n"] for e in r.emitter.events if e["kind"] == "demo_recorded"] == [1, 2, 3]
    learned = next(e for e in r.emitter.events if e["kind"] == "learned")
    assert learned["demos"] == 3
    name, demos = r.library.learned[0]
    assert name == learned["movement"] and len(demos) == 3
    r.hear("call it hop")
    assert r.state == "reproduce"  # announced under its name, then it plays
    assert ("learned", {"movement": "hop"}) in r.speech.lines
    assert all(d.space == "body" and d.values.shape[1:] == (15, 3) for d in demos)
    assert "learn" in r.emitter.path()
    finish_motion(r)
    assert r.state == "imitate"


def test_name_given_while_teaching_names_the_movement() -> None:
    r = rig(demos_to_learn=2)
    to_imitate(r)
    r.hear("learn this movement")
    assert r.state == "listen"
    r.hear("call it big wave")
    for _ in range(2):
        r.hear("start")
        r.frames(1.0)
        r.hear("stop")
    assert r.library.learned[0][0] == "big_wave"
    assert "ask_name" not in r.speech.ids()


def test_name_after_learning_renames_within_the_window_only() -> None:
    r = rig(demos_to_learn=1)
    teach_one_demonstration(r)
    assert "ask_name" in r.speech.ids()
    default = r.library.learned[0][0]
    r.hear("call it hop")
    assert "hop" in r.library.known and default not in r.library.known
    named = [e for e in r.emitter.events if e["kind"] == "named"][-1]
    assert named == {"kind": "named", "movement": "hop", "previous": default}
    r.wait(20.0)
    r.hear("call it skip")
    assert "skip" not in r.library.known


def test_learning_waits_for_the_name_before_announcing_it() -> None:
    """The lesson is learned before the name came: nothing is announced until the
    name (then under that name), or until the name timeout (then the default name)."""
    r = rig(demos_to_learn=1, timeouts={"name": 8.0, "learn": 30.0, "reproduce": 60.0})
    teach_one_demonstration(r)
    assert r.state == "learn" and r.library.learned  # stored (``learned`` event) …
    assert "learned" in r.emitter.kinds()
    assert "learned" not in r.speech.ids() and r.robot.playing is None  # … not announced
    r.wait(7.9)
    assert r.state == "learn"
    r.hear("call it hop")
    assert r.state == "reproduce"
    assert ("learned", {"movement": "hop"}) in r.speech.lines
    assert r.emitter.states[-1] == ("reproduce", "learn", "name")

    r2 = rig(demos_to_learn=1)
    teach_one_demonstration(r2)
    default = r2.library.learned[0][0]
    r2.wait(8.1)  # nobody names it: the default name
    assert r2.state == "reproduce"
    assert ("learned", {"movement": display_name(default)}) in r2.speech.lines
    assert r2.emitter.states[-1][2] == "name_timeout"


def test_name_given_while_the_new_movement_plays_names_its_reproduction() -> None:
    """The name came only after the name timeout: the movement plays under its default
    name, is renamed meanwhile, and its reproduction is reported under the new name."""
    r = rig(demos_to_learn=1)
    teach_one_demonstration(r)
    r.frames(8.1)  # the child stays in view
    assert r.state == "reproduce"
    default = r.library.learned[0][0]
    r.hear("call it hop")
    finish_motion(r)
    reproduced = [e for e in r.emitter.events if e["kind"] == "reproduced"][-1]
    assert reproduced["movement"] == "hop" and default != "hop"
    assert r.state == "imitate"


def test_bare_name_answers_the_question() -> None:
    r = rig(demos_to_learn=1)
    teach_one_demonstration(r)
    r.hear("Twirl")
    assert "twirl" in r.library.known


def test_done_ends_teaching_early_and_short_demos_do_not_count() -> None:
    r = rig(demos_to_learn=3)
    to_imitate(r)
    r.hear("teach you a new movement" if False else "learn this movement")
    r.hear("start")
    r.frames(0.2)  # too short
    r.hear("stop")
    assert r.state == "listen"
    assert "demo_too_short" in r.speech.ids()
    assert r.machine.demos == []
    r.hear("done")  # nothing to learn from yet
    assert r.state == "listen"
    r.hear("start")
    r.frames(1.0)
    r.hear("done")
    r.hear("call it skip")
    assert r.emitter.path()[-2:] == ["learn", "reproduce"]
    assert len(r.library.learned[0][1]) == 1


def test_query_window_may_count_as_first_demo() -> None:
    r = rig(record_seconds=1.0, demos_to_learn=2, query_window_as_demo=True)
    r.library.answer = answer(None)
    to_imitate(r)
    r.hear("do you know this movement")
    r.frames(1.1)
    assert r.state == "listen"
    r.hear("start")
    r.frames(1.0)
    r.hear("stop")
    assert len(r.library.learned[0][1]) == 2


def test_learning_failure_is_reported_and_safe() -> None:
    r = rig(demos_to_learn=1)
    r.library.fail_learning = True
    teach_one_demonstration(r)
    assert r.state == "imitate"
    assert "error" in r.emitter.kinds()
    assert "learned" not in r.emitter.kinds()


# --------------------------------------------------------------------------- kinesthetic


def test_kinesthetic_teaching_records_joint_states_at_10_hz() -> None:
    r = rig(demos_to_learn=2, kinesthetic_hz=10.0)
    to_imitate(r)
    r.hear("learn by touch")
    assert r.state == "kinesthetic"
    r.hear("call it lift")
    assert ("set_arm_stiffness", (0.0,)) in r.robot.calls
    r.robot_angles(2.0)  # 50 Hz states for 2 s
    r.hear("stop")
    assert r.state == "kinesthetic"  # one of two demos
    assert ("kinesthetic_stop", {"n": 1}) in r.speech.lines
    r.hear("start")
    r.robot_angles(1.0)
    r.hear("stop")
    assert r.emitter.path()[-2:] == ["learn", "reproduce"]
    demos = r.library.learned[0][1]
    assert [d.space for d in demos] == ["joint", "joint"]
    assert demos[0].values.shape[1] == 12
    assert 18 <= demos[0].values.shape[0] <= 21  # 2 s at 10 Hz
    assert (
        r.robot.calls[-2:][0] == ("set_arm_stiffness", (1.0,))
        or ("set_arm_stiffness", (1.0,)) in r.robot.calls
    )


def test_kinesthetic_cancel_stiffens_the_arms() -> None:
    r = rig()
    to_imitate(r)
    r.hear("learn by touch")
    r.hear("cancel")
    assert r.state == "imitate"
    assert r.robot.stiffness == 1.0
    assert r.library.learned == []


# --------------------------------------------------------------------------- show me


def test_show_me_plays_a_known_movement_and_refuses_an_unknown_one() -> None:
    r = rig()
    r.library.known["airplane"] = simple_motion()
    to_imitate(r)
    r.hear("show me tango")
    assert r.state == "imitate"
    assert ("show_unknown", {"movement": "tango"}) in r.speech.lines
    r.hear("show me airplane")
    assert r.state == "reproduce"
    assert ("show", {"movement": "airplane"}) in r.speech.lines
    finish_motion(r)
    assert r.state == "imitate"


def test_show_me_works_without_a_user() -> None:
    r = rig()
    r.library.known["airplane"] = simple_motion()
    r.hear("show me airplane")
    assert r.state == "reproduce"
    finish_motion(r)
    assert r.state == "idle"


# --------------------------------------------------------------------------- cancel, timeouts


@pytest.mark.parametrize("how", ["cancel", "no"])
def test_cancel_while_listening(how: str) -> None:
    r = rig()
    to_imitate(r)
    r.hear("learn this movement")
    r.hear(how)
    assert r.state == "imitate"
    assert "cancelled" in r.emitter.kinds()


def test_cancel_during_reproduction_stops_the_motion() -> None:
    r = rig()
    r.library.known["airplane"] = simple_motion(10.0)
    to_imitate(r)
    r.hear("show me airplane")
    r.hear("cancel")
    assert r.state == "imitate"
    assert r.robot.methods()[-1] == "stop_motion"


def _enter(r: Rig, state: str) -> None:
    to_imitate(r)
    if state == "listen":
        r.hear("learn this movement")
    elif state == "record_demo":
        r.hear("learn this movement")
        r.hear("start")
    elif state == "kinesthetic":
        r.hear("learn by touch")
    elif state == "reproduce":
        r.hear("show me airplane")
    elif state == "learn":
        r.machine.background = HeldBackground()
        r.hear("learn this movement")
        r.hear("start")
        r.frames(1.0)
        r.hear("done")
    elif state == "confirm":
        r.library.known["goodbye"] = simple_motion()
        r.library.answer = answer(None, best="goodbye", decision="ask")
        r.hear("do you know this movement")
        r.frames(r.machine.options.record_seconds + 0.1)
    elif state == "classify":  # the classifier hangs
        r.machine.background = HeldBackground()
        r.hear("do you know this movement")
        r.frames(r.machine.options.record_seconds + 0.1)
    assert r.state == state


@pytest.mark.parametrize("state", WAITING)
def test_every_waiting_state_times_out_to_a_safe_state(state: str) -> None:
    timeouts = {s: 2.0 for s in WAITING} | {"name": 1.0}
    r = rig(timeouts=timeouts, user_lost_seconds=100.0, record_seconds=1.0)
    r.library.known["airplane"] = simple_motion(0.5)
    _enter(r, state)
    r.robot.playing = None
    if state == "reproduce":  # the motion never reports done
        r.wait(0.5 + 1.9)
    else:
        r.wait(1.9)
    assert r.state == state
    r.wait(0.3)
    assert r.state == "imitate"
    assert {"kind": "timeout", "state": state} in r.emitter.events
    assert "timeout" in r.speech.ids()


def test_reproduce_waits_for_the_whole_motion_before_timing_out() -> None:
    r = rig(timeouts={"reproduce": 1.0, "name": 1.0}, user_lost_seconds=100.0)
    r.library.known["long"] = simple_motion(5.0)
    to_imitate(r)
    r.hear("show me long")
    r.wait(5.5)
    assert r.state == "reproduce"
    r.wait(1.0)
    assert r.state == "imitate"


def test_no_timeout_while_stopped() -> None:
    r = rig(timeouts={s: 0.5 for s in WAITING})
    to_imitate(r)
    r.hear("freeze")
    r.wait(5.0)
    assert r.state == "stopped"


# --------------------------------------------------------------------------- safety


@pytest.mark.parametrize("state", [s for s in STATES if s != "stopped"])
def test_freeze_reaches_stopped_from_every_state(state: str) -> None:
    r = rig()
    to_imitate(r)
    r.machine.machine.set_state(state)
    r.hear("emergency stop")
    assert r.state == "stopped"
    assert "estop" in r.emitter.kinds()
    assert r.robot.methods()[-1] == "stop_motion"


def test_bus_latch_goes_to_stopped_and_resume_returns() -> None:
    r = rig()
    to_imitate(r)
    r.machine.post(Latched("control/estop"))
    r.machine.drain()
    assert r.state == "stopped"
    r.frames(0.1)
    assert r.state == "stopped"
    n = len(r.robot.commands)
    r.frames(0.5)
    assert len(r.robot.commands) == n  # no mirroring while stopped
    r.hear("resume")
    assert r.state == "imitate"
    assert "resumed" in r.emitter.kinds()


def test_resume_without_a_user_goes_to_idle() -> None:
    r = rig()
    r.hear("freeze")
    assert r.state == "stopped"
    r.hear("resume")
    assert r.state == "idle"


def test_an_exception_in_a_model_goes_to_stopped_not_a_crash() -> None:
    r = rig(record_seconds=0.5)

    def boom(frames: Any) -> Any:
        raise RuntimeError("classifier exploded")

    r.library.answer = boom
    to_imitate(r)
    r.hear("do you know this movement")
    r.frames(0.6)
    assert r.state == "stopped"
    err = next(e for e in r.emitter.events if e["kind"] == "error")
    assert "classifier exploded" in err["reason"]
    assert r.emitter.states[-1][2] == "fault"
    r.hear("resume")
    assert r.state == "imitate"


def test_invalid_commands_are_ignored_without_a_transition() -> None:
    r = rig()
    to_imitate(r)
    n = len(r.emitter.states)
    for text in ("stop", "done", "start", "resume", "yes"):
        r.hear(text)
    assert r.state == "imitate"
    assert len(r.emitter.states) == n


def test_every_transition_publishes_its_state_change() -> None:
    r = rig(record_seconds=0.5)
    r.library.answer = answer(None)
    to_imitate(r)
    r.hear("do you know this movement")
    r.frames(0.6)
    r.hear("cancel")
    path = r.emitter.states
    for (state, _prev, _trig), (_next_state, next_prev, _) in itertools.pairwise(path):
        assert next_prev == state
    assert [s for s, _, _ in path] == ["imitate", "record", "classify", "listen", "imitate"]


# --------------------------------------------------------------------------- the table


def test_table_uses_only_contract_states_and_known_triggers() -> None:
    for t in TRANSITIONS:
        sources = [t["source"]] if isinstance(t["source"], str) else t["source"]
        assert set(sources) <= set(STATES)
        assert t["dest"] is None or t["dest"] in STATES
    from adapters.messages import INTENTS
    from fsm.table import INTERNAL_TRIGGERS

    assert set(triggers()) <= set(INTENTS) | set(INTERNAL_TRIGGERS)


def test_every_state_is_reachable_and_can_be_left() -> None:
    dests = {t["dest"] for t in TRANSITIONS if t["dest"]}
    sources = {
        s
        for t in TRANSITIONS
        for s in ([t["source"]] if isinstance(t["source"], str) else t["source"])
    }
    assert set(STATES) - {"idle"} <= dests
    assert set(STATES) <= sources


def test_mermaid_is_generated_from_the_table() -> None:
    text = mermaid()
    assert (
        text.count("-->")
        >= len(
            {(t["source"] if isinstance(t["source"], str) else "", t["dest"]) for t in TRANSITIONS}
        )
        // 2
    )
    for trigger in triggers():
        assert trigger in text
    assert "stateDiagram-v2" in text


