"""Body-normalised movement features: invariances, missing joints, window length.

Also holds :func:`synthetic_window`, a small kinematic generator of arm movements used
by the recognition tests (no dataset needed).
"""

from __future__ import annotations

import numpy as np
import pytest

from models.augment import augment_window, mirror_window
from models.body import INDEX, N_JOINTS
from models.features import (
    NEUTRAL_POSE,
    body_frame,
    feature_blocks,
    feature_matrix,
    feature_size,
    subwindow_features,
    window_features,
)

MOVES = ("wave_right", "raise_both", "t_pose", "punch_right", "clap", "hips_lean")


def _unit(v: np.ndarray) -> np.ndarray:
    return np.asarray(v / np.linalg.norm(v, axis=-1, keepdims=True))


def _arm(
    shoulder: np.ndarray, upper: np.ndarray, fore: np.ndarray, lu: float, lf: float
) -> tuple[np.ndarray, np.ndarray]:
    elbow = shoulder + lu * _unit(upper)
    return elbow, elbow + lf * _unit(fore)


def synthetic_window(
    move: str,
    rng: np.random.Generator,
    *,
    n_frames: int | None = None,
    rate_hz: float = 30.0,
    shoulder_width: float | None = None,
    yaw_deg: float | None = None,
    noise: float = 0.01,
) -> np.ndarray:
    """One window (T, 15, 3) in metres (sensor space: y up, the user facing the sensor
    at about 2 m) of a person doing ``move``, with random size, place, facing, tempo."""
    T = n_frames if n_frames is not None else int(rng.integers(110, 170))
    t = np.arange(T) / rate_hz
    sw = shoulder_width if shoulder_width is not None else rng.uniform(0.24, 0.40)
    yaw = np.radians(yaw_deg if yaw_deg is not None else rng.uniform(-25.0, 25.0))
    freq = rng.uniform(0.7, 1.3)
    phase = rng.uniform(0, 2 * np.pi)
    ramp = np.clip(t / 0.8, 0.0, 1.0)[:, None]  # the movement starts from rest
    body = np.repeat(NEUTRAL_POSE[None], T, axis=0).copy()  # body units, x = user's left
    lu, lf = 0.62, 0.62
    ls, rs = body[:, INDEX["left_shoulder"]], body[:, INDEX["right_shoulder"]]
    down = np.array([0.0, -1.0, 0.0])
    osc = np.sin(2 * np.pi * freq * t + phase)[:, None]
    le_up = np.broadcast_to(down, (T, 3))
    le_fo = np.broadcast_to(np.array([0.0, -1.0, 0.1]), (T, 3))
    re_up, re_fo = le_up.copy(), le_fo.copy()
    if move == "wave_right":
        re_up = (1 - ramp) * down + ramp * np.array([-0.8, 0.6, 0.2])
        re_fo = (1 - ramp) * down + ramp * (np.array([0.0, 1.0, 0.1]) + 0.6 * osc * [-1, 0, 0])
    elif move == "raise_both":
        up = 0.5 - 0.5 * np.cos(2 * np.pi * 0.5 * freq * t)[:, None]
        le_up = (1 - up) * down + up * np.array([0.3, 1.0, 0.1])
        re_up = (1 - up) * down + up * np.array([-0.3, 1.0, 0.1])
        le_fo, re_fo = le_up, re_up
    elif move == "t_pose":
        le_up = (1 - ramp) * down + ramp * np.array([1.0, 0.0, 0.0])
        re_up = (1 - ramp) * down + ramp * np.array([-1.0, 0.0, 0.0])
        le_fo, re_fo = le_up, re_up
    elif move == "punch_right":
        ext = 0.5 + 0.5 * osc
        re_up = np.array([-0.1, -0.3, 1.0]) + 0.0 * ext
        re_fo = (1 - ext) * np.array([0.0, 1.0, 0.3]) + ext * np.array([0.0, 0.0, 1.0])
    elif move == "clap":
        gap = 0.5 + 0.5 * osc
        le_up = np.broadcast_to(np.array([0.1, -0.5, 1.0]), (T, 3))
        re_up = np.broadcast_to(np.array([-0.1, -0.5, 1.0]), (T, 3))
        le_fo = np.array([-1.0, 0.0, 1.0]) * (1 - gap) + np.array([0.3, 0.0, 1.0]) * gap
        re_fo = np.array([1.0, 0.0, 1.0]) * (1 - gap) + np.array([-0.3, 0.0, 1.0]) * gap
    elif move == "hips_lean":
        le_up = np.broadcast_to(np.array([0.7, -0.7, -0.2]), (T, 3))
        re_up = np.broadcast_to(np.array([-0.7, -0.7, -0.2]), (T, 3))
        le_fo = np.broadcast_to(np.array([-0.5, -0.6, 0.1]), (T, 3))
        re_fo = np.broadcast_to(np.array([0.5, -0.6, 0.1]), (T, 3))
    elif move == "circle_right":
        re_up = np.broadcast_to(np.array([-0.2, -0.2, 1.0]), (T, 3))
        re_fo = np.stack(
            [
                -0.6 * np.cos(2 * np.pi * freq * t),
                0.8 * np.sin(2 * np.pi * freq * t) + 0.3,
                np.ones(T),
            ],
            axis=1,
        )
    elif move == "squat":
        depth = 0.5 - 0.5 * np.cos(2 * np.pi * 0.5 * freq * t)
        for j in ("left_knee", "right_knee"):
            body[:, INDEX[j], 2] += 0.9 * depth
        for j in (
            "head",
            "neck",
            "torso",
            "left_shoulder",
            "right_shoulder",
            "left_hip",
            "right_hip",
            "left_knee",
            "right_knee",
        ):
            body[:, INDEX[j], 1] -= 0.8 * depth
        le_up = np.broadcast_to(np.array([0.1, -0.2, 1.0]), (T, 3))
        re_up = np.broadcast_to(np.array([-0.1, -0.2, 1.0]), (T, 3))
        le_fo, re_fo = le_up, re_up
    else:
        raise ValueError(move)
    ls, rs = body[:, INDEX["left_shoulder"]], body[:, INDEX["right_shoulder"]]
    le, lh = _arm(ls, np.asarray(le_up) + 0 * ls, np.asarray(le_fo) + 0 * ls, lu, lf)
    re, rh = _arm(rs, np.asarray(re_up) + 0 * rs, np.asarray(re_fo) + 0 * rs, lu, lf)
    body[:, INDEX["left_elbow"]], body[:, INDEX["left_hand"]] = le, lh
    body[:, INDEX["right_elbow"]], body[:, INDEX["right_hand"]] = re, rh
    if move == "hips_lean":  # lean the upper body sideways and back
        lean = 0.3 * osc[:, 0]
        for j in (
            "head",
            "neck",
            "left_shoulder",
            "right_shoulder",
            "left_elbow",
            "right_elbow",
            "left_hand",
            "right_hand",
        ):
            body[:, INDEX[j], 0] += lean * body[:, INDEX[j], 1]
    # body units (x left, y up, z forward) → sensor space (x to the user's right, z away
    # from the sensor toward the user), facing the sensor, then turned by yaw
    pts = body * sw
    pts = pts * np.array([-1.0, 1.0, -1.0])
    c, s = np.cos(yaw), np.sin(yaw)
    rot = np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    pts = pts @ rot.T + np.array(
        [rng.uniform(-0.5, 0.5), rng.uniform(-0.2, 0.3), rng.uniform(1.8, 3.0)]
    )
    return np.asarray(pts + rng.normal(0.0, noise * sw, pts.shape))


def _rigid(
    w: np.ndarray, yaw_deg: float, pitch_deg: float, scale: float, shift: np.ndarray
) -> np.ndarray:
    a, b = np.radians(yaw_deg), np.radians(pitch_deg)
    ry = np.array([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]])
    rx = np.array([[1, 0, 0], [0, np.cos(b), -np.sin(b)], [0, np.sin(b), np.cos(b)]])
    centre = np.nanmean(w[:, INDEX["torso"]], axis=0)
    return np.asarray(((w - centre) @ (rx @ ry).T) * scale + centre + shift)


@pytest.fixture(scope="module")
def wave() -> np.ndarray:
    return synthetic_window("wave_right", np.random.default_rng(3), yaw_deg=0.0)


def test_size_and_blocks_agree(wave: np.ndarray) -> None:
    f = window_features(wave)
    assert f.shape == (feature_size(),)
    blocks = feature_blocks()
    assert sum(s.stop - s.start for s in blocks.values()) == feature_size()
    assert np.isfinite(f).all()


@pytest.mark.parametrize(
    ("yaw", "pitch", "scale", "shift"),
    [
        (0.0, 0.0, 1.0, (1.5, -0.3, 2.0)),  # translation
        (0.0, 0.0, 0.6, (0.0, 0.0, 0.0)),  # a child-sized body
        (0.0, 0.0, 1.4, (0.3, 0.0, -0.5)),
        (35.0, 0.0, 1.0, (0.0, 0.0, 0.0)),  # not facing the sensor
        (-40.0, 12.0, 0.8, (0.2, 0.1, 0.4)),  # turned, tilted camera, smaller, elsewhere
    ],
)
def test_invariant_to_rigid_motion_and_size(
    wave: np.ndarray, yaw: float, pitch: float, scale: float, shift: tuple[float, float, float]
) -> None:
    base = window_features(wave)
    moved = window_features(_rigid(wave, yaw, pitch, scale, np.array(shift)))
    assert np.allclose(base, moved, atol=1e-6 * max(1.0, float(np.abs(base).max())))


def test_without_facing_normalisation_rotation_changes_features(wave: np.ndarray) -> None:
    turned = _rigid(wave, 35.0, 0.0, 1.0, np.zeros(3))
    assert np.allclose(
        window_features(wave, facing=False),
        window_features(_rigid(wave, 0.0, 0.0, 0.7, np.array([1.0, 0, 0])), facing=False),
    )
    assert not np.allclose(
        window_features(wave, facing=False), window_features(turned, facing=False)
    )


def test_body_frame_axes(wave: np.ndarray) -> None:
    _, rot, scale = body_frame(wave)
    assert np.allclose(rot @ rot.T, np.eye(3), atol=1e-9)
    assert np.isclose(np.linalg.det(rot), 1.0)
    # facing the sensor: the user's left is the sensor's -x, forward is the sensor's -z
    assert rot[0] @ np.array([-1.0, 0, 0]) > 0.95
    assert rot[2] @ np.array([0, 0, -1.0]) > 0.95
    assert 0.2 < scale < 0.45


def test_missing_joints_in_some_frames(wave: np.ndarray) -> None:
    holes = wave.copy()
    rng = np.random.default_rng(0)
    for _ in range(40):  # 40 random joint-frames lost, and a 10-frame hand occlusion
        holes[rng.integers(len(holes)), rng.integers(N_JOINTS)] = np.nan
    holes[50:60, INDEX["right_hand"]] = np.nan
    f, g = window_features(wave), window_features(holes)
    assert np.isfinite(g).all()
    # still much closer to the complete window than to another movement
    other = window_features(synthetic_window("t_pose", np.random.default_rng(3), yaw_deg=0.0))
    assert np.linalg.norm(g - f) < 0.5 * np.linalg.norm(other - f)


def test_joint_never_seen_and_whole_frames_lost(wave: np.ndarray) -> None:
    w = wave.copy()
    w[:, INDEX["left_foot"]] = np.nan
    w[:, INDEX["right_knee"]] = np.nan
    w[20:35] = np.nan
    assert np.isfinite(window_features(w)).all()


def test_no_body_to_normalise_raises_naming_the_window() -> None:
    w = np.full((10, N_JOINTS, 3), np.nan)
    w[:, INDEX["head"]] = [0.0, 1.6, 2.0]
    with pytest.raises(ValueError, match="shoulders"):
        window_features(w)
    with pytest.raises(ValueError, match=r"windows\[1\]"):
        feature_matrix([np.zeros((5, N_JOINTS, 3)) + NEUTRAL_POSE, w])


@pytest.mark.parametrize("bad", [np.zeros((10, 14, 3)), np.zeros((15, 3)), np.zeros((0, 15, 3))])
def test_bad_shapes_raise_value_error(bad: np.ndarray) -> None:
    with pytest.raises(ValueError, match=r"\(T, 15, 3\)"):
        window_features(bad)


def test_window_length_and_frame_rate() -> None:
    """The same movement sampled at 30 and 60 Hz (twice the frames) gives nearly the
    same vector: the statistics are over the window, not per frame. (Noise-free: sensor
    jitter inflates the speed block, the more the higher the frame rate.)"""
    wave = synthetic_window("wave_right", np.random.default_rng(3), yaw_deg=0.0, noise=0.0)
    t30 = np.arange(len(wave))
    t60 = np.arange(2 * len(wave) - 1) / 2.0
    w60 = np.stack(
        [[np.interp(t60, t30, wave[:, j, c]) for c in range(3)] for j in range(N_JOINTS)]
    ).transpose(2, 0, 1)
    f30, f60 = window_features(wave, 30.0), window_features(w60, 60.0)
    clap = synthetic_window("clap", np.random.default_rng(3), yaw_deg=0.0, noise=0.0)
    other = window_features(clap)
    assert np.linalg.norm(f60 - f30) < 0.1 * np.linalg.norm(other - f30)
    # a longer recording of the same movement (more cycles) stays close too
    longer = synthetic_window(
        "wave_right", np.random.default_rng(3), yaw_deg=0.0, noise=0.0, n_frames=2 * len(wave)
    )
    assert np.linalg.norm(window_features(longer) - f30) < 0.5 * np.linalg.norm(other - f30)


def test_subwindows_end_with_the_whole_window(wave: np.ndarray) -> None:
    F = subwindow_features(wave, 3, 0.8)
    assert F.shape == (4, feature_size())
    assert np.allclose(F[-1], window_features(wave))
    assert not np.allclose(F[0], F[-1])


def test_mirror_swaps_arms_and_is_an_involution(wave: np.ndarray) -> None:
    m = mirror_window(wave)
    assert np.allclose(mirror_window(m), wave, atol=1e-9)

    # the right hand waved; in the mirror image the left hand does
    def spread(w: np.ndarray, j: str) -> float:
        return float(np.std(w[:, INDEX[j]], axis=0).sum())

    assert spread(wave, "right_hand") > 3 * spread(wave, "left_hand")
    assert spread(m, "left_hand") > 3 * spread(m, "right_hand")


def test_augmented_variants_are_valid_and_deterministic(wave: np.ndarray) -> None:
    a = augment_window(wave, np.random.default_rng(7))
    b = augment_window(wave, np.random.default_rng(7))
    assert np.array_equal(a, b)
    assert a.shape[1:] == (N_JOINTS, 3) and len(a) >= 2
    assert np.isfinite(window_features(a)).all()
    with pytest.raises(ValueError, match="crop"):
        augment_window(wave, np.random.default_rng(0), crop=0.0)


def test_pyramid_statistics_are_those_of_each_segment() -> None:
    """Every pyramid level splits the resampled window into equal segments (the
    statistics are computed level by level with one reshape)."""
    from models.features import N_SAMPLES, PYRAMID, _pyramid_stats

    rng = np.random.default_rng(3)
    pos, speed = rng.normal(size=(N_SAMPLES, 42)), np.abs(rng.normal(size=(N_SAMPLES, 52)))
    mean, std, spd = _pyramid_stats(pos, speed)
    segments = [s for k in PYRAMID for s in np.array_split(np.arange(N_SAMPLES), k)]
    assert all(N_SAMPLES % k == 0 for k in PYRAMID)
    assert np.allclose(mean, np.concatenate([pos[s].mean(axis=0) for s in segments]))
    assert np.allclose(std, np.concatenate([pos[s].std(axis=0) for s in segments]))
    assert np.allclose(spd, np.concatenate([speed[s].mean(axis=0) for s in segments]))


def test_subwindow_features_share_the_whole_window_frames(wave: np.ndarray) -> None:
    """A sub-window's features come from the whole window's per-frame work: inside the
    sub-window they equal its own features; only the speeds and smoothing at its ends,
    which see the frames just outside it, differ."""
    from models.features import normalise_window, subwindow_features_of, subwindow_slices

    p = normalise_window(wave)
    F = subwindow_features_of(p, 2, 0.9)
    blocks = feature_blocks()
    for row, sl in zip(F, subwindow_slices(len(p), 2, 0.9), strict=True):
        alone = subwindow_features_of(p[sl], 0, 1.0)[0]
        # the covariance block uses the unsmoothed positions: the same either way
        assert np.allclose(row[blocks["covariance"]], alone[blocks["covariance"]])
        # the rest differs only a little (the ends of the sub-window)
        assert np.abs(row - alone).mean() < 0.05 * np.abs(alone).mean()


@pytest.mark.parametrize(("n_sub", "fraction"), [(2, 0.6), (3, 0.8), (1, 0.25)])
def test_batched_steps_equal_one_pass_per_step(
    wave: np.ndarray, n_sub: int, fraction: float
) -> None:
    """The steps' features computed at once (one gather, batched statistics, one
    histogram) are those of one pass per step (:func:`models.features._window_stats`)."""
    from models.features import (
        _frame_terms,
        _window_stats,
        normalise_window,
        subwindow_features_of,
        subwindow_slices,
    )

    p = normalise_window(wave)
    terms = _frame_terms(p, 30.0)
    per_step = np.stack(
        [_window_stats(p, terms, sl) for sl in subwindow_slices(len(p), n_sub, fraction)]
    )
    batched = subwindow_features_of(p, n_sub, fraction)
    assert batched.shape == per_step.shape
    np.testing.assert_allclose(batched, per_step, rtol=1e-10, atol=1e-12)


def test_steps_of_two_frames_and_a_window_of_one_frame(wave: np.ndarray) -> None:
    """The shortest steps (2 frames, one displacement) are batched like the others; a
    window of one frame (no displacement) takes one pass per step."""
    from models.features import (
        _frame_terms,
        _window_stats,
        normalise_window,
        subwindow_features_of,
        subwindow_slices,
    )

    p = normalise_window(wave[:3])
    terms = _frame_terms(p, 30.0)
    per_step = np.stack([_window_stats(p, terms, sl) for sl in subwindow_slices(3, 2, 0.1)])
    np.testing.assert_allclose(subwindow_features_of(p, 2, 0.1), per_step, rtol=1e-10, atol=1e-12)
    one = subwindow_features_of(normalise_window(wave[:1]), 1, 1.0)
    assert one.shape == (2, feature_size()) and np.isfinite(one).all()
