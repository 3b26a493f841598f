"""MovementClassifier (SVM, NB, DBMM), unknown rejection, incremental learning,
persistence; the DBMM fusion itself."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from models.body import INDEX, N_JOINTS
from models.dbmm import dbmm, entropy, entropy_weights
from models.recognition import MovementClassifier, Recognition, is_one_armed
from tests.test_features import MOVES, synthetic_window

TRAIN_PER_MOVE = 6


def _data(moves: tuple[str, ...], n: int, seed: int) -> tuple[list[np.ndarray], list[str]]:
    rng = np.random.default_rng(seed)
    windows, labels = [], []
    for m in moves:
        for _ in range(n):
            windows.append(synthetic_window(m, rng))
            labels.append(m)
    return windows, labels


@pytest.fixture(scope="module")
def train() -> tuple[list[np.ndarray], list[str]]:
    return _data(MOVES, TRAIN_PER_MOVE, seed=1)


@pytest.fixture(scope="module")
def test_set() -> tuple[list[np.ndarray], list[str]]:
    return _data(MOVES, 3, seed=2)


@pytest.fixture(scope="module")
def clf(train: tuple[list[np.ndarray], list[str]]) -> MovementClassifier:
    return MovementClassifier("dbmm", random_state=0).fit(*train)


# --------------------------------------------------------------------------- basics


def test_recognises_distinct_movements(
    clf: MovementClassifier, test_set: tuple[list[np.ndarray], list[str]]
) -> None:
    windows, labels = test_set
    assert clf.classes_ == sorted(MOVES)
    for method in ("dbmm", "svm", "nb"):
        c = clf.with_method(method)
        proba = c.predict_proba(windows)
        assert proba.shape == (len(windows), len(MOVES))
        assert np.allclose(proba.sum(axis=1), 1.0)
        best = [c.classes_[i] for i in proba.argmax(axis=1)]
        assert np.mean(np.array(best) == np.array(labels)) >= 0.9, method


def test_classify_returns_label_best_and_confidence(
    clf: MovementClassifier, test_set: tuple[list[np.ndarray], list[str]]
) -> None:
    windows, labels = test_set
    r = clf.classify(windows[0])
    assert isinstance(r, Recognition)
    label, best, confidence, decision = r
    assert best == labels[0] and label in (best, None)
    assert 0.0 < confidence <= 1.0
    assert decision == ("known" if label is not None else "unknown")  # no decision rule
    assert clf.predict(windows[:3]) == [x.label for x in clf.predict_with_confidence(windows[:3])]


def test_deterministic_given_random_state(
    train: tuple[list[np.ndarray], list[str]], test_set: tuple[list[np.ndarray], list[str]]
) -> None:
    windows, labels = train[0][::2], train[1][::2]
    a = MovementClassifier("dbmm", random_state=5, n_augment=1, cv_folds=2).fit(windows, labels)
    b = MovementClassifier("dbmm", random_state=5, n_augment=1, cv_folds=2).fit(windows, labels)
    assert np.array_equal(a.predict_proba(test_set[0]), b.predict_proba(test_set[0]))
    assert np.array_equal(a.novelty(test_set[0]), b.novelty(test_set[0]))


def test_missing_joints_at_prediction(
    clf: MovementClassifier, test_set: tuple[list[np.ndarray], list[str]]
) -> None:
    windows, labels = test_set
    holed = []
    for i, w in enumerate(windows):
        h = w.copy()
        h[10:20, INDEX["left_hand"]] = np.nan
        h[:, INDEX["left_foot"]] = np.nan
        h[40 + i % 5] = np.nan  # a whole frame lost
        holed.append(h)
    proba = clf.predict_proba(holed)
    assert np.isfinite(proba).all()
    best = [clf.classes_[i] for i in proba.argmax(axis=1)]
    assert np.mean(np.array(best) == np.array(labels)) >= 0.9


def test_every_class_taught_from_one_window_still_fits() -> None:
    """Movements learned from one demonstration each (no built-ins): too few sources
    for held-out calibration, so none is made (default threshold), and fit works."""
    windows, labels = _data(MOVES[:2], 1, seed=3)
    clf = MovementClassifier("dbmm", random_state=0).fit(windows, labels)
    assert sorted(clf.classes_) == sorted(MOVES[:2])
    probe, truth = _data(MOVES[:2], 1, seed=4)
    assert clf.predict_proba(probe).shape == (2, 2)
    assert [clf.classes_[i] for i in clf.predict_proba(probe).argmax(axis=1)] == truth


@pytest.mark.parametrize(
    ("windows", "labels", "match"),
    [
        ([np.zeros((20, 14, 3))], ["a"], r"windows\[0\]"),
        ([np.zeros((20, 15))], ["a"], r"windows\[0\]"),
        ([], [], "windows"),
        ("not windows", ["a"], "windows"),
        ([np.zeros((20, 15, 3))] * 2, ["a"], "labels"),
    ],
)
def test_bad_training_input_raises_value_error(
    windows: object, labels: list[str], match: str
) -> None:
    with pytest.raises(ValueError, match=match):
        MovementClassifier().fit(windows, labels)  # type: ignore[arg-type]


def test_bad_prediction_input_and_parameters(clf: MovementClassifier) -> None:
    with pytest.raises(ValueError, match=r"windows\[1\]"):
        clf.predict([synthetic_window("clap", np.random.default_rng(0)), np.zeros((5, 15, 2))])
    with pytest.raises(ValueError, match="method"):
        MovementClassifier(method="knn")  # type: ignore[arg-type]
    with pytest.raises(RuntimeError, match="not fitted"):
        MovementClassifier().predict([np.zeros((5, N_JOINTS, 3))])


# --------------------------------------------------------------------------- unknown


def test_movement_never_taught_is_unknown(
    clf: MovementClassifier, test_set: tuple[list[np.ndarray], list[str]]
) -> None:
    rng = np.random.default_rng(9)
    squats = [synthetic_window("squat", rng) for _ in range(6)]
    assert sum(a is None for a in clf.predict(squats)) >= 5
    # while new recordings of the taught movements are accepted
    known = clf.predict(test_set[0])
    assert sum(a is not None for a in known) >= 0.8 * len(known)
    assert clf.thresholds_["distance"] > 0
    assert np.all(clf.novelty(squats) > clf.novelty(test_set[0]).max())


def _copy(clf: MovementClassifier) -> MovementClassifier:
    return MovementClassifier.from_arrays(clf.to_arrays())


def test_incremental_learning_makes_a_new_class_recognisable(
    clf: MovementClassifier, test_set: tuple[list[np.ndarray], list[str]]
) -> None:
    clf = _copy(clf)
    rng = np.random.default_rng(11)
    demos = [synthetic_window("circle_right", rng) for _ in range(3)]
    later = [synthetic_window("circle_right", rng) for _ in range(6)]
    assert "circle_right" not in clf.predict(later)
    clf.add_class("circle_right", demos)
    assert "circle_right" in clf.classes_
    assert clf.predict_proba(later).shape[1] == len(MOVES) + 1
    got = clf.predict(later)
    assert sum(g == "circle_right" for g in got) >= 5
    # the old movements are still recognised
    windows, labels = test_set
    best = [r.best for r in clf.predict_with_confidence(windows)]
    assert np.mean(np.array(best) == np.array(labels)) >= 0.9
    # and it can be forgotten again
    clf.remove_class("circle_right")
    assert "circle_right" not in clf.classes_
    assert "circle_right" not in clf.predict(later)
    with pytest.raises(ValueError, match="not a known class"):
        clf.remove_class("circle_right")


def test_incremental_equals_refit_for_untouched_svms(clf: MovementClassifier) -> None:
    """A one-vs-rest SVM is reused only when the new windows lie beyond its margin,
    where they add no loss: its decision values stay those of the old model."""
    clf = _copy(clf).with_method("svm")
    before = clf.to_arrays()
    demos = [synthetic_window("circle_right", np.random.default_rng(4)) for _ in range(3)]
    clf.add_class("circle_right", demos)
    after = clf.to_arrays()
    old = dict(zip(list(before["classes"]), before["svm.coef"], strict=True))
    new = dict(zip(list(after["classes"]), after["svm.coef"], strict=True))
    reused = [c for c in old if np.array_equal(old[c], new[c])]
    retrained = [c for c in old if not np.array_equal(old[c], new[c])]
    assert set(reused) | set(retrained) == set(old)
    n_new = sum(1 for lab in clf._training.label if lab == "circle_right")
    mean = np.asarray(before["space.mean"], dtype=np.float64)
    inv = np.asarray(before["space.inv"], dtype=np.float64)
    Xs = (clf._training.X[-n_new:] - mean) * inv
    for c in reused:
        i = list(before["classes"]).index(c)
        dec = Xs @ before["svm.coef"][i] + before["svm.intercept"][i]
        assert (dec <= -1.0 + 1e-6).all()


def test_incremental_new_class_svm_matches_training_on_all_windows(
    clf: MovementClassifier, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The working set behind add_class's SVMs gives the solution of training on every
    window (up to the solver's tolerance)."""
    from models.recognition import svm

    demos = [synthetic_window("circle_right", np.random.default_rng(4)) for _ in range(3)]
    fast = _copy(clf).add_class("circle_right", demos)
    slow = _copy(clf)
    # no working set: every retrained SVM sees all windows
    monkeypatch.setattr(svm, "WORKING_SET_ROUNDS", 0)
    slow.add_class("circle_right", demos)
    a = np.asarray(fast.to_arrays()["svm.coef"], dtype=np.float64)
    b = np.asarray(slow.to_arrays()["svm.coef"], dtype=np.float64)
    assert np.abs(a - b).max() <= 0.05 * np.abs(b).max()
    rng = np.random.default_rng(12)
    later = [synthetic_window("circle_right", rng) for _ in range(4)]
    assert [r.best for r in fast.predict_with_confidence(later)] == [
        r.best for r in slow.predict_with_confidence(later)
    ]


def test_a_class_taught_from_few_demos_gets_a_typical_distance_scale(
    clf: MovementClassifier,
) -> None:
    """Three demonstrations only tell how alike one person's repetitions are: the new
    class's distance scale is at least the typical scale of the well-sampled classes."""
    clf = _copy(clf)
    rng = np.random.default_rng(13)
    clf.add_class("circle_right", [synthetic_window("circle_right", rng) for _ in range(3)])
    scale = np.asarray(clf.to_arrays()["nearest.class_scale"], dtype=np.float64)
    new = clf.classes_.index("circle_right")
    others = np.delete(scale, new)
    assert scale[new] >= np.median(others) - 1e-12


def test_lda_directions_match_sklearn() -> None:
    from sklearn.discriminant_analysis import LinearDiscriminantAnalysis

    from models.recognition.linalg import lda_scalings

    rng = np.random.default_rng(0)
    y = rng.integers(0, 4, 300)
    Z = rng.normal(size=(300, 12)) + np.eye(4, 12)[y] * 2.0
    ours = lda_scalings(Z, y.astype(np.int64), 4)[:, :3]
    ref = LinearDiscriminantAnalysis(solver="eigen", shrinkage="auto").fit(Z, y).scalings_[:, :3]
    assert np.allclose(np.abs(ours), np.abs(ref), atol=1e-8)


def test_known_recall_sets_the_operating_point(
    train: tuple[list[np.ndarray], list[str]], test_set: tuple[list[np.ndarray], list[str]]
) -> None:
    """The unknown rule's threshold is a quantile of held-out novelty of known movements:
    asking for more known recall never rejects more known windows, and its thresholds
    are all looser."""
    windows, labels = train
    strict = MovementClassifier("dbmm", random_state=0, n_augment=1, known_recall=0.7)
    loose = MovementClassifier("dbmm", random_state=0, n_augment=1, known_recall=0.99)
    strict.fit(windows, labels)
    loose.fit(windows, labels)
    for name, value in strict.thresholds_.items():
        assert loose.thresholds_[name] >= value, name
    assert set(strict.thresholds_) == {"distance", "doubt", "density"}
    nov_strict, nov_loose = strict.novelty(test_set[0]), loose.novelty(test_set[0])
    assert (nov_loose > 1.0).sum() <= (nov_strict > 1.0).sum()
    with pytest.raises(ValueError, match="nb_pooling"):
        MovementClassifier(nb_pooling=1.5)


def test_mirror_one_armed_learns_both_sides() -> None:
    rng = np.random.default_rng(21)
    right = [synthetic_window("wave_right", rng) for _ in range(4)]
    assert all(is_one_armed(w) for w in right)
    assert not is_one_armed(synthetic_window("t_pose", rng))
    from models.augment import mirror_window

    left = [mirror_window(synthetic_window("wave_right", rng)) for _ in range(4)]
    windows, labels = _data(("raise_both", "t_pose", "clap"), 4, seed=3)
    plain = MovementClassifier("svm", random_state=0, mirror="none", n_augment=1, cv_folds=2).fit(
        windows + right, labels + ["wave"] * 4
    )
    mirrored = MovementClassifier(
        "svm", random_state=0, mirror="one_armed", n_augment=1, cv_folds=2
    ).fit(windows + right, labels + ["wave"] * 4)
    assert sum(r.best == "wave" for r in mirrored.predict_with_confidence(left)) >= 3
    assert mirrored.training_size()["wave"] == 2 * plain.training_size()["wave"]


# --------------------------------------------------------------------------- persistence


def test_arrays_round_trip_without_pickle(
    clf: MovementClassifier, test_set: tuple[list[np.ndarray], list[str]], tmp_path: Path
) -> None:
    arrays = clf.to_arrays()
    assert all(a.dtype != object for a in arrays.values())
    path = tmp_path / "clf.npz"
    clf.save(path)
    back = MovementClassifier.load(path)
    windows = test_set[0]
    assert back.classes_ == clf.classes_
    assert np.array_equal(back.predict_proba(windows), clf.predict_proba(windows))
    assert back.predict(windows) == clf.predict(windows)
    # the restored classifier keeps learning
    back.add_class("squat", [synthetic_window("squat", np.random.default_rng(2)) for _ in range(3)])
    assert "squat" in back.classes_
    with pytest.raises(ValueError, match="missing"):
        MovementClassifier.from_arrays({k: v for k, v in arrays.items() if k != "X"})
    with pytest.raises(ValueError, match="features_version"):
        MovementClassifier.from_arrays({**arrays, "features_version": np.array([0])})


def test_feature_views_blind_each_member_outside_its_blocks(
    train: tuple[list[np.ndarray], list[str]], test_set: tuple[list[np.ndarray], list[str]]
) -> None:
    from models.features import feature_blocks

    blocks = feature_blocks()
    clf = MovementClassifier(
        "dbmm", random_state=0, svm_view=["pose_mean", "covariance"], nb_view=["hod", "speed"]
    ).fit(*train)
    assert clf.nb_view == ("speed", "hod")  # in the vector's order
    arrays = clf.to_arrays()
    coef = np.asarray(arrays["svm.coef"])
    nb_proj = np.asarray(arrays["nb.proj"])
    for name, sl in blocks.items():
        assert (coef[:, sl] != 0).any() == (name in ("pose_mean", "covariance")), name
        assert (nb_proj[sl] != 0).any() == (name in ("speed", "hod")), name
    windows, labels = test_set
    back = MovementClassifier.from_arrays(arrays)
    assert back.nb_view == clf.nb_view and back.svm_view == clf.svm_view
    assert np.array_equal(back.predict_proba(windows), clf.predict_proba(windows))
    best = [clf.classes_[i] for i in clf.predict_proba(windows).argmax(axis=1)]
    assert np.mean(np.array(best) == np.array(labels)) >= 0.9
    back.add_class("squat", [synthetic_window("squat", np.random.default_rng(2)) for _ in range(3)])
    grown = back.to_arrays()
    assert (np.asarray(grown["nb.proj"])[blocks["pose_mean"]] == 0).all()
    assert (np.asarray(grown["svm.coef"])[:, blocks["hod"]] == 0).all()
    for bad in (["nope"], [], "hod"):
        with pytest.raises(ValueError, match="nb_view"):
            MovementClassifier(nb_view=bad)


def test_rename_class_keeps_predictions(
    clf: MovementClassifier, test_set: tuple[list[np.ndarray], list[str]]
) -> None:
    clf = _copy(clf)
    windows = test_set[0]
    before = clf.predict(windows)
    clf.rename_class("clap", "zz_applause")
    assert "zz_applause" in clf.classes_ and "clap" not in clf.classes_
    after = clf.predict(windows)
    assert after == ["zz_applause" if b == "clap" else b for b in before]


# --------------------------------------------------------------------------- DBMM


def test_entropy_weights_follow_the_published_formula() -> None:
    h = np.array([0.2, 0.6])
    w = entropy_weights(h)
    assert np.allclose(w, [0.6 / 0.8, 0.2 / 0.8])  # N = 2: w_1 = H_2 / (H_1 + H_2)
    w3 = entropy_weights(np.array([0.1, 0.5, 1.0]))
    assert np.isclose(w3.sum(), 1.0) and w3[0] > w3[1] > w3[2]
    assert np.allclose(entropy_weights(np.array([0.0, 0.0])), [0.5, 0.5])


def test_dbmm_recursion_accumulates_evidence_and_stays_switchable() -> None:
    k = 3
    confident = np.array([0.7, 0.2, 0.1])
    unsure = np.array([0.4, 0.35, 0.25])
    steps = np.stack([np.stack([confident, unsure])] * 4)  # (S=4, N=2, K)
    res = dbmm(steps, np.array([0.5, 0.5]), smoothing=0.1)
    assert res.trace.shape == (4, k)
    assert np.all(np.diff(res.trace[:, 0]) > 0)  # evidence accumulates
    assert res.weights[-1, 0] > res.weights[-1, 1]  # the confident classifier gains weight
    # with smoothing, a change of movement can still win after a few steps
    other = np.array([0.1, 0.8, 0.1])
    switch = np.concatenate([steps, np.stack([np.stack([other, other])] * 4)])
    assert np.argmax(dbmm(switch, np.array([0.5, 0.5]), smoothing=0.1).posterior) == 1
    assert entropy(np.array([1.0, 0.0])) < entropy(np.array([0.5, 0.5]))
    with pytest.raises(ValueError, match="step_probs"):
        dbmm(np.ones((2, 3)), np.array([0.5, 0.5]))


# --------------------------------------------------------------------------- real data


def test_real_children_unknown_full_body_motions_are_rejected(shared_data: Path) -> None:
    """Trained on six arm movements of the Kinder-Gator adults, asked about the
    children: most of their jumps, kicks, lunges and toe touches (never taught) are
    answered unknown, most of their arm movements are accepted."""
    from models.datasets import list_kinder_gator, read_kinder_gator

    known = {
        "Wave-your-hand": "wave",
        "Wave-your-other-hand": "wave",
        "Fly-like-an-airplane": "airplane",
        "Make-the-letter-Y": "letter_y",
        "Put-your-hands-on-your-hips-and-twist": "hips_twist",
        "Swim": "swim",
    }
    unknown = ("Jump", "Kick-a-ball", "Do-a-forward-lunge", "Touch-your-toes")
    train_w, train_y, train_g, kids_known, kids_unknown = [], [], [], [], []
    for e in list_kinder_gator(shared_data / "kinder-gator"):
        if e.motion in known:
            frames = read_kinder_gator(e.path).frames
            if e.group == "adult":
                train_w.append(frames)
                train_y.append(known[e.motion])
                train_g.append(e.participant)
            else:
                kids_known.append(frames)
        elif e.motion in unknown and e.group == "child":
            kids_unknown.append(read_kinder_gator(e.path).frames)
    clf = MovementClassifier("dbmm", random_state=0, mirror="all", n_augment=1)
    clf.fit(train_w, train_y, groups=train_g)
    rejected_unknown = np.mean([p is None for p in clf.predict(kids_unknown)])
    rejected_known = np.mean([p is None for p in clf.predict(kids_known)])
    assert rejected_unknown >= 0.5
    assert rejected_unknown > rejected_known + 0.3
