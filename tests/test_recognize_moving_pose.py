"""The DBMM's third member: naive-Bayes nearest neighbour on per-frame Moving Pose
descriptors (``MovementClassifier(moving_pose=True)``)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from models.body import N_JOINTS
from models.features import moving_pose, moving_pose_size, subwindow_slices
from models.recognition import FORMAT_VERSION, MovementClassifier, MovingPoseMember
from tests.test_features import MOVES, synthetic_window
from tests.test_recognize import _data


@pytest.fixture(scope="module")
def train() -> tuple[list[np.ndarray], list[str]]:
    return _data(MOVES, 5, seed=1)


@pytest.fixture(scope="module")
def test_set() -> tuple[list[np.ndarray], list[str]]:
    return _data(MOVES, 3, seed=2)


def _make() -> MovementClassifier:
    return MovementClassifier("dbmm", random_state=0, n_augment=1, cv_folds=2, moving_pose=True)


@pytest.fixture(scope="module")
def clf(train: tuple[list[np.ndarray], list[str]]) -> MovementClassifier:
    return _make().fit(*train)


def _accuracy(proba: np.ndarray, classes: list[str], labels: list[str]) -> float:
    best = [classes[i] for i in proba.argmax(axis=1)]
    return float(np.mean(np.array(best) == np.array(labels)))


def test_descriptor_shape_invariance_and_short_windows() -> None:
    rng = np.random.default_rng(3)
    w = synthetic_window("wave_right", rng)
    d = moving_pose(w, 30.0)
    assert d.shape == (len(w), moving_pose_size())
    # body frame: invariant to where the user stands and which way they face
    c, s = np.cos(0.7), np.sin(0.7)
    rot = np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
    moved = w @ rot.T + np.array([1.0, 0.2, 3.0])
    assert np.allclose(moving_pose(moved, 30.0), d, atol=1e-9)
    # velocities are per second: the same motion sampled twice as often has the same ones
    smooth = synthetic_window("wave_right", np.random.default_rng(4), noise=0.0)
    fast, slow = moving_pose(smooth, 30.0), moving_pose(smooth[::2], 15.0)
    ratio = np.abs(slow[3:-3, 42:84]).mean() / np.abs(fast[::2][3:-3, 42:84]).mean()
    assert 0.8 < ratio < 1.25
    one = moving_pose(w[:1], 30.0)
    assert one.shape == (1, moving_pose_size()) and (one[:, 42:] == 0).all()
    assert [sl.stop - sl.start for sl in subwindow_slices(10, 2, 0.9)] == [9, 9, 10]
    with pytest.raises(ValueError, match="rate_hz"):
        moving_pose(w, 0.0)


def test_member_recognises_and_is_mixed_in(
    clf: MovementClassifier, test_set: tuple[list[np.ndarray], list[str]]
) -> None:
    windows, labels = test_set
    assert clf.weights_.shape == (3,) and np.isclose(clf.weights_.sum(), 1.0)
    mp = clf.member_proba(windows, "moving_pose")
    assert mp.shape == (len(windows), len(MOVES)) and np.allclose(mp.sum(axis=1), 1.0)
    assert _accuracy(mp, clf.classes_, labels) >= 0.9
    for method in ("dbmm", "svm", "nb"):
        c = clf.with_method(method)
        assert _accuracy(c.predict_proba(windows), c.classes_, labels) >= 0.9, method
    # every frame of every training source is kept, with a held-out temperature
    arrays = clf.to_arrays()
    assert np.asarray(arrays["F"]).shape[0] == sum(len(w) for w in _data(MOVES, 5, seed=1)[0])
    assert 1e-5 <= float(np.asarray(arrays["moving_pose.temperature"])[0]) <= 1e3
    assert json.loads(str(arrays["params"]))["moving_pose"] is True


def test_deterministic_given_random_state(
    train: tuple[list[np.ndarray], list[str]], test_set: tuple[list[np.ndarray], list[str]]
) -> None:
    windows, labels = train[0][::2], train[1][::2]
    a = _make().fit(windows, labels)
    b = _make().fit(windows, labels)
    assert np.array_equal(a.predict_proba(test_set[0]), b.predict_proba(test_set[0]))
    assert np.array_equal(a.weights_, b.weights_)
    assert np.array_equal(
        a.member_proba(test_set[0], "moving_pose"), b.member_proba(test_set[0], "moving_pose")
    )


def test_round_trip_persistence(
    clf: MovementClassifier, test_set: tuple[list[np.ndarray], list[str]], tmp_path: Path
) -> None:
    windows = test_set[0]
    path = tmp_path / "clf.npz"
    clf.save(path)
    back = MovementClassifier.load(path)
    assert back.moving_pose and back.classes_ == clf.classes_
    assert np.array_equal(back.predict_proba(windows), clf.predict_proba(windows))
    assert np.array_equal(
        back.member_proba(windows, "moving_pose"), clf.member_proba(windows, "moving_pose")
    )
    assert np.array_equal(back.novelty(windows), clf.novelty(windows))
    arrays = clf.to_arrays()
    assert int(np.asarray(arrays["format_version"])[0]) == FORMAT_VERSION
    with pytest.raises(ValueError, match="format_version"):
        MovementClassifier.from_arrays({**arrays, "format_version": np.array([3])})
    with pytest.raises(ValueError, match="F must be"):
        MovementClassifier.from_arrays({**arrays, "F": np.zeros((4, 5), dtype=np.float32)})
    with pytest.raises(ValueError, match="F must be"):
        MovementClassifier.from_arrays({**arrays, "F_row": np.asarray(arrays["F_row"])[:-1]})
    with pytest.raises(ValueError, match="missing"):
        MovementClassifier.from_arrays({k: v for k, v in arrays.items() if k != "F"})


def test_add_class_makes_a_new_class_recognisable_and_remove_forgets_it(
    clf: MovementClassifier, test_set: tuple[list[np.ndarray], list[str]]
) -> None:
    clf = MovementClassifier.from_arrays(clf.to_arrays())
    rng = np.random.default_rng(11)
    demos = [synthetic_window("circle_right", rng) for _ in range(3)]
    later = [synthetic_window("circle_right", rng) for _ in range(6)]
    n_frames = len(clf.to_arrays()["F"])
    clf.add_class("circle_right", demos)
    assert "circle_right" in clf.classes_
    assert len(clf.to_arrays()["F"]) == n_frames + sum(len(d) for d in demos)
    got = clf.predict(later)
    assert sum(g == "circle_right" for g in got) >= 5
    mp = clf.member_proba(later, "moving_pose")
    assert sum(clf.classes_[i] == "circle_right" for i in mp.argmax(axis=1)) >= 5
    windows, labels = test_set
    assert _accuracy(clf.predict_proba(windows), clf.classes_, labels) >= 0.9
    # a restored copy predicts the same after the change
    back = MovementClassifier.from_arrays(clf.to_arrays())
    assert np.array_equal(back.predict_proba(later), clf.predict_proba(later))
    # renaming keeps the answers, removing forgets the class's frames
    clf.rename_class("circle_right", "a_circle")
    assert sum(g == "a_circle" for g in clf.predict(later)) >= 5
    clf.remove_class("a_circle")
    arrays = clf.to_arrays()
    assert len(arrays["F"]) == n_frames
    row = np.asarray(arrays["F_row"])
    assert row.max() < len(arrays["X"]) and np.asarray(arrays["is_source"])[row].all()
    assert _accuracy(clf.predict_proba(windows), clf.classes_, labels) >= 0.9


def test_mirrored_classes_keep_the_mirror_images_frames() -> None:
    windows, labels = _data(("wave_right", "clap"), 4, seed=5)
    clf = MovementClassifier(
        "dbmm", random_state=0, n_augment=1, cv_folds=2, moving_pose=True, mirror="all"
    ).fit(windows, labels)
    arrays = clf.to_arrays()
    n = sum(len(w) for w in windows)
    assert len(arrays["F"]) == 2 * n
    row = np.asarray(arrays["F_row"])
    # half the frames belong to the sources, half to their mirror images (variants)
    assert int(np.asarray(arrays["is_source"])[row].sum()) == n


def test_bad_input_raises_value_error(clf: MovementClassifier) -> None:
    with pytest.raises(ValueError, match="T, 15, 3"):
        clf.member_proba([np.zeros((5, N_JOINTS, 2))], "moving_pose")
    with pytest.raises(ValueError, match="empty"):
        clf.member_proba([], "moving_pose")
    with pytest.raises(ValueError, match="member"):
        clf.member_proba([np.zeros((5, N_JOINTS, 3))], "ann")
    off = MovementClassifier("dbmm", random_state=0, n_augment=1, cv_folds=2, moving_pose=False)
    off.fit(*_data(("wave_right", "clap"), 3, seed=6))
    assert off.weights_.shape == (2,)
    with pytest.raises(ValueError, match="moving_pose=True"):
        off.member_proba([synthetic_window("wave_right", np.random.default_rng(0))], "moving_pose")
    with pytest.raises(ValueError, match="T, 15, 3"):
        clf.add_class("bad", [np.zeros((4, 3))])


def test_codebook_condenses_each_class_and_add_class_keeps_the_others() -> None:
    """``mp_codebook``: each class's frames become at most that many k-means centres
    (the raw frames stay stored for refits); teaching a class condenses only its own
    frames, the other classes' codebooks are kept as they were."""
    windows, labels = _data(("wave_right", "clap", "raise_both"), 4, seed=8)
    clf = MovementClassifier(
        "dbmm", random_state=0, n_augment=1, cv_folds=2, moving_pose=True, mp_codebook=16
    ).fit(windows, labels)
    arrays = clf.to_arrays()
    counts = np.bincount(np.asarray(arrays["moving_pose.train_class"]))
    assert counts.tolist() == [16, 16, 16]
    assert len(arrays["F"]) == sum(len(w) for w in windows)  # every frame still kept
    assert json.loads(str(arrays["params"]))["mp_codebook"] == 16
    def member() -> MovingPoseMember:
        m = clf._fitted().member("moving_pose")
        assert isinstance(m, MovingPoseMember)
        return m

    before = {c: member().train[member().train_class == i] for i, c in enumerate(clf.classes_)}
    rng = np.random.default_rng(12)
    demos = [synthetic_window("circle_right", rng) for _ in range(3)]
    later = [synthetic_window("circle_right", rng) for _ in range(6)]
    clf.add_class("circle_right", demos)
    model = member()
    for i, c in enumerate(clf.classes_):
        if c in before:
            assert np.array_equal(model.train[model.train_class == i], before[c]), c
    assert int((model.train_class == clf.classes_.index("circle_right")).sum()) == 16
    mp = clf.member_proba(later, "moving_pose")
    assert sum(clf.classes_[i] == "circle_right" for i in mp.argmax(axis=1)) >= 5
    back = MovementClassifier.from_arrays(clf.to_arrays())
    assert back.mp_codebook == 16
    assert np.array_equal(back.predict_proba(later), clf.predict_proba(later))
    assert np.array_equal(back.novelty(later), clf.novelty(later))
    with pytest.raises(ValueError, match="mp_codebook"):
        MovementClassifier(mp_codebook=-1)


def test_frame_distance_novelty_test_is_calibrated_when_on(
    train: tuple[list[np.ndarray], list[str]],
) -> None:
    clf = MovementClassifier(
        "dbmm", random_state=0, n_augment=1, cv_folds=2, moving_pose=True, mp_novelty=True
    ).fit(*train)
    t = clf.thresholds_
    assert set(t) == {"distance", "doubt", "density", "frame_distance"}
    assert 0.0 < t["frame_distance"] < np.inf
    # the other methods do not run the member: no frame-distance test for them
    assert np.isinf(clf.with_method("svm")._fitted().novelty.spread[0, 3])


def test_windows_are_scored_at_about_15_frames_per_second() -> None:
    """A 30 Hz window's Moving Pose descriptors are scored every other frame, a 15 Hz
    one (MSR Action3D) every frame."""
    from models.recognition.extract import Extractor

    frames = np.arange(20.0).reshape(10, 2)
    assert Extractor(rate_hz=30.0).score_stride == 2
    np.testing.assert_array_equal(Extractor(rate_hz=30.0).scored(frames), frames[::2])
    assert Extractor(rate_hz=15.0).score_stride == 1
    np.testing.assert_array_equal(Extractor(rate_hz=15.0).scored(frames), frames)
