"""Interaction latency: how long the robot keeps the child waiting at the two big moments.

``naomi run`` (its own process: simulated robot in the daemon, a copy of the default
movement library) is driven by an outside client that knows only the wire contract
(:class:`tests.scenario_helpers.WireClient`) with a synthetic child streaming skeleton
frames (:class:`tests.scenario_helpers.Child`).

* **Recognised case.** The child waves; "do you know this movement?"; the machine
  records its 5 s window and classifies it. Measured: from the end of the window — the
  ``fsm/state`` ``classify`` message, which the machine publishes as its window timer
  fires (cross-checked against ``record`` arrival + the scaled window) — to the robot
  starting to move: the first ``robot/motion`` of the reproduction (the command leaving
  the daemon) and the first ``robot/state`` in which the simulated arms have moved.
  Target: under 100 ms.
* **Learning case.** "learn this movement", three demonstrations between "start" and
  "stop". The machine learns as soon as the last demonstration's "stop" arrives
  (:mod:`fsm.table`: ``stop`` from ``record_demo`` with ``demos_complete_with_window`` →
  ``learn``, whose entry submits the learning at once); it announces and reproduces the
  movement once it has its name. Measured: from sending that "stop" to the learned
  movement's ``robot/motion`` and to the arms moving, in two variants — the name given
  before the demonstrations ("call it …" while listening: learning stores under it
  directly), and the name given when the robot asks for it (during ``learn``: the
  movement is stored under a default name and renamed). Target: under 1 s.

The FSM runs at ``--time-scale`` (default 0.25: the 5 s window lasts 1.25 s of wall time;
the child lives in the same scaled time, so the window still holds 5 s of movement and
the classifier sees the same data). Time scale only shortens waits for the user: the
measured spans — classification, generalisation, storing, classifier work, publishing,
the robot's reaction — are real work that the time scale does not touch.

Prints one line (medians and maxima over the repetitions).
Usage: python bench/interaction.py [--reps 5] [--learn-reps 3] [--time-scale 0.25]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from tests.conftest import free_port  # noqa: E402
from tests.procs import Proc  # noqa: E402
from tests.scenario_helpers import (  # noqa: E402
    ARMS,
    Child,
    Record,
    WireClient,
    first_motion_after,
    library_template,
    now,
    scenario_config,
)

RECOGNISED_TARGET_MS = 100.0
LEARNING_TARGET_MS = 1000.0
RECORD_S = 5.0
#: A change of an arm joint (rad) that counts as the robot starting to move (the
#: simulator's settling noise on a held joint is a few thousandths of a radian).
MOVE_THRESHOLD = 0.02
WAIT = 90.0
TIMEOUTS = {"listen": 60.0, "record_demo": 120.0, "classify": 240.0, "learn": 400.0,
            "reproduce": 60.0, "name": 60.0}
LIBRARY_CACHE = ROOT / "var" / "bench-library"
MOVES_TO_TEACH = ("punch", "arm_circles", "swim")


@dataclass
class Spans:
    """Latencies of one case, in ms."""

    command: list[float] = field(default_factory=list)  # → robot/motion
    moving: list[float] = field(default_factory=list)  # → arms moved in robot/state
    notes: list[str] = field(default_factory=list)

    @staticmethod
    def _fmt(xs: list[float]) -> str:
        if not xs:
            return "n/a"
        return f"p50 {statistics.median(xs):.0f} max {max(xs):.0f} ms"

    def text(self) -> str:
        return f"motion sent {self._fmt(self.command)}, arms moving {self._fmt(self.moving)}"


def _reproduction(c: WireClient, after: dict[str, int]) -> Record:
    return c.motions.wait(lambda m: not str(m.get("id", "")).startswith("hold-"), WAIT,
                          after["motions"], "the reproduction's robot/motion")


def _moving_at(c: WireClient, since: float) -> float | None:
    deadline = now() + 10.0
    while now() < deadline:
        t = first_motion_after(c.robot_states.since(0), ARMS, since, MOVE_THRESHOLD)
        if t is not None:
            return t
        time.sleep(0.05)
    return None


def _settle(c: WireClient) -> None:
    deadline = now() + WAIT
    while now() < deadline:
        seen = c.states.since(0)
        if (not seen or seen[-1]["state"] == "imitate") and c.current_state() == "imitate":
            return
        time.sleep(0.1)
    raise AssertionError(f"not back in imitate: {c.current_state()}")


def recognised(c: WireClient, child: Child, scale: float, spans: Spans) -> None:
    m = c.mark()
    child.perform("goodbye", 10.0, settle=False)
    time.sleep(child.wall(0.8))
    c.say("do you know this movement?")
    rec = c.wait_state("record", WAIT, m)
    cls = c.wait_state("classify", WAIT, m)
    answer = c.wait_event({"recognized", "unknown"}, WAIT, m)
    skew = (cls["_at"] - (rec["_at"] + RECORD_S * scale)) * 1000
    if answer["kind"] != "recognized":
        spans.notes.append(f"not recognised ({answer.get('best')})")
        _settle(c)
        return
    motion = _reproduction(c, m)
    spans.command.append((motion["_at"] - cls["_at"]) * 1000)
    moving = _moving_at(c, motion["_at"])
    if moving is not None:
        spans.moving.append((moving - cls["_at"]) * 1000)
    spans.notes.append(f"{answer['movement']}: motion sent {spans.command[-1]:.0f} ms; "
                       f"window timer vs record + window {skew:+.0f} ms")
    c.wait_event("reproduced", WAIT, m)
    _settle(c)


def learning(
    c: WireClient, child: Child, spans: Spans, name: str, move: str, *, name_first: bool
) -> None:
    child.still()
    m = c.mark()
    c.say("learn this movement")
    c.wait_state("listen", WAIT, m)
    if name_first:
        c.say(f"call it {name}")
        c.wait_event("named", WAIT, m)
    t_stop = 0.0
    for n in (1, 2, 3):
        k = c.mark()
        c.say("start")
        c.wait_state("record_demo", WAIT, k)
        child.perform(move, 3.0, settle=False)
        while child.busy:
            time.sleep(0.02)
        t_stop = c.say("stop")
        c.wait_event("demo_recorded", WAIT, k, n=n)
    learn = c.wait_state("learn", WAIT, m)
    if not name_first:
        c.wait_line("ask_name", WAIT, m)
        c.say(f"call it {name}")
    learned = c.wait_event("learned", WAIT, m)
    motion = _reproduction(c, m)
    spans.command.append((motion["_at"] - t_stop) * 1000)
    moving = _moving_at(c, motion["_at"])
    if moving is not None:
        spans.moving.append((moving - t_stop) * 1000)
    spans.notes.append(
        f"motion sent {spans.command[-1]:.0f} ms: "
        f"stop->learn {(learn['_at'] - t_stop) * 1000:.0f} ms, "
        f"learn->learned {(learned['_at'] - learn['_at']) * 1000:.0f} ms, "
        f"learned->motion {(motion['_at'] - learned['_at']) * 1000:.0f} ms"
    )
    c.wait_event("reproduced", WAIT, m)
    _settle(c)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--reps", type=int, default=5, help="recognised-case repetitions")
    ap.add_argument("--learn-reps", type=int, default=3, help="per learning variant")
    ap.add_argument("--time-scale", type=float, default=0.25)
    ap.add_argument("--verbose", action="store_true", help="per-repetition notes on stderr")
    args = ap.parse_args()
    scale = args.time_scale
    tmp = Path(tempfile.mkdtemp(prefix="naomi-interaction-"))
    LIBRARY_CACHE.mkdir(parents=True, exist_ok=True)
    library = library_template(tmp, LIBRARY_CACHE)
    port = free_port()
    cfg = scenario_config(
        tmp / "run", port, library,
        robot={"adapter": "sim"},
        speech_out={"adapter": "log", "print_lines": False},
        fsm={"time_scale": scale, "timeouts": TIMEOUTS, "record_seconds": RECORD_S},
        log_level="WARNING",
    )
    daemon = Proc(["run", "--config", str(cfg)])
    rec, named_first, named_later = Spans(), Spans(), Spans()
    client: WireClient | None = None
    child: Child | None = None
    try:
        daemon.wait_for(lambda line: "daemon ready" in line, 180)
        client = WireClient(port)
        client.wait_ready(90, adapters=("robot",))
        child = Child(client, time_scale=scale)
        _settle(client)
        for _ in range(args.reps):
            recognised(client, child, scale, rec)
        for i in range(args.learn_reps):
            move = MOVES_TO_TEACH[i % len(MOVES_TO_TEACH)]
            learning(client, child, named_first, f"bench first {i}", move, name_first=True)
            learning(client, child, named_later, f"bench later {i}", move, name_first=False)
    finally:
        if child is not None:
            child.close()
        if client is not None:
            client.close()
        daemon.stop()
    if args.verbose:
        for label, s in (("recognised", rec), ("learn, named first", named_first),
                         ("learn, named when asked", named_later)):
            for note in s.notes:
                print(f"  {label}: {note}", file=sys.stderr)

    def verdict(s: Spans, target: float) -> str:
        return "met" if s.command and max(s.command) < target else "NOT met"

    print(
        f"interaction (time scale {scale}): window end -> reproduction "
        f"[{len(rec.command)}/{args.reps} recognised] {rec.text()} "
        f"(target < {RECOGNISED_TARGET_MS:.0f} ms: {verdict(rec, RECOGNISED_TARGET_MS)}); "
        f"last 'stop' -> learned movement: named first {named_first.text()}, "
        f"named when asked {named_later.text()} "
        f"(target < {LEARNING_TARGET_MS:.0f} ms: "
        f"{verdict(named_first, LEARNING_TARGET_MS)} / "
        f"{verdict(named_later, LEARNING_TARGET_MS)})"
    )


if __name__ == "__main__":
    main()
