"""The NAOqi emulator: NAOqi's semantics in the motion core (fast, an ideal body) and over
the real qi protocol with the pybullet NAO (``naomi naoqi-emulator`` as a subprocess)."""

from __future__ import annotations

import re
import threading
import time
from collections.abc import Callable, Iterator, Mapping
from typing import Any

import pytest

from adapters.robot.naoqi_emulator import (
    POSTURES,
    MotionCore,
    NaoqiCallError,
    Speech,
    Vec3,
)
from models.nao import JOINT_NAMES, JOINTS
from models.nao import POSTURES as NAO_POSTURES
from tests.procs import Proc

qi = pytest.importorskip("qi")


def test_postures_are_full_body_and_agree_with_models_nao() -> None:
    """One source: every joint models.nao.POSTURES gives is the emulator's value, e.g.
    qibullet's Stand (HeadPitch -0.17, both WristYaw +0.10)."""
    assert set(NAO_POSTURES) <= set(POSTURES)
    for name, values in POSTURES.items():
        assert list(values) == list(JOINT_NAMES), name
    for name, arms_head in NAO_POSTURES.items():
        for joint, value in arms_head.items():
            assert POSTURES[name][joint] == pytest.approx(JOINTS[joint].clamp(value)), (name, joint)
    assert POSTURES["Stand"]["HeadPitch"] == pytest.approx(-0.17)
    assert POSTURES["Stand"]["RWristYaw"] == pytest.approx(0.10)



class IdealBody:
    """A body that is wherever ALMotion commands it, except relaxed joints (stiffness
    ≤ 0.05), which stay put unless moved by :meth:`hold_at` (a person's hand)."""

    def __init__(self) -> None:
        self.pos = dict(POSTURES["Crouch"])
        self.stiff = dict.fromkeys(JOINT_NAMES, 0.0)
        self.lock = threading.Lock()

    def set_targets(self, angles: Mapping[str, float], speed: float = 1.0) -> None:
        with self.lock:
            for name, value in angles.items():
                if self.stiff[name] > 0.05:
                    self.pos[name] = value

    def get_angles(self) -> dict[str, float]:
        with self.lock:
            return dict(self.pos)

    def set_stiffness(self, stiffness: Mapping[str, float]) -> None:
        with self.lock:
            self.stiff.update(stiffness)

    def hold_at(self, angles: Mapping[str, float]) -> None:
        with self.lock:
            for name, value in angles.items():
                if self.stiff[name] <= 0.05:
                    self.pos[name] = value

    def push(self, link: str, force: Vec3, duration: float) -> None:
        raise NotImplementedError

    def drag(self, link: str, target: Vec3, duration: float) -> None:
        raise NotImplementedError

    def release(self) -> None:
        pass

    def link_position(self, link: str, timeout: float = 2.0) -> Vec3:
        raise NotImplementedError

    def stop(self) -> None:
        pass


@pytest.fixture
def core() -> Iterator[tuple[MotionCore, IdealBody]]:
    body = IdealBody()
    c = MotionCore(body)
    c.start()
    yield c, body
    c.close()


def stand(c: MotionCore) -> None:
    """A quick wake-up (the real ``wakeUp`` is tested on its own)."""
    c.stiffness_interpolation("Body", 1.0, 0.05)
    c.angle_interpolation_with_speed("Body", [POSTURES["StandInit"][n] for n in JOINT_NAMES], 1.0)


def wait_until(predicate: Any, timeout: float = 10.0, what: str = "condition") -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return
        time.sleep(0.02)
    raise AssertionError(f"timed out waiting for {what}")


# --------------------------------------------------------------------------- motion core


def test_boots_crouched_and_relaxed_so_commands_do_not_move_it(
    core: tuple[MotionCore, IdealBody],
) -> None:
    c, _ = core
    assert not c.robot_is_wake_up()
    assert c.get_stiffnesses("Body") == [0.0] * len(JOINT_NAMES)
    c.set_angles("LShoulderPitch", 0.0, 1.0)
    wait_until(lambda: c.get_angles("LShoulderPitch", False)[0] == 0.0, what="the command")
    # the actuator value went to 0, the (relaxed) joint did not
    assert c.get_angles("LShoulderPitch", True)[0] == pytest.approx(
        POSTURES["Crouch"]["LShoulderPitch"]
    )


def test_set_angles_is_non_blocking_at_the_speed_fraction_and_clamped(
    core: tuple[MotionCore, IdealBody],
) -> None:
    c, _ = core
    stand(c)
    start = c.get_angles("LShoulderPitch", False)[0]
    t0 = time.monotonic()
    c.set_angles(["LShoulderPitch", "LShoulderRoll"], [start - 1.0, 3.0], 0.25)
    assert time.monotonic() - t0 < 0.05  # returns at once
    samples: list[tuple[float, float]] = []
    while time.monotonic() - t0 < 1.2:
        samples.append((time.monotonic(), c.get_angles("LShoulderPitch", False)[0]))
        time.sleep(0.02)
    vmax = JOINTS["LShoulderPitch"].max_velocity * 0.25
    # 1 rad at 0.25 × 8.27 rad/s takes 0.48 s: not instant (a load can only slow it down)
    reached = next((t for t, q in samples if abs(q - (start - 1.0)) < 1e-6), None)
    assert reached is not None, "not there within 1.2 s"
    assert reached - t0 >= 1.0 / vmax - 0.03
    moved = [abs(q - start) for t, q in samples if t - t0 < 0.5 / vmax]
    assert max(moved) <= 0.5 + vmax * 0.05
    assert c.get_angles("LShoulderRoll", False)[0] == pytest.approx(JOINTS["LShoulderRoll"].upper)


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda c: c.set_angles("LShoulderPich", 0.1, 0.1), "unknown joint or chain name"),
        (lambda c: c.set_angles("HeadYaw", 0.1, 0.0), r"fractionMaxSpeed must be in \(0, 1\]"),
        (lambda c: c.set_angles("HeadYaw", 0.1, 1.5), r"fractionMaxSpeed must be in \(0, 1\]"),
        (lambda c: c.set_angles(["HeadYaw", "HeadPitch"], [0.1], 0.1), "1 angles for 2 joints"),
        (lambda c: c.set_angles("HeadYaw", float("nan"), 0.1), "not finite"),
        (lambda c: c.angle_interpolation("HeadYaw", [0.1, 0.2], [0.5, 0.4], True),
         "increasing"),
        (lambda c: c.go_to_posture("Dance", 0.5), "unknown posture"),
        (lambda c: c.get_angles(["HeadYaw", 3], True), "is not a string"),
    ],
)
def test_bad_calls_raise_like_naoqi(
    core: tuple[MotionCore, IdealBody], call: Any, message: str
) -> None:
    c, _ = core
    with pytest.raises(NaoqiCallError, match=message):
        call(c)


def test_angle_interpolation_blocks_for_its_duration_and_ends_on_the_keyframe(
    core: tuple[MotionCore, IdealBody],
) -> None:
    c, _ = core
    stand(c)
    t0 = time.monotonic()
    c.angle_interpolation(["HeadYaw", "HeadPitch"], [[0.5, -0.2], [0.2]], [[0.4, 0.8], [0.6]],
                          True)
    elapsed = time.monotonic() - t0
    assert 0.75 <= elapsed < 3.0
    assert c.get_angles(["HeadYaw", "HeadPitch"], True) == pytest.approx([-0.2, 0.2])


def in_background(call: Callable[[], object]) -> threading.Event:
    """Run ``call`` on a daemon thread; the event is set when it returns."""
    done = threading.Event()

    def run() -> None:
        call()
        done.set()

    threading.Thread(target=run, daemon=True).start()
    return done


def test_a_newer_task_takes_the_joint_from_a_running_interpolation(
    core: tuple[MotionCore, IdealBody],
) -> None:
    c, _ = core
    stand(c)
    done = in_background(lambda: c.angle_interpolation("HeadYaw", [1.5], [3.0], True))
    time.sleep(0.3)
    c.set_angles("HeadYaw", -0.3, 1.0)
    assert done.wait(1.0), "the interpolation should end when its joint is taken"
    wait_until(lambda: c.get_angles("HeadYaw", True)[0] == pytest.approx(-0.3), what="-0.3")


def test_kill_tasks_makes_blocking_calls_return_and_holds(
    core: tuple[MotionCore, IdealBody],
) -> None:
    c, _ = core
    stand(c)
    done = in_background(lambda: c.angle_interpolation("LArm", [0.0] * 6, [3.0] * 6, True))
    time.sleep(0.4)
    c.kill_tasks_using_resources(["LShoulderPitch"])
    assert done.wait(1.0)
    held = c.get_angles("LShoulderPitch", True)[0]
    time.sleep(0.2)
    assert c.get_angles("LShoulderPitch", True)[0] == pytest.approx(held)
    assert 0.0 < held < POSTURES["StandInit"]["LShoulderPitch"]  # stopped part way


def test_wake_up_then_rest_crouches_before_dropping_stiffness(
    core: tuple[MotionCore, IdealBody],
) -> None:
    c, body = core
    c.wake_up()
    assert c.robot_is_wake_up()
    assert c.posture() == "StandInit"
    seen: list[tuple[float, float]] = []  # (knee angle, leg stiffness) during rest
    stop = threading.Event()

    def watch() -> None:
        while not stop.is_set():
            seen.append((body.get_angles()["LKneePitch"], c.get_stiffnesses("LLeg")[0]))
            time.sleep(0.01)

    watcher = threading.Thread(target=watch, daemon=True)
    watcher.start()
    c.rest()
    stop.set()
    watcher.join()
    assert not c.robot_is_wake_up()
    assert c.get_stiffnesses("Body") == [0.0] * len(JOINT_NAMES)
    dropping = [knee for knee, stiffness in seen if stiffness < 0.99]
    assert dropping, "the watcher saw no stiffness ramp"
    assert min(dropping) > POSTURES["Crouch"]["LKneePitch"] - 0.05  # crouched first


def test_stiffening_a_joint_moved_by_hand_pulls_it_back_unless_commanded_first(
    core: tuple[MotionCore, IdealBody],
) -> None:
    c, body = core
    stand(c)
    before = c.get_angles("LShoulderPitch", False)[0]
    c.stiffness_interpolation("LShoulderPitch", 0.0, 0.1)
    body.hold_at({"LShoulderPitch": 0.2})
    assert c.get_angles("LShoulderPitch", True)[0] == pytest.approx(0.2)
    c.stiffness_interpolation("LShoulderPitch", 1.0, 0.1)
    wait_until(lambda: c.get_angles("LShoulderPitch", True)[0] == pytest.approx(before),
               what="the joint back at its old command")
    # the client's way: command the measured angle while relaxed, then stiffen
    c.stiffness_interpolation("LShoulderPitch", 0.0, 0.1)
    body.hold_at({"LShoulderPitch": 0.2})
    c.angle_interpolation_with_speed("LShoulderPitch", 0.2, 1.0)
    c.stiffness_interpolation("LShoulderPitch", 1.0, 0.1)
    time.sleep(0.2)
    assert c.get_angles("LShoulderPitch", True)[0] == pytest.approx(0.2)


def test_say_blocks_in_proportion_to_the_text() -> None:
    speech = Speech(chars_per_second=50.0)
    durations = []
    texts = ("hi there", "a sentence of about fifty characters in total......")
    for text in texts:
        t0 = time.monotonic()
        speech.say(text)
        durations.append(time.monotonic() - t0)
    assert durations[0] == pytest.approx(max(0.2, 8 / 50), abs=0.1)
    assert durations[1] == pytest.approx(51 / 50, abs=0.15)
    with pytest.raises(NaoqiCallError, match="unknown language"):
        speech.say("olá", "Klingon")
    assert [text for _, text in speech.spoken] == list(texts)


# --------------------------------------------------------------------------- over qi


READY = re.compile(r"naoqi-emulator listening on (tcp://\S+)")


@pytest.fixture(scope="module")
def emulator() -> Iterator[str]:
    """``naomi naoqi-emulator --port 0`` (any free port); yields its URL."""
    pytest.importorskip("pybullet")
    proc = Proc(["naoqi-emulator", "--port", "0", "--speech-cps", "50"])
    try:
        proc.wait_for(lambda line: READY.search(line) is not None, timeout=60)
        match = next(m for m in map(READY.search, proc.lines) if m)
        yield match.group(1)
    finally:
        code = proc.stop()
        if proc.popen.stdout is not None:
            proc.popen.stdout.close()
        assert code == 0, proc.output()


@pytest.fixture
def session(emulator: str) -> Iterator[Any]:
    s = qi.Session()
    s.connect(emulator)
    yield s
    s.close()


def test_serves_the_naoqi_services_over_qi(session: Any) -> None:
    names = {s["name"] for s in session.services()}
    assert {"ALMotion", "ALRobotPosture", "ALTextToSpeech", "ALMemory"} <= names
    motion = session.service("ALMotion")
    assert motion.getBodyNames("LArm") == [
        "LShoulderPitch", "LShoulderRoll", "LElbowYaw", "LElbowRoll", "LWristYaw", "LHand",
    ]
    lo, hi, vmax, _ = motion.getLimits("RElbowRoll")[0]
    assert (lo, hi, vmax) == pytest.approx((0.0349066, 1.54462, 7.19407))


def test_unknown_joint_is_an_error_for_the_caller(session: Any) -> None:
    motion = session.service("ALMotion")
    with pytest.raises(RuntimeError, match="unknown joint or chain name 'LElbowPitch'"):
        motion.setAngles(["LElbowPitch"], [0.1], 0.1)
    with pytest.raises(RuntimeError, match="unknown joint or chain name"):
        motion.getAngles("Tail", True)
    with pytest.raises(RuntimeError, match="unknown posture"):
        session.service("ALRobotPosture").goToPosture("Moonwalk", 0.5)
    with pytest.raises(RuntimeError, match="not found"):
        session.service("ALMemory").getData("no/such/key")


def test_blocking_and_non_blocking_calls_over_qi_with_the_simulated_body(session: Any) -> None:
    motion = session.service("ALMotion")
    posture = session.service("ALRobotPosture")
    tts = session.service("ALTextToSpeech")
    memory = session.service("ALMemory")
    motion.wakeUp()
    assert motion.robotIsWakeUp()
    assert posture.goToPosture("StandInit", 0.5) is True
    assert posture.getPosture() == "StandInit"

    # setAngles returns at once; the simulated arm then gets there
    t0 = time.monotonic()
    motion.setAngles("LShoulderPitch", 0.0, 0.2)
    assert time.monotonic() - t0 < 0.2
    assert motion.getAngles("LShoulderPitch", True)[0] > 0.5  # not there yet
    wait_until(lambda: abs(motion.getAngles("LShoulderPitch", True)[0]) < 0.03,
               what="LShoulderPitch at 0")
    key = "Device/SubDeviceList/LShoulderPitch/Position/Sensor/Value"
    assert memory.getData(key) == pytest.approx(motion.getAngles("LShoulderPitch", True)[0],
                                                abs=0.02)

    # angleInterpolation blocks; getAngles answers meanwhile (the service is multithreaded)
    fut = motion.angleInterpolation(["RShoulderPitch"], [[0.3, 1.0]], [[0.6, 1.2]], True,
                                    _async=True)
    time.sleep(0.3)
    assert not fut.isFinished()
    t0 = time.monotonic()
    mid = motion.getAngles("RShoulderPitch", True)[0]
    assert time.monotonic() - t0 < 0.2
    assert 0.3 < mid < POSTURES["StandInit"]["RShoulderPitch"]
    fut.value()
    wait_until(lambda: abs(motion.getAngles("RShoulderPitch", True)[0] - 1.0) < 0.03,
               what="RShoulderPitch at 1.0")

    # say blocks for len/cps s (the emulator runs at 50 characters per second)
    text = "one two three four five six seven eight nine ten"
    t0 = time.monotonic()
    tts.say(text)
    assert time.monotonic() - t0 >= len(text) / 50 - 0.05
    tts.say("olá", "Portuguese")
    spoken = session.service("NaomiEmulator").spoken()
    assert spoken[-2:] == [["English", text], ["Portuguese", "olá"]]

    motion.rest()
    assert not motion.robotIsWakeUp()
    assert motion.getStiffnesses("Body") == [0.0] * len(JOINT_NAMES)
