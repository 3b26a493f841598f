"""The recogniser's facade, :class:`MovementClassifier`: its training set, its DBMM
members, their held-out calibration, the DBMM mixture and the unknown rule, behind a
scikit-learn style API.

Usage::

    from models.recognition import MovementClassifier
    clf = MovementClassifier(method="dbmm", random_state=0)
    clf.fit(windows, labels)              # windows: sequence of (T_i, 15, 3) arrays
    clf.predict(windows)                  # -> list[str | None]; None = unknown
    clf.predict_proba(windows)            # -> (n, len(clf.classes_))
    clf.member_proba(windows, "svm")      # one member's own posterior
    label, best, confidence, decision = clf.classify(window)
    clf.add_class("big_wave", demos)      # incremental: learn a new movement
    arrays = clf.to_arrays()              # dict[str, ndarray], no pickle
    clf2 = MovementClassifier.from_arrays(arrays)

Windows are (T, 15, 3) in metres, contract joint order, NaN for a missing joint
(:mod:`models.body`), sampled at ``rate_hz``.

How a window is answered (``method="dbmm"``): its features (:mod:`models.features`) at
each DBMM step (``n_sub`` sub-windows of ``sub_fraction`` of it, evenly spaced, then
the whole window) are standardised in the feature space
(:mod:`models.recognition.space`); every member (:meth:`build_members`: SVM, NB and,
with ``moving_pose``, the Moving Pose nearest-neighbour member) scores every class at
every step; each member's scores become a posterior by a softmax with its held-out
temperature; the DBMM (:class:`models.dbmm.DbmmMixture`) mixes them with the
members' held-out entropy weights and carries the result from step to step; the
unknown rule (:mod:`models.recognition.novelty`) decides whether the best class is
the answer. ``method="svm"`` or ``"nb"`` answers with that member alone on the whole
window.

Training (:meth:`fit`) builds the training set (:mod:`models.recognition.training`),
fits the feature space and every member, then calibrates the temperatures, the DBMM
weights and the unknown rule on held-out folds (:mod:`models.recognition.calibration`).
:meth:`add_class`, :meth:`remove_class` and :meth:`rename_class` are incremental: they
keep the feature space and that calibration and let each member update itself.
"""

from __future__ import annotations

import dataclasses
import json
import warnings
import zlib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Final

import numpy as np
from numpy.typing import NDArray

from models.body import FloatArray
from models.dbmm import DbmmMixture
from models.features import FEATURES_VERSION, moving_pose_size
from models.npy import load_npz
from models.recognition.answer import (
    ABSENT_CLASS,
    DECISION_FEATURES,
    best_movement,
    class_feature_names,
    class_features,
    decision_features,
    is_background,
    movement_mask,
    readable_rule,
    renamed_feature,
    rule_columns,
)
from models.recognition.calibration import (
    HeldOut,
    calibrated_proba,
    fit_temperature,
    held_out,
    held_out_folds,
)
from models.recognition.decision import DecisionRule
from models.recognition.extract import Extractor, check_view
from models.recognition.linalg import softmax
from models.recognition.members import DbmmMember, as_float, member_proba
from models.recognition.moving_pose import MovingPoseMember
from models.recognition.nb import NaiveBayesMember
from models.recognition.novelty import (
    MIN_CALIBRATION,
    TESTS,
    NearestTraining,
    NoveltyRule,
    calibrate_rule,
    class_scales,
)
from models.recognition.personal import PersonalExamples, extend_frames, extend_nearest
from models.recognition.space import fit_space
from models.recognition.svm import SvmMember
from models.recognition.training import (
    TrainingSet,
    check_labels,
    check_windows,
    mirror_decision,
)
from models.recognition.types import (
    Arrays,
    Change,
    Decision,
    FeatureSpace,
    FitData,
    IntArray,
    Method,
    MirrorMode,
    Observations,
    Recognition,
)

#: Version of the :meth:`MovementClassifier.to_arrays` layout.
FORMAT_VERSION: Final[int] = 7
#: A taught movement drops a background class whose posterior takes at least this
#: share of its demonstrations' (on average), or that is the best class of at least
#: half of them: the movement was among the things the recogniser knew were not its own.
DROP_BACKGROUND_SHARE: Final[float] = 0.3

_SPACE_ARRAYS: Final[tuple[str, ...]] = ("mean", "inv", "emb_proj", "emb_offset", "pca_var")


@dataclass(frozen=True, eq=False)
class FittedState:
    """Everything inference needs, fitted.

    Attributes
    ----------
    space : FeatureSpace
        Standardisation and PCA embedding of the features.
    members : tuple of DbmmMember
        The fitted members, in :meth:`MovementClassifier.build_members` order.
    mixture : DbmmMixture
        The DBMM over them (one weight per member).
    nearest : NearestTraining
        The embedded training rows (the unknown rule's distance test).
    novelty : NoveltyRule
        The calibrated unknown rule.
    """

    space: FeatureSpace
    members: tuple[DbmmMember, ...]
    mixture: DbmmMixture
    nearest: NearestTraining
    novelty: NoveltyRule

    def member(self, name: str) -> DbmmMember | None:
        """The member called ``name``, or None."""
        return next((m for m in self.members if m.name == name), None)

    def nb(self) -> NaiveBayesMember:
        """The NB member (the unknown rule's density test)."""
        return _nb(self.members)


def _nb(members: Sequence[DbmmMember]) -> NaiveBayesMember:
    nb = next((m for m in members if m.name == "nb"), None)
    if not isinstance(nb, NaiveBayesMember):
        raise RuntimeError("the classifier has no NaiveBayesMember called 'nb'")
    return nb


#: With a decision rule: a movement outside the rule's movements (taught since) that
#: the unknown rule rejects is asked about when it takes at least this share of the
#: movements' posterior.
ASK_TAUGHT_SHARE: Final[float] = 0.5


class MovementClassifier:
    """Recognise movements from skeleton windows, or answer unknown.

    Parameters
    ----------
    method : {"dbmm", "svm", "nb"}
        The DBMM mixture of the members, or one member alone.
    random_state : int
        Seed of everything random (the result is deterministic given it).
    rate_hz : float
        Frame rate of the windows.
    facing : bool
        Normalise the body's facing (:mod:`models.features`).
    proportions : bool
        Standard bone lengths (:mod:`models.features`).
    mirror : {"none", "one_armed", "all"}
        Which classes are also trained on their mirror images: none, those most of
        whose demonstrations move one arm (:func:`~models.recognition.training.is_one_armed`),
        or all. (Mirroring a class whose mirror image is another taught class merges them.)
    n_augment : int
        Augmented variants per taught window (:mod:`models.augment`).
    C : float
        SVM regularisation.
    n_sub : int
        DBMM sub-windows before the whole window.
    sub_fraction : float
        Length of each sub-window, as a fraction of the window, in (0, 1].
    smoothing : float
        Additive smoothing of the DBMM's temporal prior, in [0, 1).
    dynamic_weights : bool
        The DBMM's dynamic weight update.
    known_recall : float
        Operating point of the unknown rule: the share of held-out known windows
        accepted, in (0, 1].
    cv_folds : int
        Most folds of the held-out calibration (≥ 2).
    n_components : int
        PCA size of the feature space's embedding and of a viewed NB's own PCA.
    nb_pooling : float
        NB variance pooling, in [0, 1].
    svm_view, nb_view : list of str or None
        Feature blocks (:func:`models.features.feature_blocks`) the SVM / NB see
        (None: all).
    moving_pose : bool
        Add the Moving Pose nearest-neighbour member.
    mp_codebook : int
        Its k-means centres per class (0: every frame).
    mp_novelty : bool
        Add its frame-distance test to the DBMM's unknown rule.

    Attributes
    ----------
    classes_ : list of str
        The known classes, sorted; the columns of :meth:`predict_proba`.
    """

    def __init__(
        self,
        method: Method = "dbmm",
        random_state: int = 0,
        *,
        rate_hz: float = 30.0,
        facing: bool = True,
        proportions: bool = False,
        mirror: MirrorMode = "none",
        n_augment: int = 4,
        C: float = 1.0,
        n_sub: int = 2,
        sub_fraction: float = 0.9,
        smoothing: float = 0.1,
        dynamic_weights: bool = True,
        known_recall: float = 0.9,
        cv_folds: int = 3,
        n_components: int = 128,
        nb_pooling: float = 0.8,
        svm_view: Sequence[str] | None = None,
        nb_view: Sequence[str] | None = None,
        moving_pose: bool = True,
        mp_codebook: int = 32,
        mp_novelty: bool = False,
    ) -> None:
        if method not in ("dbmm", "svm", "nb"):
            raise ValueError(f"method must be 'dbmm', 'svm' or 'nb', got {method!r}")
        if mirror not in ("none", "one_armed", "all"):
            raise ValueError(f"mirror must be 'none', 'one_armed' or 'all', got {mirror!r}")
        if not rate_hz > 0:
            raise ValueError(f"rate_hz must be > 0, got {rate_hz}")
        if n_augment < 0:
            raise ValueError(f"n_augment must be >= 0, got {n_augment}")
        if not C > 0:
            raise ValueError(f"C must be > 0, got {C}")
        if n_sub < 0:
            raise ValueError(f"n_sub must be >= 0, got {n_sub}")
        if not 0.0 < sub_fraction <= 1.0:
            raise ValueError(f"sub_fraction must be in (0, 1], got {sub_fraction}")
        if not 0.0 <= smoothing < 1.0:
            raise ValueError(f"smoothing must be in [0, 1), got {smoothing}")
        if not 0.0 < known_recall <= 1.0:
            raise ValueError(f"known_recall must be in (0, 1], got {known_recall}")
        if cv_folds < 2:
            raise ValueError(f"cv_folds must be >= 2, got {cv_folds}")
        if n_components < 1:
            raise ValueError(f"n_components must be >= 1, got {n_components}")
        if not 0.0 <= nb_pooling <= 1.0:
            raise ValueError(f"nb_pooling must be in [0, 1], got {nb_pooling}")
        if mp_codebook < 0:
            raise ValueError(f"mp_codebook must be >= 0 (0: every frame), got {mp_codebook}")
        views = [check_view(v, name) for v, name in ((svm_view, "svm_view"), (nb_view, "nb_view"))]
        self.method: Method = method
        self.random_state = int(random_state)
        self.rate_hz = float(rate_hz)
        self.facing = bool(facing)
        self.proportions = bool(proportions)
        self.mirror: MirrorMode = mirror
        self.n_augment = int(n_augment)
        self.C = float(C)
        self.n_sub = int(n_sub)
        self.sub_fraction = float(sub_fraction)
        self.smoothing = float(smoothing)
        self.dynamic_weights = bool(dynamic_weights)
        self.known_recall = float(known_recall)
        self.cv_folds = int(cv_folds)
        self.n_components = int(n_components)
        self.nb_pooling = float(nb_pooling)
        self.svm_view: tuple[str, ...] | None = views[0]
        self.nb_view: tuple[str, ...] | None = views[1]
        self.moving_pose = bool(moving_pose)
        self.mp_codebook = int(mp_codebook)
        self.mp_novelty = bool(mp_novelty)
        self.classes_: list[str] = []
        #: Turns decision features into known / ask / unknown with a calibrated
        #: confidence (:mod:`models.recognition.decision`); None: the unknown rule
        #: alone answers known or unknown, with the posterior as confidence.
        self.decision_rule: DecisionRule | None = None
        #: The movements the decision rule was calibrated for (None: every movement);
        #: a window whose best movement is another one (e.g. taught since, from a few
        #: demonstrations) is answered by the classifier's own unknown rule.
        self.decision_rule_movements: frozenset[str] | None = None
        #: Background classes the last :meth:`add_class` dropped (the taught movement
        #: looked like them).
        self.dropped_background_: list[str] = []
        #: (rule names, decision feature names, the rule's columns) of the last answer
        self._rule_columns: tuple[tuple[str, ...], tuple[str, ...], NDArray[np.intp]] | None = (
            None
        )
        self._extractor = Extractor(self.rate_hz, self.facing, self.proportions)
        self._uses_frames = any(m.uses_frames for m in self.build_members())
        self._training = TrainingSet()
        self._state: FittedState | None = None
        self._personal: dict[str, PersonalExamples] = {}
        self._personal_states: dict[str, FittedState] = {}

    # ------------------------------------------------------------------ parameters

    def get_params(self) -> dict[str, object]:
        """The constructor parameters (JSON-serialisable)."""
        return {
            "method": self.method,
            "random_state": self.random_state,
            "rate_hz": self.rate_hz,
            "facing": self.facing,
            "proportions": self.proportions,
            "mirror": self.mirror,
            "n_augment": self.n_augment,
            "C": self.C,
            "n_sub": self.n_sub,
            "sub_fraction": self.sub_fraction,
            "smoothing": self.smoothing,
            "dynamic_weights": self.dynamic_weights,
            "known_recall": self.known_recall,
            "cv_folds": self.cv_folds,
            "n_components": self.n_components,
            "nb_pooling": self.nb_pooling,
            "svm_view": None if self.svm_view is None else list(self.svm_view),
            "nb_view": None if self.nb_view is None else list(self.nb_view),
            "moving_pose": self.moving_pose,
            "mp_codebook": self.mp_codebook,
            "mp_novelty": self.mp_novelty,
        }

    def build_members(self) -> list[DbmmMember]:
        """The DBMM's members, unfitted, in mixture order: the SVM, the NB and, with
        ``moving_pose``, the Moving Pose member. ``"svm"`` and ``"nb"`` must be there
        (the methods of the same names and the unknown rule use them); a subclass
        may list more (any :class:`~models.recognition.members.DbmmMember`)."""
        members: list[DbmmMember] = [
            SvmMember(C=self.C, view=self.svm_view, random_state=self.random_state),
            NaiveBayesMember(
                pooling=self.nb_pooling,
                view=self.nb_view,
                n_components=self.n_components,
                random_state=self.random_state,
            ),
        ]
        if self.moving_pose:
            members.append(
                MovingPoseMember(codebook=self.mp_codebook, random_state=self.random_state)
            )
        return members

    # ------------------------------------------------------------------ training

    def fit(
        self,
        windows: Sequence[FloatArray],
        labels: Sequence[str],
        groups: Sequence[object] | None = None,
        *,
        augment: bool = True,
    ) -> MovementClassifier:
        """Train on ``windows``, replacing any previous training.

        Parameters
        ----------
        windows : sequence of (T_i, 15, 3)
        labels : sequence of str
            The class of each window.
        groups : sequence, optional
            Which windows belong together for the held-out calibration (e.g. the
            participant); by default every window is its own group.
        augment : bool
            Train ``n_augment`` random variants of each window too (default). False for
            windows that are varied already (e.g. many synthetic people): fewer rows,
            faster fits and :meth:`add_class`; movements added later are augmented.

        Returns
        -------
        self
        """
        ws = check_windows(windows, "windows")
        labs = check_labels(labels, len(ws))
        if groups is None:
            gid = np.arange(len(ws), dtype=np.int64)
        else:
            if isinstance(groups, str | bytes) or len(groups) != len(ws):
                raise ValueError(f"groups must have one entry per window ({len(ws)})")
            _, inverse = np.unique(np.array([str(g) for g in groups]), return_inverse=True)
            gid = inverse.astype(np.int64)
        self._training = TrainingSet()
        self._state = None
        rng = np.random.default_rng([self.random_state, 0])
        for name in sorted(set(labs)):
            idx = [i for i, lab in enumerate(labs) if lab == name]
            self._append(
                name, [ws[i] for i in idx], gid[idx], rng, None, positions=idx,
                n_augment=None if augment else 0,
            )  # fmt: skip
        self._refit()
        return self

    def add_class(
        self, name: str, windows: Sequence[FloatArray], mirror: bool | None = None
    ) -> MovementClassifier:
        """Learn a new movement, or add demonstrations to a known one, incrementally.

        Parameters
        ----------
        name : str
        windows : sequence of (T_i, 15, 3)
            Its demonstrations (each its own group).
        mirror : bool, optional
            Also learn their mirror images (None: the ``mirror`` mode decides).

        Returns
        -------
        self

        Notes
        -----
        The feature space and the calibration of the last :meth:`fit` are kept; each
        member updates itself (:meth:`DbmmMember.update`: the SVMs the new windows
        cannot affect are kept, the NB is refitted on the kept PCA basis, the Moving
        Pose codebooks of the other classes are kept).
        """
        if not isinstance(name, str) or not name:
            raise ValueError(f"name must be a non-empty string, got {name!r}")
        ws = check_windows(windows, "windows")
        dropped = self._background_like(ws) if not is_background(name) else []
        removed = [self._training.remove(b) for b in dropped]
        start = self._training.next_group()
        rng = np.random.default_rng([self.random_state, 1, zlib.crc32(name.encode())])
        n_before = len(self._training)
        self._append(name, ws, np.arange(start, start + len(ws), dtype=np.int64), rng, mirror)
        self.dropped_background_ = dropped
        if self._state is None or len(self.classes_) < 2:
            self._refit()
        else:
            self._refit(changed=np.vstack([*removed, self._training.X[n_before:]]), grown={name})
        return self

    def _background_like(self, windows: list[FloatArray]) -> list[str]:
        """The background classes a movement demonstrated by ``windows`` looks like:
        each whose posterior takes at least ``DROP_BACKGROUND_SHARE`` of theirs on
        average, or that is the best class of at least half of them."""
        if self._state is None or not any(is_background(c) for c in self.classes_):
            return []
        posts = np.stack([post for post, _, _ in self._evaluate(windows, None)])
        best = posts.argmax(axis=1)
        out = []
        for j, c in enumerate(self.classes_):
            if not is_background(c):
                continue
            if posts[:, j].mean() >= DROP_BACKGROUND_SHARE or 2 * (best == j).sum() >= len(best):
                out.append(c)
        return out

    def remove_class(self, name: str) -> MovementClassifier:
        """Forget movement ``name`` and refit incrementally (as :meth:`add_class`).

        Raises
        ------
        ValueError
            If ``name`` is not a known class.
        """
        if name not in self.classes_:
            raise ValueError(f"name {name!r} is not a known class (known: {self.classes_})")
        removed = self._training.remove(name)
        self._personal = {u: ex.without(name) for u, ex in self._personal.items()}
        if self.decision_rule_movements is not None:
            self.decision_rule_movements = self.decision_rule_movements - {name}
        if not len(self._training):
            self._state = None
            self.classes_ = []
            return self
        if len(set(self._training.label)) < 2:
            self._refit()
        else:
            self._refit(changed=removed, grown=set())
        return self

    def rename_class(self, old: str, new: str) -> MovementClassifier:
        """Rename class ``old`` to ``new`` (no refit).

        Raises
        ------
        ValueError
            If ``old`` is unknown or ``new`` is empty or taken.
        """
        if old not in self.classes_:
            raise ValueError(f"old {old!r} is not a known class (known: {self.classes_})")
        if not isinstance(new, str) or not new or (new in self.classes_ and new != old):
            raise ValueError(f"new must be a non-empty name not already used, got {new!r}")
        if new == old:
            return self
        state = self._fitted()
        renamed = [new if c == old else c for c in self.classes_]
        order = np.argsort(np.array(renamed, dtype=str), kind="stable").astype(np.int64)
        self._training.rename(old, new)
        self._personal = {u: ex.renamed(old, new) for u, ex in self._personal.items()}
        self._personal_states.clear()
        if self.decision_rule_movements is not None and old in self.decision_rule_movements:
            self.decision_rule_movements = (self.decision_rule_movements - {old}) | {new}
        if self.decision_rule is not None:
            rule = self.decision_rule
            names = tuple(renamed_feature(x, old, new) for x in rule.names)
            self.decision_rule = dataclasses.replace(rule, names=names)
        self._state = dataclasses.replace(
            state,
            members=tuple(m.reorder(order) for m in state.members),
            nearest=state.nearest.reorder(order),
        )
        self.classes_ = [renamed[i] for i in order]
        return self

    def recalibrate(self) -> MovementClassifier:
        """Refit everything from the stored training windows, with a new held-out
        calibration, as :meth:`fit` does."""
        if not len(self._training):
            raise RuntimeError("MovementClassifier is not fitted")
        self._refit()
        return self

    def with_method(self, method: Method) -> MovementClassifier:
        """A copy answering with another ``method`` (no refit)."""
        arrays = self.to_arrays()
        params = json.loads(str(arrays["params"]))
        params["method"] = method
        arrays["params"] = np.array(json.dumps(params))
        return type(self).from_arrays(arrays)

    def _append(
        self,
        name: str,
        windows: list[FloatArray],
        groups: IntArray,
        rng: np.random.Generator,
        mirror: bool | None,
        *,
        positions: Sequence[int] | None = None,
        n_augment: int | None = None,
    ) -> None:
        self._training.append(
            name,
            windows,
            groups,
            rng,
            extractor=self._extractor,
            n_augment=self.n_augment if n_augment is None else n_augment,
            mirror=mirror_decision(self.mirror, windows) if mirror is None else mirror,
            keep_frames=self._uses_frames,
            positions=positions,
        )

    # ------------------------------------------------------------------ fitting

    def _refit(self, changed: FloatArray | None = None, grown: set[str] | None = None) -> None:
        """Fit the state on the training set: from scratch (``changed`` None, or
        nothing fitted yet) or incrementally after the rows ``changed`` (m, D) were
        added or removed and the classes ``grown`` gained rows."""
        from sklearn.exceptions import ConvergenceWarning

        with warnings.catch_warnings():
            # few groups per class (StratifiedGroupKFold) and slow liblinear convergence
            # on tiny training sets are expected here, not errors
            warnings.simplefilter("ignore", ConvergenceWarning)
            warnings.filterwarnings(
                "ignore", message="The least populated class", category=UserWarning
            )
            classes, y = self._training.classes()
            k = len(classes)
            if changed is None or self._state is None:
                state = self._calibrate(self._fit_full(y, k), y, k)
            else:
                state = self._fit_incremental(classes, y, k, changed, grown or set())
        self._state = state
        self.classes_ = classes
        self._personal_states.clear()

    def _fit_data(
        self, space: FeatureSpace, Xs: FloatArray, y: IntArray, k: int, rows: IntArray | None
    ) -> FitData:
        if self._uses_frames:
            frames, frame_class = self._training.frames_of(y, rows)
        else:
            frames, frame_class = np.empty((0, moving_pose_size())), np.empty(0, dtype=np.int64)
        return FitData(Xs, y, k, space, space.embed(Xs), frames, frame_class)

    def _fit_members(
        self, rows: IntArray | None, y: IntArray, k: int
    ) -> tuple[tuple[DbmmMember, ...], FitData]:
        """Members fitted from scratch, in a feature space fitted on training ``rows``
        (None: all) labelled ``y`` in 0..k−1; also what they were fitted on."""
        X = self._training.X if rows is None else self._training.X[rows]
        space = fit_space(X, self.n_components, self.random_state)
        data = self._fit_data(space, space.standardise(X), y, k, rows)
        return tuple(m.fit(data) for m in self.build_members()), data

    def _fit_full(self, y: IntArray, k: int) -> FittedState:
        members, data = self._fit_members(None, y, k)
        return FittedState(
            space=data.space,
            members=members,
            # uniform until the held-out calibration sets them (none without folds)
            mixture=DbmmMixture.uniform(len(members), self.smoothing, self.dynamic_weights),
            nearest=self._nearest(data.embedding, y, k),
            novelty=NoveltyRule(),
        )

    def _nearest(self, embedding: FloatArray, y: IntArray, k: int) -> NearestTraining:
        t = self._training
        return NearestTraining(embedding, y, class_scales(embedding, y, k, t.is_source, t.group))

    def _fit_incremental(
        self, classes: list[str], y: IntArray, k: int, changed: FloatArray, grown: set[str]
    ) -> FittedState:
        """Members updated on the kept feature space; calibration kept."""
        old = self._fitted()
        unchanged = {
            classes.index(name): i_old
            for i_old, name in enumerate(self.classes_)
            if name in classes and name not in grown
        }
        space = old.space
        Xs = space.standardise(self._training.X)
        data = self._fit_data(space, Xs, y, k, None)
        change = Change(unchanged, space.standardise(changed))
        return dataclasses.replace(
            old,
            members=tuple(m.update(data, change) for m in old.members),
            nearest=self._nearest(data.embedding, y, k),
        )

    def _calibrate(self, state: FittedState, y: IntArray, k: int) -> FittedState:
        """Temperatures, DBMM weights and the unknown rule from held-out folds."""
        if k < 2:
            return state
        t = self._training
        folds = held_out_folds(y, t.group, t.is_source, self.cv_folds, self.random_state)

        def score_fold(
            train: IntArray, test: IntArray, present: IntArray
        ) -> tuple[list[FloatArray], FloatArray]:
            members, data = self._fit_members(
                train, np.searchsorted(present, y[train]).astype(np.int64), len(present)
            )
            Xs = data.space.standardise(t.X[test])
            scored = self._extractor.scored
            frames = [scored(t.frames_of_row(int(r))) for r in test] if self._uses_frames else []
            obs = Observations(Xs[:, None, :], frames, 0, 1.0)
            scores = [m.scores(obs)[:, -1, :] for m in members]
            return scores, _nb(members).log_density(Xs)

        ho = held_out(folds, y, k, score_fold)
        if ho is None:
            return state
        members = tuple(
            m.with_temperature(
                fit_temperature(s, ho.y, m.temperature_range, m.coarse_temperature)
            )
            for m, s in zip(state.members, ho.scores, strict=True)
        )
        probs = [
            calibrated_proba(s, m.temperature) for m, s in zip(members, ho.scores, strict=True)
        ]
        state = dataclasses.replace(
            state, members=members, mixture=state.mixture.with_weights_from(probs)
        )
        if len(ho.y) < MIN_CALIBRATION:
            return state
        return dataclasses.replace(state, novelty=self._calibrate_novelty(state, ho, probs))

    def _frame_test(self) -> bool:
        """Whether the DBMM's unknown rule has the frame-distance test."""
        return self.mp_novelty and self.moving_pose

    def _calibrate_novelty(
        self, state: FittedState, ho: HeldOut, probs: list[FloatArray]
    ) -> NoveltyRule:
        names = [m.name for m in state.members]
        # the Moving Pose member's nearest-frame distance: minus its best class score
        frame_scores = ho.scores[names.index("moving_pose")] if "moving_pose" in names else None
        posteriors: list[tuple[Method, FloatArray]] = [
            ("svm", probs[names.index("svm")]),
            ("nb", probs[names.index("nb")]),
            ("dbmm", state.mixture.static_batch(probs)),
        ]
        return calibrate_rule(
            state.novelty,
            state.nearest,
            ho,
            posteriors,
            None if frame_scores is None else -frame_scores.max(axis=1),
            frame_test="dbmm" if self._frame_test() else None,
            known_recall=self.known_recall,
        )

    # ------------------------------------------------------------------ inference

    def _fitted(self) -> FittedState:
        if self._state is None:
            raise RuntimeError("MovementClassifier is not fitted (call fit or add_class first)")
        return self._state

    def _member_named(self, state: FittedState, name: str) -> DbmmMember:
        member = state.member(name)
        if member is None:
            raise ValueError(
                f"member must be one of {[m.name for m in state.members]}, got {name!r}"
            )
        return member

    def _window_proba(
        self, state: FittedState, window: FloatArray
    ) -> tuple[FloatArray, FloatArray, float, float, FloatArray | None]:
        """One window's posterior (K,), standardised full-window features (D,), doubt
        (1 − the largest full-window posterior, for the DBMM of its static mixture),
        the Moving Pose member's nearest-frame distance (NaN without it) and that
        member's own full-window posterior (K,; None without it)."""
        ex = self._extractor
        if self.method == "dbmm":
            # normalised once for the window features and the per-frame descriptors
            p = ex.normalise(window)
            Xs = state.space.standardise(ex.step_features(p, self.n_sub, self.sub_fraction))
            frames = [ex.scored(ex.frames_of(p))] if self._uses_frames else []
            obs = Observations(Xs[None], frames, self.n_sub, self.sub_fraction)
            scores = [m.scores(obs)[0] for m in state.members]
            frame_dist = float("nan")
            names = [m.name for m in state.members]
            steps = np.stack(
                [softmax(s * m.temperature) for m, s in zip(state.members, scores, strict=True)],
                axis=1,
            )  # (S, N, K)
            frame_post = None
            if "moving_pose" in names:
                i = names.index("moving_pose")
                frame_dist = -float(scores[i][-1].max())
                frame_post = steps[-1, i]
            res = state.mixture.combine(steps)
            mix = state.mixture.static(steps[-1])
            return res.posterior, Xs[-1], 1.0 - float(mix.max()), frame_dist, frame_post
        Xs = state.space.standardise(ex.features(window)[None])
        member = self._member_named(state, self.method)
        post = member_proba(member, Observations(Xs[None], [], 0, 1.0))[0, -1]
        return post, Xs[0], 1.0 - float(post.max()), float("nan"), None

    def _novelty(
        self, state: FittedState, xs: FloatArray, c: int, doubt: float, frame_dist: float
    ) -> tuple[float, FloatArray]:
        """The unknown rule's score of one window (standardised features ``xs`` (D,),
        best movement ``c``; above 1: unknown) and its raw test values (distance, doubt,
        density, frame distance)."""
        e = xs @ state.space.emb_proj + state.space.emb_offset
        density = -float(state.nb().log_density(xs[None])[0].max())
        values = np.array([state.nearest.distance(e, c), doubt, density, frame_dist])
        return state.novelty.novelty(self.method, values), values

    def _evaluate(
        self, windows: object, user: str | None
    ) -> list[tuple[FloatArray, float, FloatArray]]:
        """Per window: posterior (K,), novelty and decision features."""
        state = self._state_for(user)
        mask = movement_mask(self.classes_)
        ws = check_windows(windows, "windows")
        out = []
        for i, w in enumerate(ws):
            try:
                post, xs, doubt, frame_dist, frame_post = self._window_proba(state, w)
            except ValueError as err:
                raise ValueError(f"windows[{i}]: {err}") from err
            c = best_movement(post, mask)
            nov, values = self._novelty(state, xs, c, doubt, frame_dist)
            feats = decision_features(
                post,
                mask,
                distance=float(values[0]),
                doubt=float(values[1]),
                density=float(values[2]),
                frame=float(values[3]),
                frame_post=frame_post,
            )
            out.append((post, nov, np.concatenate([feats, class_features(post, frame_post)])))
        return out

    def predict_proba(
        self, windows: Sequence[FloatArray], user: str | None = None
    ) -> FloatArray:
        """Posterior (n, len(classes_)) of the method for each window (rows sum to 1;
        background classes included), with ``user``'s own examples if given."""
        return np.stack([post for post, _, _ in self._evaluate(windows, user)])

    def background_proba(
        self, windows: Sequence[FloatArray], user: str | None = None
    ) -> FloatArray:
        """Posterior mass (n,) of the background classes: how much each window looks
        like the movements the classifier knows are not its own."""
        mask = movement_mask(self.classes_)
        evaluated = self._evaluate(windows, user)
        return np.array([float(post[mask == 0].sum()) for post, _, _ in evaluated])

    def decision_features(
        self, windows: Sequence[FloatArray], user: str | None = None
    ) -> FloatArray:
        """The decision features (n, len(decision_feature_names)) of each window
        (:mod:`models.recognition.answer`), what :attr:`decision_rule` answers from."""
        return np.stack([f for _, _, f in self._evaluate(windows, user)])

    @property
    def decision_feature_names(self) -> tuple[str, ...]:
        """What each column of :meth:`decision_features` is: :data:`DECISION_FEATURES`,
        then the class features of :attr:`classes_` (``post:<class>`` and, with the
        Moving Pose member, ``mp:<class>``)."""
        state = self._fitted()
        member = self.method == "dbmm" and state.member("moving_pose") is not None
        return DECISION_FEATURES + class_feature_names(self.classes_, member)

    def _rule_input(self, rule: DecisionRule, F: FloatArray) -> FloatArray:
        """The columns of decision features ``F`` (n, len(decision_feature_names)) that
        ``rule`` reads, in its order (a class the classifier no longer has:
        :data:`ABSENT_CLASS`)."""
        names = self.decision_feature_names
        cached = self._rule_columns
        if cached is None or cached[0] != rule.names or cached[1] != names:
            cached = (rule.names, names, rule_columns(rule.names, names))
            self._rule_columns = cached
        cols = cached[2]
        picked = F[:, np.maximum(cols, 0)]
        picked[:, cols < 0] = ABSENT_CLASS
        return np.asarray(picked)

    def member_proba(self, windows: Sequence[FloatArray], member: str) -> FloatArray:
        """Full-window posterior (n, len(classes_)) of one DBMM member.

        Parameters
        ----------
        windows : sequence of (T_i, 15, 3)
        member : str
            ``"svm"``, ``"nb"``, ``"moving_pose"`` (with ``moving_pose=True``) or the
            name of another listed member.
        """
        if member == "moving_pose" and not self.moving_pose:
            raise ValueError("member 'moving_pose' needs MovementClassifier(moving_pose=True)")
        state = self._fitted()
        m = self._member_named(state, member)
        ex = self._extractor
        ws = check_windows(windows, "windows")
        out = []
        for i, w in enumerate(ws):
            try:
                if m.uses_features:
                    Xs = state.space.standardise(ex.features(w)[None])
                else:
                    Xs = np.empty((1, 0))
                frames = [ex.scored(ex.frames(w))] if m.uses_frames else []
                obs = Observations(Xs[None], frames, 0, self.sub_fraction)
                out.append(member_proba(m, obs)[0, -1])
            except ValueError as err:
                raise ValueError(f"windows[{i}]: {err}") from err
        return np.stack(out)

    def novelty(self, windows: Sequence[FloatArray], user: str | None = None) -> FloatArray:
        """Novelty (n,) of each window: its largest normalised unknown test minus the
        threshold, plus 1 (:mod:`models.recognition.novelty`); above 1: unknown."""
        return np.array([nov for _, nov, _ in self._evaluate(windows, user)])

    @property
    def thresholds_(self) -> dict[str, float]:
        """The unknown rule of this method: for each test that is on (``distance``,
        ``doubt``, ``density``, with ``mp_novelty`` ``frame_distance``) the value at
        which it alone makes a window unknown."""
        names = list(TESTS[:3]) + (["frame_distance"] if self._frame_test() else [])
        return self._fitted().novelty.thresholds(self.method, names)

    @property
    def weights_(self) -> FloatArray:
        """The static DBMM weights (N,), one per member in :meth:`build_members` order,
        from the held-out entropies."""
        return np.asarray(self._fitted().mixture.weights).copy()

    @property
    def movements_(self) -> list[str]:
        """The classes that are movements (not background classes), sorted."""
        return [c for c in self.classes_ if not is_background(c)]

    def predict_with_confidence(
        self, windows: Sequence[FloatArray], user: str | None = None
    ) -> list[Recognition]:
        """One :class:`Recognition` per window, with ``user``'s own examples if given.

        With a :attr:`decision_rule`, the rule answers known / ask / unknown with the
        probability that the answer is right (for the movements of
        :attr:`decision_rule_movements`); without one, and for the other movements, the
        unknown rule answers known (a movement, not a background class, is the most
        probable class and the window is not novel) or unknown, with the posterior of
        the best movement — with a rule, a movement outside its movements that the
        unknown rule rejects but that takes at least ``ASK_TAUGHT_SHARE`` of the
        movements' posterior is asked about (confidence: that share; not calibrated)."""
        mask = movement_mask(self.classes_)
        evaluated = self._evaluate(windows, user)
        answers: list[tuple[Decision, float]] = []
        for post, nov, _ in evaluated:
            c = best_movement(post, mask)
            known = nov <= 1.0 and int(np.argmax(post)) == c
            answers.append(("known" if known else "unknown", float(post[c])))
        if self.decision_rule is not None:
            rule = self.decision_rule
            ruled = rule.decide(self._rule_input(rule, np.stack([f for _, _, f in evaluated])))
            calibrated = self.decision_rule_movements
            for i, (post, _, _) in enumerate(evaluated):
                c = best_movement(post, mask)
                if calibrated is None or str(self.classes_[c]) in calibrated:
                    answers[i] = ruled[i]
                elif answers[i][0] == "unknown":
                    # a taught movement is the most probable of the movements, but the
                    # window is novel for it or a background class is more probable: a
                    # movement taught from a few demonstrations of one style has neither
                    # a calibrated rule nor a background of its own, so when it clearly
                    # leads the movements it is asked about ("Is it …?") instead
                    share = float(post[c] / max(float(post @ mask), 1e-12))
                    if share >= ASK_TAUGHT_SHARE:
                        answers[i] = ("ask", share)
        out = []
        for (post, _, _), (decision, confidence) in zip(evaluated, answers, strict=True):
            best = str(self.classes_[best_movement(post, mask)])
            label = best if decision == "known" else None
            out.append(Recognition(label, best, float(confidence), decision))
        return out

    def classify(self, window: FloatArray, user: str | None = None) -> Recognition:
        """The answer for one window (T, 15, 3), with ``user``'s own examples if given:
        (label or None, best movement, confidence, decision)."""
        return self.predict_with_confidence([window], user)[0]

    def predict(
        self, windows: Sequence[FloatArray], user: str | None = None
    ) -> list[str | None]:
        """A movement name per window, or None when it is not answered by name."""
        return [r.label for r in self.predict_with_confidence(windows, user)]

    # ------------------------------------------------------------------ one user

    def adapt(self, name: str, window: FloatArray, user: str) -> MovementClassifier:
        """``window`` (T, 15, 3) joins movement ``name`` for ``user``: its frames join
        the class's Moving Pose frames and its embedding the distance test's rows, for
        that user's answers only (:mod:`models.recognition.personal`). Nothing is
        refitted.

        Raises
        ------
        ValueError
            If ``name`` is not a known movement, ``user`` is empty, or the window has
            no body.
        """
        if name not in self.movements_:
            raise ValueError(f"name {name!r} is not a known movement (known: {self.movements_})")
        if not isinstance(user, str) or not user:
            raise ValueError(f"user must be a non-empty string, got {user!r}")
        state = self._fitted()
        w = check_windows([window], "window")[0]
        xs = state.space.standardise(self._extractor.features(w)[None])[0]
        embedding = xs @ state.space.emb_proj + state.space.emb_offset
        frames = self._extractor.frames(w) if self._uses_frames else np.empty((0, 0))
        self._personal[user] = self._personal.get(user, PersonalExamples()).add(
            name, frames, embedding
        )
        self._personal_states.pop(user, None)
        return self

    def forget_user(self, user: str) -> MovementClassifier:
        """Drop ``user``'s own examples (no error when there are none)."""
        self._personal.pop(user, None)
        self._personal_states.pop(user, None)
        return self

    def personal_size(self, user: str) -> dict[str, int]:
        """How many own examples ``user`` has per movement."""
        ex = self._personal.get(user, PersonalExamples())
        return {n: ex.names.count(n) for n in sorted(set(ex.names))}

    def _state_for(self, user: str | None) -> FittedState:
        """The fitted state, with ``user``'s own examples added (cached)."""
        state = self._fitted()
        ex = self._personal.get(user) if user else None
        if ex is None or not len(ex):
            return state
        cached = self._personal_states.get(user or "")
        if cached is not None:
            return cached
        idx = np.array([self.classes_.index(n) for n in ex.names], dtype=np.int64)
        members = tuple(
            extend_frames(m, list(ex.frames), idx) if isinstance(m, MovingPoseMember) else m
            for m in state.members
        )
        personal = dataclasses.replace(
            state, members=members, nearest=extend_nearest(state.nearest, list(ex.embeddings), idx)
        )
        self._personal_states[user or ""] = personal
        return personal

    def training_size(self) -> dict[str, int]:
        """Training windows per class (sources and their variants)."""
        return self._training.size(self.classes_)

    # ------------------------------------------------------------------ persistence

    def to_arrays(self) -> dict[str, NDArray[np.generic]]:
        """Everything needed to restore this classifier, as plain arrays (no objects).

        Returns
        -------
        dict
            ``format_version``, ``features_version``, ``params`` (JSON text),
            ``classes``; the training set (``X`` float32, ``label``, ``group``,
            ``is_source``, ``mirrored``, ``F`` float32, ``F_row``); the fitted state:
            ``space.*``, one ``<member>.*`` group per member, ``dbmm.weights``,
            ``nearest.*`` and ``novelty.*``; ``decision.rule`` (JSON text) when a
            decision rule is set. A user's own examples (:meth:`adapt`) are not saved:
            their owner (the application's store) gives them again.
        """
        state = self._fitted()
        out: Arrays = {
            "format_version": np.array([FORMAT_VERSION], dtype=np.int64),
            "features_version": np.array([FEATURES_VERSION], dtype=np.int64),
            "params": np.array(json.dumps(self.get_params())),
            "classes": np.array(self.classes_, dtype=str),
            **self._training.to_arrays(self.classes_),
        }
        for name in _SPACE_ARRAYS:
            out[f"space.{name}"] = np.asarray(getattr(state.space, name)).copy()
        for member in state.members:
            for key, value in member.to_arrays().items():
                out[f"{member.name}.{key}"] = value
        out["dbmm.weights"] = np.asarray(state.mixture.weights).copy()
        for key, value in state.nearest.to_arrays().items():
            out[f"nearest.{key}"] = value
        for key, value in state.novelty.to_arrays().items():
            out[f"novelty.{key}"] = value
        if self.decision_rule is not None:
            out["decision.rule"] = np.array(self.decision_rule.to_json())
        if self.decision_rule_movements is not None:
            out["decision.movements"] = np.array(json.dumps(sorted(self.decision_rule_movements)))
        return out

    @classmethod
    def from_arrays(cls, arrays: Mapping[str, NDArray[np.generic]]) -> MovementClassifier:
        """Restore a classifier saved by :meth:`to_arrays` (no refit).

        Raises
        ------
        ValueError
            When the arrays come from another format or features version, or an array
            is missing or has the wrong shape.
        """
        try:
            version = int(np.asarray(arrays["format_version"]).ravel()[0])
            if version != FORMAT_VERSION:
                raise ValueError(f"arrays: format_version {version}, expected {FORMAT_VERSION}")
            feats = int(np.asarray(arrays["features_version"]).ravel()[0])
            if feats != FEATURES_VERSION:
                raise ValueError(
                    f"arrays: saved with features_version {feats}, this code computes "
                    f"version {FEATURES_VERSION} (retrain)"
                )
            clf = cls(**json.loads(str(np.asarray(arrays["params"]))))
            classes = [str(c) for c in np.asarray(arrays["classes"]).astype(str)]
            clf._training = TrainingSet.from_arrays(arrays, classes)
            space = FeatureSpace(**{k: as_float(arrays, f"space.{k}") for k in _SPACE_ARRAYS})
            members = tuple(
                m.from_arrays(_prefixed(arrays, m.name)) for m in clf.build_members()
            )
            weights = as_float(arrays, "dbmm.weights")
            if weights.shape != (len(members),):
                raise ValueError(
                    f"arrays: dbmm.weights must have one weight per member ({len(members)}), "
                    f"got shape {weights.shape}"
                )
            clf._state = FittedState(
                space=space,
                members=members,
                mixture=DbmmMixture(weights, clf.smoothing, clf.dynamic_weights),
                nearest=NearestTraining.from_arrays(_prefixed(arrays, "nearest")),
                novelty=NoveltyRule.from_arrays(_prefixed(arrays, "novelty")),
            )
            clf.classes_ = classes
            if "decision.rule" in arrays:
                rule = DecisionRule.from_json(str(np.asarray(arrays["decision.rule"])))
                # a rule saved with other decision features than today's cannot answer
                clf.decision_rule = rule if readable_rule(rule.names) else None
            if "decision.movements" in arrays:
                clf.decision_rule_movements = frozenset(
                    json.loads(str(np.asarray(arrays["decision.movements"])))
                )
        except KeyError as err:
            raise ValueError(
                f"arrays: missing {err} (not saved by MovementClassifier.to_arrays)"
            ) from err
        return clf

    def save(self, path: str | Path) -> None:
        """Write :meth:`to_arrays` to ``path`` (``.npz``, no pickle)."""
        with Path(path).open("wb") as fh:
            np.savez(fh, **self.to_arrays())  # type: ignore[arg-type]

    @classmethod
    def load(cls, path: str | Path) -> MovementClassifier:
        """Read a classifier written by :meth:`save` (refuses pickled content)."""
        return cls.from_arrays(load_npz(path))


class _Prefixed(dict[str, NDArray[np.generic]]):
    """The arrays of one group, keys without the prefix; a missing key is reported
    with it."""

    prefix: str = ""

    def __missing__(self, key: str) -> NDArray[np.generic]:
        raise KeyError(f"{self.prefix}.{key}")


def _prefixed(arrays: Mapping[str, NDArray[np.generic]], prefix: str) -> _Prefixed:
    out = _Prefixed(
        {k[len(prefix) + 1 :]: v for k, v in arrays.items() if k.startswith(prefix + ".")}
    )
    out.prefix = prefix
    return out
