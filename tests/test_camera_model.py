"""The camera source with the real BlazePose model (camera extra) on real photographs
that packages ship, and the adapter on video files made of them."""

from __future__ import annotations

import json
import sys
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("mediapipe.python.solutions.pose", reason="the camera extra is not installed")

from adapters.base import (
    AdapterContext,
    FatalAdapterError,
    MissingDependency,
    NotReady,
    RecordingBus,
)
from adapters.messages import JOINTS, SkeletonFrame
from adapters.skeleton.camera import (
    BlazePose,
    CameraSettings,
    CameraSkeleton,
    import_pose,
)
from models.blazepose import BLAZEPOSE_NOISE, Landmarks, Tracker, to_joints, unmirror
from models.body import INDEX
from tests.camera_helpers import on_canvas, person_video, photo

FIXTURES = Path(__file__).resolve().parent / "fixtures" / "blazepose"


@pytest.fixture(scope="module")
def static_pose() -> Iterator[BlazePose]:
    pose = BlazePose(static=True)
    yield pose
    pose.close()


def landmarks(pose: BlazePose, rgb: np.ndarray) -> Landmarks:
    lm = pose.process(np.ascontiguousarray(rgb))
    assert lm is not None, "no person found"
    return lm


@pytest.mark.parametrize("name", ["astronaut", "grace_hopper", "cameraman"])
def test_a_person_is_found_and_the_fixture_is_what_the_model_gives(
    static_pose: BlazePose, name: str
) -> None:
    lm = landmarks(static_pose, photo(name))
    stored = Landmarks.from_dict(json.loads((FIXTURES / f"{name}.json").read_text()))
    assert np.abs(lm.world - stored.world).max() < 0.01
    assert np.abs(lm.visibility - stored.visibility).max() < 0.02


@pytest.mark.parametrize("name", ["astronaut", "grace_hopper"])
def test_photographs_give_a_body_the_right_way_round(static_pose: BlazePose, name: str) -> None:
    img = photo(name)
    frame, _ = to_joints(landmarks(static_pose, img))
    head, neck = frame[INDEX["head"]], frame[INDEX["neck"]]
    ls, rs = frame[INDEX["left_shoulder"]], frame[INDEX["right_shoulder"]]
    assert head[1] > neck[1] > min(ls[1], rs[1])
    assert 0.25 < float(np.linalg.norm(ls - rs)) < 0.5
    assert ls[0] < rs[0]  # the user's left at the sensor's right
    # the flipped image, said to be mirrored, keeps the sides
    mirrored, _ = to_joints(unmirror(landmarks(static_pose, img[:, ::-1])))
    for joint in ("left_shoulder", "right_shoulder"):
        a = frame[INDEX[joint]] - neck
        b = mirrored[INDEX[joint]] - mirrored[INDEX["neck"]]
        assert float(np.linalg.norm(a[:2] - b[:2])) < 0.06, joint
    assert mirrored[INDEX["left_shoulder"], 0] < mirrored[INDEX["right_shoulder"], 0]


def test_still_person_jitter_is_within_the_noise_profile() -> None:
    """Tracking mode on a still photograph with camera noise: the joints shake less than
    twice the synthetic BlazePose profile's hand jitter."""
    import cv2

    rng = np.random.default_rng(0)
    base = on_canvas(photo("astronaut"))
    pose, tracker, frames = BlazePose(), Tracker(), []
    try:
        for i in range(40):
            noisy = np.clip(base + rng.normal(0, 4, base.shape), 0, 255).astype(np.uint8)
            shift = np.array([[1, 0, rng.normal(0, 0.5)], [0, 1, rng.normal(0, 0.5)]], np.float32)
            img = cv2.warpAffine(noisy, shift, (640, 480), borderMode=cv2.BORDER_REPLICATE)
            out = tracker.update(pose.process(np.asarray(img, dtype=np.uint8)), i / 30)
            if out is not None:
                frames.append(out.frame - out.frame[INDEX["neck"]])
    finally:
        pose.close()
    assert len(frames) >= 35 and {tracker.user} == {1}
    f = np.array(frames[5:])
    seen = np.isfinite(f).all(axis=(0, 2))  # joints seen in every image
    assert seen[INDEX["head"]] and seen[INDEX["right_shoulder"]]
    sd = np.full((15, 3), np.nan)
    sd[seen] = f[:, seen].std(axis=0)
    assert float(np.nanmax(sd)) < 2 * BLAZEPOSE_NOISE.jitter_m + 0.03  # a half-hidden hand
    hand = f[:, INDEX["right_hand"]]
    hand = hand[np.isfinite(hand).all(axis=1)]
    assert len(hand) >= 10  # the free hand is seen most of the time
    assert float(hand.std(axis=0).max()) < 2 * BLAZEPOSE_NOISE.jitter_m


# --------------------------------------------------------------------------- the adapter


def test_settings() -> None:
    from app.config import config_from_dict

    cfg = config_from_dict({"skeleton": {"adapter": "camera"}})
    assert isinstance(cfg.skeleton, CameraSettings) and cfg.skeleton.source == "device 0"
    with pytest.raises(ValueError, match="one of device, path, url"):
        CameraSettings(device=0, path="x.avi")
    from adapters.base import ConfigError

    with pytest.raises(ConfigError, match=r"skeleton\.fov"):
        config_from_dict({"skeleton": {"adapter": "camera", "fov": 3}})


def test_video_file_user_found_lost_and_found_again(tmp_path: Path) -> None:
    video = person_video(tmp_path / "v.avi", seconds=3.0, gap=(1.0, 2.2))
    bus = RecordingBus()
    cam = CameraSkeleton(CameraSettings(path=str(video), realtime=False), bus, AdapterContext())
    cam.setup()
    try:
        assert cam.finished.wait(120)
    finally:
        cam.close()
    msgs = [m for m in bus.messages("skeleton") if isinstance(m, SkeletonFrame)]
    assert cam.failed is None and cam.images == 90 and "skeleton" in bus.alive
    assert 45 <= len(msgs) <= 56  # nobody in the 1.2 s gap: nothing published
    assert [m.user for m in msgs] == sorted(m.user for m in msgs)
    assert {m.user for m in msgs} == {1, 2}
    ts = [m.t for m in msgs]
    assert ts == sorted(ts) and ts[-1] - ts[0] == pytest.approx(3.0 - 1 / 30, abs=0.1)
    m = msgs[0]
    assert set(m.joints) <= set(JOINTS) and {"head", "neck", "left_shoulder"} <= set(m.joints)
    assert m.joints["left_shoulder"][0] < m.joints["right_shoulder"][0]
    assert 0.5 < m.joints["neck"][2] < 2.0  # a close-up portrait: about a metre away
    assert m.confidence is not None and set(m.confidence) == set(m.joints)


def test_mirrored_video_gives_the_same_sides(tmp_path: Path) -> None:
    """The astronaut holds her helmet with her left arm; her right elbow is free. A
    mirrored video of her, with ``mirrored: true``, gives her right elbow where the true
    video does; taken as a true video it would be called her left."""
    from tests.camera_helpers import write_video

    true_view = on_canvas(photo("astronaut"))
    videos = {
        "true": (write_video(tmp_path / "t.avi", [true_view] * 8), False),
        "mirrored": (write_video(tmp_path / "m.avi", [true_view[:, ::-1].copy()] * 8), True),
        "mirrored, not said": (tmp_path / "m.avi", False),
    }
    out: dict[str, SkeletonFrame] = {}
    for name, (video, mirrored) in videos.items():
        bus = RecordingBus()
        s = CameraSettings(path=str(video), realtime=False, mirrored=mirrored)
        cam = CameraSkeleton(s, bus, AdapterContext())
        cam.setup()
        assert cam.finished.wait(60)
        cam.close()
        msg = bus.messages("skeleton")[-1]
        assert isinstance(msg, SkeletonFrame)
        out[name] = msg

    def rel(msg: SkeletonFrame, joint: str) -> np.ndarray:
        if joint not in msg.joints:
            return np.full(3, np.nan)
        return np.subtract(msg.joints[joint], msg.joints["neck"])

    truth = rel(out["true"], "right_elbow")
    assert np.isfinite(truth).all()
    said = float(np.linalg.norm(rel(out["mirrored"], "right_elbow") - truth))
    not_said = float(np.linalg.norm(rel(out["mirrored, not said"], "right_elbow") - truth))
    assert said < 0.08
    assert not not_said < said  # NaN (not seen) or farther: it is the other arm
    for msg in out.values():
        assert msg.joints["left_shoulder"][0] < msg.joints["right_shoulder"][0]


def test_bad_sources_fail_clearly(tmp_path: Path) -> None:
    ctx = AdapterContext()
    missing = CameraSkeleton(CameraSettings(path=str(tmp_path / "nope.avi")), RecordingBus(), ctx)
    with pytest.raises(FatalAdapterError, match="no such video file"):
        missing.setup()
    (tmp_path / "text.avi").write_text("not a video")
    bad = CameraSkeleton(CameraSettings(path=str(tmp_path / "text.avi")), RecordingBus(), ctx)
    with pytest.raises(FatalAdapterError, match="cannot read it as a video"):
        bad.setup()
    absent = CameraSkeleton(CameraSettings(device=63), RecordingBus(), ctx)
    with pytest.raises(NotReady, match="device 63 does not open"):
        absent.setup()


def test_missing_sdk_names_the_extra(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "mediapipe.python.solutions", None)
    monkeypatch.setitem(sys.modules, "mediapipe.python.solutions.pose", None)
    with pytest.raises(MissingDependency, match=r"naomi\[camera\]"):
        import_pose()


class _Broken:
    def __init__(self, fail: bool) -> None:
        self.fail = fail

    def process(self, rgb: np.ndarray) -> Landmarks | None:
        raise RuntimeError("the model broke")

    def close(self) -> None:
        pass


class _Camera:
    """A live camera that delivers a few images and is then unplugged."""

    def __init__(self, n: int) -> None:
        self.n = n

    def read(self) -> tuple[np.ndarray, float] | None:
        if self.n <= 0:
            raise NotReady("camera device 0 stopped delivering images")
        self.n -= 1
        return np.zeros((48, 64, 3), dtype=np.uint8), 1.0

    def close(self) -> None:
        pass


def test_a_lost_camera_or_a_broken_model_ends_the_adapter_with_a_reason() -> None:
    ctx = AdapterContext()
    cam = CameraSkeleton(CameraSettings(), RecordingBus(), ctx, source=_Camera(3),
                         estimator=_Broken(False))  # fmt: skip
    cam.setup()
    assert cam.finished.wait(10)
    cam.close()
    assert cam.failed == "camera device 0 stopped delivering images" and cam.images == 3
    cam = CameraSkeleton(CameraSettings(), RecordingBus(), ctx, source=_Camera(100),
                         estimator=_Broken(True))  # fmt: skip
    cam.setup()
    assert cam.finished.wait(10)
    cam.close()
    assert cam.failed is not None and "the pose model failed on 30 images" in cam.failed
