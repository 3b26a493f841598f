"""The wire contract: payload models, key builders and the bus's validation."""

from __future__ import annotations

import json

import pytest

from adapters import messages as m
from app.bus import decode
from models import body, nao


def test_contract_vocabularies_match_the_models() -> None:
    assert m.JOINTS == body.JOINTS
    assert set(m.NAO_JOINTS) == set(nao.JOINT_NAMES)
    assert len(m.JOINTS) == 15


def test_keys_are_namespaced_by_prefix_and_robot_id() -> None:
    assert m.key("naomi", "nao", m.SUFFIX_SKELETON) == "naomi/nao/skeleton"
    assert m.key("lab", "nao2", m.SUFFIX_HEARD) == "lab/nao2/speech/heard"
    assert m.key("naomi", "nao", m.SUFFIX_MOTION_DONE) == "naomi/nao/robot/motion/done"
    assert m.key("naomi", "nao", f"{m.SUFFIX_MOVEMENTS}/goodbye") == "naomi/nao/movements/goodbye"
    assert m.key("naomi", "nao", m.SUFFIX_ESTOP) == "naomi/nao/control/estop"


def frame(**joints: object) -> bytes:
    return json.dumps({"t": 1.0, "joints": joints or {"torso": [0, 0, 2]}}).encode()


def test_valid_payloads_decode() -> None:
    f = decode("skeleton", frame(torso=[0.0, 0.1, 2.0], head=[0, 0.6, 2]))
    assert isinstance(f, m.SkeletonFrame)
    assert f.joints["torso"] == (0.0, 0.1, 2.0)
    cmd = decode("robot/command", b'{"t": 0, "names": ["HeadYaw"], "angles": [0.1], "speed": 0.5}')
    assert isinstance(cmd, m.JointCommand) and cmd.as_dict() == {"HeadYaw": 0.1}


@pytest.mark.parametrize(
    ("suffix", "payload", "words"),
    [
        ("skeleton", b"not json", "not valid JSON"),
        ("skeleton", b"[1, 2]", "JSON object"),
        ("skeleton", b'{"t": 1, "joints": {"head": [0, NaN, 1]}}', "NaN"),
        ("skeleton", b'{"t": 1, "joints": {"head": [0, Infinity, 1]}}', "NaN or infinity"),
        ("skeleton", b'{"t": 1, "joints": {"tail": [0, 0, 1]}}', "unknown joint"),
        ("skeleton", b'{"t": 1, "joints": {"head": [0, 1]}}', "joints.head"),
        ("skeleton", b'{"t": 1, "joints": {}, "extra": 1}', "unknown field"),
        ("robot/command", b'{"t": 0, "names": ["Elbow"], "angles": [0]}', "unknown NAO joint"),
        ("robot/command", b'{"t": 0, "names": ["HeadYaw"], "angles": [0], "speed": 0}', "speed"),
        ("robot/command", b'{"t": 0, "names": ["HeadYaw"], "angles": [0, 1]}', "2 values"),
        (
            "robot/motion",
            b'{"id": "a", "names": ["HeadYaw"], "times": [1, 1], "angles": [[0], [0]]}',
            "strictly increasing",
        ),
        ("speech/heard", b'{"text": 5}', "field text"),
    ],
)
def test_bad_payloads_are_rejected_with_a_readable_reason(
    suffix: str, payload: bytes, words: str
) -> None:
    with pytest.raises(ValueError, match=words):
        decode(suffix, payload)


def test_oversized_payloads_are_rejected() -> None:
    big = frame(torso=[0, 0, 2]) + b" " * (64 * 1024)
    with pytest.raises(ValueError, match="64 KiB"):
        decode("skeleton", big)
    motion = json.dumps(
        {
            "id": "m",
            "names": ["HeadYaw", "HeadPitch", "LShoulderPitch"],
            "times": [0.02 * (i + 1) for i in range(3000)],
            "angles": [[0.0, 0.1, 1.2]] * 3000,
        }
    ).encode()
    assert len(motion) > 64 * 1024
    assert isinstance(decode("robot/motion", motion), m.PlayMotion)  # 1 MiB limit there


def test_plain_text_utterances_are_accepted() -> None:
    u = decode("speech/heard", b"do you know this movement?", "text/plain")
    assert isinstance(u, m.Utterance) and u.text == "do you know this movement?"
    u = decode("speech/heard", b"start", "zenoh/bytes")
    assert isinstance(u, m.Utterance) and u.text == "start"
    with pytest.raises(ValueError, match="UTF-8"):
        decode("speech/heard", b"\xff\xfe", "text/plain")


def test_events_are_flat() -> None:
    ev = m.Event(t=1.0, kind="recognized", movement="goodbye", confidence=0.9)
    assert ev.field("movement") == "goodbye"
    with pytest.raises(ValueError, match="scalar"):
        m.Event(t=1.0, kind="x", nested={"a": 1})
