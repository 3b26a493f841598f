"""The interaction machine's newer answers, on its public fakes: "Is it …?" (ask when
unsure), the robot's link coming and going, spoken hints for commands that do nothing,
names in both languages, and demonstrations that disagree."""

from __future__ import annotations

import logging
from typing import Any

import numpy as np
import pytest

from fsm.commands import parse
from fsm.fakes import simple_motion
from fsm.interfaces import Classification
from fsm.machine import Frame, RobotLink
from models import agreement
from models.body import array_to_frame
from models.human import Body, perform
from tests.fsm_helpers import Rig, answer, rig


def to_imitate(r: Rig) -> None:
    r.frames(0.2)
    assert r.state == "imitate"


def ask_about_goodbye(r: Rig, confidence: float = 0.55) -> None:
    """From ``imitate``: "do you know this movement?" answered "ask" about goodbye."""
    r.library.known["goodbye"] = simple_motion()
    r.library.answer = answer(None, best="goodbye", confidence=confidence, decision="ask")
    r.hear("do you know this movement?")
    r.frames(r.machine.options.record_seconds + 0.1)


# --------------------------------------------------------------------------- the answer


def test_classification_decision_defaults_from_the_movement_and_is_checked() -> None:
    assert Classification("goodbye", "goodbye", 0.9).decision == "known"
    assert Classification(None, "goodbye", 0.2).decision == "unknown"
    asked = Classification(None, "goodbye", 0.5, "ask")
    assert asked.decision == "ask" and asked.candidate == "goodbye"
    with pytest.raises(ValueError, match="known"):
        Classification(None, "goodbye", 0.9, "known")
    with pytest.raises(ValueError, match="ask"):
        Classification(None, None, 0.5, "ask")
    with pytest.raises(ValueError, match="unknown"):
        Classification("goodbye", "goodbye", 0.5, "unknown")
    with pytest.raises(ValueError, match="decision must be one of"):
        Classification("goodbye", "goodbye", 0.5, "maybe")  # type: ignore[arg-type]


def test_a_plausible_answer_asks_and_yes_reproduces_and_adapts() -> None:
    r = rig(record_seconds=1.0)
    to_imitate(r)
    ask_about_goodbye(r)
    assert r.state == "confirm"
    assert r.emitter.path()[-3:] == ["record", "classify", "confirm"]
    confirm = next(e for e in r.emitter.events if e["kind"] == "confirm")
    assert confirm == {"kind": "confirm", "movement": "goodbye", "confidence": 0.55}
    assert ("confirm", {"movement": "goodbye"}) in r.speech.lines
    assert "recognized" not in r.emitter.kinds()  # not asserted before the child says so
    r.hear("yes")
    assert r.state == "reproduce"
    recognized = next(e for e in r.emitter.events if e["kind"] == "recognized")
    assert recognized["movement"] == "goodbye" and recognized["confirmed"] is True
    assert ("confirmed", {"movement": "goodbye"}) in r.speech.lines
    assert r.robot.playing is not None
    # the query window (1 s at 30 Hz) adapts recognition to this child
    assert len(r.library.adapted) == 1
    name, n_frames = r.library.adapted[0]
    assert name == "goodbye" and 27 <= n_frames <= 33


def test_no_starts_the_teaching_flow() -> None:
    r = rig(record_seconds=1.0, demos_to_learn=1)
    to_imitate(r)
    ask_about_goodbye(r)
    r.hear("no")
    assert r.state == "listen"
    assert "confirm_no" in r.speech.ids()
    unknown = [e for e in r.emitter.events if e["kind"] == "unknown"][-1]
    assert unknown["best"] == "goodbye"
    assert r.library.adapted == [] and "recognized" not in r.emitter.kinds()
    r.hear("start")
    r.frames(1.0)
    r.hear("stop")
    assert r.state == "learn"


@pytest.mark.parametrize(("yes", "no"), [("sim", "não"), ("yes please", "no thanks")])
def test_yes_and_no_in_both_languages(yes: str, no: str) -> None:
    for text, state in ((yes, "reproduce"), (no, "listen")):
        r = rig(record_seconds=1.0)
        to_imitate(r)
        ask_about_goodbye(r)
        assert parse(text) is not None
        r.hear(text)
        assert r.state == state, text


def test_other_commands_while_asked_get_the_question_again() -> None:
    r = rig(record_seconds=1.0)
    to_imitate(r)
    ask_about_goodbye(r)
    n = len(r.emitter.states)
    r.hear("learn this movement")
    assert r.state == "confirm" and len(r.emitter.states) == n
    assert r.speech.lines[-1] == ("hint_yes_no", {"movement": "goodbye"})
    heard = r.emitter.events[-1]
    assert heard == {"kind": "heard", "text": "learn this movement", "intent": "teach",
                     "handled": False, "state": "confirm"}


def test_a_failed_adaptation_is_reported_and_changes_nothing() -> None:
    r = rig(record_seconds=1.0)

    def broken(name: str, frames: Any, times: Any) -> None:
        raise RuntimeError("adaptation store full")

    r.library.adapt = broken  # type: ignore[method-assign]
    to_imitate(r)
    ask_about_goodbye(r)
    r.hear("yes")
    assert r.state == "reproduce"
    err = [e for e in r.emitter.events if e["kind"] == "error"][-1]
    assert "adaptation store full" in err["reason"]


# --------------------------------------------------------------------------- the robot's link


def test_losing_the_robot_waits_safely_says_so_once_and_resumes() -> None:
    r = rig()
    r.library.known["airplane"] = simple_motion(10.0)
    to_imitate(r)
    r.hear("show me airplane")
    assert r.state == "reproduce"
    r.machine.post(RobotLink(False, "NAO at tcp://x: connection lost"))
    r.machine.drain()
    assert r.state == "idle"  # the motion is cut, nothing mirrors
    assert r.robot.methods()[-1] == "stop_motion"
    assert {"kind": "robot_link", "up": False,
            "reason": "NAO at tcp://x: connection lost"} in r.emitter.events
    n = len(r.robot.commands)
    r.frames(1.0)
    assert r.state == "idle" and len(r.robot.commands) == n
    r.hear("show me airplane")  # nothing can be played: a hint, no transition
    r.hear("do you know this movement")
    assert r.state == "idle"
    said = r.speech.ids()
    assert said.count("robot_lost") == 1 and said[-2:] == ["robot_missing", "robot_missing"]
    assert "show" not in said[said.index("robot_lost"):]
    r.machine.post(RobotLink(True))
    r.machine.drain()
    assert r.state == "imitate"
    assert r.speech.ids()[-1] == "robot_back"
    assert r.emitter.states[-1] == ("imitate", "idle", "robot_back")
    r.hear("show me airplane")
    assert r.state == "reproduce"


def test_without_a_robot_at_start_the_child_is_not_invited_to_play() -> None:
    r = rig()
    r.machine.robot_ready = False
    r.frames(1.0)
    r.frames(1.0)
    assert r.state == "idle"
    assert "user_found" in r.emitter.kinds()
    assert "greet" not in r.speech.ids()
    assert r.speech.ids().count("robot_missing") == 1  # said once, not on every frame
    r.machine.post(RobotLink(True))
    r.machine.drain()
    assert r.state == "imitate" and r.speech.ids()[-1] == "robot_back"  # "I'm back! Move …"


def test_the_robot_lost_while_stopped_stays_stopped() -> None:
    r = rig()
    to_imitate(r)
    r.hear("freeze")
    r.machine.post(RobotLink(False))
    r.machine.post(RobotLink(True))
    r.machine.drain()
    assert r.state == "stopped"
    r.hear("resume")
    assert r.state == "imitate"


def test_a_motion_the_robot_could_not_play_is_explained() -> None:
    from fsm.machine import MotionFinished

    r = rig()
    r.library.known["airplane"] = simple_motion()
    to_imitate(r)
    r.hear("show me airplane")
    play = [c for c in r.robot.calls if c[0] == "play"][-1]
    r.machine.post(MotionFinished(play[1][0], False, "rejected: a leg joint"))
    r.machine.drain()
    assert r.state == "imitate"
    assert ("motion_failed", {"movement": "airplane"}) in r.speech.lines
    assert {"kind": "reproduced", "movement": "airplane", "ok": False} in r.emitter.events


# --------------------------------------------------------------------------- hints


def test_a_command_ignored_while_stopped_gets_a_spoken_hint(
    caplog: pytest.LogCaptureFixture,
) -> None:
    r = rig()
    r.library.known["goodbye"] = simple_motion()
    to_imitate(r)
    r.hear("freeze")
    caplog.set_level(logging.INFO)
    r.hear("show me goodbye")
    assert r.state == "stopped"
    assert r.speech.ids()[-1] == "hint_stopped"
    heard = [e for e in r.emitter.events if e["kind"] == "heard"][-1]
    assert (heard["intent"], heard["argument"], heard["handled"]) == ("show", "goodbye", False)
    mine = [rec for rec in caplog.records if rec.name == "fsm.machine"]
    assert any("'show' does nothing in state stopped" in rec.getMessage() for rec in mine)
    assert not any("Can't trigger" in rec.getMessage() for rec in caplog.records)


@pytest.mark.parametrize(
    ("setup", "text", "line"),
    [
        ([], "start", "hint_teach_first"),
        (["learn this movement"], "done", "hint_show_first"),
        (["learn this movement"], "show me goodbye", "hint_teaching"),
        (["learn this movement", "start"], "start", "hint_recording"),
        ([], "call it hop", "hint_name"),
        ([], "resume", None),
        ([], "cancel", None),
    ],
)
def test_hints_for_commands_that_do_nothing(setup: list[str], text: str, line: str | None) -> None:
    r = rig()
    to_imitate(r)
    for s in setup:
        r.hear(s)
    said = len(r.speech.lines)
    state = r.state
    r.hear(text)
    assert r.state == state
    assert [i for i, _ in r.speech.lines[said:]] == ([line] if line else [])


# --------------------------------------------------------------------------- names


@pytest.mark.parametrize(
    ("text", "name", "spoken"),
    [
        ("call it big wave", "big_wave", "big wave"),
        ("chama-lhe avião", "avião", "avião"),
        ("Chama-lhe Onda Grande!", "onda_grande", "onda grande"),
    ],
)
@pytest.mark.parametrize("when", ["before", "while_learning", "after"])
def test_names_in_both_languages_at_any_moment(text: str, name: str, spoken: str,
                                               when: str) -> None:
    from fsm.fakes import HeldBackground

    r = rig(demos_to_learn=1)
    to_imitate(r)
    r.hear("learn this movement")
    if when == "before":
        r.hear(text)
    r.hear("start")
    r.frames(1.0)
    if when == "while_learning":
        held = HeldBackground()
        r.machine.background = held
        r.hear("stop")
        r.hear(text)  # learning still runs
        held.run_all()
        r.machine.drain()
    else:
        r.hear("stop")
        if when == "after":
            r.hear(text)
    assert r.state == "reproduce", r.emitter.path()
    assert name in r.library.known
    assert ("learned", {"movement": spoken}) in r.speech.lines  # said back as written
    assert "error" not in r.emitter.kinds()


def test_a_bad_name_is_said_to_be_bad() -> None:
    r = rig(demos_to_learn=1)
    to_imitate(r)
    r.hear("learn this movement")
    r.hear("call it " + " ".join(["abcdefghij"] * 5))  # 54 characters
    assert r.speech.ids()[-1] == "bad_name"
    err = [e for e in r.emitter.events if e["kind"] == "error"][-1]
    assert "bad name" in err["reason"] and "_name(" not in err["reason"]


# --------------------------------------------------------------------------- demonstrations


def feed(r: Rig, frames: np.ndarray[Any, Any], rate: float = 30.0) -> None:
    """Stream skeleton frames (T, 15, 3) of a synthetic person."""
    for f in frames:
        r.t += 1.0 / rate
        r.clock.now += 1.0 / rate
        r.machine.post(Frame(r.t, array_to_frame(f), r.clock.now))
        r.machine.drain()


def demo(movement: str, rep: int) -> np.ndarray[Any, Any]:
    _, frames = perform(movement, Body.from_height(1.25), duration_s=5.0, style=3,
                        speed=1.0 + 0.05 * rep, rng=50 + rep)
    return frames


def test_a_demonstration_unlike_the_others_is_left_out_and_another_asked_for() -> None:
    r = rig(check_agreement=True, demos_to_learn=3)
    to_imitate(r)
    r.hear("learn this movement")
    for movement, rep in (("goodbye", 0), ("goodbye", 1), ("punch", 0)):
        r.hear("start")
        feed(r, demo(movement, rep))
        r.hear("stop")
    assert r.state == "listen"
    assert r.speech.lines[-1] == ("demo_disagrees", {"n": 3})
    assert [e for e in r.emitter.events if e["kind"] == "demo_rejected"] == [
        {"kind": "demo_rejected", "n": 3}
    ]
    assert len(r.machine.demos) == 2
    r.hear("start")
    feed(r, demo("goodbye", 2))
    r.hear("stop")
    r.hear("call it wave")
    assert r.state == "reproduce"
    assert len(r.library.learned[0][1]) == 3


def test_the_first_demonstration_can_be_the_odd_one() -> None:
    r = rig(check_agreement=True, demos_to_learn=3)
    to_imitate(r)
    r.hear("learn this movement")
    for movement, rep in (("punch", 0), ("goodbye", 0), ("goodbye", 1)):
        r.hear("start")
        feed(r, demo(movement, rep))
        r.hear("stop")
    # the second disagreed with the first and was left out; the third agrees with it,
    # so the first was the odd one: it goes, the second and the third stay
    assert r.state == "listen"
    assert r.speech.lines[-1] == ("demo_disagrees", {"n": 1})
    assert [e["n"] for e in r.emitter.events if e["kind"] == "demo_rejected"] == [2, 1]
    assert len(r.machine.demos) == 2


def test_a_child_whose_every_take_differs_as_much_is_asked_again_only_once(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Real children's repeats of one movement differ by about the agreement threshold
    (docs/agreement.md). Every take here is 1.0 from every other, above the threshold:
    the second is left out (two cannot tell the child's looseness), the third is judged
    against how the first two differ, and the lesson goes on; before, it was left out
    too, and so was each one after it."""
    def every_take_apart(demos: Any, *, columns: Any = None) -> np.ndarray[Any, Any]:
        d = np.full((len(demos), len(demos)), 1.0)
        np.fill_diagonal(d, 0.0)
        return d

    monkeypatch.setattr(agreement, "dissimilarities", every_take_apart)
    r = rig(check_agreement=True, demos_to_learn=3)
    to_imitate(r)
    r.hear("learn this movement")
    for rep in range(4):
        r.hear("start")
        feed(r, demo("goodbye", rep))
        r.hear("stop")
    assert [e["n"] for e in r.emitter.events if e["kind"] == "demo_rejected"] == [2]
    assert [e["n"] for e in r.emitter.events if e["kind"] == "demo_recorded"] == [1, 2, 3]
    r.hear("call it wave")
    assert r.state == "reproduce", r.emitter.path()
    assert len(r.library.learned[0][1]) == 3


def _lesson_bench() -> Any:
    """``bench/agreement_lessons.py`` as a module."""
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parent.parent / "bench" / "agreement_lessons.py"
    spec = importlib.util.spec_from_file_location("agreement_lessons", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


SHIFT = 5.0  # take k stands k * 5 m to the side: how a fake measure tells takes apart


def take_of(values: np.ndarray[Any, Any]) -> int:
    return round(float(np.nanmedian(values[:, 2, 0])) / SHIFT)


def judged_by(monkeypatch: pytest.MonkeyPatch, d: np.ndarray[Any, Any]) -> None:
    """The agreement check reads the dissimilarities between takes from ``d``."""

    def table(demos: Any, *, columns: Any = None) -> np.ndarray[Any, Any]:
        ids = [take_of(v) for v in demos]
        return np.asarray(d[np.ix_(ids, ids)])

    monkeypatch.setattr(agreement, "dissimilarities", table)


def show_takes(r: Rig, n: int) -> None:
    """Takes 0 … n-1 (each ``SHIFT`` further aside), until the lesson is learned."""
    base = demo("goodbye", 0)
    for k in range(n):
        if r.library.learned:
            break
        frames = base.copy()
        frames[..., 0] += SHIFT * k
        r.hear("start")
        feed(r, frames)
        r.hear("stop")


def test_leaving_out_a_kept_take_that_leaves_enough_learns_without_another(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Takes 0 and 1 agree, take 2 does not and is kept aside; take 3 agrees with 1 and
    2, so take 0 was the odd one. That leaves three takes: the robot says it left
    number 1 out and learns, instead of asking for a fifth."""
    d = np.zeros((4, 4))
    for (i, j), v in {(0, 1): 0.5, (0, 2): 1.5, (1, 2): 1.2, (0, 3): 1.6, (1, 3): 0.4,
                      (2, 3): 0.4}.items():
        d[i, j] = d[j, i] = v
    judged_by(monkeypatch, d)
    r = rig(check_agreement=True, demos_to_learn=3)
    to_imitate(r)
    r.hear("learn this movement")
    show_takes(r, 4)
    assert [e["n"] for e in r.emitter.events if e["kind"] == "demo_rejected"] == [3, 1]
    said = [line for line in r.speech.lines if line[0] in ("demo_disagrees", "demo_left_out")]
    assert said == [("demo_disagrees", {"n": 3}), ("demo_left_out", {"n": 1})]
    # the count shown follows the takes kept: 1, 2, then 3 once number 1 was left out
    assert [e["n"] for e in r.emitter.events if e["kind"] == "demo_recorded"] == [1, 2, 3]
    assert [take_of(x.values) for x in r.library.learned[0][1]] == [1, 2, 3]


@pytest.mark.parametrize("odd", [2, 0])
def test_done_after_an_odd_take_learns_from_the_others(
    monkeypatch: pytest.MonkeyPatch, odd: int
) -> None:
    """"Done" ends the lesson: when the take it ends is unlike the others, the odd one
    (that take, or an earlier one) is left out and the rest are learned, instead of
    asking for another."""
    d = np.full((3, 3), 0.4)
    np.fill_diagonal(d, 0.0)
    for j in range(3):
        if j != odd:
            d[odd, j] = d[j, odd] = 1.6
    judged_by(monkeypatch, d)
    r = rig(check_agreement=True, demos_to_learn=5)
    to_imitate(r)
    r.hear("learn this movement")
    base = demo("goodbye", 0)
    for k in range(3):
        frames = base.copy()
        frames[..., 0] += SHIFT * k
        r.hear("start")
        feed(r, frames)
        r.hear("done" if k == 2 else "stop")
    rejected = [e["n"] for e in r.emitter.events if e["kind"] == "demo_rejected"]
    assert r.library.learned, r.emitter.path()
    learned = [take_of(x.values) for x in r.library.learned[0][1]]
    if odd == 2:
        assert rejected == [3] and learned == [0, 1]
    else:  # take 1 was set aside (1.6 from take 0); take 2 agrees with it
        assert rejected == [2, 1] and learned == [1, 2]
    assert ("demo_left_out", {"n": rejected[-1]}) in r.speech.lines


def test_the_same_for_takes_taught_by_moving_the_robots_arms(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Kinesthetic takes (10 Hz joint states), told apart by their length: take k
    lasts 1 + 0.5 k seconds. The dissimilarities are those of the skeleton test, twice
    as large (the arm threshold is 1.51, the body's 0.87)."""
    d = np.zeros((4, 4))
    for (i, j), v in {(0, 1): 0.5, (0, 2): 1.5, (1, 2): 1.2, (0, 3): 1.6, (1, 3): 0.4,
                      (2, 3): 0.4}.items():
        d[i, j] = d[j, i] = 2.0 * v

    def take(values: Any) -> int:
        return round((len(values) / 10.0 - 1.0) / 0.5)

    def table(demos: Any, *, columns: Any = None) -> np.ndarray[Any, Any]:
        assert columns is not None  # judged in joint space
        ids = [take(v) for v in demos]
        return np.asarray(d[np.ix_(ids, ids)])

    monkeypatch.setattr(agreement, "dissimilarities", table)
    r = rig(check_agreement=True, demos_to_learn=3, kinesthetic_hz=10.0)
    to_imitate(r)
    r.hear("learn by touch")
    r.hear("call it lift")
    for k in range(4):
        if k:
            r.hear("start")
        r.robot_angles(1.0 + 0.5 * k)
        r.hear("stop")
    assert [e["n"] for e in r.emitter.events if e["kind"] == "demo_rejected"] == [3, 1]
    assert ("demo_left_out", {"n": 1}) in r.speech.lines
    assert [take(x.values) for x in r.library.learned[0][1]] == [1, 2, 3]
    assert r.emitter.path()[-2:] == ["learn", "reproduce"]
    assert r.robot.stiffness == 1.0  # the arms are held again


def test_the_lesson_bench_judges_takes_as_the_machine_does(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """``bench/agreement_lessons.py`` follows the machine's lesson logic (what is kept,
    left out, kept aside and forgotten) rather than calling it: both are given the
    same dissimilarities between six takes, 40 times, and must keep the same takes and
    turn down as many."""
    bench = _lesson_bench()
    rng = np.random.default_rng(3)
    left_out = 0  # lessons learned once a kept take was left out
    for _ in range(40):
        d = rng.choice([0.3, 0.6, 0.8, 0.95, 1.1, 1.3, 1.6, 2.2], size=(6, 6))
        d = np.triu(d, 1) + np.triu(d, 1).T
        judged_by(monkeypatch, d)
        done, kept, turned = bench.lesson(d, range(6), agreement.RELATIVE)
        r = rig(check_agreement=True, demos_to_learn=3)
        to_imitate(r)
        r.hear("learn this movement")
        show_takes(r, 6)
        rejected = [e for e in r.emitter.events if e["kind"] == "demo_rejected"]
        assert len(rejected) == turned, (d, kept)
        if done:
            assert [take_of(x.values) for x in r.library.learned[0][1]] == kept, d
        else:
            assert not r.library.learned
            assert [take_of(x.values) for x in r.machine.demos] == kept, d
        left_out += any(line[0] == "demo_left_out" for line in r.speech.lines)
    assert left_out >= 3  # the sets reach that path too


def test_two_takes_of_one_punch_agree_though_the_shoulders_are_read_apart() -> None:
    """The Portuguese scenario's lesson on the machine: two 3-s takes of one punch, the
    second with the shoulders read 12 % narrower (the skeleton fit's drift; the
    scenario's takes differed by up to 15 %), both kept; a wave after them is not."""
    r = rig(check_agreement=True, demos_to_learn=3)
    to_imitate(r)
    r.hear("learn this movement")
    child = Body.from_height(1.2)
    takes = [perform("punch", child, duration_s=3.0, style=7, rng=100 + rep)[1]
             for rep in (0, 1)]
    mid = 0.5 * (takes[1][:, 3] + takes[1][:, 6])
    for j in (3, 6):
        takes[1][:, j] = mid + 0.88 * (takes[1][:, j] - mid)
    wave = perform("goodbye", child, duration_s=3.0, style=3, rng=102)[1]
    for frames in (*takes, wave):
        r.hear("start")
        feed(r, frames)
        r.hear("stop")
    recorded = [e["n"] for e in r.emitter.events if e["kind"] == "demo_recorded"]
    assert recorded == [1, 2]
    assert [e["n"] for e in r.emitter.events if e["kind"] == "demo_rejected"] == [3]
    assert r.state == "listen" and len(r.machine.demos) == 2
