"""Evaluation of movement recognition on the shared real datasets (``naomi eval``).

**MSR Action3D** (:func:`evaluate_msr`, 4 augmented variants per training sequence):
the usual cross-subject protocol — the 557 sequences of
``files_used_in_cvpr12_paper.txt``, all 20 actions, training on subjects 1, 3, 5, 7, 9
and testing on 2, 4, 6, 8, 10. One classifier is trained (``groups`` =
subject for its held-out calibration); SVM, NB and DBMM answer from the same trained
models. Accuracy here is closed-set (the arg-max of ``predict_proba``); the rejection
of unknown movements is measured separately.

**Kinder-Gator** (:func:`evaluate_kinder_gator`, ``KG_AUGMENT`` variants per training
trial, plus mirror images): the upper-body motions of ``KG_UPPER_BODY`` (20 classes:
motions made with the arms and torso while the feet stay in place; the dataset's
"…your hand" / "…your other hand" pairs are one class because each participant chose
the side — children 337, 342 and 474 raised their left hand
first — and those classes are trained with their mirror images). Two protocols:
leave-one-participant-out over all shared participants (children and adults reported
separately) and training on the adults only, testing on the children (size
invariance) — the latter also with standard bone lengths (``proportions=True`` of
:mod:`models.features`). ``--drawing`` adds the eight "draw … in the air" motions
(``KG_AIR_DRAWING``), a much harder fine-trajectory task.

**Unknown movements** (both datasets): the classes are split into four groups; for each
group the classifier is trained without it (MSR: on the training subjects; Kinder-Gator:
on the adults), then asked about test recordings of the known classes and of the held-out
ones (Kinder-Gator also: the full-body motions of ``KG_UNKNOWN_MOTIONS``, never taught).
Reported: the share of unknown movements falsely accepted and of known ones wrongly
rejected at the calibrated operating point, the ROC AUC of the novelty score, and the
false-accept rate at 90 % known recall read off the ROC curve.

**Learning curve** (Kinder-Gator, ``--curve``, :func:`learning_curve_kinder_gator`): the
children's accuracy when trained on 3, 7 and 11 randomly drawn other participants (two
draws per child) and on all of them — how much more data would help.

Reported per kind of unknown movement as well: its acceptance rate and the ROC AUC of
the novelty score against the known movements.

Everything is deterministic (``random_state``). Progress goes to stderr.

What these protocols measured, when and with which settings:
``docs/results-recognition.md``.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Final, TextIO

import numpy as np
from numpy.typing import NDArray
from tqdm import tqdm

from app.config import RecognitionSettings
from app.recognition import CLASSIFIER_RATE_HZ, classifier_from_settings
from models.body import FloatArray
from models.datasets import (
    MSR_ACTIONS,
    MSR_RATE_HZ,
    list_kinder_gator,
    list_msr_action3d,
    read_kinder_gator,
    read_msr_action3d,
)
from models.recognition import Method, MovementClassifier

METHODS: Final[tuple[Method, ...]] = ("svm", "nb", "dbmm")
MSR_TRAIN_SUBJECTS: Final[tuple[int, ...]] = (1, 3, 5, 7, 9)
MSR_TEST_SUBJECTS: Final[tuple[int, ...]] = (2, 4, 6, 8, 10)
KG_RATE_HZ: Final[float] = 30.0
#: Published cross-subject accuracy to beat on MSR Action3D (Lie group, CVPR 2014).
MSR_BAR: Final[float] = 0.895
#: The Moving Pose member on Kinder-Gator (``evaluate_kinder_gator``), with the settings
#: chosen on MSR Action3D and every training frame kept (nothing tuned on Kinder-Gator).
KG_MOVING_POSE: Final[bool] = True
#: Name of the Moving Pose member's result in the report (not a ``method``: its
#: accuracy is the arg-max of :meth:`MovementClassifier.member_proba`).
MOVING_POSE_RESULT: Final[str] = "pose-nn"

#: Kinder-Gator upper-body classes → the dataset's motion names they group.
KG_UPPER_BODY: Final[dict[str, tuple[str, ...]]] = {
    "raise_hand": ("Raise-your-hand", "Raise-your-other-hand"),
    "wave": ("Wave-your-hand", "Wave-your-other-hand"),
    "raise_arm_side": ("Raise-your-arm-to-one-side", "Raise-your-arm-to-the-other-side"),
    "point": ("Point-at-the-camera",),
    "stop": ("Signal-someone-to-stop",),
    "come_here": ("Signal-someone-to-come-here",),
    "push_button": ("Push-an-imaginary-button-in-front-of-you",),
    "swipe": (
        "Swipe-across-an-imaginary-screen-in-front-of-you-from-left-to-right",
        "Swipe-across-an-imaginary-screen-in-front-of-you-from-right-to-left",
    ),
    "fly_bird": ("Fly-like-a-bird",),
    "airplane": ("Fly-like-an-airplane",),
    "swim": ("Swim",),
    "throw": (
        "Throw-a-ball",
        "Throw-a-ball-with-your-other-arm",
        "Throw-a-ball-as-far-as-you-can",
        "Throw-a-ball-as-far-as-you-can-with-the-other-arm",
    ),
    "punch": ("Punch",),
    "hips_lean": (
        "Put-your-hands-on-your-hips-and-lean-to-the-side",
        "Put-your-hands-on-your-hips-and-lean-to-the-other-side",
    ),
    "hips_twist": ("Put-your-hands-on-your-hips-and-twist",),
    "letter_y": ("Make-the-letter-Y",),
    "letter_t": ("Make-the-letter-T",),
    "letter_m": ("Make-the-letter-M",),
    "letter_c": ("Make-the-letter-C",),
    "letter_p": ("Make-the-letter-P",),
}
#: Kinder-Gator "draw in the air" classes (``--drawing``).
KG_AIR_DRAWING: Final[dict[str, tuple[str, ...]]] = {
    "draw_circle": ("Draw-a-circle",),
    "draw_square": ("Draw-a-square",),
    "draw_triangle": ("Draw-a-triangle",),
    "draw_a": ("Draw-the-letter-A",),
    "draw_c": ("Draw-the-letter-C",),
    "draw_k": ("Draw-the-letter-K",),
    "draw_m": ("Draw-the-letter-M",),
    "draw_x": ("Draw-the-letter-X",),
}
#: Kinder-Gator full-body motions: movements the classifier is never taught.
KG_UNKNOWN_MOTIONS: Final[tuple[str, ...]] = (
    "Bow",
    "Bend-your-knee-while-raising-your-leg",
    "Bend-your-other-knee-while-raising-your-leg",
    "Touch-your-toes",
    "Do-a-forward-lunge",
    "Lift-your-leg-to-one-side",
    "Lift-your-leg-to-the-other-side",
    "Walk-in-place",
    "Walk-in-place-as-fast-as-you-can",
    "Run-in-place",
    "Run-in-place-as-fast-as-you-can",
    "Jump",
    "Jump-as-high-as-you-can",
    "Do-two-jumping-jacks",
    "Kick-a-ball",
    "Kick-a-ball-as-far-as-you-can",
    "Kick-a-ball-with-the-other-leg",
    "Kick-a-ball-as-far-as-you-can-with-the-other-leg",
    "Climb-and-imaginary-ladder",
)
#: Augmented variants per Kinder-Gator training trial (each is also mirrored).
KG_AUGMENT: Final[int] = 2
#: The classifier on MSR Action3D (:func:`evaluate_msr`; 15 Hz): the shipped settings
#: (``RecognitionSettings()``, the classifier's own defaults) without mirroring, since
#: MSR's actions are told apart by the arm that does them.
MSR_SETTINGS: Final[RecognitionSettings] = RecognitionSettings(mirror="none")
#: The classifier on Kinder-Gator (:func:`evaluate_kinder_gator`, the learning curve;
#: 30 Hz): every class mirrored (each participant chose the side), ``KG_AUGMENT``
#: variants, every Moving Pose frame kept; the MSR settings otherwise untouched.
KG_SETTINGS: Final[RecognitionSettings] = RecognitionSettings(
    mirror="all", n_augment=KG_AUGMENT, moving_pose=KG_MOVING_POSE, mp_codebook=0
)
#: Numbers of training participants of the Kinder-Gator learning curve (besides all
#: the other participants).
KG_CURVE_SIZES: Final[tuple[int, ...]] = (3, 7, 11)
#: Random draws of the training participants per child and size of the curve.
KG_CURVE_REPEATS: Final[int] = 2
#: Known recall at which the false-accept rate is read off the ROC curve.
ROC_RECALL: Final[float] = 0.90
#: Number of class groups held out in turn for the rejection evaluation.
N_HOLDOUT_GROUPS: Final[int] = 4


# --------------------------------------------------------------------------- progress


#: tqdm's meter without the bar, for streams that are not terminals.
_PLAIN_METER: Final = (
    "{desc}{n_fmt}/{total_fmt} {percentage:3.0f} % [{elapsed}<{remaining}, {rate_fmt}]"
)


class Progress:
    """Progress of ``total`` units on a stream (stderr by default), with rate and ETA.

    On a terminal, a tqdm bar redrawn in place. Elsewhere (a log file, a pipe, CI) no
    carriage returns: one plain line each time another tenth of the work is done,
    ``done/total percent [elapsed<remaining, rate] message``.
    """

    def __init__(self, total: int, stream: TextIO | None = None, desc: str = "") -> None:
        self.total = max(int(total), 1)
        self.done = 0
        self.stream = stream if stream is not None else sys.stderr
        self.desc = desc
        self.t0 = time.perf_counter()
        self._tenths = 0
        isatty = getattr(self.stream, "isatty", None)
        self._bar: Any = (
            tqdm(total=self.total, file=self.stream, desc=desc or None, dynamic_ncols=True)
            if callable(isatty) and isatty()
            else None
        )

    def step(self, message: str = "", n: int = 1) -> None:
        """Mark ``n`` more units done (``message``: what was just done)."""
        before, self.done = self.done, min(self.done + n, self.total)
        if self._bar is not None:
            self._bar.set_postfix_str(message[:40], refresh=False)
            self._bar.update(self.done - before)
            if self.done >= self.total:
                self._bar.close()
            return
        tenths = 10 * self.done // self.total
        if tenths > self._tenths:
            self._tenths = tenths
            meter = tqdm.format_meter(
                self.done, self.total, time.perf_counter() - self.t0, prefix=self.desc,
                bar_format=_PLAIN_METER,
            )
            self.stream.write(f"{meter} {message}".rstrip() + "\n")
            self.stream.flush()


class _Silent(Progress):
    def step(self, message: str = "", n: int = 1) -> None:
        self.done = min(self.done + n, self.total)


# --------------------------------------------------------------------------- results


@dataclass(frozen=True)
class ClassScore:
    name: str
    precision: float
    recall: float
    f1: float
    support: int


@dataclass(frozen=True)
class MethodResult:
    """Closed-set result of one method: accuracy, per-class scores, confusion matrix
    (rows true, columns predicted, in ``classes`` order)."""

    method: str
    accuracy: float
    n: int
    classes: tuple[str, ...]
    per_class: tuple[ClassScore, ...]
    confusion: NDArray[np.int64]


@dataclass(frozen=True)
class RejectionResult:
    """Unknown-movement rejection at the calibrated operating point.

    ``false_accept``: share of unknown windows given a class; ``false_reject``: share of
    known windows answered unknown; ``auc``: ROC AUC of the novelty score (unknown vs
    known); ``fa_at_recall``: false-accept rate when the threshold keeps ``ROC_RECALL``
    of the known windows; ``by_kind``: false-accept rate per kind of unknown."""

    method: str
    n_known: int
    n_unknown: int
    false_accept: float
    false_reject: float
    auc: float
    fa_at_recall: float
    by_kind: dict[str, tuple[float, int]]
    known_accuracy_accepted: float
    auc_by_kind: dict[str, float] = field(default_factory=dict)


@dataclass
class Section:
    """One protocol: a title, the results of each method and notes."""

    title: str
    results: list[MethodResult] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)


@dataclass(frozen=True)
class CurvePoint:
    """One point of a learning curve: the closed-set accuracy of each method on the
    children's trials when trained on ``n_participants`` other participants (``n``
    test windows over every child and draw)."""

    n_participants: int
    n: int
    accuracy: dict[str, float]


@dataclass
class Report:
    dataset: str
    sections: list[Section] = field(default_factory=list)
    rejection: list[RejectionResult] = field(default_factory=list)
    rejection_notes: list[str] = field(default_factory=list)
    curve: list[CurvePoint] = field(default_factory=list)
    curve_notes: list[str] = field(default_factory=list)
    seconds: float = 0.0


def score(
    method: str, y_true: Sequence[str], y_pred: Sequence[str], classes: Sequence[str]
) -> MethodResult:
    """Accuracy, per-class precision/recall/F1 and the confusion matrix."""
    from sklearn.metrics import confusion_matrix, precision_recall_fscore_support

    cls = list(classes)
    p, r, f, s = precision_recall_fscore_support(
        list(y_true), list(y_pred), labels=cls, zero_division=0
    )
    conf = confusion_matrix(list(y_true), list(y_pred), labels=cls).astype(np.int64)
    acc = float(np.mean(np.array(y_true) == np.array(y_pred))) if len(y_true) else 0.0
    rows = tuple(
        ClassScore(c, float(p[i]), float(r[i]), float(f[i]), int(s[i])) for i, c in enumerate(cls)
    )
    return MethodResult(method, acc, len(y_true), tuple(cls), rows, conf)


def _closed_set(clf: MovementClassifier, windows: Sequence[FloatArray]) -> dict[str, list[str]]:
    """Closed-set predictions of every method from one trained classifier."""
    out: dict[str, list[str]] = {}
    for m in METHODS:
        c = clf if clf.method == m else clf.with_method(m)
        proba = c.predict_proba(windows)
        out[m] = [c.classes_[i] for i in proba.argmax(axis=1)]
    return out


def _chunks(seq: Sequence[FloatArray], size: int) -> Iterable[Sequence[FloatArray]]:
    for i in range(0, len(seq), size):
        yield seq[i : i + size]


def _predict_all(
    clf: MovementClassifier,
    windows: Sequence[FloatArray],
    progress: Progress,
    label: str,
    chunk: int = 25,
) -> dict[str, list[str]]:
    preds: dict[str, list[str]] = {m: [] for m in METHODS}
    if clf.moving_pose:
        preds[MOVING_POSE_RESULT] = []
    for part in _chunks(windows, chunk):
        for m, p in _closed_set(clf, part).items():
            preds[m] += p
        if clf.moving_pose:
            proba = clf.member_proba(part, "moving_pose")
            preds[MOVING_POSE_RESULT] += [clf.classes_[i] for i in proba.argmax(axis=1)]
        progress.step(label, len(part))
    return preds


def _result_names(preds: dict[str, list[str]]) -> list[str]:
    """The reported results in order: SVM, NB, the Moving Pose NN (when on), DBMM."""
    return [m for m in ("svm", "nb", MOVING_POSE_RESULT, "dbmm") if m in preds]


@dataclass(frozen=True)
class ClassifierSpec:
    """What :func:`app.recognition.classifier_from_settings` makes a classifier from
    (picklable, for the worker processes)."""

    settings: RecognitionSettings
    seed: int = 0
    rate_hz: float = CLASSIFIER_RATE_HZ

    def make(self) -> MovementClassifier:
        return classifier_from_settings(self.settings, self.seed, rate_hz=self.rate_hz)


#: One fit-and-test job: the classifier, training and test items.
_Job = tuple[ClassifierSpec, list["_Item"], list["_Item"]]


def _fit_and_predict(job: _Job) -> dict[str, list[str]]:
    """Train a classifier on the job's training items and predict its test items (every
    method; a top-level function, so that a worker process can run it)."""
    spec, train, test = job
    clf = spec.make().fit(
        [it.frames for it in train], [it.label for it in train], [it.subject for it in train]
    )
    return _predict_all(clf, [it.frames for it in test], _Silent(1), "")


def _run_jobs(
    jobs: Sequence[_Job], n_jobs: int, bar: Progress, messages: Sequence[str]
) -> list[dict[str, list[str]]]:
    """The predictions of every job, in order: one after the other (``n_jobs`` 1) or in
    ``n_jobs`` worker processes (the same results: every fit is seeded). The bar moves
    by one step per fit plus one per test item as each job ends."""
    if n_jobs <= 1 or len(jobs) <= 1:
        out = []
        for job, msg in zip(jobs, messages, strict=True):
            out.append(_fit_and_predict(job))
            bar.step(msg, 1 + len(job[2]))
        return out
    from concurrent.futures import ProcessPoolExecutor, as_completed

    with ProcessPoolExecutor(min(n_jobs, len(jobs))) as pool:
        futures = {pool.submit(_fit_and_predict, job): i for i, job in enumerate(jobs)}
        for fut in as_completed(futures):
            i = futures[fut]
            bar.step(messages[i], 1 + len(jobs[i][2]))
        return [fut.result() for fut in sorted(futures, key=futures.__getitem__)]


# --------------------------------------------------------------------------- MSR


@dataclass(frozen=True, eq=False)
class _Item:
    frames: FloatArray
    label: str
    subject: str
    group: str


def load_msr(root: str | Path) -> list[_Item]:
    """The 557 protocol sequences as items (label = action name)."""
    items = []
    for e in list_msr_action3d(root, protocol=True):
        rec = read_msr_action3d(e.path)
        items.append(_Item(rec.frames, rec.label, str(e.subject), "adult"))
    return items


def evaluate_msr(
    root: str | Path,
    *,
    random_state: int = 0,
    facing: bool = True,
    proportions: bool = False,
    rejection: bool = True,
    progress: bool = True,
    max_per_class: int | None = None,
) -> Report:
    """MSR Action3D cross-subject evaluation (see the module docstring).

    ``max_per_class``: keep at most that many training and test sequences per action
    (a quick smoke run); None: the full protocol.
    """
    t0 = time.perf_counter()
    items = load_msr(root)
    train = [it for it in items if int(it.subject) in MSR_TRAIN_SUBJECTS]
    test = [it for it in items if int(it.subject) in MSR_TEST_SUBJECTS]
    if max_per_class is not None:
        train, test = _limit(train, max_per_class), _limit(test, max_per_class)
    classes = [a for a in MSR_ACTIONS if any(it.label == a for it in train)]
    n_fit = 1 + (N_HOLDOUT_GROUPS if rejection else 0)
    bar: Progress = (
        Progress(n_fit + len(test) * (1 + (N_HOLDOUT_GROUPS if rejection else 0)))
        if progress
        else _Silent(1)
    )

    spec = ClassifierSpec(
        MSR_SETTINGS.model_copy(update={"facing": facing, "proportions": proportions}),
        random_state,
        MSR_RATE_HZ,
    )
    make = spec.make

    report = Report("msr-action3d")
    clf = make().fit(
        [it.frames for it in train], [it.label for it in train], [it.subject for it in train]
    )
    bar.step("fit: 20 actions, subjects 1 3 5 7 9")
    preds = _predict_all(clf, [it.frames for it in test], bar, "test: subjects 2 4 6 8 10")
    sec = Section(
        f"cross-subject: train subjects {MSR_TRAIN_SUBJECTS}, test {MSR_TEST_SUBJECTS}, "
        f"{len(train)} + {len(test)} sequences, {len(classes)} actions"
    )
    y = [it.label for it in test]
    for m in _result_names(preds):
        sec.results.append(score(m, y, preds[m], classes))
    sec.notes.append(f"published bar (Lie group, Vemulapalli et al. CVPR 2014): {MSR_BAR:.1%}")
    members = "SVM, NB, Moving Pose NN" if clf.moving_pose else "SVM, NB"
    sec.notes.append(
        f"DBMM static weights ({members}) from held-out entropies: "
        f"{np.round(clf.weights_, 3).tolist()}"
    )
    sec.notes.append(
        "facing normalisation: " + ("on (product default)" if facing else "off (sensor axes)")
    )
    report.sections.append(sec)
    report.sections.append(_user_adapted_msr(clf, test, classes, bar))
    if rejection:
        _rejection_msr(report, train=train, test=test, classes=classes, make=make, bar=bar)
    report.seconds = time.perf_counter() - t0
    return report


def _user_adapted_msr(
    clf: MovementClassifier, test: list[_Item], classes: Sequence[str], bar: Progress
) -> Section:
    """The user-adapted protocol: for each test subject, their first repetition of each
    action is confirmed (:meth:`MovementClassifier.adapt` for that subject, nothing
    refitted) and their other repetitions are classified with it."""
    y: list[str] = []
    pred: list[str] = []
    seconds: list[float] = []
    for subject in sorted({it.subject for it in test}):
        user = f"subject-{subject}"
        mine = [it for it in test if it.subject == subject]
        first: dict[str, _Item] = {}
        rest: list[_Item] = []
        for it in mine:
            if it.label in first:
                rest.append(it)
            else:
                first[it.label] = it
        if rest:
            for it in first.values():
                t = time.perf_counter()
                clf.adapt(it.label, it.frames, user)
                seconds.append(time.perf_counter() - t)
            proba = clf.predict_proba([it.frames for it in rest], user)
            movements = list(clf.classes_)
            y += [it.label for it in rest]
            pred += [movements[int(i)] for i in proba.argmax(axis=1)]
            clf.forget_user(user)
        bar.step(f"user-adapted: subject {subject}")
    sec = Section(
        "user-adapted: each test subject's first repetition of each action confirmed "
        f"(adapt, no refit), their other {len(y)} repetitions classified"
    )
    if not y:
        sec.notes.append("no test subject has a second repetition of an action (subset)")
        return sec
    sec.results.append(score("dbmm", y, pred, classes))
    sec.notes.append(
        f"adapting to one confirmed window: median {1000 * float(np.median(seconds)):.1f} ms, "
        f"max {1000 * float(np.max(seconds)):.1f} ms ({len(seconds)} windows)"
    )
    return sec


def _limit(items: list[_Item], n: int) -> list[_Item]:
    seen: dict[str, int] = {}
    out = []
    for it in items:
        if seen.get(it.label, 0) < n:
            out.append(it)
            seen[it.label] = seen.get(it.label, 0) + 1
    return out


def _holdout_groups(classes: Sequence[str]) -> list[list[str]]:
    ordered = sorted(classes)
    return [ordered[g::N_HOLDOUT_GROUPS] for g in range(N_HOLDOUT_GROUPS)]


def _fit_without(
    make: Callable[[], MovementClassifier], items: Sequence[_Item], held: Sequence[str]
) -> MovementClassifier:
    """A classifier fitted on ``items`` except those of the ``held`` classes (grouped by
    subject for its held-out calibration)."""
    tr = [it for it in items if it.label not in held]
    return make().fit([it.frames for it in tr], [it.label for it in tr], [it.subject for it in tr])


def _rejection_msr(
    report: Report,
    *,
    train: list[_Item],
    test: list[_Item],
    classes: Sequence[str],
    make: Callable[[], MovementClassifier],
    bar: Progress,
) -> None:
    runs = []
    for held in _holdout_groups(classes):
        clf = _fit_without(make, train, held)
        bar.step(f"fit without {len(held)} actions")
        kinds = ["known" if it.label not in held else "held-out actions" for it in test]
        runs.append(_rejection_run(clf, test, kinds, bar))
    report.rejection = _merge_rejection(runs)
    report.rejection_notes.append(
        f"{N_HOLDOUT_GROUPS} runs, each trained on the training subjects without a quarter "
        "of the actions; unknown = test sequences of the held-out actions"
    )


# --------------------------------------------------------------------------- Kinder-Gator


def load_kinder_gator(
    root: str | Path, classes: dict[str, tuple[str, ...]], unknown: Sequence[str] = ()
) -> tuple[list[_Item], list[_Item]]:
    """(items of ``classes``, items of the ``unknown`` motions labelled by motion)."""
    motion_to_class = {m: c for c, ms in classes.items() for m in ms}
    items, extra = [], []
    for e in list_kinder_gator(root):
        if e.motion in motion_to_class:
            rec = read_kinder_gator(e.path)
            items.append(_Item(rec.frames, motion_to_class[e.motion], e.participant, e.group))
        elif e.motion in unknown:
            rec = read_kinder_gator(e.path)
            extra.append(_Item(rec.frames, e.motion, e.participant, e.group))
    return items, extra


def _kg_spec(random_state: int, moving_pose: bool, standard: bool = False) -> ClassifierSpec:
    """The Kinder-Gator classifier: ``KG_SETTINGS`` with or without the Moving Pose
    member, with or without standard bone lengths."""
    settings = KG_SETTINGS.model_copy(update={"moving_pose": moving_pose, "proportions": standard})
    return ClassifierSpec(settings, random_state, KG_RATE_HZ)


def evaluate_kinder_gator(
    root: str | Path,
    *,
    random_state: int = 0,
    drawing: bool = False,
    lopo: bool = True,
    rejection: bool = True,
    progress: bool = True,
    participants: Sequence[str] | None = None,
    moving_pose: bool = KG_MOVING_POSE,
    n_jobs: int = 1,
) -> Report:
    """Kinder-Gator evaluation (see the module docstring). ``participants``: restrict to
    these participant ids (a quick run); None: all. ``moving_pose``: the DBMM's Moving
    Pose NN member (:data:`KG_MOVING_POSE`). ``n_jobs``: worker processes for the
    leave-one-participant-out folds (the same results; the other protocols run here)."""
    t0 = time.perf_counter()
    classes = dict(KG_UPPER_BODY)
    if drawing:
        classes.update(KG_AIR_DRAWING)
    items, unknown = load_kinder_gator(root, classes, KG_UNKNOWN_MOTIONS if rejection else ())
    if participants is not None:
        keep = {str(p) for p in participants}
        items = [it for it in items if it.subject in keep]
        unknown = [it for it in unknown if it.subject in keep]
    people = sorted({it.subject for it in items})
    children = [it for it in items if it.group == "child"]
    adults = [it for it in items if it.group == "adult"]
    names = sorted(classes)
    n_steps = 2 * (1 + len(children))
    if lopo:
        n_steps += len(people) + len(items)
    if rejection:
        n_steps += (
            N_HOLDOUT_GROUPS
            + N_HOLDOUT_GROUPS * len(children)
            + len([u for u in unknown if u.group == "child"]) * N_HOLDOUT_GROUPS
        )
    bar: Progress = Progress(n_steps) if progress else _Silent(1)

    def make(standard: bool = False) -> MovementClassifier:
        return _kg_spec(random_state, moving_pose, standard).make()

    report = Report("kinder-gator")
    if lopo:
        preds: dict[str, dict[int, str]] = {}
        folds = [[i for i, it in enumerate(items) if it.subject == p] for p in people]
        spec = _kg_spec(random_state, moving_pose)
        fold_preds = _run_jobs(
            [
                (spec, [it for it in items if it.subject != p], [items[i] for i in te])
                for p, te in zip(people, folds, strict=True)
            ],
            n_jobs,
            bar,
            [f"left out participant {p}" for p in people],
        )
        for te_idx, p in zip(folds, fold_preds, strict=True):
            for m, labs in p.items():
                for i, lab in zip(te_idx, labs, strict=True):
                    preds.setdefault(m, {})[i] = lab
        for group, title in (("child", "children"), ("adult", "adults")):
            idx = [i for i, it in enumerate(items) if it.group == group]
            if not idx:
                continue
            sec = Section(
                f"leave-one-participant-out, {title}: {len({items[i].subject for i in idx})} "
                f"participants, {len(idx)} trials, {len(names)} classes (trained on all other "
                "participants, children and adults)"
            )
            for m in _result_names({m: [] for m in preds}):
                sec.results.append(
                    score(m, [items[i].label for i in idx], [preds[m][i] for i in idx], names)
                )
            report.sections.append(sec)
    if adults and children:
        for standard in (False, True):
            clf = make(standard).fit(
                [it.frames for it in adults],
                [it.label for it in adults],
                [it.subject for it in adults],
            )
            bar.step("fit on the adults")
            p = _predict_all(clf, [it.frames for it in children], bar, "test the children")
            sec = Section(
                f"train on the {len({it.subject for it in adults})} adults, test on the "
                f"{len({it.subject for it in children})} children: {len(children)} trials, "
                f"{len(names)} classes"
                + (", standard bone lengths (proportions=True)" if standard else "")
            )
            for m in _result_names(p):
                sec.results.append(score(m, [it.label for it in children], p[m], names))
            report.sections.append(sec)
        if rejection:
            _rejection_kg(
                report,
                adults=adults,
                children=children,
                unknown_children=[u for u in unknown if u.group == "child"],
                classes=names,
                make=make,
                bar=bar,
            )
    report.sections[0].notes.append(
        "classes (Kinder-Gator motions): "
        + "; ".join(f"{c} = {' + '.join(classes[c])}" for c in names)
    )
    report.seconds = time.perf_counter() - t0
    return report


def _rejection_kg(
    report: Report,
    *,
    adults: list[_Item],
    children: list[_Item],
    unknown_children: list[_Item],
    classes: Sequence[str],
    make: Callable[[], MovementClassifier],
    bar: Progress,
) -> None:
    runs = []
    for held in _holdout_groups(classes):
        clf = _fit_without(make, adults, held)
        bar.step(f"fit on adults without {len(held)} classes")
        test = children + unknown_children
        kinds = [
            ("known" if it.label not in held else "held-out upper-body classes") for it in children
        ] + ["full-body motions"] * len(unknown_children)
        runs.append(_rejection_run(clf, test, kinds, bar))
    report.rejection = _merge_rejection(runs)
    report.rejection_notes.append(
        f"{N_HOLDOUT_GROUPS} runs, each trained on the adults without a quarter of the "
        "classes; tested on the children: known classes, the held-out classes and the "
        f"{len(KG_UNKNOWN_MOTIONS)} full-body motions (never taught)"
    )


def learning_curve_kinder_gator(
    root: str | Path,
    *,
    sizes: Sequence[int] = KG_CURVE_SIZES,
    repeats: int = KG_CURVE_REPEATS,
    random_state: int = 0,
    progress: bool = True,
    participants: Sequence[str] | None = None,
    moving_pose: bool = False,
    n_jobs: int = 1,
) -> tuple[list[CurvePoint], list[str]]:
    """How the children's accuracy grows with the number of training participants:
    each child is tested on its upper-body trials after training on ``k`` of the other
    participants (children and adults) drawn at random (``repeats`` draws, seeded by
    ``random_state``), for each ``k`` of ``sizes`` below their number, and on all of
    them (leave-one-participant-out). The classifier is the Kinder-Gator evaluation's,
    without the Moving Pose member unless ``moving_pose`` (with every frame kept, a fit
    and its predictions then cost about four times as much). ``n_jobs``: worker
    processes (the same results). Returns (points by size, notes)."""
    classes = dict(KG_UPPER_BODY)
    items, _ = load_kinder_gator(root, classes)
    if participants is not None:
        keep = {str(p) for p in participants}
        items = [it for it in items if it.subject in keep]
    people = sorted({it.subject for it in items})
    kids = sorted({it.subject for it in items if it.group == "child"})
    if not kids or len(people) < 2:
        raise ValueError("the learning curve needs children and at least two participants")
    plan = [(k, r) for k in sorted(set(sizes)) if 0 < k < len(people) - 1 for r in range(repeats)]
    plan.append((len(people) - 1, 0))
    spec = _kg_spec(random_state, moving_pose)
    jobs: list[_Job] = []
    sizes_of_jobs, messages = [], []
    for k, rep in plan:
        for ci, child in enumerate(kids):
            others = [q for q in people if q != child]
            rng = np.random.default_rng([random_state, k, rep, ci])
            chosen = set(rng.choice(others, size=k, replace=False).tolist())
            tr = [it for it in items if it.subject in chosen]
            jobs.append((spec, tr, [it for it in items if it.subject == child]))
            sizes_of_jobs.append(k)
            messages.append(f"{k} training participants, child {child}")
    n_steps = sum(1 + len(job[2]) for job in jobs)
    bar: Progress = Progress(n_steps) if progress else _Silent(1)
    truth: dict[int, list[str]] = {}
    preds: dict[int, dict[str, list[str]]] = {}
    for k, job, out in zip(
        sizes_of_jobs, jobs, _run_jobs(jobs, n_jobs, bar, messages), strict=True
    ):
        truth.setdefault(k, []).extend(it.label for it in job[2])
        for m, labs in out.items():
            preds.setdefault(k, {}).setdefault(m, []).extend(labs)
    points = [
        CurvePoint(
            k,
            len(truth[k]),
            {m: float(np.mean(np.array(truth[k]) == np.array(p))) for m, p in preds[k].items()},
        )
        for k in sorted(truth)
    ]
    notes = [
        f"{len(kids)} children tested on {len(classes)} upper-body classes; trained on k of "
        f"the {len(people) - 1} other participants (children and adults) drawn at random, "
        f"{repeats} draws per child and k (one with all of them); DBMM of SVM and NB "
        + ("with" if moving_pose else "without")
        + " the Moving Pose member"
    ]
    return points, notes


# --------------------------------------------------------------------------- rejection


@dataclass
class _Run:
    method: str
    novelty: NDArray[np.float64]
    accepted: NDArray[np.bool_]
    correct: NDArray[np.bool_]
    kinds: list[str]


def _rejection_run(
    clf: MovementClassifier, test: Sequence[_Item], kinds: Sequence[str], bar: Progress
) -> list[_Run]:
    out = []
    nov_all: dict[str, list[float]] = {m: [] for m in METHODS}
    acc_all: dict[str, list[bool]] = {m: [] for m in METHODS}
    cor_all: dict[str, list[bool]] = {m: [] for m in METHODS}
    clfs = {m: (clf if clf.method == m else clf.with_method(m)) for m in METHODS}
    for part_start in range(0, len(test), 25):
        part = test[part_start : part_start + 25]
        windows = [it.frames for it in part]
        for m, c in clfs.items():
            recs = c.predict_with_confidence(windows)
            nov = c.novelty(windows)
            nov_all[m] += [float(v) for v in nov]
            acc_all[m] += [r.label is not None for r in recs]
            cor_all[m] += [r.best == it.label for r, it in zip(recs, part, strict=True)]
        bar.step("unknown movements", len(part))
    for m in METHODS:
        out.append(
            _Run(m, np.array(nov_all[m]), np.array(acc_all[m]), np.array(cor_all[m]), list(kinds))
        )
    return out


def _merge_rejection(runs: list[list[_Run]]) -> list[RejectionResult]:
    from sklearn.metrics import roc_auc_score, roc_curve

    results = []
    for mi, m in enumerate(METHODS):
        nov = np.concatenate([r[mi].novelty for r in runs])
        acc = np.concatenate([r[mi].accepted for r in runs])
        cor = np.concatenate([r[mi].correct for r in runs])
        kinds = np.array([k for r in runs for k in r[mi].kinds])
        known = kinds == "known"
        if known.all() or not known.any():
            continue
        y_unknown = (~known).astype(int)
        auc = float(roc_auc_score(y_unknown, nov))
        fpr, tpr, _ = roc_curve(known.astype(int), -nov)  # positives: known, score: −novelty
        reach = tpr >= ROC_RECALL
        fa_at = float(fpr[np.argmax(reach)]) if reach.any() else 1.0
        unknown_kinds = sorted(set(kinds.tolist()) - {"known"})
        by_kind = {
            str(k): (float(acc[kinds == k].mean()), int((kinds == k).sum())) for k in unknown_kinds
        }
        auc_by_kind = {}
        for k in unknown_kinds:
            sel = known | (kinds == k)
            auc_by_kind[str(k)] = float(roc_auc_score((kinds[sel] == k).astype(int), nov[sel]))
        results.append(
            RejectionResult(
                method=m,
                n_known=int(known.sum()),
                n_unknown=int((~known).sum()),
                false_accept=float(acc[~known].mean()),
                false_reject=float((~acc[known]).mean()),
                auc=auc,
                fa_at_recall=fa_at,
                by_kind=by_kind,
                known_accuracy_accepted=float(cor[known & acc].mean())
                if (known & acc).any()
                else 0.0,
                auc_by_kind=auc_by_kind,
            )
        )
    return results


# --------------------------------------------------------------------------- output


def format_report(report: Report, per_class: bool = True) -> str:
    """The report as text: accuracy per method, then per-class P/R/F1 of each method."""
    lines = [f"naomi eval: {report.dataset} ({report.seconds:.0f} s)"]
    for sec in report.sections:
        lines += ["", f"== {sec.title}"]
        lines.append(
            "accuracy: " + ", ".join(f"{r.method.upper()} {r.accuracy:.1%}" for r in sec.results)
        )
        lines += [f"   {n}" for n in sec.notes]
        if per_class and sec.results:
            lines.append("")
            header = (
                f"{'class':22s}"
                + "".join(f" | {r.method.upper():^17s}" for r in sec.results)
                + " |  n"
            )
            lines.append(header)
            lines.append(f"{'':22s}" + " |  prec  rec   F1 " * len(sec.results) + " |")
            lines.append("-" * len(header))
            for i, name in enumerate(sec.results[0].classes):
                row = f"{name[:22]:22s}"
                for r in sec.results:
                    c = r.per_class[i]
                    row += f" | {c.precision:5.2f} {c.recall:4.2f} {c.f1:4.2f}"
                row += f" | {sec.results[0].per_class[i].support:3d}"
                lines.append(row)
    if report.curve:
        lines += ["", "== learning curve: children's accuracy against training participants"]
        lines += [f"   {n}" for n in report.curve_notes]
        for pt in report.curve:
            accs = ", ".join(f"{m.upper()} {a:.1%}" for m, a in pt.accuracy.items())
            lines.append(f"{pt.n_participants:3d} participants: {accs} ({pt.n} windows)")
    if report.rejection:
        lines += ["", "== unknown movements (rejection)"]
        lines += [f"   {n}" for n in report.rejection_notes]
        for rej in report.rejection:
            kinds = ", ".join(
                f"{k} {v:.1%} of {n}"
                + (f" (AUC {rej.auc_by_kind[k]:.3f})" if k in rej.auc_by_kind else "")
                for k, (v, n) in rej.by_kind.items()
            )
            lines.append(
                f"{rej.method.upper():5s} false accepts {rej.false_accept:.1%} of {rej.n_unknown} "
                "unknown "
                f"({kinds}); wrong rejections {rej.false_reject:.1%} of {rej.n_known} known; "
                f"ROC AUC {rej.auc:.3f}; false accepts at {ROC_RECALL:.0%} known recall "
                f"{rej.fa_at_recall:.1%}; accuracy of accepted knowns "
                f"{rej.known_accuracy_accepted:.1%}"
            )
    return "\n".join(lines)


def plot_confusion(result: MethodResult, out: str | Path, title: str = "") -> None:
    """Draw ``result``'s confusion matrix (rows normalised) to the image file ``out``."""
    from adapters.base import import_optional

    import_optional("matplotlib", "plot")
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    conf = result.confusion.astype(np.float64)
    rows = conf.sum(axis=1, keepdims=True)
    norm = np.divide(conf, rows, out=np.zeros_like(conf), where=rows > 0)
    k = len(result.classes)
    size = max(5.0, 0.38 * k + 2.5)
    fig = Figure(figsize=(size + 1.0, size), layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.subplots()
    im = ax.imshow(norm, vmin=0.0, vmax=1.0, cmap="Blues")
    ax.set_xticks(range(k), result.classes, rotation=90, fontsize=8)
    ax.set_yticks(range(k), result.classes, fontsize=8)
    ax.set_xlabel("predicted")
    ax.set_ylabel("true")
    for i in range(k):
        for j in range(k):
            if conf[i, j]:
                ax.text(
                    j,
                    i,
                    str(int(conf[i, j])),
                    ha="center",
                    va="center",
                    fontsize=6,
                    color="white" if norm[i, j] > 0.5 else "black",
                )
    fig.colorbar(im, ax=ax, fraction=0.046, label="share of the true class")
    ax.set_title(
        title or f"{result.method.upper()}: accuracy {result.accuracy:.1%} ({result.n} windows)"
    )
    fig.savefig(Path(out), dpi=110)
