"""The movement library: body arrays, reproduction motions, learning through the store."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from adapters.base import ConfigError
from app.config import AppConfig, config_from_dict
from app.library import (
    BODY_COLUMNS,
    MovementLibrary,
    at_rate,
    body_frames,
    build_builtin,
    motion_from_signature,
    torso_relative,
)
from app.store import Store
from fsm.interfaces import Demo
from models.body import INDEX
from models.human import Body, perform
from models.nao import JOINTS


def test_body_columns_do_not_depend_on_position_or_size() -> None:
    _, child = perform(
        "raise_arms", Body.from_height(1.1), duration_s=3.0, style=1, rng=1, jitter_m=0.0
    )
    moved = child + np.array([0.4, 0.1, 0.7])
    a, b = torso_relative(child), torso_relative(moved)
    np.testing.assert_allclose(a, b, atol=1e-9)
    scaled = torso_relative(child * 1.6)
    np.testing.assert_allclose(a, scaled, atol=1e-9)
    assert a.shape == (len(child), len(BODY_COLUMNS))


def test_missing_joints_are_interpolated_not_left_nan() -> None:
    _, frames = perform("goodbye", Body.from_height(1.3), duration_s=2.0, rng=3)
    frames = frames.copy()
    frames[10:20, INDEX["right_hand"]] = np.nan
    cols = torso_relative(frames)
    assert np.isfinite(cols).all()
    with pytest.raises(ValueError, match="shape"):
        torso_relative(frames[:, :10])


def test_windows_from_a_slower_camera_are_resampled() -> None:
    frames = np.random.default_rng(0).normal(size=(16, 15, 3))
    fifteen = at_rate(frames, np.arange(16) / 15.0, 30.0)
    assert fifteen.shape == (31, 15, 3)
    np.testing.assert_allclose(fifteen[::2], frames)  # the original samples survive
    thirty = np.arange(16) / 30.0
    assert at_rate(frames, thirty, 30.0) is frames


@pytest.fixture
def builtin_store(tmp_path: Path) -> Store:
    store = Store(tmp_path / "n.db")
    store.setup()
    build_builtin(store)
    return store


def test_builtin_movements_reproduce_within_the_robot_limits(builtin_store: Store) -> None:
    for name in builtin_store.names():
        stored = builtin_store.get(name)
        assert stored is not None and stored.source == "builtin" and len(stored.demos) == 6
        motion = motion_from_signature(stored, mirror=True)
        assert motion.times[0] > 0
        assert np.all(np.diff(motion.times) > 0)
        assert {"LShoulderPitch", "RShoulderPitch", "RElbowRoll"} <= set(motion.names)
        angles = np.asarray(motion.angles)
        for j, joint in enumerate(motion.names):
            assert JOINTS[joint].lower - 1e-9 <= angles[:, j].min()
            assert angles[:, j].max() <= JOINTS[joint].upper + 1e-9


def test_the_builtin_goodbye_waves_back_with_one_arm_raised(builtin_store: Store) -> None:
    stored = builtin_store.get("goodbye")
    assert stored is not None
    mirrored = motion_from_signature(stored, mirror=True)
    names = list(mirrored.names)
    a = np.asarray(mirrored.angles)
    # the user's right hand waves; face to face the robot answers with its left arm
    lsp, rsp = a[:, names.index("LShoulderPitch")], a[:, names.index("RShoulderPitch")]
    # the left arm rises to shoulder height or above (the forearm wave of a "hi" or the
    # whole arm overhead, whichever style the demonstrations drew), the right stays low
    assert lsp.min() < 0.2  # up at shoulder height or above
    assert rsp.min() > 1.0  # down
    frames = body_frames(np.asarray(stored.signature["trajectory"]))
    hand_x = frames[:, INDEX["right_hand"], 0]
    mid = hand_x[len(hand_x) // 4 : 3 * len(hand_x) // 4]
    crossings = np.sum(np.diff(np.sign(mid - mid.mean())) != 0)
    assert crossings >= 6  # still waving after generalisation (several cycles)


def test_learning_stores_and_makes_the_movement_known(tmp_path: Path) -> None:
    cfg = config_from_dict(
        {
            "store": {"path": str(tmp_path / "n.db")},
            "library": {"builtin": False, "cache": str(tmp_path / "cache")},
        }
    )
    with Store(tmp_path / "n.db") as store:
        lib = MovementLibrary(cfg, store)
        lib.setup()
        assert lib.names() == []
        demos = []
        for rep in range(3):
            times, frames = perform(
                "clapping", Body.from_height(1.2), duration_s=3.0, style=2, rng=rep
            )
            demos.append(Demo("body", times, frames))
        name = lib.learn(demos, None)
        assert name == "movement_1"
        assert lib.names() == ["movement_1"]
        stored = store.get("movement_1")
        assert stored is not None and stored.source == "kinect" and len(stored.demos) == 3
        assert lib.rename("movement_1", "Big Clap") == "big_clap"
        assert lib.names() == ["big_clap"] and store.get("movement_1") is None
        motion = lib.motion("big_clap")
        assert motion is not None and len(motion.times) == stored.frames
        info = lib.info("big_clap")
        assert info is not None and info.demos == 3 and len(info.columns) == 45
        times, frames = perform("clapping", Body.from_height(1.4), duration_s=4.0, rng=9)
        assert lib.classify(frames, times).best == "big_clap"


def test_learn_returns_once_stored_and_classify_waits_for_the_classifier(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The movement is stored and reproducible when learn() returns; the classifier's
    refit goes on behind it, and a question asked meanwhile waits for it."""
    import threading

    from models.recognition import MovementClassifier

    cfg = config_from_dict(
        {
            "store": {"path": str(tmp_path / "n.db")},
            "library": {"builtin": False, "cache": str(tmp_path / "cache")},
        }
    )
    gate = threading.Event()
    real_add = MovementClassifier.add_class

    def slow_add(self: MovementClassifier, name: str, windows: object) -> MovementClassifier:
        assert gate.wait(60.0)
        return real_add(self, name, windows)  # type: ignore[arg-type]

    monkeypatch.setattr(MovementClassifier, "add_class", slow_add)
    with Store(tmp_path / "n.db") as store:
        lib = MovementLibrary(cfg, store)
        lib.setup()
        for movement, name in (("clapping", "clap"), ("raise_arms", "arms_up")):
            demos = [
                Demo("body", *perform(movement, Body.from_height(1.2), duration_s=3.0,
                                      style=2, rng=rep))
                for rep in range(3)
            ]
            gate.clear()
            assert lib.learn(demos, name) == name
            assert store.get(name) is not None and lib.motion(name) is not None
            assert lib.updating and not lib.wait_updated(timeout=0.05)
            gate.set()
            assert lib.wait_updated(timeout=60.0)
        # renamed while the classifier is still learning it: neither call waits for that
        gate.clear()
        demos = [
            Demo("body", *perform("goodbye", Body.from_height(1.3), duration_s=3.0,
                                  style=4, rng=rep))
            for rep in range(3)
        ]
        assert lib.learn(demos, None) == "movement_1"
        assert lib.rename("movement_1", "wave") == "wave" and lib.updating
        gate.set()
        times, frames = perform("raise_arms", Body.from_height(1.4), duration_s=4.0, rng=9)
        assert lib.classify(frames, times).best == "arms_up"  # waited for both changes
        assert lib.wait_updated(timeout=0.0)  # nothing left to wait for
        assert sorted(lib._classifier.classes_) == ["arms_up", "clap", "wave"]


def test_teaching_a_name_again_replaces_it_in_the_classifier_too(tmp_path: Path) -> None:
    """The store replaces a movement taught again under its name; the running classifier
    must forget the old demonstrations as well (as a restart, trained from the store,
    would)."""
    cfg = config_from_dict(
        {
            "store": {"path": str(tmp_path / "n.db")},
            "library": {"builtin": False, "cache": str(tmp_path / "cache")},
        }
    )

    def demos(movement: str, n: int) -> list[Demo]:
        return [
            Demo("body", *perform(movement, Body.from_height(1.2), duration_s=3.0,
                                  style=2, rng=rep))
            for rep in range(n)
        ]

    with Store(tmp_path / "n.db") as store:
        lib = MovementLibrary(cfg, store)
        lib.setup()
        lib.learn(demos("clapping", 3), "mine")
        lib.learn(demos("goodbye", 3), "other")
        assert lib.wait_updated(60.0)
        before = lib._classifier.training_size()["mine"]
        lib.learn(demos("raise_arms", 2), "mine")  # taught again, with two demos
        assert lib.wait_updated(60.0)
        stored = store.get("mine")
        assert stored is not None and len(stored.demos) == 2
        assert lib._classifier.training_size()["mine"] < before
        times, frames = perform("raise_arms", Body.from_height(1.4), duration_s=4.0, rng=9)
        assert lib.classify(frames, times).best == "mine"
        times, frames = perform("clapping", Body.from_height(1.4), duration_s=4.0, rng=9)
        assert lib.classify(frames, times).best != "mine"


def test_joint_space_movements_replay_their_own_columns(tmp_path: Path) -> None:
    cfg = config_from_dict(
        {
            "store": {"path": str(tmp_path / "n.db")},
            "library": {"builtin": False, "cache": str(tmp_path / "cache")},
        }
    )
    columns = (
        "LShoulderPitch",
        "LShoulderRoll",
        "LElbowYaw",
        "LElbowRoll",
        "LWristYaw",
        "RShoulderPitch",
        "RShoulderRoll",
        "RElbowYaw",
        "RElbowRoll",
        "RWristYaw",
        "LHand",
        "RHand",
    )
    t = np.arange(30) / 10.0
    demos = []
    for rep in range(2):
        values = np.tile(
            np.array([1.4, 0.3, -1.4, -1.0, 0.0, 1.4, -0.3, 1.4, 1.0, 0.0, 0.3, 0.3]), (30, 1)
        )
        values[:, 5] = 1.4 - 1.2 * np.sin(np.pi * t / 3.0) + 0.01 * rep
        demos.append(Demo("joint", t, values, columns))
    with Store(tmp_path / "n.db") as store:
        lib = MovementLibrary(cfg, store)
        lib.setup()
        name = lib.learn(demos, "reach")
        stored = store.get(name)
        assert stored is not None and stored.space == "joint" and stored.source == "kinesthetic"
        motion = lib.motion(name)
        assert motion is not None and motion.names == columns
        rsp = np.asarray(motion.angles)[:, columns.index("RShoulderPitch")]
        assert rsp.min() < 0.4  # the arm rose as it was moved
        assert lib.names() == ["reach"]


def test_recognition_settings_choose_the_classifier_and_key_its_cache(tmp_path: Path) -> None:
    """``recognition.moving_pose`` / ``mp_codebook`` reach the classifier, and a cached
    classifier built with other settings is not reused."""
    from app.recognition import classifier_from_settings
    from models.recognition import MovementClassifier

    def cfg(**recognition: object) -> AppConfig:
        return config_from_dict(
            {
                "store": {"path": str(tmp_path / "n.db")},
                "library": {"builtin": False, "cache": str(tmp_path / "cache")},
                "recognition": recognition,
            }
        )

    def new_classifier(c: AppConfig) -> MovementClassifier:
        return classifier_from_settings(c.recognition)

    default = new_classifier(cfg())
    assert default.moving_pose and default.mp_codebook == 32
    off = new_classifier(cfg(moving_pose=False))
    assert not off.moving_pose
    assert new_classifier(cfg(mp_codebook=0)).mp_codebook == 0
    with Store(tmp_path / "n.db") as store:
        keys = {
            MovementLibrary(c, store).base_key()
            for c in (cfg(), cfg(moving_pose=False), cfg(mp_codebook=64))
        }
    assert len(keys) == 3
    with pytest.raises(ConfigError, match="mp_codebook"):
        cfg(mp_codebook=-1)


# --------------------------------------------------------------------------- start-up


def _tiny_training(monkeypatch: pytest.MonkeyPatch) -> list[int]:
    """Make the base classifier's training set tiny (a few seconds to fit); count fits."""
    from app import library
    from models.human import synthetic_dataset
    from models.recognition.answer import BACKGROUND_PREFIX

    calls: list[int] = []

    def tiny(movements: list[str], seed: int = 0) -> tuple[list[np.ndarray], list[str]]:
        calls.append(1)
        w, lab = synthetic_dataset(movements, 3, rng=seed)
        bw, bl = synthetic_dataset(["kick", "point"], 2, rng=seed + 1,
                                   label=BACKGROUND_PREFIX + "{}")
        return w + bw, lab + bl

    monkeypatch.setattr(library, "training_windows", tiny)
    return calls


def _demos(movement: str, style: int) -> list[Demo]:
    return [
        Demo("body", *perform(movement, Body.from_height(1.3), duration_s=3.0, style=style,
                              rng=rep))
        for rep in range(3)
    ]


def test_a_start_after_learning_reuses_the_classifier(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The base classifier is trained once; a movement learned since is added to it and
    the result kept, so the next start trains nothing and adds nothing (issue 17)."""
    from app import library
    from models.recognition import MovementClassifier

    calls = _tiny_training(monkeypatch)
    cfg = config_from_dict({"store": {"path": str(tmp_path / "n.db")},
                            "library": {"cache": str(tmp_path / "cache")}})
    with Store(tmp_path / "n.db") as store:
        first = MovementLibrary(cfg, store)
        first.setup()
        assert len(calls) == 1
        first.learn(_demos("punch", 4), "boxing")
        assert first.wait_updated(120)
        assert "boxing" in first.names()
    added: list[str] = []
    real_add = MovementClassifier.add_class

    def counting_add(self: MovementClassifier, name: str, *a: object, **k: object) -> object:
        added.append(name)
        return real_add(self, name, *a, **k)  # type: ignore[arg-type]

    monkeypatch.setattr(MovementClassifier, "add_class", counting_add)
    with Store(tmp_path / "n.db") as store:
        again = MovementLibrary(cfg, store)
        again.setup()
        assert len(calls) == 1 and added == []  # nothing trained, nothing added
        times, frames = perform("punch", Body.from_height(1.25), duration_s=3.0, style=4, rng=9)
        assert again.classify(frames, times).best == "boxing"
        # the store changed while the daemon was away: start from the base, add the rest
        store.delete("boxing")
        store_names = store.names()
    with Store(tmp_path / "n.db") as store:
        third = MovementLibrary(cfg, store)
        third.setup()
        assert len(calls) == 1 and added == []
        assert third.names() == store_names and "boxing" not in third._classifier.classes_
    assert library.LIBRARY_VERSION >= 5


def test_the_shipped_decision_rule_is_used_only_for_its_classifier(tmp_path: Path) -> None:
    import json

    from app.library import load_decision_rule
    from models.recognition.answer import DECISION_FEATURES

    d = len(DECISION_FEATURES)
    rule = {
        "names": list(DECISION_FEATURES), "mean": [0.0] * d, "scale": [1.0] * d,
        "coef_right": [0.0] * d, "intercept_right": 0.0, "coef_mine": [0.0] * d,
        "intercept_mine": 0.0, "known_at": 0.8, "ask_at": 0.4,
    }
    path = tmp_path / "rule.json"
    path.write_text(json.dumps({"base_key": "abc", "rule": rule}))
    assert load_decision_rule("abc", path) is not None
    assert load_decision_rule("other", path) is None
    path.write_text("{broken")
    assert load_decision_rule("abc", path) is None
    assert load_decision_rule("abc", tmp_path / "missing.json") is None


def test_the_shipped_decision_rule_belongs_to_the_classifier_this_code_builds(
    builtin_store: Store, tmp_path: Path
) -> None:
    """Whoever changes how the library's classifier is made must calibrate its decision
    rule again (``naomi eval --dataset kinder-gator --library --fit-decision
    app/data/decision-rule.json``): else the daemon would answer without it."""
    import json

    from app.config import load_config
    from app.library import DECISION_RULE_FILE

    cfg = load_config(None, [f"store.path={tmp_path / 'x.db'}"])
    key = MovementLibrary(cfg, builtin_store).base_key()
    shipped = json.loads(DECISION_RULE_FILE.read_text(encoding="utf-8"))
    assert shipped["base_key"] == key, (
        "app/data/decision-rule.json was calibrated for another classifier: run "
        "naomi eval --dataset kinder-gator --data ../shared/data/kinder-gator --library "
        "--fit-decision app/data/decision-rule.json"
    )


def test_a_childs_confirmed_windows_adapt_the_answers_and_survive_a_restart(
    tmp_path: Path,
) -> None:
    """Recognition issue: a confirmed answer adapts the classifier to this child (kept
    with their profile in the store); after a restart, choosing the child brings it
    back; another child and no child are not adapted; renaming or deleting the
    movement carries or drops the child's windows."""
    cfg = config_from_dict(
        {
            "store": {"path": str(tmp_path / "n.db")},
            "library": {"builtin": False, "cache": str(tmp_path / "cache")},
        }
    )

    def demos(movement: str) -> list[Demo]:
        out = []
        for rep in range(3):
            times, frames = perform(
                movement, Body.from_height(1.2), duration_s=3.0, style=2, rng=rep
            )
            out.append(Demo("body", times, frames))
        return out

    times, frames = perform("clapping", Body.from_height(1.3), duration_s=3.0, rng=21)
    with Store(tmp_path / "n.db") as store:
        store.add_child("ana")
        store.add_child("bo")
        lib = MovementLibrary(cfg, store)
        lib.setup()
        assert lib.learn(demos("clapping"), "clap") == "clap"
        assert lib.learn(demos("raise_arms"), "arms_up") == "arms_up"
        lib.wait_updated()
        lib.set_child("ana")
        lib.adapt("clap", frames, times)
        assert [a.movement for a in store.adaptations("ana")] == ["clap"]
        assert lib._classifier.personal_size("ana") == {"clap": 1}
    with Store(tmp_path / "n.db") as store:  # the daemon starts again
        lib = MovementLibrary(cfg, store)
        lib.set_child("ana")  # as `naomi run --child ana` does, before the classifier is ready
        lib.setup()
        assert lib._classifier.personal_size("ana") == {"clap": 1}
        lib.set_child("bo")
        lib.set_child("ana")  # chosen again: loaded again, not twice
        assert lib._classifier.personal_size("ana") == {"clap": 1}
        lib.set_child("bo")
        assert lib._classifier.personal_size("bo") == {}
        assert store.adaptations("bo") == []
        lib.set_child(None)
        lib.adapt("clap", frames, times)  # no child: this run only
        assert store.adaptations("bo") == [] and len(store.adaptations("ana")) == 1
        assert lib.rename("clap", "big clap") == "big_clap"
        assert [a.movement for a in store.adaptations("ana")] == ["big_clap"]
        assert store.delete("big_clap")
        assert store.adaptations("ana") == []



def test_a_decision_rule_of_other_features_is_not_used(tmp_path: Path) -> None:
    """A rule fitted on an older set of decision features (the file, or one saved with a
    cached classifier) is refused with a message, not applied to features it does not
    know."""
    import json

    from app.library import load_decision_rule
    from models.recognition.answer import DECISION_FEATURES

    names = list(DECISION_FEATURES[:7])
    rule = {
        "names": names, "mean": [0.0] * 7, "scale": [1.0] * 7, "coef_right": [0.0] * 7,
        "intercept_right": 0.0, "coef_mine": [0.0] * 7, "intercept_mine": 0.0,
        "known_at": 0.8, "ask_at": 0.4,
    }  # fmt: skip
    path = tmp_path / "rule.json"
    path.write_text(json.dumps({"base_key": "abc", "rule": rule}))
    assert len(DECISION_FEATURES) > 7
    assert load_decision_rule("abc", path) is None
    # today's features then class posteriors: read; any other name after them: refused
    for extra, readable in ((["post:goodbye", "mp:~kick"], True), (["speed"], False),
                            (["post:"], False)):  # fmt: skip
        names = [*DECISION_FEATURES, *extra]
        d = len(names)
        rule = {
            "names": names, "mean": [0.0] * d, "scale": [1.0] * d, "coef_right": [0.0] * d,
            "intercept_right": 0.0, "coef_mine": [0.0] * d, "intercept_mine": 0.0,
            "known_at": 0.8, "ask_at": 0.4,
        }  # fmt: skip
        path.write_text(json.dumps({"base_key": "abc", "rule": rule}))
        assert (load_decision_rule("abc", path) is not None) == readable, extra
