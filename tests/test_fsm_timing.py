"""The controller's time: inputs are handled at the time they were posted, so one that
falls behind its inputs (a busy CPU) does what it would have done on time; and
:meth:`Interaction.shutdown` ends :meth:`Interaction.run` before whatever is still queued."""

from __future__ import annotations

import threading
import time
from collections.abc import Mapping
from typing import Any

import numpy as np

from fsm.commands import parse
from fsm.machine import Frame, Heard, Shutdown
from tests.fsm_helpers import Rig, answer, rig, standing


def _post_frames(r: Rig, seconds: float, rate: float = 30.0) -> None:
    """Post ``seconds`` of frames as they arrive (the clock advances) without handling
    them: a controller that has fallen behind."""
    for _ in range(round(seconds * rate)):
        r.t += 1.0 / rate
        r.clock.now += 1.0 / rate
        r.machine.post(Frame(r.t, standing(r.t * 6.0), r.clock.now))


def _to_imitate(r: Rig) -> None:
    r.frames(0.2)
    assert r.state == "imitate"


def _query_rig() -> tuple[Rig, list[np.ndarray[Any, Any]]]:
    """A rig in ``imitate`` whose classifier keeps the windows it is given."""
    r = rig(record_seconds=5.0)
    seen: list[np.ndarray[Any, Any]] = []
    decide = answer(None)

    def spy(frames: np.ndarray[Any, Any]) -> Any:
        seen.append(frames)
        return decide(frames)

    r.library.answer = spy
    _to_imitate(r)
    return r, seen


def test_a_window_holds_the_frames_that_arrived_while_it_was_open_however_late() -> None:
    r, seen = _query_rig()
    before = len(r.emitter.states)
    r.hear("do you know this movement?")  # the window opens now
    _post_frames(r, 7.0)  # 5 s of window, then 2 s more, none handled yet
    r.clock.now += 3.0  # and the controller gets to them 3 s late
    r.machine.drain()
    assert [s for s, _, _ in r.emitter.states[before:]][:2] == ["record", "classify"]
    assert len(seen) == 1
    assert abs(len(seen[0]) - 5.0 * 30) <= 1  # the window's 5 s, not what came after


def test_a_window_opens_when_the_robot_says_it_watches_not_before() -> None:
    r, seen = _query_rig()
    r.machine.post(Heard("do you know this movement?", parse("do you know this movement?")))
    _post_frames(r, 2.0)  # frames that arrive while the question waits in the queue
    r.machine.drain()  # the question is reached: the robot says it watches now
    assert r.state == "record" and r.speech.ids()[-1] == "query_watch"
    r.frames(5.5)
    assert len(seen) == 1
    assert abs(len(seen[0]) - 5.0 * 30) <= 1  # none of the 2 s before the window opened


def test_a_child_is_not_lost_while_its_frames_wait_in_the_queue() -> None:
    r = rig(user_lost_seconds=1.0)
    _to_imitate(r)
    _post_frames(r, 3.0)  # a steady stream the controller has not reached yet
    r.clock.now += 0.5  # reached 3.5 s after the first of them (user_lost_seconds: 1)
    r.machine.drain()
    assert "user_lost" not in r.emitter.kinds()
    assert r.state == "imitate"
    r.wait(1.5)  # and once the stream really ends, the child is missed
    assert r.state == "idle" and "user_lost" in r.emitter.kinds()


class _SlowRobot:
    """A robot whose every command takes ``seconds`` (a controller that falls behind)."""

    def __init__(self, inner: Any, seconds: float) -> None:
        self.inner = inner
        self.seconds = seconds

    def command(self, angles: Mapping[str, float], speed: float) -> None:
        time.sleep(self.seconds)
        self.inner.command(angles, speed)

    def __getattr__(self, name: str) -> Any:
        return getattr(self.inner, name)


def test_shutdown_ends_run_at_once_however_many_inputs_are_queued() -> None:
    r = rig()
    _to_imitate(r)
    r.machine.robot = _SlowRobot(r.robot, 0.002)  # 2 ms a frame: 20 s of backlog below
    r.machine.clock = time.monotonic
    for i in range(10_000):
        r.machine.post(Frame(float(i), standing(i / 5.0), time.monotonic()))
    thread = threading.Thread(target=r.machine.run, daemon=True)
    thread.start()
    time.sleep(0.2)
    asked = time.monotonic()
    r.machine.shutdown()
    thread.join(10.0)
    assert not thread.is_alive(), "run() did not return within 10 s of shutdown()"
    assert time.monotonic() - asked < 5.0
    assert len(r.robot.calls) < 5_000  # it did not work through the backlog first


def test_a_shutdown_input_stops_run_after_what_was_posted_before_it() -> None:
    r = rig()
    _to_imitate(r)
    r.machine.post(Heard("learn this movement", parse("learn this movement")))
    r.machine.post(Shutdown())
    r.machine.post(Heard("cancel", parse("cancel")))
    thread = threading.Thread(target=r.machine.run, daemon=True)
    thread.start()
    thread.join(10.0)
    assert not thread.is_alive()
    assert r.state == "listen"  # handled "learn this movement", never reached "cancel"
