"""The copy-me game in the machine (fsm/table.py section 8), on its public fakes: the
robot shows a movement, the child copies it, the copy is scored and praised, the next
one; a round ends after N movements or by command, and every way out ends it."""

from __future__ import annotations

import itertools

import pytest

from fsm.fakes import HeldBackground, ScriptedScorer, simple_motion
from fsm.machine import MotionFinished
from tests.fsm_helpers import Rig, rig


def game_rig(n: int = 3, scores: list[float] | None = None, **options: object) -> Rig:
    scorer = ScriptedScorer(movements=["airplane", "goodbye"], scores=scores or [80.0])
    r = rig(scorer=scorer, game_movements=n, game_copy_seconds=1.0, **options)
    r.library.known["airplane"] = simple_motion(1.0)
    r.library.known["goodbye"] = simple_motion(1.0)
    r.frames(0.2)
    assert r.state == "imitate"
    return r


def finish_show(r: Rig, ok: bool = True) -> None:
    play = [c for c in r.robot.calls if c[0] == "play"][-1]
    r.machine.post(MotionFinished(play[1][0], ok))
    r.machine.drain()


def scorer_of(r: Rig) -> ScriptedScorer:
    scorer = r.machine.scorer
    assert isinstance(scorer, ScriptedScorer)
    return scorer


def test_a_whole_round_shows_copies_scores_and_ends() -> None:
    r = game_rig(n=3, scores=[80.0, 50.0, 20.0])
    r.hear("let's play copy me")
    assert r.state == "game_show"
    started = next(e for e in r.emitter.events if e["kind"] == "game_started")
    assert len(started["movements"]) == 3
    assert set(started["movements"]) <= {"airplane", "goodbye"}
    # never the same movement twice in a row
    assert all(a != b for a, b in itertools.pairwise(started["movements"]))
    assert r.speech.ids()[-2:] == ["game_intro", "game_watch"]
    for k, praise in enumerate(["game_great", "game_good", "game_try"]):
        assert r.state == "game_show"
        assert r.robot.playing is not None
        finish_show(r)
        assert r.state == "game_copy"
        assert r.speech.ids()[-1] == "game_your_turn"
        n = len(r.robot.commands)
        r.frames(1.1)  # the child copies (and the robot mirrors them meanwhile)
        assert len(r.robot.commands) > n
        assert praise in r.speech.ids()
        assert scorer_of(r).scored[k][0] == started["movements"][k]
        assert scorer_of(r).scored[k][1] >= 25  # about a second of frames at 30 Hz
    assert r.state == "imitate"
    scores = [e for e in r.emitter.events if e["kind"] == "game_score"]
    assert [s["score"] for s in scores] == [80.0, 50.0, 20.0]
    assert [s["movement"] for s in scores] == started["movements"]
    assert [s["words"] for s in scores] == ["game_great", "game_good", "game_try"]
    ended = [e for e in r.emitter.events if e["kind"] == "game_ended"]
    assert ended == [{"kind": "game_ended", "played": 3, "mean_score": 50.0}]
    assert r.speech.lines[-1] == ("game_over", {"n": 3})
    path = r.emitter.path()
    assert path[-10:] == ["game_show", "game_copy", "game_score"] * 3 + ["imitate"]


def test_stop_the_game_ends_the_round_at_once() -> None:
    r = game_rig(n=5)
    r.hear("let's play copy me")
    finish_show(r)
    r.frames(1.1)
    finish_show(r)
    assert r.state == "game_copy"
    r.hear("stop the game")
    assert r.state == "imitate"
    assert {"kind": "game_ended", "played": 1, "mean_score": 80.0} in r.emitter.events
    assert "game_stopped" in r.speech.ids()
    n = len(scorer_of(r).scored)
    r.frames(2.0)
    assert len(scorer_of(r).scored) == n  # nothing scored after the round


@pytest.mark.parametrize("text", ["stop", "done"])
def test_stop_while_copying_scores_the_copy_now(text: str) -> None:
    r = game_rig(n=2)
    r.hear("let's play copy me")
    finish_show(r)
    r.frames(0.6)
    assert r.state == "game_copy"
    r.hear(text)
    assert r.state == "game_show"  # scored, on to the next
    assert len(scorer_of(r).scored) == 1


def test_losing_the_child_ends_the_game() -> None:
    r = game_rig(n=3, user_lost_seconds=1.0)
    r.hear("vamos jogar")
    finish_show(r)
    r.wait(1.5)
    assert r.state == "idle"
    assert any(e["kind"] == "game_ended" for e in r.emitter.events)
    assert r.robot.methods()[-1] == "safe_posture"


def test_freeze_in_the_game_stops_and_resume_goes_back_to_imitation() -> None:
    r = game_rig()
    r.hear("let's play copy me")
    r.hear("freeze")
    assert r.state == "stopped"
    assert any(e["kind"] == "game_ended" for e in r.emitter.events)
    assert "estop" in r.emitter.kinds()
    r.hear("resume")
    assert r.state == "imitate"


def test_a_copy_that_cannot_be_scored_goes_on_to_the_next() -> None:
    r = game_rig(n=2)
    scorer_of(r).fail = True
    r.hear("let's play copy me")
    finish_show(r)
    r.frames(1.1)
    assert r.state == "game_show"
    err = next(e for e in r.emitter.events if e["kind"] == "error")
    assert "scoring" in err["reason"]
    assert "game_not_seen" in r.speech.ids()


def test_a_copy_without_frames_is_not_scored() -> None:
    r = game_rig(n=1, user_lost_seconds=100.0)
    r.hear("let's play copy me")
    finish_show(r)
    r.wait(1.2)  # the window passes, the child stands out of view
    assert r.state == "imitate"
    assert scorer_of(r).scored == []
    assert {"kind": "game_ended", "played": 0, "mean_score": None} in r.emitter.events


def test_a_motion_the_robot_cannot_play_ends_the_game() -> None:
    r = game_rig()
    r.hear("let's play copy me")
    finish_show(r, ok=False)
    assert r.state == "imitate"
    assert any(e["kind"] == "game_ended" for e in r.emitter.events)
    assert "motion_failed" in r.speech.ids()


def test_the_game_needs_a_scorer_and_a_movement_to_play() -> None:
    r = rig()  # no scorer
    r.frames(0.2)
    r.hear("let's play copy me")
    assert r.state == "imitate"
    assert r.speech.ids()[-1] == "game_unavailable"
    r2 = rig(scorer=ScriptedScorer(movements=["tango"]))  # not in the library
    r2.frames(0.2)
    r2.hear("let's play copy me")
    assert r2.state == "imitate" and r2.speech.ids()[-1] == "game_unavailable"


def test_commands_in_the_game_get_a_hint_and_change_nothing() -> None:
    r = game_rig()
    r.hear("let's play copy me")
    r.hear("do you know this movement")
    assert r.state == "game_show"
    assert r.speech.ids()[-1] == "hint_game"
    r.hear("let's play copy me")
    assert r.speech.ids()[-1] == "hint_playing"
    r.hear("stop the game")
    r.hear("stop the game")
    assert r.speech.ids()[-1] == "hint_no_game"
    assert r.state == "imitate"


def test_play_without_a_child_or_without_the_robot_says_why() -> None:
    r = rig(scorer=ScriptedScorer())
    r.library.known["airplane"] = simple_motion()
    r.hear("let's play copy me")
    assert r.state == "idle" and r.speech.ids()[-1] == "hint_no_user"
    r.frames(0.2)
    r.machine.robot_ready = False
    r.hear("let's play copy me")
    assert r.state == "imitate" and r.speech.ids()[-1] == "robot_missing"


def test_a_slow_score_is_dropped_when_the_game_is_stopped() -> None:
    r = game_rig(n=2)
    r.hear("let's play copy me")
    finish_show(r)
    r.machine.background = HeldBackground()
    r.frames(1.1)
    assert r.state == "game_score"
    r.hear("cancel")
    assert r.state == "imitate"
    held = r.machine.background
    assert isinstance(held, HeldBackground)
    held.run_all()
    r.machine.drain()
    assert not any(e["kind"] == "game_score" for e in r.emitter.events)
    assert r.state == "imitate"


def test_the_score_timeout_ends_the_game() -> None:
    r = game_rig(n=2, timeouts={"game_score": 1.0, "reproduce": 60.0})
    r.hear("let's play copy me")
    finish_show(r)
    r.machine.background = HeldBackground()
    r.frames(1.1)
    assert r.state == "game_score"
    r.wait(1.2)
    assert r.state == "imitate"
    assert {"kind": "timeout", "state": "game_score"} in r.emitter.events
    assert any(e["kind"] == "game_ended" for e in r.emitter.events)
