"""The whole interaction, end to end, driven from outside over the wire contract.

An outside client (:class:`tests.scenario_helpers.WireClient`: plain Zenoh + JSON, no
naomi code) plays the child and the speech recogniser: it publishes ``skeleton`` frames
(a synthetic child, :class:`~tests.scenario_helpers.Child`) and ``speech/heard``
utterances, and watches ``fsm/state``, ``events``, ``speech/say``, ``robot/command``,
``robot/motion`` and ``robot/state``. The same scenarios run in three deployments:

* ``in_daemon`` — every adapter in the daemon (``naomi run``'s ``Daemon`` in this
  process: simulated robot and log voice), the simulator reachable for a person's hand;
* ``own_processes`` — ``naomi run`` with ``adapter: none`` everywhere; the robot
  (simulator, with a test hand) and the voice (``naomi adapter speech-out``) in their
  own processes, the skeleton and the utterances from the client;
* ``naoqi_emulator`` — ``naomi run`` with the NAOqi adapter against
  ``naomi naoqi-emulator`` (the real qi protocol), the robot speaking with NAO's voice.

Each deployment starts once per module on a copy of the default library (built once per
session) and every test starts from ``imitate``. The FSM runs at :data:`SCALE` (its
waits shortened); the child lives in the same scaled time; the robot plays motions in
real time.
"""

from __future__ import annotations

import re
from collections.abc import Iterator
from contextlib import ExitStack, contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pytest

from models.nao import KINESTHETIC_JOINTS
from tests.conftest import free_port
from tests.procs import Proc, daemon
from tests.scenario_helpers import (
    ARMS,
    LEFT_WRIST,
    LIFT,
    Child,
    Hand,
    Procs,
    QiHand,
    Record,
    SimHand,
    WireClient,
    ZenohHand,
    angles_of,
    first_motion_after,
    in_process_daemon,
    now,
    robot_process,
    scenario_config,
    spread,
    wait_until,
)

#: The FSM's time scale in these tests (the 5 s window lasts 1.25 s).
SCALE = 0.25
#: Timeouts (seconds before SCALE): short where a test waits for one (listen: 4 s),
#: generous where a busy machine must not time out a step that works (classify, learn).
TIMEOUTS = {
    "listen": 16.0,
    "record_demo": 60.0,
    "kinesthetic": 80.0,
    "classify": 120.0,
    "learn": 160.0,
    "reproduce": 60.0,
    "name": 60.0,
}
USER_LOST_S = 3.0
#: Wall seconds to wait for something the daemon should do (the machine is shared).
WAIT = 45.0
#: A joint range (rad) that means "clearly moved", and one that means "held still"
#: (sensor noise and settling of a held joint are a few thousandths of a radian).
MOVED = 0.3
STILL = 0.02
#: LShoulderPitch (rad) of a left arm lifted forward (0 = horizontal) / hanging down.
LIFTED = 0.5
DOWN = 1.1

DEPLOYMENTS = ("in_daemon", "own_processes", "naoqi_emulator")
#: The style seed of the child's waves (the first one, 0): the same child waves the
#: same way each time, whatever the run (a wave drawn at random is now and then one the
#: classifier does not take for goodbye at all).
WAVE_STYLE = 0
EMULATOR_READY = re.compile(r"naoqi-emulator listening on (tcp://\S+)")

across = pytest.mark.parametrize("deployment", DEPLOYMENTS, indirect=True)
#: Scenarios whose wiring does not differ between deployments: the daemon in-process.
in_daemon = pytest.mark.parametrize("deployment", ["in_daemon"], indirect=True)


@dataclass
class Deployment:
    name: str
    client: WireClient
    child: Child
    hand: Hand
    daemon: Any = None
    procs: Procs = field(default_factory=Procs)
    #: The in-process daemon (``in_daemon`` only), for test doubles of its library.
    inproc: Any = None


# --------------------------------------------------------------------------- fixtures


def _config(tmp: Path, port: int, library: Path, **sections: Any) -> Path:
    return scenario_config(
        tmp, port, library,
        fsm={"time_scale": SCALE, "timeouts": TIMEOUTS, "user_lost_seconds": USER_LOST_S},
        **sections,
    )


@contextmanager
def deploy(name: str, tmp: Path, library: Path) -> Iterator[Deployment]:
    port = free_port()
    with ExitStack() as stack:
        procs = Procs()
        stack.callback(procs.stop_all)
        hand: Hand
        alive: tuple[str, ...]
        the_daemon: Any = None
        inproc: Any = None
        if name == "in_daemon":
            cfg = _config(tmp, port, library, robot={"adapter": "sim"},
                          speech_out={"adapter": "log", "print_lines": False})
            d = inproc = stack.enter_context(in_process_daemon(cfg))
            hand = SimHand(d.adapters["robot"].sim)
            alive = ("robot", "speech_out")
        elif name == "own_processes":
            cfg = _config(tmp, port, library, robot={"adapter": "none"},
                          speech_out={"adapter": "none"})
            the_daemon = stack.enter_context(daemon(cfg))
            procs.add(robot_process(cfg))
            voice = procs.add(Proc(["adapter", "speech-out", "--adapter", "log",
                                    "--config", str(cfg)]))
            voice.wait_for(lambda line: "speech-out adapter log ready" in line, 60)
            alive = ("robot", "speech_out")
        elif name == "naoqi_emulator":
            pytest.importorskip("qi")
            eport = free_port()
            emulator = procs.add(Proc(["naoqi-emulator", "--port", str(eport),
                                       "--speech-cps", "40"]))
            emulator.wait_for(lambda line: EMULATOR_READY.search(line) is not None, 90)
            url = f"tcp://127.0.0.1:{eport}"
            cfg = _config(tmp, port, library, robot={"adapter": "naoqi", "url": url},
                          speech_out={"adapter": "robot"})
            the_daemon = stack.enter_context(daemon(cfg))
            qi_hand = QiHand(url)
            stack.callback(qi_hand.close)
            hand = qi_hand
            alive = ("robot",)
        else:
            raise ValueError(f"unknown deployment {name!r}")
        client = WireClient(port)
        stack.callback(client.close)
        client.wait_ready(timeout=90, adapters=alive)
        if name == "own_processes":
            hand = ZenohHand(client.session)
        child = Child(client, time_scale=SCALE)
        stack.callback(child.close)
        client.wait_state("imitate", WAIT)
        yield Deployment(name, client, child, hand, the_daemon, procs, inproc)
    if the_daemon is not None:
        assert the_daemon.last_code == 0, the_daemon.output()[-3000:]
        assert "Traceback" not in the_daemon.output(), the_daemon.output()[-3000:]


@pytest.fixture(scope="module")
def deployment(
    request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory,
    default_library: Path,
) -> Iterator[Deployment]:
    name = str(request.param)
    with deploy(name, tmp_path_factory.mktemp(name), default_library) as d:
        yield d


@pytest.fixture
def world(deployment: Deployment) -> Iterator[Deployment]:
    """The deployment with the child standing in view and the machine in ``imitate``."""
    d = deployment
    d.hand.release()
    d.child.show()
    d.child.still()
    c = d.client
    state = c.current_state()
    if state == "stopped":
        c.say("resume")
    elif state not in ("imitate", "idle", "learn"):
        c.say("cancel")
    wait_until("imitate before the test", lambda: settled(c, "imitate"), WAIT)
    d.child.gaps.clear()
    start = c.mark()
    yield d
    lost = [e["_at"] for e in c.events.since(0) if e["kind"] == "user_lost"]
    print(f"child frame gaps > 0.25 s: {d.child.gaps}; user_lost at {lost}")
    # shown when the test failed: what the machine did, and what the daemon said
    path = [(s.get("state"), s.get("trigger")) for s in c.states.since(start["states"])]
    print(f"states during the test (state, trigger): {path}")
    events = [(e.get("kind"), e.get("reason")) for e in c.events.since(start["events"])]
    print(f"events during the test (kind, reason): {events}")
    if d.daemon is not None and hasattr(d.daemon, "output"):
        print("daemon output (last 3000 characters):\n" + d.daemon.output()[-3000:])


# --------------------------------------------------------------------------- helpers


def settled(c: WireClient, state: str) -> bool:
    """The daemon is in ``state`` and its last ``fsm/state`` has reached this client."""
    seen = c.states.since(0)
    return bool(seen) and seen[-1]["state"] == state and c.current_state() == state


def motions(c: WireClient, after: dict[str, int]) -> list[Record]:
    """``robot/motion`` trajectories since ``after`` (not the daemon's short holds)."""
    return [m for m in c.motions.since(after["motions"]) if not str(m["id"]).startswith("hold-")]


def states_between(c: WireClient, t0: float, t1: float) -> list[Record]:
    return [s for s in c.robot_states.since(0) if t0 <= s["_at"] <= t1]


def robot_moving(c: WireClient, joints: tuple[str, ...] = ARMS, window: float = 0.5) -> bool:
    t = now()
    return spread(states_between(c, t - window, t), joints) > 0.1


def stiffness(state: Record, joints: tuple[str, ...]) -> list[float]:
    names = state.get("names", [])
    stiff = state.get("stiffness") or []
    index = {n: i for i, n in enumerate(names)}
    return [float(stiff[index[j]]) for j in joints if j in index and index[j] < len(stiff)]


def teach_by_demonstration(
    d: Deployment, movement: str, name: str, *, style: int, seconds: float = 3.0,
    asked: bool = False,
) -> tuple[Record, dict[str, int]]:
    """"learn this movement" (unless the robot ``asked`` to be taught: already in
    ``listen``), three demonstrations between start and stop, "call it NAME" when asked;
    returns the ``learned`` event and the mark before it all."""
    c, child = d.client, d.child
    m = c.mark()
    if not asked:
        c.say("learn this movement")
        c.wait_state("listen", WAIT, m)
    for n in (1, 2, 3):
        k = c.mark()
        c.say("start")
        c.wait_state("record_demo", WAIT, k)
        child.perform(movement, seconds, style=style, settle=False)
        wait_until("the demonstration", lambda: not child.busy, WAIT)
        c.say("stop")
        c.wait_event("demo_recorded", WAIT, k, n=n)
        c.wait_state("listen" if n < 3 else "learn", WAIT, k)
    c.wait_line("ask_name", WAIT, m)
    c.say(f"call it {name.replace('_', ' ')}")
    learned = c.wait_event("learned", WAIT, m)
    return learned, m


# --------------------------------------------------------------------------- the story


@across
def test_story_goodbye_is_recognised_then_a_new_movement_is_taught(world: Deployment) -> None:
    c, child = world.client, world.child

    # 1. mirroring: every frame becomes a robot/command, and the robot's arms follow
    m = c.mark()
    child.perform("raise_arms", 6.0, settle=False)
    wait_until("the child raising the arms", lambda: not child.busy, WAIT)
    assert len(c.commands.since(m["commands"])) >= 30, "mirroring yields robot/command"
    arms_up = spread(c.robot_states.since(m["robot_states"]), ("LShoulderPitch", "RShoulderPitch"))
    assert arms_up > MOVED, f"the robot's shoulders moved {arms_up:.2f} rad while mirroring"
    assert c.state_path(m) == [], f"longest gap between frames {child.max_gap:.2f} s"

    # 2. "do you know this movement?" while waving → goodbye, and the robot waves back
    m = c.mark()
    start = child.perform("goodbye", 10.0, style=WAVE_STYLE, settle=False)
    wait_until("the wave under way", lambda: child.time >= start + 0.8, WAIT)
    c.say("do you know this movement?")
    # sure: "That's goodbye!"; fairly sure: "Is it goodbye?" — "yes" (the shipped
    # decision rule asks about some synthetic waves too)
    answer, asked = c.answer_yes_if_asked("goodbye", WAIT, m)
    assert (answer["kind"], answer.get("movement")) == ("recognized", "goodbye"), answer
    reproduced = c.wait_event("reproduced", WAIT, m)
    c.wait_state("imitate", WAIT, m)
    confirm = ["confirm"] if asked else []
    assert c.state_path(m) == ["record", "classify", *confirm, "reproduce", "imitate"]
    assert (reproduced["movement"], reproduced["ok"]) == ("goodbye", True)
    played = motions(c, m)
    assert len(played) == 1, played
    waved = spread(states_between(c, played[0]["_at"], reproduced["_at"]), ARMS)
    assert waved > MOVED, f"the robot's arms moved {waved:.2f} rad reproducing goodbye"
    assert c.lines_said(m)[:2] == ["query_watch", "confirm" if asked else "recognized"]
    assert "goodbye" in [s["text"] for s in c.says.since(m["says"])][1]

    # 3. a movement it does not know: it says so and asks to be taught
    m = c.mark()
    start = child.perform("punch", 10.0, style=7, settle=False)
    wait_until("the punches under way", lambda: child.time >= start + 0.8, WAIT)
    c.say("do you know this movement?")
    answer = c.wait_event({"recognized", "unknown"}, WAIT, m)
    assert answer["kind"] == "unknown", answer
    c.wait_state("listen", WAIT, m)
    c.wait_line("unknown", WAIT, m)  # "I don't know this movement. Will you teach me?"
    assert c.lines_said(m)[:2] == ["query_watch", "unknown"]
    wait_until("the query's punches over", lambda: not child.busy, WAIT)

    # 4. teaching it: three demonstrations, a name, learned, reproduced
    child.still()
    learned, m = teach_by_demonstration(world, "punch", "boxing", style=7, asked=True)
    c.wait_event("named", WAIT, m, movement="boxing")
    reproduced = c.wait_event("reproduced", WAIT, m, movement="boxing")
    c.wait_state("imitate", WAIT, m)
    assert learned["demos"] == 3
    assert c.state_path(m) == [
        "record_demo", "listen", "record_demo", "listen", "record_demo",
        "learn", "reproduce", "imitate",
    ]
    names = c.movements()
    assert "boxing" in names
    assert learned["movement"] == "boxing" or learned["movement"] not in names  # renamed
    info = c.get("movements/boxing")[0]
    assert (info["source"], info["space"], info["demos"]) == ("kinect", "body", 3)
    assert len(info["columns"]) == 45 and len(info["trajectory"]) > 10
    played = motions(c, m)
    assert len(played) == 1 and played[0]["_at"] >= learned["_at"]
    moved = spread(states_between(c, played[0]["_at"], reproduced["_at"]), ARMS)
    assert moved > MOVED, f"the robot's arms moved {moved:.2f} rad reproducing boxing"
    said = c.lines_said(m)
    for line in ("demo_start", "demo_stop", "learning", "ask_name", "named", "learned"):
        assert line in said, (line, said)

    # 5. and it is recognised from then on: a new performance (another tempo and reach)
    m = c.mark()
    start = child.perform("punch", 10.0, style=11, settle=False)
    wait_until("the punches under way", lambda: child.time >= start + 0.8, WAIT)
    c.say("do you know this movement?")
    answer, _ = c.answer_yes_if_asked("boxing", WAIT, m)
    assert (answer["kind"], answer.get("movement")) == ("recognized", "boxing"), answer
    c.wait_event("reproduced", WAIT, m, movement="boxing")
    c.wait_state("imitate", WAIT, m)


# --------------------------------------------------------------------------- kinesthetic


@across
def test_kinesthetic_teaching_learns_what_a_hand_showed_the_relaxed_arm(
    world: Deployment,
) -> None:
    c, hand = world.client, world.hand
    m = c.mark()
    c.say("learn by touch")
    c.wait_state("kinesthetic", WAIT, m)
    c.wait_line("kinesthetic_start", WAIT, m)
    relaxed = c.robot_states.wait(
        lambda s: bool(stiffness(s, ARMS)) and max(stiffness(s, ARMS)) < 0.05, WAIT,
        m["robot_states"], "the arms relaxed",
    )
    # a person lifts the relaxed left arm forward to about shoulder height (ShoulderPitch
    # near 0; hanging down it is about 1.5 rad), holds it there, and lets it go
    assert relaxed["_at"] > 0
    hand.drag(LEFT_WRIST, LIFT, 2.0)
    lifted = c.robot_states.wait(
        lambda s: angles_of(s, ("LShoulderPitch",))[0] < LIFTED, WAIT,
        c.robot_states.mark(), "the hand lifting the relaxed arm",
    )
    wait_until("the hand to let go", lambda: now() > lifted["_at"] + 1.5, WAIT)
    hand.release()
    wait_until("the arm to fall back", lambda: now() > lifted["_at"] + 2.3, WAIT)
    c.say("stop")
    c.wait_event("demo_recorded", WAIT, m, n=1)
    c.wait_line("kinesthetic_stop", WAIT, m)
    assert c.state_path(m) == ["kinesthetic"]  # stop ends a demonstration, not the lesson
    c.say("done")
    c.wait_state("learn", WAIT, m)
    c.wait_line("ask_name", WAIT, m)
    c.say("call it arm lift")
    learned = c.wait_event("learned", WAIT, m)
    c.wait_event("named", WAIT, m, movement="arm_lift")
    reproduced = c.wait_event("reproduced", WAIT, m, movement="arm_lift")
    c.wait_state("imitate", WAIT, m)
    assert learned["demos"] == 1
    assert c.state_path(m) == ["kinesthetic", "learn", "reproduce", "imitate"]

    info = c.get("movements/arm_lift")[0]
    assert (info["source"], info["space"]) == ("kinesthetic", "joint")
    assert info["columns"] == list(KINESTHETIC_JOINTS)
    col = info["columns"].index("LShoulderPitch")
    taught = [row[col] for row in info["trajectory"]]
    assert min(taught) < LIFTED + 0.2, "the signature holds the lift the hand showed"
    assert max(taught) > DOWN, "… and the arm hanging down before and after"
    # the arms are held again, and the robot reproduces the lift by itself
    left = c.states.since(m["states"])[1]["_at"]  # kinesthetic → learn
    stiff = c.robot_states.wait(
        lambda s: s["_at"] > left and bool(stiffness(s, ARMS)) and min(stiffness(s, ARMS)) > 0.9,
        WAIT, 0, "the arms held again",
    )
    print(f"arms stiff again {stiff['_at'] - left:.2f} s after leaving kinesthetic")
    played = motions(c, m)
    assert len(played) == 1 and set(played[0]["names"]) == set(KINESTHETIC_JOINTS)
    during = states_between(c, played[0]["_at"], reproduced["_at"])
    lowest = min(angles_of(s, ("LShoulderPitch",))[0] for s in during)
    assert lowest < LIFTED + 0.3, f"reproducing, LShoulderPitch only reached {lowest:.2f}"


# --------------------------------------------------------------------------- show me, cancel


@across
def test_show_me_plays_a_known_movement_and_cancel_gives_up_anything(world: Deployment) -> None:
    c, child = world.client, world.child

    # a movement it does not know: it says so and keeps playing
    m = c.mark()
    c.say("show me the moonwalk")
    line = c.wait_line("show_unknown", WAIT, m)
    assert "moonwalk" in line["text"]
    assert c.state_path(m) == [] and c.current_state() == "imitate"

    # "show me clapping": the robot plays it; "cancel" while it moves cuts it short
    m = c.mark()
    c.say("show me clapping")
    c.wait_state("reproduce", WAIT, m)
    c.wait_line("show", WAIT, m)
    started = c.motions.wait(lambda x: not str(x["id"]).startswith("hold-"), WAIT, m["motions"])
    assert started["names"] and len(started["times"]) == len(started["angles"])
    wait_until("the robot clapping", lambda: robot_moving(c), WAIT)
    k = c.mark()
    c.say("cancel")
    c.wait_state("imitate", WAIT, k)
    c.wait_event("cancelled", WAIT, k)
    c.wait_line("cancelled", WAIT, k)
    cut = c.motions.wait(lambda x: str(x["id"]).startswith("hold-"), WAIT, k["motions"])
    assert cut["times"][-1] < 1.0  # a short motion to the measured pose replaces it
    assert not [e for e in c.events.since(m["events"]) if e["kind"] == "reproduced"]
    assert c.state_path(m) == ["reproduce", "imitate"]

    # cancel while listening, and in the middle of a demonstration: nothing is kept
    before = c.movements()
    m = c.mark()
    c.say("learn this movement")
    c.wait_state("listen", WAIT, m)
    c.say("cancel")
    c.wait_state("imitate", WAIT, m)
    k = c.mark()
    c.say("learn this movement")
    c.wait_state("listen", WAIT, k)
    c.say("start")
    c.wait_state("record_demo", WAIT, k)
    child.perform("arm_circles", 3.0, settle=False)
    wait_until("half a demonstration", lambda: not child.busy, WAIT)
    c.say("cancel")
    c.wait_state("imitate", WAIT, k)
    # published after the transition and on another key: it may come after the state
    c.wait_event("cancelled", WAIT, k)
    assert c.state_path(m) == ["listen", "imitate", "listen", "record_demo", "imitate"]
    kinds = [e["kind"] for e in c.events.since(m["events"])]
    assert kinds.count("cancelled") == 2 and "demo_recorded" not in kinds
    assert c.movements() == before


# --------------------------------------------------------------------------- timeouts


@across
def test_waiting_too_long_times_out_and_a_child_who_leaves_is_missed(world: Deployment) -> None:
    c, child = world.client, world.child
    m = c.mark()
    c.say("learn this movement")
    entered = c.wait_state("listen", WAIT, m)
    timeout = c.wait_event("timeout", WAIT, m)
    c.wait_state("imitate", WAIT, m)
    c.wait_line("timeout", WAIT, m)
    assert timeout["state"] == "listen"
    waited = timeout["_at"] - entered["_at"]
    assert waited >= 0.9 * TIMEOUTS["listen"] * SCALE, f"timed out early, after {waited:.2f} s"
    assert c.state_path(m) == ["listen", "imitate"]

    # the child walks away while the robot waits for a demonstration, then comes back
    m = c.mark()
    c.say("learn this movement")
    c.wait_state("listen", WAIT, m)
    hidden = now()
    child.hide()
    lost = c.wait_event("user_lost", WAIT, m)
    c.wait_state("idle", WAIT, m)
    c.wait_line("user_lost", WAIT, m)
    assert lost["_at"] - hidden >= 0.9 * USER_LOST_S * SCALE, "missed the child too early"
    k = c.mark()
    child.show()
    c.wait_event("user_found", WAIT, k)
    c.wait_state("imitate", WAIT, k)
    c.wait_line("greet", WAIT, k)
    assert c.state_path(m) == ["listen", "idle", "imitate"]


# --------------------------------------------------------------------------- emergency stop


def assert_halted(c: WireClient, seconds: float = 1.0) -> None:
    """robot/state keeps flowing but the arms do not move; no robot/command leaves."""
    # settled: still to within STILL for 0.3 s (an arm braking from a wave is below
    # robot_moving's 0.1 rad long before it stops)
    wait_until(
        "the halt to settle",
        lambda: spread(states_between(c, now() - 0.3, now()), ARMS) < STILL,
        5.0,
    )
    k = c.mark()
    t0 = now()
    wait_until("a second of halted robot", lambda: now() > t0 + seconds, WAIT)
    held = c.robot_states.since(k["robot_states"])
    assert len(held) >= 10 * seconds, "robot/state still flows while stopped"
    assert spread(held, ARMS) < STILL, f"the arms moved {spread(held, ARMS):.3f} rad while stopped"
    assert c.commands.since(k["commands"]) == [], "no robot/command while stopped"
    assert motions(c, k) == []


@across
def test_emergency_stop_halts_the_robot_until_resume(world: Deployment) -> None:
    c, child = world.client, world.child

    # control/estop while the robot mirrors a moving child
    child.perform("random", 60.0, settle=False)
    wait_until("the robot mirroring the moving child", lambda: robot_moving(c), WAIT)
    m = c.mark()
    sent = c.estop("scenario test")
    stopped = c.wait_state("stopped", WAIT, m)
    c.wait_event("estop", WAIT, m)
    c.wait_line("estop", WAIT, m)
    assert_halted(c)  # the child goes on moving meanwhile
    status = c.status()
    assert status is not None and status["estop"] is True and status["state"] == "stopped"
    c.say("show me goodbye")  # nothing moves the robot while stopped
    assert_halted(c, 0.5)
    assert c.state_path(m) == ["stopped"]

    # "resume": mirroring again
    k = c.mark()
    c.say("resume")
    c.wait_state("imitate", WAIT, k)
    c.wait_event("resumed", WAIT, k)
    wait_until("mirroring after resume", lambda: robot_moving(c), WAIT)
    assert c.commands.since(k["commands"])

    # a spoken "freeze" in the middle of a reproduction
    child.still()
    k = c.mark()
    c.say("show me goodbye")
    c.wait_state("reproduce", WAIT, k)
    wait_until("the robot waving", lambda: robot_moving(c), WAIT)
    c.say("freeze")
    c.wait_state("stopped", WAIT, k)
    assert_halted(c)
    c.say("resume")
    c.wait_state("imitate", WAIT, k)
    assert c.state_path(k) == ["reproduce", "stopped", "imitate"]
    assert stopped["_at"] >= sent


# --------------------------------------------------------------------------- ask when unsure


class AskingLibrary:
    """The daemon's library, except that a movement it recognises is only plausible:
    the answer is "ask" (a test double standing for an unsure classifier)."""

    def __init__(self, real: Any) -> None:
        self.real = real
        self.adapted: list[tuple[str, int]] = []

    def __getattr__(self, name: str) -> Any:
        return getattr(self.real, name)

    def classify(self, frames: Any, times: Any) -> Any:
        from fsm.interfaces import Classification

        answer = self.real.classify(frames, times)
        if answer.decision == "known":
            return Classification(None, answer.movement, answer.confidence, "ask")
        return answer

    def adapt(self, name: str, frames: Any, times: Any) -> None:
        self.adapted.append((name, len(frames)))
        self.real.adapt(name, frames, times)


@contextmanager
def asking(d: Deployment) -> Iterator[AskingLibrary]:
    machine = d.inproc.machine
    double = AskingLibrary(machine.library)
    machine.library = double
    try:
        yield double
    finally:
        machine.library = double.real


def wave_and_ask(d: Deployment) -> dict[str, int]:
    """Wave for 10 s and ask 2 s into the wave (the child's own time): the 5 s window,
    which opens when the robot says it watches, holds only the wave."""
    c, child = d.client, d.child
    m = c.mark()
    start = child.perform("goodbye", 10.0, style=WAVE_STYLE, settle=False)
    wait_until("the wave under way", lambda: child.time >= start + 2.0, WAIT)
    c.say("do you know this movement?")
    return m


@in_daemon
def test_a_plausible_movement_is_asked_about_yes_reproduces_it_no_teaches(
    world: Deployment,
) -> None:
    c, child = world.client, world.child
    with asking(world) as library:
        m = wave_and_ask(world)
        confirm = c.wait_event("confirm", WAIT, m)
        assert confirm["movement"] == "goodbye" and 0.0 <= confirm["confidence"] <= 1.0
        c.wait_state("confirm", WAIT, m)
        question = c.wait_line("confirm", WAIT, m)
        assert "goodbye?" in question["text"]  # "Is it goodbye?"
        assert not [e for e in c.events.since(m["events"]) if e["kind"] == "recognized"]
        c.say("yes")
        recognized = c.wait_event("recognized", WAIT, m)
        assert (recognized["movement"], recognized["confirmed"]) == ("goodbye", True)
        reproduced = c.wait_event("reproduced", WAIT, m, movement="goodbye")
        c.wait_state("imitate", WAIT, m)
        assert reproduced["ok"] is True
        assert c.state_path(m) == ["record", "classify", "confirm", "reproduce", "imitate"]
        assert [n for n, _ in library.adapted] == ["goodbye"]
        assert library.adapted[0][1] >= 30  # the query window

        wait_until("the wave over", lambda: not child.busy, WAIT)
        m = wave_and_ask(world)
        c.wait_state("confirm", WAIT, m)
        c.say("não", lang="pt")
        c.wait_state("listen", WAIT, m)
        c.wait_line("confirm_no", WAIT, m)  # "… Will you teach me?"
        c.say("cancel")
        c.wait_state("imitate", WAIT, m)
        assert c.state_path(m) == ["record", "classify", "confirm", "listen", "imitate"]
        assert len(library.adapted) == 1
        wait_until("the wave over", lambda: not child.busy, WAIT)


# --------------------------------------------------------------------------- a lesson in pt


@in_daemon
def test_a_lesson_in_portuguese_with_an_odd_demonstration_waits_for_its_accented_name(
    world: Deployment,
) -> None:
    """"aprende este movimento", demonstrations started and stopped in Portuguese; one
    of them is another movement: the robot says so and asks for another; the lesson is
    learned, but announced only once it has its name, "avião", which the robot says back
    and which works from then on."""
    c, child = world.client, world.child
    m = c.mark()
    c.say("aprende este movimento", lang="pt")
    c.wait_state("listen", WAIT, m)
    for n, (movement, style) in enumerate(
        [("punch", 7), ("punch", 7), ("raise_arms", 3), ("punch", 7)], start=1
    ):
        k = c.mark()
        c.say("começa", lang="pt")
        c.wait_state("record_demo", WAIT, k)
        child.perform(movement, 3.0, style=style, settle=False)
        wait_until("the demonstration", lambda: not child.busy, WAIT)
        c.say("pára", lang="pt")
        if n == 3:
            rejected = c.wait_event("demo_rejected", WAIT, k)
            assert rejected["n"] == 3
            line = c.wait_line("demo_disagrees", WAIT, k)
            assert "number 3" in line["text"]
            c.wait_state("listen", WAIT, k)
        else:
            c.wait_event("demo_recorded", WAIT, k, n=min(n, 3))
    learned = c.wait_event("learned", WAIT, m)  # stored under a default name …
    c.wait_line("ask_name", WAIT, m)
    k = c.mark()
    wait_until("a moment", lambda: now() > learned["_at"] + 1.0, WAIT)
    assert "learned" not in c.lines_said(m), c.lines_said(m)  # … not announced
    assert c.current_state() == "learn"
    c.say("chama-lhe avião", lang="pt")
    said = c.wait_line("learned", WAIT, k)
    assert "avião" in said["text"]  # said back as written
    c.wait_event("named", WAIT, k, movement="avião")
    c.wait_event("reproduced", WAIT, k, movement="avião")
    c.wait_state("imitate", WAIT, k)
    assert "avião" in c.movements()
    assert c.get("movements/avião")[0]["name"] == "avião"
    assert not [e for e in c.events.since(m["events"]) if e["kind"] == "error"]
    k = c.mark()
    c.say("mostra-me avião", lang="pt")
    shown = c.wait_line("show", WAIT, k)
    assert "avião" in shown["text"]
    c.wait_event("reproduced", WAIT, k, movement="avião")
    c.wait_state("imitate", WAIT, k)


@in_daemon
def test_a_command_that_does_nothing_while_stopped_gets_a_spoken_hint(
    world: Deployment,
) -> None:
    c = world.client
    m = c.mark()
    c.estop("scenario test")
    c.wait_state("stopped", WAIT, m)
    k = c.mark()
    c.say("show me goodbye")
    c.wait_line("hint_stopped", WAIT, k)  # "I'm stopped. Say continue, …"
    heard = c.wait_event("heard", WAIT, k, intent="show")
    assert (heard["handled"], heard["state"]) == (False, "stopped")
    assert c.state_path(k) == []
    c.say("resume")
    c.wait_state("imitate", WAIT, k)


def test_first_motion_after_finds_the_start_of_a_movement() -> None:
    states = [
        {"_at": float(t), "names": ["LShoulderPitch"], "angles": [a]}
        for t, a in [(0, 1.0), (1, 1.0), (2, 1.001), (3, 1.2), (4, 1.5)]
    ]
    assert first_motion_after(states, ("LShoulderPitch",), 1.5, 0.05) == 3.0
    assert first_motion_after(states, ("LShoulderPitch",), 3.5, 0.5) is None
    assert spread(states, ("LShoulderPitch",)) == pytest.approx(0.5)
