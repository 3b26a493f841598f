"""Recording files (format, reader, writer), ``naomi record`` and the replay adapter."""

from __future__ import annotations

import itertools
import json
import queue
import time
from collections.abc import Iterator
from pathlib import Path
from typing import TypeVar

import numpy as np
import pytest

from adapters.base import AdapterContext, FatalAdapterError, RecordingBus
from adapters.messages import SUFFIX_HEARD, SUFFIX_SKELETON, Message, SkeletonFrame, Utterance
from adapters.skeleton.recording import (
    FORMAT,
    VERSION,
    RecordingError,
    RecordingWriter,
    is_recording,
    iter_recording,
    read_recording_file,
)
from adapters.skeleton.replay import ReplaySettings, ReplaySkeleton
from models.body import INDEX, array_to_frame, frame_to_array
from models.datasets import DatasetError, read_kinder_gator, read_msr_action3d
from models.human import perform

KG_TRIAL = "kinder-gator/Children/POSE-p103_03-Wave-your-hand-1455370172442.csv"
MSR_SEQ = "msr-action3d/a01_s01_e01_skeleton3D.txt"
T = TypeVar("T")


def _take(q: queue.SimpleQueue[T], n: int, seconds: float) -> list[T]:
    """Up to ``n`` items of ``q``, as many as arrive within ``seconds``."""
    out: list[T] = []
    deadline = time.monotonic() + seconds
    while len(out) < n and time.monotonic() < deadline:
        try:
            out.append(q.get(timeout=0.5))
        except queue.Empty:
            continue
    return out


def frames(n: int = 10, seed: int = 0) -> list[SkeletonFrame]:
    _, f = perform("goodbye", duration_s=n / 30.0, rng=seed)
    return [SkeletonFrame(t=i / 30.0, user=1, joints=array_to_frame(x)) for i, x in enumerate(f)]


def write(path: Path, n: int = 10, with_speech: bool = True) -> list[tuple[float, str, Message]]:
    """A small recording: n frames at 30 Hz and two utterances."""
    items: list[tuple[float, str, Message]] = [
        (i / 30.0, SUFFIX_SKELETON, fr) for i, fr in enumerate(frames(n))
    ]
    if with_speech:
        items += [(0.1, SUFFIX_HEARD, Utterance(text="do you know this movement", source="cli"))]
        items += [(0.2, SUFFIX_HEARD, Utterance(text="olá", lang="pt"))]
    items.sort(key=lambda x: x[0])
    with RecordingWriter(path, robot_id="nao7", prefix="lab", note="test") as w:
        for t, key, msg in items:
            w.write(key, msg, t=t)
    return items


# --------------------------------------------------------------------------- the format


def test_a_recording_reads_back_exactly(tmp_path: Path) -> None:
    path = tmp_path / "s.jsonl"
    items = write(path)
    lines = path.read_text(encoding="utf-8").splitlines()
    header = json.loads(lines[0])
    assert header["format"] == FORMAT
    assert header["version"] == VERSION
    assert header["robot_id"] == "nao7"
    assert header["prefix"] == "lab"
    assert header["note"] == "test"
    assert abs(header["start"] - time.time()) < 60
    assert header["keys"] == ["skeleton", "speech/heard"]
    assert all(set(json.loads(line)) == {"t", "key", "msg"} for line in lines[1:])
    assert is_recording(path)
    session = read_recording_file(path)
    assert [(e.key, e.message) for e in session.entries] == [(k, m) for _, k, m in items]
    np.testing.assert_allclose([e.t for e in session.entries], [t for t, _, _ in items], atol=1e-6)
    t, arr = session.skeleton()
    assert arr.shape == (10, 15, 3)
    assert [u.text for _, u in session.utterances()] == ["do you know this movement", "olá"]
    np.testing.assert_allclose(t, np.arange(10) / 30.0, atol=1e-6)


def test_the_writer_refuses_to_overwrite_and_keeps_time_monotonic(tmp_path: Path) -> None:
    path = tmp_path / "s.jsonl"
    write(path)
    with pytest.raises(FileExistsError, match="exists"):
        RecordingWriter(path, robot_id="nao", prefix="naomi")
    with RecordingWriter(path, robot_id="nao", prefix="naomi", overwrite=True) as w:
        w.write(SUFFIX_SKELETON, frames(1)[0], t=1.0)
        w.write(SUFFIX_SKELETON, frames(1)[0], t=0.5)  # a late arrival stamp
        w.write(SUFFIX_SKELETON, frames(1)[0])  # now
        with pytest.raises(ValueError, match="does not carry"):
            w.write(SUFFIX_HEARD, frames(1)[0])
    times = [e.t for e in read_recording_file(path).entries]
    assert times == sorted(times)
    assert times[:2] == [1.0, 1.0]


def _corrupt(tmp_path: Path, text: str | bytes, name: str = "bad.jsonl") -> Path:
    path = tmp_path / name
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text, encoding="utf-8")
    return path


def _good_lines(tmp_path: Path) -> list[str]:
    write(tmp_path / "good.jsonl", 3, with_speech=False)
    return (tmp_path / "good.jsonl").read_text(encoding="utf-8").splitlines()


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda g: "", "empty file"),
        (lambda g: "hello\n", "line 1: not a naomi recording"),
        (lambda g: '{"format": "other"}\n', "line 1: not a naomi recording"),
        (
            lambda g: g[0].replace('"version":1', '"version":99') + "\n",
            "version 99 is not supported",
        ),
        (lambda g: g[0].replace('"start":', '"start":"x","was":') + "\n", '"start"'),
        (lambda g: "\n".join([g[0], g[1], "{not json"]) + "\n", "line 3: not valid JSON"),
        (lambda g: "\n".join([g[0], g[1], g[2][: len(g[2]) // 2]]), "line 3: truncated"),
        (
            lambda g: "\n".join([g[0], '{"t": 0, "key": "robot/command", "msg": {}}']) + "\n",
            "not recordable",
        ),
        (
            lambda g: "\n".join([g[0], '{"t": 0, "key": "skeleton"}']) + "\n",
            'exactly "t", "key" and "msg"',
        ),
        (lambda g: "\n".join([g[0], g[2], g[1]]) + "\n", "goes backwards"),
        (
            lambda g: "\n".join([g[0], g[1].replace('"head"', '"tail"')]) + "\n",
            "line 2: invalid SkeletonFrame",
        ),
        (lambda g: "\n".join([g[0], g[1].replace('"t":0.0', '"t":NaN', 1)]) + "\n", "line 2"),
        (lambda g: g[0] + "\n" + "x" * 70_000 + "\n", "longer than"),
    ],
)
def test_corrupt_recordings_are_refused_with_the_line(
    tmp_path: Path, make: object, message: str
) -> None:
    path = _corrupt(tmp_path, make(_good_lines(tmp_path)))  # type: ignore[operator]
    with pytest.raises(RecordingError, match=message) as err:
        read_recording_file(path)
    assert str(path) in str(err.value)
    assert isinstance(err.value, DatasetError)


def test_binary_garbage_is_not_text(tmp_path: Path) -> None:
    path = _corrupt(tmp_path, bytes(range(256)) * 4)
    with pytest.raises(RecordingError, match=r"UTF-8|not a naomi recording"):
        read_recording_file(path)
    assert not is_recording(path)


def test_a_recording_cut_short_can_be_read_up_to_the_cut_if_asked(tmp_path: Path) -> None:
    g = _good_lines(tmp_path)
    path = _corrupt(tmp_path, "\n".join([g[0], g[1], g[2], g[3][:40]]))
    with pytest.raises(RecordingError, match="truncated"):
        read_recording_file(path)
    assert len(read_recording_file(path, allow_partial_tail=True).entries) == 2
    # the iterator yields what it validated before the error
    it = iter_recording(path)
    assert next(it).robot_id == "nao7"  # type: ignore[union-attr]


# --------------------------------------------------------------------------- replay


def _replay(
    settings: ReplaySettings, ctx: AdapterContext | None = None
) -> tuple[ReplaySkeleton, RecordingBus]:
    bus = RecordingBus()
    adapter = ReplaySkeleton(settings, bus, ctx or AdapterContext(time_scale=1.0))
    adapter.setup()
    return adapter, bus


@pytest.fixture
def closing() -> Iterator[list[ReplaySkeleton]]:
    adapters: list[ReplaySkeleton] = []
    yield adapters
    for a in adapters:
        a.close()


def test_a_recording_replays_in_order_with_its_timing(
    tmp_path: Path, closing: list[ReplaySkeleton]
) -> None:
    path = tmp_path / "s.jsonl"
    items = write(path, n=30)
    adapter, bus = _replay(ReplaySettings(path=str(path), speed=4.0))
    closing.append(adapter)
    assert "skeleton" in bus.alive
    t0 = time.monotonic()
    assert adapter.wait_done(30.0)
    wall = time.monotonic() - t0
    assert 0.15 < wall < 5.0  # 1 s recorded at 4x ≈ 0.25 s; generous
    assert [(k, m.text if isinstance(m, Utterance) else "frame") for k, m in bus.published] == [
        (k, m.text if isinstance(m, Utterance) else "frame") for _, k, m in items
    ]
    sk = [m for m in bus.messages(SUFFIX_SKELETON) if isinstance(m, SkeletonFrame)]
    # re-stamped with the replay clock: the recorded spacing divided by the speed
    np.testing.assert_allclose(np.diff([m.t for m in sk]), (1 / 30.0) / 4.0, atol=1e-6)
    original = [m for _, k, m in items if isinstance(m, SkeletonFrame)]
    assert [m.joints for m in sk] == [m.joints for m in original]


def test_looping_starts_again_with_time_still_going_forward(
    tmp_path: Path, closing: list[ReplaySkeleton]
) -> None:
    path = tmp_path / "s.jsonl"
    write(path, n=6, with_speech=False)
    adapter, bus = _replay(
        ReplaySettings(path=str(path), loop=True, loop_gap_s=0.5), AdapterContext(time_scale=0.05)
    )
    closing.append(adapter)
    deadline = time.monotonic() + 30.0
    while len(bus.messages(SUFFIX_SKELETON)) < 18 and time.monotonic() < deadline:
        time.sleep(0.01)
    adapter.close()
    assert adapter.loops >= 2
    ts = [m.t for m in bus.messages(SUFFIX_SKELETON) if isinstance(m, SkeletonFrame)]
    assert all(b > a for a, b in itertools.pairwise(ts))
    assert max(np.diff(ts)) >= 0.5  # the pause between two passes


def test_utterances_can_be_left_out(tmp_path: Path, closing: list[ReplaySkeleton]) -> None:
    path = tmp_path / "s.jsonl"
    write(path, n=5)
    adapter, bus = _replay(ReplaySettings(path=str(path), speed=50.0, utterances=False))
    closing.append(adapter)
    assert adapter.wait_done(30.0)
    assert bus.messages(SUFFIX_HEARD) == []
    assert len(bus.messages(SUFFIX_SKELETON)) == 5


def test_a_kinder_gator_trial_is_replayed_in_the_contract(
    shared_data: Path, closing: list[ReplaySkeleton]
) -> None:
    path = shared_data / KG_TRIAL
    rec = read_kinder_gator(path)
    adapter, bus = _replay(ReplaySettings(path=str(path), speed=100.0, user=3))
    closing.append(adapter)
    assert adapter.wait_done(30.0)
    sk = [m for m in bus.messages(SUFFIX_SKELETON) if isinstance(m, SkeletonFrame)]
    assert len(sk) == len(rec.frames)
    assert all(m.user == 3 for m in sk)
    arr = np.stack([frame_to_array(m.joints) for m in sk])
    np.testing.assert_allclose(arr, rec.frames)
    # the recording's own timing, at 100x
    np.testing.assert_allclose([m.t for m in sk], rec.times / 100.0, atol=1e-9)
    # the child waves with the right hand, raised above the head in the contract's space
    assert np.nanmax(arr[:, INDEX["right_hand"], 1] - arr[:, INDEX["head"], 1]) > 0.0


def test_an_msr_action3d_sequence_is_replayed(
    shared_data: Path, closing: list[ReplaySkeleton]
) -> None:
    path = shared_data / MSR_SEQ
    rec = read_msr_action3d(path)
    adapter, bus = _replay(ReplaySettings(path=str(path), format="msr-action3d", speed=100.0))
    closing.append(adapter)
    assert adapter.wait_done(30.0)
    sk = [m for m in bus.messages(SUFFIX_SKELETON) if isinstance(m, SkeletonFrame)]
    assert len(sk) == len(rec.frames)
    np.testing.assert_allclose(np.diff([m.t for m in sk]), 1 / 15.0 / 100.0, atol=1e-9)


def _cut(src: Path, dst: Path, fraction: float) -> Path:
    data = src.read_bytes()
    dst.write_bytes(data[: int(len(data) * fraction)])
    return dst


def test_bad_files_fail_setup_clearly_and_quickly(tmp_path: Path, shared_data: Path) -> None:
    g = _good_lines(tmp_path)
    cases = {
        "missing": (tmp_path / "nope.jsonl", "no such file"),
        "unknown format": (_corrupt(tmp_path, "1 2 3\n", "notes.txt"), "unknown dataset format"),
        "jsonl without header": (
            _corrupt(tmp_path, g[1] + "\n", "x.jsonl"),
            "not a naomi recording",
        ),
        "truncated recording": (_corrupt(tmp_path, "\n".join(g)[:-30], "cut.jsonl"), "truncated"),
        "header only": (_corrupt(tmp_path, g[0] + "\n", "empty.jsonl"), "nothing to replay"),
        "truncated csv": (
            _cut(shared_data / KG_TRIAL, tmp_path / "POSE-p1_01-Wave-your-hand-1.csv", 0.5),
            "truncated or not numeric",
        ),
        "truncated msr": (
            _cut(shared_data / MSR_SEQ, tmp_path / "a01_s01_e01_skeleton3D.txt", 0.5),
            r"whole number of 20-joint frames|expected 4 numbers",
        ),
    }
    for name, (path, message) in cases.items():
        adapter = ReplaySkeleton(ReplaySettings(path=str(path)), RecordingBus(), AdapterContext())
        t0 = time.monotonic()
        with pytest.raises(FatalAdapterError, match=message) as err:
            adapter.setup()
        assert time.monotonic() - t0 < 10.0, name
        assert str(path.name) in str(err.value), name
        adapter.close()


def test_a_partial_recording_can_be_replayed_when_allowed(
    tmp_path: Path, closing: list[ReplaySkeleton]
) -> None:
    g = _good_lines(tmp_path)
    path = _corrupt(tmp_path, "\n".join(g)[:-30], "cut.jsonl")
    adapter, bus = _replay(ReplaySettings(path=str(path), speed=50.0, allow_partial_tail=True))
    closing.append(adapter)
    assert adapter.wait_done(30.0)
    assert len(bus.messages(SUFFIX_SKELETON)) == 2


# --------------------------------------------------------------------------- naomi record


def test_naomi_record_captures_the_bus_and_replays_it(tmp_path: Path, port: int) -> None:
    from app.bus import Bus
    from app.config import load_config
    from tests.procs import Proc, write_config

    cfg_path = write_config(tmp_path, port)
    cfg = load_config(cfg_path)
    out = tmp_path / "session.jsonl"
    sent = frames(60, seed=1)
    with Bus(cfg, role="daemon") as bus:  # stands in for the daemon and the sensor
        proc = Proc(["record", "-o", str(out), "--frames", "40", "--config", str(cfg_path)])
        try:
            proc.wait_for(lambda line: "recording to" in line, 60.0)
            deadline = time.monotonic() + 30.0
            i = 0
            while proc.popen.poll() is None and time.monotonic() < deadline:
                bus.publish(SUFFIX_SKELETON, sent[i % len(sent)])
                if i % 10 == 5:
                    bus.publish(SUFFIX_HEARD, Utterance(text=f"start {i}"))
                i += 1
                time.sleep(1 / 60)
            code = proc.popen.wait(30)
        finally:
            proc.stop()
            if proc.popen.stdout is not None:
                proc.popen.stdout.close()
    assert code == 0, proc.output()
    assert "recorded 40 skeleton frames" in proc.output()
    session = read_recording_file(out)
    assert session.header.robot_id == "nao"
    assert session.header.source == "naomi record"
    sk = [e for e in session.entries if e.key == SUFFIX_SKELETON]
    assert len(sk) == 40
    heard = [e.message.text for e in session.entries if isinstance(e.message, Utterance)]
    assert heard
    assert all(t.startswith("start ") for t in heard)
    arrival = np.array([e.t for e in sk])
    assert np.all(np.diff(arrival) >= 0)
    assert 0.3 < arrival[-1] - arrival[0] < 20.0  # ~40 frames sent at 60 Hz
    # and back onto a bus through the replay adapter
    rbus = RecordingBus()
    replay = ReplaySkeleton(ReplaySettings(path=str(out), speed=20.0), rbus, AdapterContext())
    replay.setup()
    try:
        assert replay.wait_done(30.0)
    finally:
        replay.close()
    assert len(rbus.messages(SUFFIX_SKELETON)) == 40
    assert [m.text for m in rbus.messages(SUFFIX_HEARD) if isinstance(m, Utterance)] == heard


def test_naomi_record_refuses_to_overwrite(tmp_path: Path) -> None:
    from tests.procs import run_cli, write_config

    cfg_path = write_config(tmp_path)
    out = tmp_path / "exists.jsonl"
    out.write_text("keep me", encoding="utf-8")
    res = run_cli(["record", "-o", str(out), "--duration", "1", "--config", str(cfg_path)])
    assert res.returncode == 1
    assert "exists" in res.stderr
    assert "--force" in res.stderr
    assert out.read_text(encoding="utf-8") == "keep me"
    res = run_cli(["record", "--help"])
    assert res.returncode == 0
    assert "-o" in res.stdout


def test_the_replay_adapter_runs_as_its_own_process_over_zenoh(
    tmp_path: Path, port: int, shared_data: Path
) -> None:
    from app.bus import Bus
    from app.config import load_config
    from tests.procs import Proc, write_config

    cfg_path = write_config(tmp_path, port)
    cfg = load_config(cfg_path)
    rec = read_kinder_gator(shared_data / KG_TRIAL)
    got: queue.SimpleQueue[SkeletonFrame] = queue.SimpleQueue()
    with Bus(cfg, role="daemon") as bus:  # stands in for the daemon: listens on the port
        bus.subscribe(SUFFIX_SKELETON, SkeletonFrame, got.put)
        proc = Proc(
            [
                "adapter",
                "skeleton",
                "--adapter",
                "replay",
                "--config",
                str(cfg_path),
                "--set",
                f"skeleton.path={shared_data / KG_TRIAL}",
                "--set",
                "skeleton.loop=true",
                "--set",
                "skeleton.speed=4",
            ]
        )
        try:
            proc.wait_for(lambda line: "skeleton adapter replay ready" in line, 60.0)
            frames = _take(got, 60, 30.0)
        finally:
            code = proc.stop()
            if proc.popen.stdout is not None:
                proc.popen.stdout.close()
    assert code == 0, proc.output()
    assert len(frames) >= 60, proc.output()
    # consecutive frames of the trial, in order (looping), at 4x its pace
    arr = np.stack([frame_to_array(f.joints) for f in frames])
    matches = np.flatnonzero(np.all(np.isclose(rec.frames, arr[0]), axis=(1, 2)))
    assert len(matches) == 1
    k = int(matches[0])
    n = len(rec.frames)
    np.testing.assert_allclose(arr, rec.frames[[(k + i) % n for i in range(len(arr))]])
    steps = np.diff([f.t for f in frames])
    assert np.median(steps) == pytest.approx(np.median(np.diff(rec.times)) / 4, rel=0.2)


# --------------------------------------------------------------------------- into the daemon


@pytest.mark.parametrize("trial", [KG_TRIAL, MSR_SEQ])
def test_a_replayed_real_person_drives_imitation(
    tmp_path: Path, port: int, shared_data: Path, trial: str
) -> None:
    """A Kinder-Gator child's wave and an MSR Action3D sequence, replayed into the
    daemon: it finds the user, imitates, and every joint command is within NAO's limits."""
    pytest.importorskip("models.recognition", reason="the daemon needs models/recognition")
    from adapters.messages import SUFFIX_COMMAND, SUFFIX_FSM_STATE, JointCommand, StateChanged
    from app.bus import Bus
    from app.config import load_config
    from models.nao import JOINTS as NAO
    from tests.procs import Proc, write_config

    cfg_path = write_config(
        tmp_path,
        port,
        skeleton={
            "adapter": "replay",
            "path": str(shared_data / trial),
            "loop": True,
            "speed": 2.0,
        },
    )
    cfg = load_config(cfg_path)
    commands: queue.SimpleQueue[JointCommand] = queue.SimpleQueue()
    states: queue.SimpleQueue[StateChanged] = queue.SimpleQueue()
    proc = Proc(["run", "--config", str(cfg_path)])
    got: list[JointCommand] = []
    try:
        proc.wait_for(lambda line: "daemon ready" in line, 90.0)
        with Bus(cfg, role="client") as bus:
            bus.subscribe(SUFFIX_COMMAND, JointCommand, commands.put)
            bus.subscribe(SUFFIX_FSM_STATE, StateChanged, states.put)
            got = _take(commands, 120, 60.0)  # a pass of the trial
    finally:
        code = proc.stop()
        if proc.popen.stdout is not None:
            proc.popen.stdout.close()
    assert code == 0, proc.output()
    assert len(got) >= 60, proc.output()
    seen = []
    while not states.empty():
        seen.append(states.get().state)
    arms = {n for c in got for n in c.names}
    assert {"LShoulderPitch", "RShoulderPitch", "LElbowRoll", "RElbowRoll"} <= arms
    for c in got:
        for name, angle in c.as_dict().items():
            assert NAO[name].lower - 1e-6 <= angle <= NAO[name].upper + 1e-6, (name, angle)
    arm_joints = ("ShoulderPitch", "ShoulderRoll", "ElbowYaw", "ElbowRoll")
    spans = {
        f"{side}{j}": float(
            np.ptp([c.as_dict()[f"{side}{j}"] for c in got if f"{side}{j}" in c.names])
        )
        for side in "LR"
        for j in arm_joints
    }
    assert max(spans.values()) > 0.3, spans  # the robot follows the person's arm
