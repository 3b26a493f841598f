"""BlazePose landmarks → contract joints (models/blazepose.py), without the model.

Real landmark output of photographs is stored in tests/fixtures/blazepose/ (written by
tests/make_blazepose_fixtures.py); synthetic people (models.human) are turned into
BlazePose-like landmarks by ``synthesize``.
"""

from __future__ import annotations

import itertools
import json
from pathlib import Path

import numpy as np
import pytest

from models.blazepose import (
    BLAZEPOSE_NOISE,
    LANDMARKS,
    LM,
    MIRROR_LANDMARKS,
    Landmarks,
    Placement,
    Tracker,
    VirtualCamera,
    estimate_distance,
    framing_advice,
    image_joints,
    synthesize,
    to_joints,
    unmirror,
)
from models.body import INDEX, JOINTS
from models.human import LIBRARY_MOVEMENTS, Body, perform
from models.tracking import CalibrationDetector, UserTracker, is_calibration_pose

FIXTURES = Path(__file__).resolve().parent / "fixtures" / "blazepose"


def fixture(name: str) -> Landmarks:
    data = json.loads((FIXTURES / f"{name}.json").read_text(encoding="utf-8"))
    return Landmarks.from_dict(data)


def j(frame: np.ndarray, name: str) -> np.ndarray:
    return np.asarray(frame[INDEX[name]])


# --------------------------------------------------------------------------- vocabulary


def test_landmark_names_are_mediapipes() -> None:
    pose = pytest.importorskip("mediapipe.python.solutions.pose", reason="camera extra")
    assert tuple(p.name.lower() for p in pose.PoseLandmark) == LANDMARKS


def test_mirror_pairs_swap_sides_and_are_an_involution() -> None:
    assert len(MIRROR_LANDMARKS) == 33
    for i, k in enumerate(MIRROR_LANDMARKS):
        assert MIRROR_LANDMARKS[k] == i
        a, b = LANDMARKS[i], LANDMARKS[k]
        assert a.replace("left", "right") == b or a.replace("right", "left") == b
    assert MIRROR_LANDMARKS[LM["nose"]] == LM["nose"]
    assert LANDMARKS[MIRROR_LANDMARKS[LM["mouth_left"]]] == "mouth_right"


def test_bad_shapes_name_the_argument() -> None:
    with pytest.raises(ValueError, match="world must have shape"):
        Landmarks(np.zeros((32, 3)), np.zeros((33, 2)), np.zeros(33), 640, 480)
    with pytest.raises(ValueError, match="frame must have shape"):
        synthesize(np.zeros((14, 3)))
    with pytest.raises(ValueError, match="hfov_deg"):
        estimate_distance(fixture("astronaut"), hfov_deg=200.0)


# --------------------------------------------------------------------------- real landmarks


@pytest.mark.parametrize("name", ["astronaut", "grace_hopper"])
def test_real_photographs_map_to_a_body(name: str) -> None:
    """Head above neck above torso/shoulders, shoulders apart by an adult's width, the
    user's left shoulder at the sensor's right (−x) as the contract says."""
    lm = fixture(name)
    frame, conf = to_joints(lm)
    head, neck = j(frame, "head"), j(frame, "neck")
    ls, rs = j(frame, "left_shoulder"), j(frame, "right_shoulder")
    assert np.isfinite([head, neck, ls, rs]).all()
    assert head[1] > neck[1] > max(ls[1], rs[1]) - 0.02
    assert 0.25 < float(np.linalg.norm(ls - rs)) < 0.5
    assert ls[0] < rs[0]  # facing the camera: their left is the sensor's right
    assert lm.image[LM["left_shoulder"], 0] > lm.image[LM["right_shoulder"], 0]
    assert 0.5 <= conf[INDEX["head"]] <= 1.0
    # both portraits end above the hips (the astronaut's at the image's lower edge, seen
    # with visibility ~0.2): no hips and so no torso joint — absent, not guessed
    assert lm.visibility[LM["left_hip"]] < 0.5
    assert not np.isfinite(j(frame, "torso")).any()
    assert not np.isfinite(j(frame, "left_hip")).any()


@pytest.mark.parametrize("name", ["astronaut", "grace_hopper"])
def test_flipped_photograph_with_mirrored_gives_the_same_sides(name: str) -> None:
    """A mirrored image, un-mirrored, gives each joint on the same side of the body and
    at about the same place as the true image; without un-mirroring the sides swap."""
    true_frame, _ = to_joints(fixture(name))
    flipped = fixture(f"{name}_flipped")
    fixed, _ = to_joints(unmirror(flipped))
    raw, _ = to_joints(flipped)

    def rel(frame: np.ndarray, joint: str) -> np.ndarray:
        return np.asarray(j(frame, joint) - j(frame, "neck"))

    compared = 0
    for side, other in (("left", "right"), ("right", "left")):
        for part in ("shoulder", "elbow"):
            a, b = rel(true_frame, f"{side}_{part}"), rel(fixed, f"{side}_{part}")
            if not (np.isfinite(a).all() and np.isfinite(b).all()):
                continue  # the model saw it in one of the two images only
            compared += 1
            same = float(np.linalg.norm(a[:2] - b[:2]))
            swapped = float(np.linalg.norm(rel(true_frame, f"{other}_{part}")[:2] - b[:2]))
            assert same < 0.06, (side, part, same)
            assert not swapped < 0.06, (side, part, swapped)  # NaN: the other one unseen
            # the flipped image taken as a true one: the user's sides swap
            wrong = rel(raw, f"{other}_{part}")
            assert not float(np.linalg.norm(wrong[:2] - a[:2])) < 0.1
    assert compared >= 2
    ls, rs = j(fixed, "left_shoulder"), j(fixed, "right_shoulder")
    assert ls[0] < rs[0]  # still: the user's left at the sensor's right


def test_low_visibility_or_outside_the_image_is_an_absent_joint() -> None:
    lm = fixture("astronaut")
    frame, _ = to_joints(lm)
    assert np.isfinite(j(frame, "right_elbow")).all()
    vis = lm.visibility.copy()
    vis[LM["right_elbow"]] = 0.3
    frame2, conf = to_joints(Landmarks(lm.world, lm.image, vis, lm.width, lm.height))
    assert not np.isfinite(j(frame2, "right_elbow")).any() and conf[INDEX["right_elbow"]] == 0
    image = lm.image.copy()
    image[LM["left_ear"], 0] = 1.02  # out of the image: no head, even if "visible"
    frame3, _ = to_joints(Landmarks(lm.world, image, lm.visibility, lm.width, lm.height))
    assert not np.isfinite(j(frame3, "head")).any()
    assert np.isfinite(j(frame3, "neck")).all()
    with pytest.raises(ValueError, match="min_visibility"):
        to_joints(lm, min_visibility=1.5)


def test_image_joints_lie_on_the_landmarks() -> None:
    lm = fixture("astronaut")
    px = image_joints(lm)
    ls = lm.image[LM["left_shoulder"]] * [lm.width, lm.height]
    assert np.allclose(px[INDEX["left_shoulder"]], ls)
    # image y down
    assert px[INDEX["head"], 1] < px[INDEX["neck"], 1] < px[INDEX["left_shoulder"], 1]


def test_framing_advice() -> None:
    frame, _ = to_joints(fixture("grace_hopper"))
    advice = framing_advice(frame)
    assert "legs/feet not seen" in advice
    full = perform("still", Body.from_height(1.2), duration_s=0.1, rng=0)[1][0]
    assert framing_advice(full) == "fully in view"
    assert framing_advice(np.full((15, 3), np.nan)) == "nobody in view"


# --------------------------------------------------------------------------- synthetic people


@pytest.mark.parametrize("distance", [1.6, 2.5, 3.5])
def test_distance_and_place_from_the_image_scale(distance: float) -> None:
    body = Body.from_height(1.3, distance_m=distance, lateral_m=0.3)
    frame = perform("still", body, duration_s=0.1, jitter_m=0, drift_m=0, rng=1)[1][0]
    lm = synthesize(frame)
    trunk_depth = float(frame[[INDEX["neck"], INDEX["left_hip"], INDEX["right_hip"]], 2].mean())
    assert estimate_distance(lm) == pytest.approx(trunk_depth, rel=0.08)
    tracked = Tracker().update(lm, 0.0)
    assert tracked is not None
    err = np.linalg.norm(tracked.frame - frame, axis=1)
    assert float(np.nanmax(err)) < 0.25  # the whole body where it stands
    hips = 0.5 * (j(tracked.frame, "left_hip") + j(tracked.frame, "right_hip"))
    assert hips[0] == pytest.approx(0.3, abs=0.1)  # 0.3 m to the sensor's left


def test_a_fixed_distance_is_used_as_given() -> None:
    frame = perform("still", Body.from_height(1.3, distance_m=2.0), duration_s=0.1, rng=1)[1][0]
    tracked = Tracker(placement=Placement(distance_m=3.0)).update(synthesize(frame), 0.0)
    assert tracked is not None
    hips = 0.5 * (j(tracked.frame, "left_hip") + j(tracked.frame, "right_hip"))
    assert hips[2] == pytest.approx(3.0)


@pytest.mark.parametrize("movement", [*LIBRARY_MOVEMENTS, "punch"])
def test_synthetic_people_through_the_camera_mapping(movement: str) -> None:
    """Noise-free people doing every movement: the joints come back where they were
    (up to the placement, one offset for the whole body), every joint present."""
    body = Body.from_height(1.25, distance_m=2.4)
    _, frames = perform(movement, body, duration_s=2.0, jitter_m=0, drift_m=0, rng=4)
    tracker = Tracker()
    for i, f in enumerate(frames[::6]):
        tracked = tracker.update(synthesize(f, occlusion=False), i / 5)
        assert tracked is not None and tracked.user == 1
        def hips(f: np.ndarray) -> np.ndarray:
            return np.asarray(0.5 * (f[INDEX["left_hip"]] + f[INDEX["right_hip"]]))

        err = np.linalg.norm((tracked.frame - hips(tracked.frame)) - (f - hips(f)), axis=1)
        # the Kinect SDK's torso sits behind the spine line; the neck's height above
        # the shoulders changes as a Kinect's shoulders rise with the arms
        assert err[INDEX["neck"]] < 0.07, movement
        err[[INDEX["torso"], INDEX["neck"]]] = 0.0
        assert float(err.max()) < 0.03, (movement, JOINTS[int(err.argmax())])


def test_a_hand_behind_the_back_is_absent() -> None:
    body = Body.from_height(1.3, distance_m=2.4)
    frame = perform("still", body, duration_s=0.1, jitter_m=0, drift_m=0, rng=2)[1][0].copy()
    trunk = frame[[INDEX[n] for n in ("left_shoulder", "right_shoulder", "left_hip",
                                      "right_hip")]].mean(axis=0)  # fmt: skip
    frame[INDEX["left_hand"]] = trunk + np.array([0.0, -0.05, 0.15])  # behind the trunk
    tracked = Tracker().update(synthesize(frame), 0.0)
    assert tracked is not None
    assert not np.isfinite(j(tracked.frame, "left_hand")).any()
    assert np.isfinite(j(tracked.frame, "right_hand")).all()
    assert np.isfinite(j(tracked.frame, "left_elbow")).all()


def test_a_person_walking_out_of_view_and_back() -> None:
    """Walking to the sensor's left (+x): their right side leaves the image first,
    then nobody is published; back in view after a while, they are a new user."""
    body = Body.from_height(1.2, distance_m=2.5)
    _, frames = perform("still", body, duration_s=4.0, jitter_m=0, drift_m=0, rng=3)
    tracker, counts, users, first_lost = Tracker(lost_after_s=0.5), [], [], None
    for i, f in enumerate(frames):
        t = i / 30.0
        walked = f + np.array([max(0.0, 2.0 * (t - 0.5)), 0.0, 0.0])  # 2 m/s after 0.5 s
        if t > 3.0:  # and back in the middle
            walked = f
        out = tracker.update(synthesize(walked), t)
        counts.append(0 if out is None else int(np.isfinite(out.frame).all(axis=1).sum()))
        users.append(0 if out is None else out.user)
        if out is not None and first_lost is None and counts[-1] < 15:
            first_lost = [JOINTS[k] for k in range(15) if not np.isfinite(out.frame[k]).all()]
    assert counts[0] == 15 and counts[-1] == 15
    assert first_lost is not None and not any(n.startswith("left_") for n in first_lost)
    assert "right_hand" in first_lost
    walking = counts[: 90]
    assert all(a >= b for a, b in itertools.pairwise(walking))  # only fewer
    assert 0 in counts  # out of view: nothing published
    assert users[0] == 1 and users[-1] == 2  # a new user after being lost > 0.5 s
    assert set(users[: counts.index(0)]) == {1}


def test_one_user_id_through_short_dropouts() -> None:
    body = Body.from_height(1.2)
    _, frames = perform("goodbye", body, duration_s=2.0, rng=5)
    tracker, users = Tracker(lost_after_s=0.5), []
    for i, f in enumerate(frames):
        lm = None if 20 <= i < 30 else synthesize(f)  # 1/3 s without a detection
        out = tracker.update(lm, i / 30.0)
        if out is not None:
            users.append(out.user)
    assert set(users) == {1}


def test_found_lost_and_calibration_as_with_other_sources() -> None:
    """The daemon's user tracker and calibration detector work on camera frames."""
    body = Body.from_height(1.3, distance_m=2.3)
    nz = BLAZEPOSE_NOISE
    _, frames = perform(
        "calibration_pose", body, duration_s=5.0, rng=6, jitter_m=nz.jitter_m, drift_m=nz.drift_m
    )
    tracker, users, det = Tracker(), UserTracker(lost_after_s=1.0), CalibrationDetector(1.0)
    events, held, in_pose = [], False, 0
    for i, f in enumerate(frames):
        t = i / 30.0
        out = tracker.update(synthesize(f, rng=i, depth_noise_m=0.02), t)
        frame = None if out is None else out.frame
        ev = users.update(frame, t)
        if ev:
            events.append(ev)
        held = det.update(frame, t) or held
        in_pose += frame is not None and is_calibration_pose(frame)
    for t in np.arange(5.0, 7.0, 0.1):  # then nobody
        ev = users.update(None, float(t))
        if ev:
            events.append(ev)
    assert events == ["found", "lost"]
    assert held and in_pose > 30


def test_blazepose_noise_profile_is_a_sensor_noise() -> None:
    assert BLAZEPOSE_NOISE.jitter_m > 0.005 and 0 < BLAZEPOSE_NOISE.dropout < 0.1
    cam = VirtualCamera()
    assert cam.project(np.array([[0.0, 0.0, 2.0]])).tolist() == [[0.5, 0.5]]
    left = cam.project(np.array([[0.5, 0.0, 2.0]]))  # the sensor's left = image left
    assert left[0, 0] < 0.5
