"""What a window's answer is made of: background classes, the decision rule, dropping a
background class a taught movement looks like, and one user's own examples."""

from __future__ import annotations

import numpy as np
import pytest

from models.human import Body, perform
from models.recognition import MovementClassifier
from models.recognition.answer import DECISION_FEATURES, background_label, is_background
from models.recognition.decision import DecisionRule

MOVES = ("goodbye", "raise_arms", "hands_on_hips")
OTHERS = ("kick", "point", "punch")


def _perf(movement: str, seed: int, height: float = 1.4) -> np.ndarray:
    g = np.random.default_rng(seed)
    _, frames = perform(
        movement,
        Body.random(g, (height - 0.15, height + 0.15)),
        duration_s=float(g.uniform(3.5, 5.0)),
        speed=float(g.uniform(0.8, 1.2)),
        rng=g,
    )
    return frames


def _set(moves: tuple[str, ...], n: int, seed: int, background: bool = False) -> tuple[
    list[np.ndarray], list[str]
]:
    windows, labels = [], []
    for i, m in enumerate(moves):
        for k in range(n):
            windows.append(_perf(m, seed + 100 * i + k))
            labels.append(background_label(m) if background else m)
    return windows, labels


@pytest.fixture(scope="module")
def clf() -> MovementClassifier:
    w, lab = _set(MOVES, 6, 0)
    wb, lb = _set(OTHERS, 5, 1000, background=True)
    return MovementClassifier("dbmm", random_state=0).fit(w + wb, lab + lb)


def test_background_classes_are_never_answered(clf: MovementClassifier) -> None:
    assert clf.movements_ == sorted(MOVES)
    assert set(clf.classes_) == set(MOVES) | {background_label(m) for m in OTHERS}
    windows, _ = _set(OTHERS, 3, 5000)
    answers = clf.predict_with_confidence(windows)
    assert all(r.best in MOVES for r in answers)  # the best *movement*, even for a kick
    assert all(r.label is None for r in answers)
    # and they look like the background: most of their posterior goes there
    assert float(np.mean(clf.background_proba(windows))) > 0.5
    mine, _ = _set(MOVES, 3, 6000)
    assert float(np.mean(clf.background_proba(mine))) < 0.3
    assert [r.label for r in clf.predict_with_confidence(mine)].count(None) <= 3


def test_decision_features_and_a_rule_that_asks(clf: MovementClassifier) -> None:
    windows, _ = _set(MOVES, 2, 7000)
    others, _ = _set(OTHERS, 2, 8000)
    F = clf.decision_features(windows + others)
    names = list(clf.decision_feature_names)
    k = len(clf.classes_)
    assert names == [*DECISION_FEATURES, *(f"post:{c}" for c in clf.classes_),
                     *(f"mp:{c}" for c in clf.classes_)]  # fmt: skip
    assert F.shape == (len(windows) + len(others), len(DECISION_FEATURES) + 2 * k)
    assert np.isfinite(F).all()
    # the Moving Pose member's own view of the best movement
    mp = clf.member_proba(windows, "moving_pose")
    best = [clf.classes_.index(r.best) for r in clf.predict_with_confidence(windows)]
    for f, q, c in zip(F[: len(windows)], mp, best, strict=True):
        p = min(max(float(q[c]), 1e-6), 1 - 1e-6)
        assert f[names.index("mp_best")] == pytest.approx(np.log(p / (1 - p)), abs=1e-6)
        assert f[names.index("mp_agrees")] == float(int(np.argmax(q)) == c)
    # the class features: where the posterior goes, under the mixture and the member
    post = np.clip(clf.predict_proba(windows), 1e-6, 1 - 1e-6)
    q = np.clip(mp, 1e-6, 1 - 1e-6)
    d = len(DECISION_FEATURES)
    assert np.allclose(F[: len(windows), d : d + k], np.log(post / (1 - post)), atol=1e-6)
    assert np.allclose(F[: len(windows), d + k :], np.log(q / (1 - q)), atol=1e-6)
    # a rule that asks about everything that is not sure: thresholds at the extremes
    rule = DecisionRule(
        DECISION_FEATURES,
        np.zeros(len(DECISION_FEATURES)),
        np.ones(len(DECISION_FEATURES)),
        np.zeros(len(DECISION_FEATURES)),
        0.0,  # P(right) = 0.5 for every window
        np.zeros(len(DECISION_FEATURES)),
        0.0,
        known_at=0.9,
        ask_at=0.4,
    )
    clf.decision_rule = rule
    try:
        answers = clf.predict_with_confidence(windows)
        assert {r.decision for r in answers} == {"ask"}
        assert all(r.label is None and abs(r.confidence - 0.5) < 1e-9 for r in answers)
        again = MovementClassifier.from_arrays(clf.to_arrays())
        assert again.decision_rule is not None
        assert {r.decision for r in again.predict_with_confidence(windows)} == {"ask"}
        # a rule calibrated for some movements only: the others (e.g. taught since,
        # from a few demonstrations) get the classifier's own known / unknown answer
        clf.decision_rule_movements = frozenset({"raise_arms"})
        answers = clf.predict_with_confidence(windows)
        for r in answers:
            assert r.decision == ("ask" if r.best == "raise_arms" else r.decision)
            if r.best != "raise_arms":
                assert r.decision in ("known", "unknown")
        assert {r.best for r in answers} - {"raise_arms"}, "some windows of other movements"
        clf.rename_class("raise_arms", "arms_up")
        assert clf.decision_rule_movements == frozenset({"arms_up"})
        again = MovementClassifier.from_arrays(clf.to_arrays())
        assert again.decision_rule_movements == frozenset({"arms_up"})
        clf.rename_class("arms_up", "raise_arms")
    finally:
        clf.decision_rule = None
        clf.decision_rule_movements = None


def _rule_on_posterior_of(movement: str) -> DecisionRule:
    """A rule whose P(right) is the posterior of ``movement`` (its class feature alone)."""
    names = (*DECISION_FEATURES, f"post:{movement}")
    d = len(names)
    coef = np.zeros(d)
    coef[-1] = 1.0
    return DecisionRule(
        names, np.zeros(d), np.ones(d), coef, 0.0, coef, 0.0, known_at=0.5, ask_at=0.2
    )


def test_a_rule_on_a_class_posterior_follows_renames_and_removals(
    clf: MovementClassifier,
) -> None:
    windows, _ = _set(("goodbye",), 3, 7500)
    mine = MovementClassifier.from_arrays(clf.to_arrays())
    mine.decision_rule = _rule_on_posterior_of("goodbye")
    post = mine.predict_proba(windows)[:, mine.classes_.index("goodbye")]
    before = mine.predict_with_confidence(windows)
    for r, p in zip(before, post, strict=True):
        assert r.confidence == pytest.approx(float(p), abs=1e-5)
    assert any(r.decision == "known" for r in before)
    mine.rename_class("goodbye", "wave")
    assert mine.decision_rule is not None
    assert mine.decision_rule.names[-1] == "post:wave"
    after = mine.predict_with_confidence(windows)
    assert [r.decision for r in after] == [r.decision for r in before]
    assert [r.confidence for r in after] == pytest.approx([r.confidence for r in before])
    # saved and loaded with the renamed class
    again = MovementClassifier.from_arrays(mine.to_arrays())
    assert again.decision_rule is not None and again.decision_rule.names[-1] == "post:wave"
    # the class gone: its posterior reads as 0, nothing is answered from it
    again.remove_class("wave")
    answers = again.predict_with_confidence(windows)
    assert {r.decision for r in answers} == {"unknown"}
    assert all(r.label is None for r in answers)


def test_teaching_a_movement_the_background_holds_drops_that_background() -> None:
    w, lab = _set(MOVES, 5, 100)
    wb, lb = _set(OTHERS, 5, 1100, background=True)
    clf = MovementClassifier("dbmm", random_state=0).fit(w + wb, lab + lb)
    demos = [_perf("punch", 9000 + k) for k in range(3)]
    clf.add_class("boxing", demos)
    assert clf.dropped_background_ == [background_label("punch")]
    assert background_label("punch") not in clf.classes_
    assert background_label("kick") in clf.classes_  # the others stay
    later = [_perf("punch", 9100 + k) for k in range(3)]
    assert [r.best for r in clf.predict_with_confidence(later)].count("boxing") >= 2
    # a rule calibrated on the other movements that rejects everything: the taught
    # movement is still answered (known by the classifier's own rule, or asked about
    # when it leads the movements), the others are not
    d = len(DECISION_FEATURES)
    z = np.zeros(d)
    clf.decision_rule = DecisionRule(
        DECISION_FEATURES, z, np.ones(d), z, -10.0, z, -10.0, known_at=0.9, ask_at=0.5
    )
    clf.decision_rule_movements = frozenset(MOVES)
    answers = clf.predict_with_confidence(later)
    assert all(r.decision in ("known", "ask") for r in answers if r.best == "boxing")
    assert any(r.best == "boxing" for r in answers)
    mine, _ = _set(MOVES, 1, 9300)
    assert {r.decision for r in clf.predict_with_confidence(mine)} == {"unknown"}
    clf.decision_rule, clf.decision_rule_movements = None, None
    # a movement unlike any background class drops none
    clf.add_class("arms_out", [_perf("airplane", 9200 + k) for k in range(3)])
    assert clf.dropped_background_ == []


def test_own_examples_adapt_only_their_user(clf: MovementClassifier) -> None:
    window = _perf("goodbye", 12345, height=1.1)
    before = clf.decision_features([window], user="ana")
    clf.adapt("goodbye", window, user="ana")
    try:
        assert clf.personal_size("ana") == {"goodbye": 1}
        after = clf.decision_features([window], user="ana")
        # the very window is now a training example for ana: no distance to it
        i = DECISION_FEATURES.index("distance")
        assert after[0, i] < before[0, i]
        # another child is not affected
        assert np.array_equal(clf.decision_features([window], user="rui"), before)
        with pytest.raises(ValueError, match="not a known movement"):
            clf.adapt("~kick", window, user="ana")
        with pytest.raises(ValueError, match="user"):
            clf.adapt("goodbye", window, user="")
    finally:
        clf.forget_user("ana")
    assert np.array_equal(clf.decision_features([window], user="ana"), before)


def test_is_background() -> None:
    assert is_background("~kick") and not is_background("kick")


def test_a_saved_rule_of_other_decision_features_is_dropped_on_load(
    clf: MovementClassifier,
) -> None:
    old = ("p_best", "p_background")
    clf.decision_rule = DecisionRule(
        old, np.zeros(2), np.ones(2), np.zeros(2), 0.0, np.zeros(2), 0.0, known_at=0.9, ask_at=0.4
    )
    try:
        again = MovementClassifier.from_arrays(clf.to_arrays())
    finally:
        clf.decision_rule = None
    assert again.decision_rule is None
