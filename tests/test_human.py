"""The parametric human (the models.human package): body, kinematics, movements, noise, streams."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from models.body import INDEX, N_JOINTS
from models.human import (
    ALL_MOVEMENTS,
    ARM_LIMITS,
    ARM_OFFSET,
    BACKGROUND_MOVEMENTS,
    EXTRA_MOVEMENTS,
    LIBRARY_MOVEMENTS,
    MOVEMENTS,
    N_POSE,
    Body,
    Handedness,
    Performer,
    SensorNoise,
    Step,
    arm_ik,
    arm_vectors,
    perform,
    pose_to_frames,
    rest_pose,
    scenario,
    step_poses,
    synthetic_dataset,
)

RATE = 30.0


def jt(frames: np.ndarray, name: str) -> np.ndarray:
    return frames[:, INDEX[name]]


def dist(frames: np.ndarray, a: str, b: str) -> np.ndarray:
    return np.asarray(np.linalg.norm(jt(frames, a) - jt(frames, b), axis=-1))


def core(frames: np.ndarray) -> np.ndarray:
    """The middle of a 6 s performance (after the reach, before the return)."""
    n = len(frames)
    return frames[int(0.4 * n) : int(0.7 * n)]


BODIES = [Body.from_height(1.1), Body.from_height(1.75)]


# --------------------------------------------------------------------------- the body


def test_movement_names_are_the_contract_ones() -> None:
    assert LIBRARY_MOVEMENTS == (
        "goodbye",
        "clapping",
        "raise_arms",
        "bolt",
        "crossed_arms",
        "hands_on_hips",
        "airplane",
        "calibration_pose",
    )
    assert set(MOVEMENTS) == {*LIBRARY_MOVEMENTS, "still", "random"}
    assert not set(EXTRA_MOVEMENTS) & set(MOVEMENTS)
    assert not set(BACKGROUND_MOVEMENTS) & set(MOVEMENTS + EXTRA_MOVEMENTS)
    assert ALL_MOVEMENTS == MOVEMENTS + EXTRA_MOVEMENTS + BACKGROUND_MOVEMENTS + ("tpose",)
    assert len(set(ALL_MOVEMENTS)) == len(ALL_MOVEMENTS)


def test_segments_scale_with_height_and_children_have_bigger_heads_shorter_legs() -> None:
    child, adult = Body.from_height(1.1), Body.from_height(1.8)
    for name in ("upper_arm", "forearm", "trunk", "thigh", "shin", "shoulder_width"):
        assert getattr(child, name) < getattr(adult, name)
    assert child.head_neck / child.height_m > adult.head_neck / adult.height_m
    assert (child.thigh + child.shin) / child.height_m < (adult.thigh + adult.shin) / adult.height_m
    # the head joint sits below the top of the head, the feet just above the floor
    frame = pose_to_frames(adult, rest_pose())[0]
    span = frame[INDEX["head"], 1] - frame[INDEX["left_foot"], 1]
    assert 0.85 * adult.height_m < span < 0.95 * adult.height_m


def test_random_bodies_vary_but_stay_human() -> None:
    bodies = [Body.random(i) for i in range(30)]
    heights = [b.height_m for b in bodies]
    assert min(heights) >= 1.05
    assert max(heights) <= 1.85
    assert np.std(heights) > 0.1
    for b in bodies:
        assert 0.3 < b.arm_length / b.height_m < 0.4
        assert 1.8 <= b.distance_m <= 3.5


@pytest.mark.parametrize("bad", [0.5, 2.5, math.nan])
def test_impossible_heights_are_refused(bad: float) -> None:
    with pytest.raises(ValueError, match="height_m"):
        Body.from_height(bad)


def test_skeleton_space_of_a_user_facing_the_sensor() -> None:
    body = Body.from_height(1.5, distance_m=2.5)
    f = pose_to_frames(body, rest_pose())[0]
    # x to the sensor's left = the user's right; y up; z from the sensor to the user
    assert f[INDEX["right_shoulder"], 0] > f[INDEX["left_shoulder"], 0]
    assert f[INDEX["right_hand"], 0] > f[INDEX["left_hand"], 0]
    assert (
        f[INDEX["head"], 1] > f[INDEX["neck"], 1] > f[INDEX["torso"], 1] > f[INDEX["left_knee"], 1]
    )
    assert f[INDEX["left_foot"], 1] == pytest.approx(-0.9 + body.foot_height)
    assert np.all(np.abs(f[:, 2] - 2.5) < 0.3)
    # turned half round, the user's right is on the sensor's right
    back = pose_to_frames(Body.from_height(1.5, facing_rad=math.pi), rest_pose())[0]
    assert back[INDEX["right_shoulder"], 0] < back[INDEX["left_shoulder"], 0]


# --------------------------------------------------------------------------- kinematics


def test_arm_angles_mean_what_they_say() -> None:
    L1, L2 = 0.3, 0.25
    D = math.pi / 180
    cases = {
        "hanging": ([0, 0, 0, 0], [0, -(L1 + L2), 0]),
        "out to the side": ([90 * D, 0, 0, 0], [L1 + L2, 0, 0]),
        "forward": ([90 * D, 90 * D, 0, 0], [0, 0, L1 + L2]),
        "straight up": ([180 * D, 0, 0, 0], [0, L1 + L2, 0]),
        "psi (elbow 90, forearm up)": ([90 * D, 0, -90 * D, 90 * D], [L1, L2, 0]),
        "hanging, elbow 90 → forearm forward": ([0, 0, 0, 90 * D], [0, -L1, L2]),
        "hanging, internal 90 → forearm across the belly": ([0, 0, 90 * D, 90 * D], [-L2, -L1, 0]),
    }
    for name, (angles, hand) in cases.items():
        _, h = arm_vectors(np.array([angles], dtype=float), L1, L2)
        np.testing.assert_allclose(h[0], hand, atol=1e-12, err_msg=name)


@settings(max_examples=200, deadline=None)
@given(
    st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.floats(-1, 1)),
    st.floats(0.3, 0.98),
    st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.floats(-1, 1)),
)
def test_inverse_kinematics_reaches_reachable_targets(
    direction: tuple[float, float, float], reach: float, elbow: tuple[float, float, float]
) -> None:
    x, y, z = direction
    ex, ey, ez = elbow
    L1, L2 = 0.28, 0.31
    v = np.array([x, y, z])
    if np.linalg.norm(v) < 1e-3 or np.linalg.norm([ex, ey, ez]) < 1e-3:
        return
    target = v / np.linalg.norm(v) * (abs(L1 - L2) + reach * (L1 + L2 - abs(L1 - L2)))
    angles = arm_ik(target, L1, L2, elbow_dir=(ex, ey, ez))
    _, hand = arm_vectors(angles[None], L1, L2)
    np.testing.assert_allclose(hand[0], target, atol=1e-9)


@pytest.mark.parametrize("movement", ALL_MOVEMENTS)
def test_bones_keep_their_length_and_arms_their_limits(movement: str) -> None:
    for body in BODIES:
        q = step_poses(Step(movement, duration_s=6.0), body, rng=3)
        assert q.shape == (180, N_POSE)
        for side in ("right", "left"):
            o = ARM_OFFSET[side]
            for k, (lo, hi) in enumerate(ARM_LIMITS):
                assert np.all((q[:, o + k] >= lo - 1e-9) & (q[:, o + k] <= hi + 1e-9))
        f = pose_to_frames(body, q)
        for side in ("right", "left"):
            np.testing.assert_allclose(dist(f, f"{side}_shoulder", f"{side}_elbow"), body.upper_arm)
            np.testing.assert_allclose(dist(f, f"{side}_elbow", f"{side}_hand"), body.forearm)


@pytest.mark.parametrize("movement", ALL_MOVEMENTS)
def test_motion_is_humanly_possible(movement: str) -> None:
    """No teleporting, even done fast (speed 1.4): noise-free hands move under 6.5 m/s
    (9 in ballistic movements: a boxer's punch reaches about 9, a child's throw 8-10),
    joints turn under 20 rad/s (a fast wave is about 8 rad/s at the elbow)."""
    limit = 9.0 if movement in ("punch", "throw", "kick", "jump", "jumping_jacks") else 6.5
    for seed in range(6):
        body = BODIES[seed % 2]
        q = step_poses(Step(movement, duration_s=5.0, speed=1.4), body, rng=seed)
        f = pose_to_frames(body, q)
        for side in ("right", "left"):
            speed = np.linalg.norm(np.diff(jt(f, f"{side}_hand"), axis=0), axis=1) * RATE
            assert speed.max() < limit, (movement, side, speed.max())
            o = ARM_OFFSET[side]
            omega = np.abs(np.diff(q[:, o : o + 4], axis=0)) * RATE
            # elevation and raising plane: the upper arm's direction, whose angular
            # speed is measured directly (the plane angle flips as an arm swings past
            # hanging straight down, where it means nothing)
            d, _ = arm_vectors(q[:, o : o + 4], 1.0, 1.0)
            cos_step = np.clip(np.sum(d[1:] * d[:-1], axis=1), -1.0, 1.0)
            omega[:, 0] = np.arccos(cos_step) * RATE
            omega[:, 1] = 0.0
            assert omega.max() < 20.0, (movement, side, omega.max())


# --------------------------------------------------------------------------- movements


def _perf(movement: str, seed: int, body: Body, handedness: Handedness = "right") -> np.ndarray:
    _, f = perform(
        movement, body, duration_s=6.0, rng=seed, handedness=handedness, jitter_m=0.0, drift_m=0.0
    )
    return f


@pytest.mark.parametrize("movement", LIBRARY_MOVEMENTS)
def test_a_person_asked_starts_from_rest_and_returns_to_it(movement: str) -> None:
    body = BODIES[1]
    f = _perf(movement, 0, body)
    for frame in (f[0], f[-1]):
        for side in ("right", "left"):
            assert frame[INDEX[f"{side}_hand"], 1] < frame[INDEX["torso"], 1], movement
    _, kept = perform(
        movement, body, duration_s=6.0, rng=0, settle=False, jitter_m=0.0, drift_m=0.0
    )
    assert not np.allclose(kept[-1], f[-1], atol=0.05)  # without settling it stays in pose


def _dominant_frequency(x: np.ndarray) -> float:
    x = x - x.mean()
    spec = np.abs(np.fft.rfft(x * np.hanning(len(x))))
    freqs = np.fft.rfftfreq(len(x), 1 / RATE)
    return float(freqs[1:][np.argmax(spec[1:])])


@pytest.mark.parametrize("handedness", ["right", "left"])
def test_goodbye_waves_one_raised_hand_at_a_human_tempo(handedness: Handedness) -> None:
    other = "left" if handedness == "right" else "right"
    for seed in range(6):
        body = BODIES[seed % 2]
        c = core(_perf("goodbye", seed, body, handedness=handedness))
        hand, low = jt(c, f"{handedness}_hand"), jt(c, f"{other}_hand")
        assert np.mean(hand[:, 1] > jt(c, f"{handedness}_shoulder")[:, 1]) > 0.9
        assert np.all(low[:, 1] < jt(c, "torso")[:, 1])
        # the hand goes back and forth: side to side or toward the sensor, from a big
        # whole-arm wave about once a second (most children on Kinder-Gator) to a quick
        # wave of the forearm
        axis = int(np.argmax(np.ptp(hand[:, [0, 2]], axis=0))) * 2
        f0 = _dominant_frequency(hand[:, axis])
        assert 0.5 <= f0 <= 3.5, (seed, f0)


def test_clapping_brings_the_hands_together_again_and_again() -> None:
    for seed in range(6):
        body = BODIES[seed % 2]
        _, f = perform("clapping", body, duration_s=8.0, rng=seed, jitter_m=0.0, drift_m=0.0)
        c = f[60:200]
        gap = dist(c, "left_hand", "right_hand")
        closed = gap < 0.06 * body.height_m
        claps = int(np.sum(closed[1:] & ~closed[:-1]))
        assert claps >= 3, (seed, claps, gap.min())
        assert gap.max() > 0.1 * body.height_m
        # in front of the chest
        assert np.all(jt(c, "right_hand")[:, 2] < jt(c, "torso")[:, 2] - 0.05)


def test_raise_arms_puts_both_hands_above_the_head() -> None:
    for seed in range(6):
        c = core(_perf("raise_arms", seed, BODIES[seed % 2]))
        for side in ("right", "left"):
            assert np.all(jt(c, f"{side}_hand")[:, 1] > jt(c, "head")[:, 1])


@pytest.mark.parametrize("handedness", ["right", "left"])
def test_bolt_points_one_arm_up_and_bends_the_other_across_the_chest(
    handedness: Handedness,
) -> None:
    other = "left" if handedness == "right" else "right"
    sign = 1.0 if handedness == "right" else -1.0  # +x = the user's right
    for seed in range(6):
        body = BODIES[seed % 2]
        c = core(_perf("bolt", seed, body, handedness=handedness))
        point, bent = jt(c, f"{handedness}_hand"), jt(c, f"{other}_hand")
        assert np.all(point[:, 1] > jt(c, "neck")[:, 1])  # up
        assert np.all(
            sign * (point[:, 0] - jt(c, "neck")[:, 0]) > 0.3 * body.shoulder_width
        )  # diagonal
        straight = dist(c, f"{handedness}_shoulder", f"{handedness}_hand")
        assert np.all(straight > 0.9 * body.arm_length)
        # the bent arm's hand has crossed the midline toward the pointing side, at chest height
        assert np.all(sign * (bent[:, 0] - jt(c, "neck")[:, 0]) > 0.0)
        assert np.all(bent[:, 1] < jt(c, "neck")[:, 1])
        assert np.all(bent[:, 1] > jt(c, "torso")[:, 1] - 0.1)


def test_crossed_arms_put_each_hand_on_the_other_side_of_the_chest() -> None:
    for seed in range(6):
        body = BODIES[seed % 2]
        c = core(_perf("crossed_arms", seed, body))
        mid = jt(c, "neck")[:, 0]
        assert np.all(jt(c, "right_hand")[:, 0] < mid)
        assert np.all(jt(c, "left_hand")[:, 0] > mid)
        for side in ("right", "left"):
            h = jt(c, f"{side}_hand")
            assert np.all(h[:, 1] < jt(c, "neck")[:, 1])
            assert np.all(h[:, 1] > jt(c, "torso")[:, 1] - 0.1)
            assert np.all(h[:, 2] < jt(c, "torso")[:, 2])  # in front


def test_hands_on_hips_with_the_elbows_out() -> None:
    for seed in range(6):
        body = BODIES[seed % 2]
        c = core(_perf("hands_on_hips", seed, body))
        for side, s in (("right", 1.0), ("left", -1.0)):
            assert np.all(dist(c, f"{side}_hand", f"{side}_hip") < 0.12 * body.height_m)
            elbow_out = s * (jt(c, f"{side}_elbow")[:, 0] - jt(c, f"{side}_shoulder")[:, 0])
            # in the body's own frame the elbows stick out sideways
            assert np.median(elbow_out) > 0.0


def test_airplane_spreads_the_arms_and_tilts() -> None:
    for seed in range(6):
        body = BODIES[seed % 2]
        _, f = perform("airplane", body, duration_s=8.0, rng=seed, jitter_m=0.0, drift_m=0.0)
        c = f[60:190]
        span = dist(c, "left_hand", "right_hand")
        assert np.all(span > 2 * 0.85 * body.arm_length)
        for side in ("right", "left"):
            h = jt(c, f"{side}_hand")[:, 1] - jt(c, f"{side}_shoulder")[:, 1]
            assert np.all(np.abs(h) < 0.6 * body.arm_length)
        # tilting: the line between the hands rolls one way and the other
        roll = np.arctan2(
            jt(c, "right_hand")[:, 1] - jt(c, "left_hand")[:, 1],
            jt(c, "right_hand")[:, 0] - jt(c, "left_hand")[:, 0],
        )
        assert np.ptp(roll) > math.radians(5)


def test_the_calibration_pose_is_the_psi_pose() -> None:
    from models.tracking import is_calibration_pose

    for seed in range(6):
        c = core(_perf("calibration_pose", seed, BODIES[seed % 2]))
        assert all(is_calibration_pose(fr) for fr in c)


def test_still_stands_and_random_moves_freely() -> None:
    body = BODIES[0]
    still = _perf("still", 1, body)
    rnd = _perf("random", 1, body)

    def path(f: np.ndarray) -> float:
        return float(
            sum(
                np.linalg.norm(np.diff(jt(f, h), axis=0), axis=1).sum()
                for h in ("left_hand", "right_hand")
            )
        )

    assert path(still) < 0.6
    assert path(rnd) > 5 * path(still)
    assert np.all(jt(still, "right_hand")[:, 1] < jt(still, "torso")[:, 1])


def test_the_extra_movements_are_what_they_say() -> None:
    body = BODIES[1]
    _, f = perform("punch", body, duration_s=8.0, rng=2, jitter_m=0.0, drift_m=0.0)
    reach = dist(f, "right_shoulder", "right_hand")
    assert reach.max() > 0.9 * body.arm_length  # the arm shoots out
    ahead = jt(f, "torso")[:, 2] - jt(f, "right_hand")[:, 2]
    assert ahead.max() > 0.7 * body.arm_length  # toward the sensor
    _, f = perform("arm_circles", body, duration_s=8.0, rng=2, jitter_m=0.0, drift_m=0.0)
    c = f[90:180]
    span = dist(c, "left_hand", "right_hand")
    assert np.all(span > 1.5 * body.arm_length)
    assert np.ptp(jt(c, "right_hand")[:, 1]) > 0.15 * body.arm_length  # circling
    _, f = perform("swim", body, duration_s=8.0, rng=2, jitter_m=0.0, drift_m=0.0)
    c = f[90:200]
    # each hand goes over the head and down again, the two in turn
    for side in ("right", "left"):
        y = jt(c, f"{side}_hand")[:, 1] - jt(c, "head")[:, 1]
        assert y.max() > 0.0
        assert y.min() < -0.3 * body.height_m
    r = jt(c, "right_hand")[:, 1]
    lh = jt(c, "left_hand")[:, 1]
    assert np.corrcoef(r, lh)[0, 1] < 0.0


def test_speed_changes_the_tempo() -> None:
    body = BODIES[1]
    slow = step_poses(Step("goodbye", duration_s=8.0, speed=0.6, style=5), body)
    fast = step_poses(Step("goodbye", duration_s=8.0, speed=1.5, style=5), body)
    o = ARM_OFFSET["right"]
    f_slow = _dominant_frequency(slow[90:200, o + 3])
    f_fast = _dominant_frequency(fast[90:200, o + 3])
    assert f_fast == pytest.approx(f_slow * 1.5 / 0.6, rel=0.25)


def test_amplitude_scales_the_motion() -> None:
    body = BODIES[1]
    small = step_poses(Step("goodbye", duration_s=8.0, speed=0.6, amplitude=0.3, style=2), body)
    big = step_poses(Step("goodbye", duration_s=8.0, speed=0.6, amplitude=0.9, style=2), body)
    fs, fb = pose_to_frames(body, small)[100:160], pose_to_frames(body, big)[100:160]
    assert (
        np.ptp(jt(fb, "right_hand"), axis=0).max()
        > 1.8 * np.ptp(jt(fs, "right_hand"), axis=0).max()
    )


# --------------------------------------------------------------------------- noise and streams


def test_same_seed_same_performance_other_seed_other_style() -> None:
    a = perform("goodbye", BODIES[0], rng=11)[1]
    b = perform("goodbye", BODIES[0], rng=11)[1]
    c = perform("goodbye", BODIES[0], rng=12)[1]
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c, atol=0.01)


def test_times_and_shapes() -> None:
    t, f = perform("still", duration_s=2.0, rate_hz=15.0)
    assert f.shape == (30, N_JOINTS, 3)
    assert f.dtype == np.float64
    np.testing.assert_allclose(t, np.arange(30) / 15.0)


def test_jitter_is_small_and_correlated_like_a_kinect() -> None:
    body = BODIES[1]
    _, clean = perform("still", body, rng=4, jitter_m=0.0, drift_m=0.0)
    _, noisy = perform("still", body, rng=4, jitter_m=0.01, drift_m=0.0)
    err = noisy - clean
    hand = err[:, INDEX["right_hand"]]
    assert 0.005 < hand.std() < 0.02
    assert err[:, INDEX["torso"]].std() < hand.std()
    lag1 = np.corrcoef(hand[1:, 0], hand[:-1, 0])[0, 1]
    assert lag1 > 0.3  # not white noise


def test_drift_makes_bone_lengths_wobble_as_on_a_kinect() -> None:
    body = BODIES[1]
    _, f = perform("still", body, duration_s=10.0, rng=5, jitter_m=0.0, drift_m=0.012)
    fore = dist(f, "right_elbow", "right_hand")
    assert 0.02 < fore.std() / fore.mean() < 0.15  # Kinder-Gator: 4–8 %


def test_dropout_removes_joints_in_bursts() -> None:
    _, f = perform("random", BODIES[0], duration_s=20.0, rng=6, dropout=0.1)
    missing = np.asarray(np.isnan(f).any(axis=2))
    assert 0.05 < missing.mean() < 0.15
    hand = missing[:, INDEX["right_hand"]]
    starts = int(np.sum(hand[1:] & ~hand[:-1]))
    assert hand.sum() / max(starts, 1) > 2.0  # bursts, not isolated frames
    assert missing[:, INDEX["right_hand"]].mean() > missing[:, INDEX["torso"]].mean()


def test_lost_tracking_blanks_whole_frames() -> None:
    _, f = perform("still", BODIES[0], duration_s=60.0, rng=7, lost_tracking=6.0)
    lost = np.asarray(np.isnan(f).all(axis=(1, 2)))
    assert 0.0 < lost.mean() < 0.6
    _, none = perform("still", BODIES[0], duration_s=10.0, rng=7)
    assert not np.isnan(none).any()


def test_a_scenario_joins_its_steps_smoothly() -> None:
    body = BODIES[1]
    steps = [
        Step("goodbye", 3.0, settle=False),
        Step("raise_arms", 3.0, settle=False),
        Step("airplane", 3.0),
        Step("hands_on_hips", 3.0),
    ]
    _t, f = scenario(steps, body, rng=1, jitter_m=0.0, drift_m=0.0)
    assert f.shape == (360, N_JOINTS, 3)
    step = np.linalg.norm(np.diff(f, axis=0), axis=2).max()
    assert step < 0.12  # < 3.6 m/s for any joint between two frames
    # it really went through the poses
    up = jt(f[90:180], "left_hand")[:, 1] > jt(f[90:180], "head")[:, 1]
    assert up.sum() >= 15  # the arms were up for at least half a second


def busy(p: Performer) -> bool:
    return p.busy


def test_a_performer_can_be_steered_while_streaming() -> None:
    p = Performer(BODIES[0], noise=SensorNoise(jitter_m=0, drift_m=0), rng=2, idle="still")
    first = p.next(30)
    assert not busy(p)
    assert first.movement == ("still",) * 30
    p.play(Step("raise_arms", 4.0))
    assert busy(p)
    second = p.next(120)
    assert set(second.movement) == {"raise_arms"}
    jump = np.linalg.norm(second.frames[0] - first.frames[-1], axis=1).max()
    assert jump < 0.05  # the interruption starts from the present pose
    assert not busy(p)
    np.testing.assert_allclose(second.times, np.arange(30, 150) / 30.0)
    # losing the user: empty frames, user 0, then a new user id
    p.lose_tracking(1.0)
    lost = p.next(30)
    assert (lost.user == 0).all()
    assert not lost.tracked.any()
    back = p.next(5)
    assert (back.user == 2).all()
    assert back.tracked.all()


def test_a_new_person_walks_in() -> None:
    p = Performer(BODIES[0], noise=SensorNoise(jitter_m=0, drift_m=0), rng=2)
    p.set_steps([Step("still", 1.0), Step("still", 3.0, height_m=1.8)])
    c = p.next(120)
    assert c.user[0] == 1
    assert 0 in c.user
    assert c.user[-1] == 2
    assert p.body.height_m == 1.8
    seen = c.frames[c.tracked]
    heights = seen[:, INDEX["head"], 1] - seen[:, INDEX["left_foot"], 1]
    assert heights.max() - heights.min() > 0.5


def test_an_untracked_step_hides_the_user() -> None:
    _t, f = scenario([Step("still", 1.0), Step("still", 2.0, tracked=False), Step("still", 1.0)])
    lost = np.asarray(np.isnan(f).all(axis=(1, 2)))
    assert not lost[:30].any()
    assert lost[30:90].all()
    assert not lost[90:].any()


@pytest.mark.parametrize(
    ("kwargs", "word"),
    [
        ({"movement": "moonwalk"}, "movement"),
        ({"movement": "still", "duration_s": 0.0}, "duration_s"),
        ({"movement": "still", "speed": 10.0}, "speed"),
        ({"movement": "still", "handedness": "both"}, "handedness"),
        ({"movement": "still", "height_m": 3.0}, "height_m"),
    ],
)
def test_bad_steps_are_refused_with_the_field_named(kwargs: dict[str, object], word: str) -> None:
    with pytest.raises(ValueError, match=word):
        Step(**kwargs)  # type: ignore[arg-type]


def test_synthetic_dataset_for_training() -> None:
    windows, labels = synthetic_dataset(["goodbye", "airplane"], 4, rng=0)
    assert labels == ["goodbye"] * 4 + ["airplane"] * 4
    for w in windows:
        assert w.ndim == 3
        assert w.shape[1:] == (N_JOINTS, 3)
        assert 120 <= len(w) <= 195
    heights = {
        round(float(np.nanmax(w[:, INDEX["head"], 1] - w[:, INDEX["left_foot"], 1])), 4)
        for w in windows
    }
    assert len(heights) == 8  # a different person each time
    with pytest.raises(ValueError, match="unknown movement"):
        synthetic_dataset(["moonwalk"], 1)


def test_a_fixed_style_repeats_the_movement_with_new_noise() -> None:
    body = BODIES[0]
    faster = []
    for style in range(6):
        _, a = perform("goodbye", body, style=style, rng=1)
        _, b = perform("goodbye", body, style=style, rng=2)
        _, c = perform("goodbye", body, style=style, rng=3, speed=1.1)
        diff = np.abs(a - b)
        assert 0.0 < np.median(diff) < 0.02  # same motion, other sensor noise
        faster.append(np.abs(a - c).max())
    # a little faster: visibly another repetition (a small wave of the hand changes less)
    assert np.median(faster) > 0.1
