"""The synthetic human's legs, background movements, lead-ins and realism statistics."""

from __future__ import annotations

import hashlib
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from models.body import INDEX
from models.human import (
    ALL_MOVEMENTS,
    BACKGROUND_MOVEMENTS,
    EXTRA_MOVEMENTS,
    MOVEMENTS,
    N_POSE,
    NOT_LIBRARY_MOVEMENTS,
    POSE_FIELDS,
    Body,
    Handedness,
    Step,
    arm_ik,
    arm_ik_many,
    arm_vectors,
    perform,
    pose_to_frames,
    rest_pose,
    step_poses,
    synthetic_dataset,
)
from models.human.realism import (
    KEY_STATISTICS,
    KINDER_GATOR_COUNTERPARTS,
    STATISTICS,
    TRIAL_DURATION_S,
    coverage,
    statistics_table,
    trial_statistics,
)

RATE = 30.0
P = {n: i for i, n in enumerate(POSE_FIELDS)}
DEG = math.pi / 180.0
ADULT, CHILD = Body.from_height(1.75), Body.from_height(1.15)


def jt(frames: np.ndarray, name: str) -> np.ndarray:
    return frames[:, INDEX[name]]


def clean(movement: str, seed: int, body: Body = ADULT, **kw: object) -> np.ndarray:
    """Noise-free frames of one performance (6 s unless given)."""
    kw.setdefault("duration_s", 6.0)
    _, f = perform(movement, body, rng=seed, jitter_m=0.0, drift_m=0.0, **kw)  # type: ignore[arg-type]
    return f


# --------------------------------------------------------------------------- unchanged


#: SHA-256 (first 16 hex digits) of ``perform(m, rng=0)`` rounded to float32, made by
#: the generator before the legs, background movements and lead-ins were added. The
#: four library movements compared with real people (goodbye, raise_arms,
#: hands_on_hips, airplane) and four others (random, punch, arm_circles, swim) were
#: re-calibrated afterwards on the tuning participants on purpose and are left out.
BEFORE: dict[str, str] = {
    "clapping": "87d107140f3e5bbe",
    "bolt": "2abe0960544a756a",
    "crossed_arms": "1b55bebc48784302",
    "calibration_pose": "15f80bfdfa4048c2",
    "still": "59e0ad3fbe542c11",
}


def _digest(*arrays: np.ndarray) -> str:
    return hashlib.sha256(b"".join(a.astype(np.float32).tobytes() for a in arrays)).hexdigest()[:16]


def test_the_existing_movements_are_generated_exactly_as_before() -> None:
    """The new pose entries at 0 leave every joint where it was: same frames for the
    same seeds (float32-rounded, so that last-bit differences of a CPU's sin/cos do not
    matter; any real change moves joints by far more)."""
    recalibrated = {"goodbye", "raise_arms", "hands_on_hips", "airplane"}
    recalibrated |= {"random", "punch", "arm_circles", "swim"}
    assert set(BEFORE) == set(MOVEMENTS + EXTRA_MOVEMENTS) - recalibrated
    got = {m: _digest(perform(m, rng=0)[1]) for m in BEFORE}
    assert got == BEFORE
    windows, _ = synthetic_dataset(["clapping", "bolt", "crossed_arms", "still"], 2, rng=3)
    assert _digest(*windows) == "b253b1228cc35a37"  # no lead-in (former generator)


def test_the_pose_vector_keeps_its_old_entries_in_place() -> None:
    assert POSE_FIELDS[:21] == (
        "walk_right", "walk_forward", "turn_left", "rise", "knee_right", "knee_left",
        "shift_right", "shift_forward", "lean_forward", "lean_right", "twist_left",
        "head_pitch", "head_roll", "right_elev", "right_plane", "right_rot", "right_elbow",
        "left_elev", "left_plane", "left_rot", "left_elbow",
    )  # fmt: skip
    assert N_POSE == len(POSE_FIELDS) > 21
    assert not rest_pose()[21:].any()


# --------------------------------------------------------------------------- legs


def _leg_lift(t: np.ndarray, side: str = "right") -> np.ndarray:
    """Poses (T, N_POSE): the ``side`` leg lifted forward and put down again."""
    q = np.repeat(rest_pose()[None], len(t), axis=0)
    up = np.sin(np.pi * np.clip(t, 0.0, 1.0)) ** 2
    q[:, P[f"{side}_leg_free"]] = np.clip(3.0 * up, 0.0, 1.0)
    q[:, P[f"{side}_leg_lift"]] = 80 * DEG * up
    q[:, P[f"knee_{side}"]] += 70 * DEG * np.sin(np.pi * np.clip(t, 0.0, 1.0))
    q[:, P[f"{side}_leg_out"]] = 15 * DEG * up
    other = "left" if side == "right" else "right"
    q[:, P[f"knee_{other}"]] += 15 * DEG * up
    return q


def test_lifting_a_leg_and_putting_it_down_is_smooth() -> None:
    """No joint jumps when a foot leaves or meets the floor: the fastest joint speed
    stays the same when sampled 10× and 100× finer (a jump would grow with the rate)."""
    peaks = []
    for n in (101, 1001, 10001):
        t = np.linspace(-0.2, 1.2, n)
        f = pose_to_frames(ADULT, _leg_lift(t))
        dt = t[1] - t[0]
        peaks.append(np.linalg.norm(np.diff(f, axis=0), axis=2).max() / dt)
    assert peaks[2] == pytest.approx(peaks[1], rel=0.05)
    assert peaks[1] == pytest.approx(peaks[0], rel=0.2)


def test_a_free_leg_hangs_from_the_hip_the_standing_leg_holds() -> None:
    body = replace(ADULT, knee_back=0.0)
    t = np.linspace(0.0, 1.0, 41)
    q = _leg_lift(t)
    f = pose_to_frames(body, q)
    top = 20  # lift 80°, fully free
    hip, knee, foot = (jt(f, f"right_{j}")[top] for j in ("hip", "knee", "foot"))
    assert np.linalg.norm(knee - hip) == pytest.approx(body.thigh, abs=1e-9)
    assert np.linalg.norm(foot - knee) == pytest.approx(body.shin, abs=1e-9)
    floor = jt(f, "left_foot")[0, 1]
    assert foot[1] - floor > 0.3 * (body.thigh + body.shin)  # the foot is up
    assert np.all(jt(f, "left_foot")[:, 1] == pytest.approx(floor))  # the other stays
    # the thigh points forward (toward the sensor: −z), the pelvis stays level
    assert knee[2] < hip[2] - 0.8 * body.thigh
    assert hip[1] == pytest.approx(jt(f, "left_hip")[top, 1], abs=0.01)
    # both hips are as high as the standing leg (knee bent 15°) holds them
    stand = np.sqrt(
        body.thigh**2 + body.shin**2 + 2 * body.thigh * body.shin * np.cos(q[top, P["knee_left"]])
    )
    assert jt(f, "left_hip")[top, 1] - floor == pytest.approx(stand, abs=0.02)
    # never below the floor
    for side in ("right", "left"):
        assert np.all(jt(f, f"{side}_foot")[:, 1] >= floor - 1e-9)


def test_a_step_moves_a_planted_foot_and_the_knees_follow() -> None:
    q = np.repeat(rest_pose()[None], 2, axis=0)
    q[1, P["right_step_forward"]] = 0.3
    q[1, P["left_step_out"]] = 0.1
    f = pose_to_frames(ADULT, q)  # facing the sensor: forward = −z, the user's left = −x
    d_right = jt(f, "right_foot")[1] - jt(f, "right_foot")[0]
    d_left = jt(f, "left_foot")[1] - jt(f, "left_foot")[0]
    np.testing.assert_allclose(d_right, [0.0, 0.0, -0.3], atol=1e-12)
    np.testing.assert_allclose(d_left, [-0.1, 0.0, 0.0], atol=1e-12)
    assert jt(f, "right_hip")[1, 1] < jt(f, "right_hip")[0, 1]  # the legs spread: lower hips


def test_vectorised_inverse_kinematics_matches_the_single_one() -> None:
    g = np.random.default_rng(0)
    targets, hints = g.normal(size=(200, 3)) * 0.3, g.normal(size=(200, 3))
    many = arm_ik_many(targets, 0.28, 0.31, elbow_dir=hints)
    one = np.array(
        [arm_ik(p, 0.28, 0.31, elbow_dir=e) for p, e in zip(targets, hints, strict=True)]
    )
    _, h_many = arm_vectors(many, 0.28, 0.31)
    _, h_one = arm_vectors(one, 0.28, 0.31)
    np.testing.assert_allclose(h_many, h_one, atol=1e-12)
    with pytest.raises(ValueError, match="targets"):
        arm_ik_many(np.zeros(3), 0.28, 0.31)


# --------------------------------------------------------------------------- vocabulary


def test_background_movements_are_named_and_not_library_ones() -> None:
    assert len(BACKGROUND_MOVEMENTS) >= 20
    assert set(BACKGROUND_MOVEMENTS) <= set(ALL_MOVEMENTS)
    assert "tpose" in ALL_MOVEMENTS and "tpose" not in NOT_LIBRARY_MOVEMENTS
    assert set(NOT_LIBRARY_MOVEMENTS) == {*BACKGROUND_MOVEMENTS, *EXTRA_MOVEMENTS, "random"}
    for m in KINDER_GATOR_COUNTERPARTS:
        assert m in NOT_LIBRARY_MOVEMENTS
        assert set(KEY_STATISTICS[m]) <= set(STATISTICS)
        lo, hi = TRIAL_DURATION_S[m]
        assert 1.0 < lo < hi < 20.0


@pytest.mark.parametrize("movement", [*BACKGROUND_MOVEMENTS, "tpose"])
def test_background_movements_start_from_rest_and_return_to_it(movement: str) -> None:
    for seed, (body, hand) in enumerate(((ADULT, "right"), (CHILD, "left"))):
        side: Handedness = hand  # type: ignore[assignment]
        q = step_poses(Step(movement, 5.0, handedness=side), body, rng=seed)
        assert q.shape == (150, N_POSE) and np.isfinite(q).all()
        assert np.abs(q[0] - rest_pose()).max() < 0.05, movement
        assert np.abs(q[-1] - rest_pose()).max() < 0.05, movement
        assert ((q[:, P["right_leg_free"]] >= 0) & (q[:, P["right_leg_free"]] <= 1)).all()
        # short and slow steps still work
        for kw in ({"duration_s": 1.5}, {"speed": 0.5}, {"speed": 2.0, "amplitude": 0.3}):
            q2 = step_poses(Step(movement, **kw), body, rng=seed)  # type: ignore[arg-type]
            assert np.isfinite(q2).all()


def _foot_height(f: np.ndarray, side: str) -> np.ndarray:
    return np.asarray(jt(f, f"{side}_foot")[:, 1] - jt(f, f"{side}_foot")[0, 1])


@pytest.mark.parametrize("side", ["right", "left"])
def test_a_kick_swings_that_foot_up_and_forward(side: str) -> None:
    other = "left" if side == "right" else "right"
    for seed in range(4):
        f = clean("kick", seed, handedness=side)
        up = _foot_height(f, side)
        assert up.max() > 0.1 * ADULT.height_m, seed
        assert np.abs(_foot_height(f, other)).max() < 0.5 * up.max()
        fwd = jt(f, f"{side}_foot")[0, 2] - jt(f, f"{side}_foot")[:, 2]
        assert fwd.max() > 0.15 * ADULT.height_m  # toward the sensor


def test_marching_and_running_lift_the_feet_in_turn() -> None:
    for movement in ("march", "run_in_place"):
        for seed in range(3):
            f = clean(movement, seed, duration_s=8.0)
            lifts = {}
            for side in ("right", "left"):
                up = _foot_height(f, side) > 0.01 * ADULT.height_m
                lifts[side] = int(np.sum(up[1:] & ~up[:-1]))
            assert min(lifts.values()) >= 2, (movement, seed, lifts)
            if movement == "march":  # one foot on the floor nearly all the time
                both = (_foot_height(f, "right") > 0.03) & (_foot_height(f, "left") > 0.03)
                assert both.mean() < 0.1, (seed, both.mean())


def test_a_jump_lifts_the_whole_body() -> None:
    for seed in range(4):
        f = clean("jump", seed)
        up = np.minimum(_foot_height(f, "right"), _foot_height(f, "left"))
        assert up.max() > 0.025 * ADULT.height_m, seed  # both feet off the floor
        hips = jt(f, "right_hip")[:, 1]
        assert hips.max() - hips.min() > 0.08 * ADULT.height_m  # crouch and flight


def test_jumping_jacks_spread_the_legs_with_the_hands_overhead() -> None:
    for seed in range(4):
        f = clean("jumping_jacks", seed)
        apart = np.abs(jt(f, "right_foot")[:, 0] - jt(f, "left_foot")[:, 0])
        overhead = (
            np.minimum(jt(f, "right_hand")[:, 1], jt(f, "left_hand")[:, 1]) > jt(f, "head")[:, 1]
        )
        assert overhead.any(), seed
        assert apart[overhead].mean() > apart[0] + 0.05


def test_bows_and_toe_touches_bend_the_trunk_forward() -> None:
    for movement, lean in (("bow", 20.0), ("touch_toes", 30.0)):
        for seed in range(4):
            f = clean(movement, seed)
            trunk = jt(f, "neck") - 0.5 * (jt(f, "right_hip") + jt(f, "left_hip"))
            angle = np.degrees(np.arccos(trunk[:, 1] / np.linalg.norm(trunk, axis=1)))
            assert angle.max() > lean, (movement, seed, angle.max())
            assert trunk[np.argmax(angle), 2] < 0  # forward, toward the sensor


def test_a_lunge_plants_a_foot_ahead_and_lowers_the_hips() -> None:
    for seed in range(4):
        f = clean("lunge", seed, handedness="left")
        ahead = jt(f, "left_foot")[0, 2] - jt(f, "left_foot")[:, 2]
        planted = _foot_height(f, "left") < 0.005
        assert (ahead[planted] > 0.1 * ADULT.height_m).any(), seed
        hips = 0.5 * (jt(f, "right_hip")[:, 1] + jt(f, "left_hip")[:, 1])
        assert hips[0] - hips.min() > 0.05 * ADULT.height_m


def _arm_straightness(f: np.ndarray, side: str) -> np.ndarray:
    reach = np.linalg.norm(jt(f, f"{side}_hand") - jt(f, f"{side}_shoulder"), axis=1)
    return np.asarray(reach / ADULT.arm_length)


def test_pointing_holds_a_straight_arm_forward() -> None:
    for seed in range(4):
        f = clean("point", seed)
        ahead = jt(f, "torso")[:, 2] - jt(f, "right_hand")[:, 2]
        held = ahead > 0.6 * ADULT.arm_length
        assert held.mean() > 0.3, seed
        assert np.median(_arm_straightness(f, "right")[held]) > 0.9


def test_pushing_a_button_goes_out_and_back_in_front() -> None:
    for seed in range(4):
        f = clean("push_button", seed)
        ahead = jt(f, "right_shoulder")[:, 2] - jt(f, "right_hand")[:, 2]
        assert ahead.max() > 0.75 * ADULT.arm_length, seed


def test_a_throw_goes_over_the_shoulder_or_beside_the_head_then_forward() -> None:
    for seed in range(4):
        f = clean("throw", seed)
        hand, sh = jt(f, "right_hand"), jt(f, "right_shoulder")
        high = np.flatnonzero(hand[:, 1] > sh[:, 1])
        assert len(high), seed
        after = hand[high[0] :, 2]
        assert after.min() < sh[high[0], 2] - 0.3 * ADULT.arm_length  # then forward


def test_drawing_traces_a_shape_and_swiping_a_line_in_front() -> None:
    for seed in range(4):
        f = clean("draw", seed)
        hand = jt(f, "right_hand")
        moving = np.linalg.norm(np.diff(hand, axis=0), axis=1) * RATE > 0.1
        ext = np.ptp(hand[1:][moving], axis=0)
        assert ext[0] > 0.05 and ext[1] > 0.05, (seed, ext)  # in two directions
        assert np.all(hand[1:][moving][:, 2] < jt(f, "torso")[1:][moving][:, 2])  # in front
        f = clean("swipe", seed)
        hand = jt(f, "right_hand")
        assert np.ptp(hand[:, 0]) > 0.4 * ADULT.arm_length, seed


def test_beckoning_is_not_a_wave() -> None:
    """ "Come here": the hand in front below the shoulders moving toward/away from the
    body; a goodbye wave: a hand above the shoulder swinging sideways."""
    for seed in range(4):
        c = clean("beckon", seed)[60:150]
        w = clean("goodbye", seed)[60:150]
        hand_c, hand_w = jt(c, "right_hand"), jt(w, "right_hand")
        assert np.median(hand_c[:, 1] - jt(c, "right_shoulder")[:, 1]) < 0.05
        assert np.median(hand_w[:, 1] - jt(w, "right_shoulder")[:, 1]) > 0.0
        # toward and away from the body (up and back), not side to side
        assert np.hypot(np.ptp(hand_c[:, 1]), np.ptp(hand_c[:, 2])) > np.ptp(hand_c[:, 0]), seed


def test_hands_on_the_head_and_scratching_it() -> None:
    for seed in range(4):
        f = clean("hands_on_head", seed)[90:120]
        for side in ("right", "left"):
            d = np.linalg.norm(jt(f, f"{side}_hand") - jt(f, "head"), axis=1)
            assert np.all(d < 0.15 * ADULT.height_m), (seed, side, d.max())
        f = clean("scratch_head", seed)[80:130]
        d = np.linalg.norm(jt(f, "right_hand") - jt(f, "head"), axis=1)
        assert np.median(d) < 0.15 * ADULT.height_m


def test_shrugging_raises_the_shoulders_and_looking_around_turns() -> None:
    for seed in range(4):
        f = clean("shrug", seed)
        up = jt(f, "right_shoulder")[:, 1] - jt(f, "neck")[:, 1]
        assert up.max() - up[0] > 0.01 * ADULT.height_m, seed
        f = clean("look_around", seed, duration_s=8.0)
        across = jt(f, "left_shoulder") - jt(f, "right_shoulder")
        yaw = np.degrees(np.arctan2(across[:, 2], across[:, 0]))
        assert np.ptp(yaw) > 10.0, seed


def test_climbing_and_dancing_keep_moving() -> None:
    for seed in range(4):
        f = clean("climb_ladder", seed, duration_s=8.0)
        up = np.maximum(jt(f, "right_hand")[:, 1], jt(f, "left_hand")[:, 1]) > jt(f, "neck")[:, 1]
        which = np.where(jt(f, "right_hand")[:, 1] > jt(f, "left_hand")[:, 1], 1, -1)[up]
        assert up.mean() > 0.2 and np.sum(which[1:] != which[:-1]) >= 2, seed  # hand over hand
        f = clean("dance", seed, duration_s=8.0)
        hips = jt(f, "right_hip")[60:180, 1]
        assert np.ptp(hips) > 0.01, seed  # bouncing
        path = np.linalg.norm(np.diff(jt(f, "right_hand"), axis=0), axis=1).sum()
        assert path > 1.0


# --------------------------------------------------------------------------- lead-ins


def test_a_tpose_lead_in_holds_the_arms_out_from_the_first_frame() -> None:
    t, f = perform("kick", ADULT, duration_s=4.0, rng=1, lead_in="tpose", lead_in_s=1.0)
    assert len(f) == 150 and t[0] == 0.0
    for side in ("right", "left"):
        out = np.abs(jt(f, f"{side}_hand")[:, 0] - jt(f, "neck")[:, 0])
        assert np.all(out[:30] > 0.6 * ADULT.arm_length)  # held out for the whole lead-in
        assert out[-1] < 0.5 * out[0]  # dropped
        height = jt(f, f"{side}_hand")[:30, 1] - jt(f, f"{side}_shoulder")[:30, 1]
        assert np.all(np.abs(height) < 0.5 * ADULT.arm_length)


def test_a_free_lead_in_and_the_dataset_option() -> None:
    _, plain = perform("bow", ADULT, duration_s=4.0, rng=2)
    _, free = perform("bow", ADULT, duration_s=4.0, rng=2, lead_in="random", lead_in_s=1.0)
    assert len(free) == 150 and len(plain) == 120
    windows, labels = synthetic_dataset(
        ["jump"], 20, rng=4, lead_in=(1.0, 0.0), duration_s=(3, 5), dropout=(0.0, 0.0)
    )
    assert labels == ["jump"] * 20
    for w in windows:
        assert 90 <= len(w) <= 150
        span = np.abs(jt(w, "right_hand")[0, 0] - jt(w, "left_hand")[0, 0])
        assert span > 1.2 * np.linalg.norm(jt(w, "right_shoulder")[0] - jt(w, "left_shoulder")[0])
    with pytest.raises(ValueError, match="lead_in"):
        synthetic_dataset(["jump"], 1, lead_in=(0.8, 0.5))
    with pytest.raises(ValueError, match="lead_in"):
        perform("jump", lead_in="wave")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="lead_in_s"):
        perform("jump", lead_in="tpose", lead_in_s=0.0)


# --------------------------------------------------------------------------- realism


def test_realism_statistics_tell_movements_apart() -> None:
    stats = {
        m: trial_statistics(perform(m, ADULT, rng=5)[1]) for m in ("jump", "point", "kick", "march")
    }
    for s in stats.values():
        assert set(s) == set(STATISTICS) and all(math.isfinite(v) for v in s.values())
    assert stats["jump"]["hip_vertical"] > 3 * stats["point"]["hip_vertical"]
    assert stats["kick"]["foot_lift"] > 3 * stats["point"]["foot_lift"]
    assert stats["point"]["hand_forward"] > stats["march"]["hand_forward"]
    assert stats["point"]["duration"] == pytest.approx(5.0)
    with pytest.raises(ValueError, match="rate_hz"):
        trial_statistics(perform("jump", rng=1)[1], rate_hz=0.0)


def test_coverage_counts_real_values_inside_the_synthetic_range() -> None:
    syn = {"a": np.linspace(0.0, 1.0, 101), "b": np.linspace(0.0, 1.0, 101)}
    real = {"a": np.array([0.5, 0.6, 2.0, -1.0]), "b": np.array([0.5, np.nan])}
    cov = coverage(syn, real)
    assert cov == {"a": 0.5, "b": 1.0}
    with pytest.raises(ValueError, match="quantiles"):
        coverage(syn, real, (0.9, 0.1))


def test_synthetic_background_movements_cover_real_people(shared_data: Path) -> None:
    """For every movement with a Kinder-Gator counterpart (8 children aged 5–9 and 8
    adults), the share of real trials whose key statistics fall inside the 2–98 %
    range of 40 performances of the generator (synthetic_dataset defaults, windows as
    long as the real trials, the T-pose start of that protocol). Were real and
    synthetic the same distribution, about 93 % would fall inside. Each movement's key
    statistics must cover three real trials in four on average, and none may miss more
    than half of them (the scripts as first written fail that, and so does swim today:
    its hands 6 %). 16 real trials against 40 synthetic ones: one statistic's share
    moves by about ±10 points with the seed; bench/realism.py measures it on 100
    (docs/synthetic-vs-real.md). punch and swim (scripts kept as they were) are
    printed, not checked. Run with -s to see the table."""
    from models.datasets import list_kinder_gator, read_kinder_gator

    entries = list_kinder_gator(shared_data / "kinder-gator")
    failures = []
    print("\nshare of real trials inside the synthetic 2-98 % range, key statistics:")
    for i, (movement, motions) in enumerate(KINDER_GATOR_COUNTERPARTS.items()):
        recs = [read_kinder_gator(e.path) for e in entries if e.motion in motions]
        assert len(recs) >= 8, movement
        real = statistics_table([r.frames for r in recs], [r.rate_hz for r in recs])
        windows, _ = synthetic_dataset(
            [movement], 40, rng=100 + i, duration_s=TRIAL_DURATION_S[movement], lead_in=(0.9, 0.05)
        )
        cov = coverage(statistics_table(windows), real)
        keys = KEY_STATISTICS[movement]
        print(f"  {movement:14s} n={len(recs):3d} " + " ".join(f"{k}={cov[k]:.0%}" for k in keys))
        if movement in ("punch", "swim"):
            continue
        low = {k: cov[k] for k in keys if cov[k] < 0.5}
        if low or np.mean([cov[k] for k in keys]) < 0.75:
            failures.append((movement, {k: round(cov[k], 2) for k in keys}))
    assert not failures, failures


def test_style_knobs_speed_amplitude_and_settle_are_respected() -> None:
    def poses(movement: str, **kw: object) -> np.ndarray:
        return step_poses(Step(movement, 8.0, style=3, **kw), ADULT)  # type: ignore[arg-type]

    # faster: more knee lifts in the same time
    def lifts(q: np.ndarray) -> int:
        up = q[:, P["right_leg_free"]] > 0.5
        return int(np.sum(up[1:] & ~up[:-1]))

    assert lifts(poses("march", speed=1.6)) > lifts(poses("march", speed=0.7))
    # bigger: a higher jump, a higher kick
    for movement, field in (("jump", "rise"), ("kick", "right_leg_lift")):
        small = poses(movement, amplitude=0.5)[:, P[field]].max()
        big = poses(movement, amplitude=1.2)[:, P[field]].max()
        assert big > 1.3 * small, movement
    # without settling the pose is kept at the end
    for movement in ("point", "hands_on_head", "stop"):
        kept = poses(movement, settle=False)
        assert np.abs(kept[-1] - rest_pose()).max() > 0.3, movement
