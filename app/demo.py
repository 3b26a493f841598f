"""``naomi demo``: the whole interaction, headless, on the default adapters, narrated.

The story of the original system (its Chapter 3): a synthetic child is mirrored by the
simulated NAO; she waves and asks "do you know this movement?" — the robot recognises
``goodbye`` and waves back; she shows a movement it does not know — the robot says so
and asks to be taught; three demonstrations between "start" and "stop", "call it …";
the robot learns, reproduces the new movement, and recognises it when asked again.

Everything happens through the real daemon: the utterances are published on the bus as
any client would, the child is the synthetic skeleton adapter, the robot the pybullet
simulator. The narration prints what the bus carries (states, events, the robot's
lines). The store is a temporary one unless ``--store`` is given; the trained
classifier is cached where the configuration says, so later runs start faster.
"""

from __future__ import annotations

import queue
import shutil
import sys
import tempfile
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO

from adapters.messages import (
    SUFFIX_EVENTS,
    SUFFIX_FSM_STATE,
    SUFFIX_HEARD,
    SUFFIX_SAY,
    Event,
    Say,
    StateChanged,
    Utterance,
)
from app.config import AppConfig

#: The movement the robot does not know at first, and the name it is taught under.
NEW_MOVEMENT = "punch"
NEW_NAME = "boxing"


@dataclass
class Outcome:
    """What happened, for the exit status and the tests."""

    recognized_first: str | None = None
    unknown_said: bool = False
    learned: str | None = None
    recognized_later: str | None = None
    gif: Path | None = None
    states: list[str] = field(default_factory=list)
    problems: list[str] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return not self.problems


class Narrator:
    """Prints the bus traffic as a story and lets the script wait on it."""

    def __init__(self, out: TextIO) -> None:
        self.out = out
        self.t0 = time.monotonic()
        self.states: queue.Queue[StateChanged] = queue.Queue()
        self.events: queue.Queue[Event] = queue.Queue()
        self.lock = threading.Lock()
        self.state = "idle"
        self.outcome = Outcome()

    def line(self, who: str, text: str) -> None:
        with self.lock:
            print(
                f"{time.monotonic() - self.t0:6.1f} s  {who:<6} {text}", file=self.out, flush=True
            )

    def on_state(self, msg: StateChanged) -> None:
        self.state = msg.state
        self.outcome.states.append(msg.state)
        self.line("state", f"{msg.previous} → {msg.state}  ({msg.trigger})")
        self.states.put(msg)

    def on_event(self, msg: Event) -> None:
        extra = {k: v for k, v in (msg.model_extra or {}).items()}
        shown = ", ".join(f"{k}={v}" for k, v in extra.items())
        self.line("event", f"{msg.kind}" + (f"  {shown}" if shown else ""))
        self.events.put(msg)

    def on_say(self, msg: Say) -> None:
        self.line("robot", f"“{msg.text}”")

    def wait_state(self, wanted: str | set[str], timeout: float) -> str | None:
        targets = {wanted} if isinstance(wanted, str) else wanted
        if self.state in targets:
            return self.state
        deadline = time.monotonic() + timeout
        while (left := deadline - time.monotonic()) > 0:
            try:
                msg = self.states.get(timeout=left)
            except queue.Empty:
                break
            if msg.state in targets:
                return msg.state
        return None

    def wait_event(self, kinds: set[str], timeout: float) -> Event | None:
        deadline = time.monotonic() + timeout
        while (left := deadline - time.monotonic()) > 0:
            try:
                msg = self.events.get(timeout=left)
            except queue.Empty:
                break
            if msg.kind in kinds:
                return msg
        return None

    def drain(self) -> None:
        for q in (self.states, self.events):
            while not q.empty():
                q.get_nowait()


def demo_config(cfg: AppConfig, store_dir: Path, time_scale: float) -> AppConfig:
    """The demo's configuration: default adapters, headless, its own store."""
    from adapters.robot.sim import SimSettings
    from adapters.skeleton.synthetic import SyntheticSettings
    from adapters.speech.log import LogSettings
    from app.config import NoneSettings

    return cfg.model_copy(
        update={
            "robot": SimSettings(gui=False),
            "skeleton": SyntheticSettings(height_m=1.2, behaviour="still"),
            "speech_in": NoneSettings(),
            "speech_out": LogSettings(print_lines=False),
            "store": cfg.store.model_copy(update={"path": str(store_dir / "naomi.db")}),
            "library": cfg.library.model_copy(
                update={"builtin": True, "cache": str(cfg.resolve(cfg.library.cache))}
            ),
            "fsm": cfg.fsm.model_copy(update={"time_scale": time_scale}),
            "log_level": "WARNING",
        }
    )


def run_demo(
    cfg: AppConfig,
    *,
    gif: Path | None,
    time_scale: float = 0.5,
    store: Path | None = None,
    out: TextIO = sys.stdout,
) -> Outcome:
    """Run the story; return what happened (``Outcome.ok`` when it went as told)."""
    import logging

    from app.daemon import Daemon

    logging.getLogger().setLevel(logging.WARNING)  # the narration tells the story

    tmp = Path(tempfile.mkdtemp(prefix="naomi-demo-")) if store is None else None
    store_dir = store if store is not None else tmp
    assert store_dir is not None
    store_dir.mkdir(parents=True, exist_ok=True)
    dcfg = demo_config(cfg, store_dir, time_scale)
    n = Narrator(out)
    n.line(
        "demo",
        "starting the daemon: simulated NAO, synthetic child (1.2 m), "
        "default movement library (built on first run)",
    )
    daemon = Daemon(dcfg)
    try:
        daemon.setup()
        n.line(
            "demo",
            f"daemon up; the robot knows: {', '.join(daemon.library.names())}"
            if daemon.library
            else "daemon up",
        )
        bus = daemon.bus
        bus.subscribe(SUFFIX_FSM_STATE, StateChanged, n.on_state)
        bus.subscribe(SUFFIX_EVENTS, Event, n.on_event)
        bus.subscribe(SUFFIX_SAY, Say, n.on_say)
        child = daemon.adapters.get("skeleton")
        if child is None:
            n.outcome.problems.append("the synthetic skeleton adapter did not start")
            return n.outcome
        _story(daemon, child, n, time_scale, gif)
    finally:
        daemon.close()
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)
    verdict = "the story went as told" if n.outcome.ok else "; ".join(n.outcome.problems)
    n.line("demo", f"done: {verdict}")
    return n.outcome


def _story(daemon: Any, child: Any, n: Narrator, scale: float, gif: Path | None) -> None:
    o = n.outcome
    wait = 30.0 + 40.0 * scale

    def utter(text: str) -> None:
        n.line("child", f"“{text}”")
        daemon.bus.publish(SUFFIX_HEARD, Utterance(text=text, source="demo"))

    def act(movement: str, seconds: float, **variation: Any) -> None:
        n.line("child", f"({movement.replace('_', ' ')} for {seconds:.0f} s)")
        child.perform(movement, duration_s=seconds, settle=False, **variation)

    def sleep(seconds: float) -> None:
        time.sleep(seconds * scale)

    def step(check: Callable[[], bool], problem: str) -> bool:
        if not check():
            o.problems.append(problem)
            return False
        return True

    # 1. the child is found and mirrored
    if not step(
        lambda: n.wait_state("imitate", wait) is not None,
        "the robot never started imitating the child",
    ):
        return
    act("random", 3.0)
    sleep(3.0)
    n.line("demo", "the robot mirrors her arms (every skeleton frame → robot/command)")

    def answer_yes_if_asked(movement: str) -> Event | None:
        """The answer; when the robot is only fairly sure it asks "Is it …?", and the
        child, who did show that movement, says yes."""
        ev = n.wait_event({"recognized", "unknown", "confirm"}, wait)
        if ev is not None and ev.kind == "confirm" and ev.field("movement") == movement:
            n.wait_state("confirm", wait)
            utter("yes")
            ev = n.wait_event({"recognized", "unknown"}, wait)
        return ev

    # 2. a known movement: goodbye
    act("goodbye", 7.0)
    sleep(0.8)
    n.drain()
    utter("Hello robot, do you know this movement?")
    ev = answer_yes_if_asked("goodbye")
    o.recognized_first = (
        ev.field("movement") if ev is not None and ev.kind == "recognized" else None
    )
    step(
        lambda: o.recognized_first == "goodbye",
        f"the wave was not recognised as goodbye ({ev.kind if ev else 'no answer'})",
    )
    n.wait_state({"imitate", "idle", "listen"}, wait)
    if n.state == "listen":
        utter("cancel")
        n.wait_state("imitate", wait)

    # 3. an unknown movement: the robot asks to be taught
    act(NEW_MOVEMENT, 7.0)
    sleep(0.8)
    n.drain()
    utter("do you know this movement?")
    ev = n.wait_event({"recognized", "unknown"}, wait)
    o.unknown_said = ev is not None and ev.kind == "unknown"
    if not step(
        lambda: n.wait_state("listen", wait) == "listen",
        f"the new movement was not answered 'unknown' ({ev.field('movement') if ev else '-'})",
    ):
        utter("learn this movement")
        n.wait_state("listen", wait)
    for _i in range(3):
        utter("start")
        n.wait_state("record_demo", wait)
        act(NEW_MOVEMENT, 4.0, style=7)
        sleep(4.2)
        utter("stop")
        n.wait_state({"listen", "learn"}, wait)
    utter(f"call it {NEW_NAME.replace('_', ' ')}")
    ev = n.wait_event({"learned", "error"}, wait)
    o.learned = ev.field("movement") if ev is not None and ev.kind == "learned" else None
    step(lambda: o.learned is not None, "the movement was not learned")
    n.wait_state({"imitate", "idle"}, wait + 15.0)
    names = daemon.library.names() if daemon.library else []
    step(lambda: NEW_NAME in names, f"{NEW_NAME!r} is not among the movements ({names})")

    # 4. it is recognised from then on
    act(NEW_MOVEMENT, 7.0, style=11)
    sleep(0.8)
    n.drain()
    utter("do you know this movement?")
    ev = answer_yes_if_asked(NEW_NAME)
    o.recognized_later = (
        ev.field("movement") if ev is not None and ev.kind == "recognized" else None
    )
    step(
        lambda: o.recognized_later == NEW_NAME,
        f"the learned movement was not recognised ({ev.kind if ev else 'no answer'})",
    )
    n.wait_state({"imitate", "idle", "listen"}, wait + 15.0)
    if n.state == "listen":
        utter("cancel")

    # 5. a GIF of the learned reproduction
    if gif is not None and NEW_NAME in names and daemon.library is not None:
        from adapters.robot.render import render_motion

        motion = daemon.library.motion(NEW_NAME)
        if motion is not None:
            render_motion(
                list(motion.names), list(motion.times), [list(r) for r in motion.angles], gif
            )
            o.gif = gif
            n.line("demo", f"wrote {gif} (the robot performing '{NEW_NAME}')")
