"""Movement recognition: SVM, Gaussian Naive Bayes (and optionally a nearest-neighbour
member on per-frame Moving Pose descriptors) and their DBMM mixture, with an explicit
"unknown" answer and incremental learning of new movements.

Usage::

    from models.recognize import MovementClassifier
    clf = MovementClassifier(method="dbmm", random_state=0)
    clf.fit(windows, labels)              # windows: sequence of (T_i, 15, 3) arrays
    clf.predict(windows)                  # -> list[str | None]; None = unknown
    clf.predict_proba(windows)            # -> (n, len(clf.classes_))
    clf.member_proba(windows, "svm")      # one member's own posterior
    label, best, confidence = clf.classify(window)
    clf.add_class("big_wave", demos)      # refit with the new demonstrations
    arrays = clf.to_arrays()              # dict[str, ndarray], no pickle
    clf2 = MovementClassifier.from_arrays(arrays)

Windows are (T, 15, 3) in metres, contract joint order, NaN for a missing joint
(:mod:`models.body`), sampled at ``rate_hz``. Each is described by the body-normalised
features of :mod:`models.features` (invariant to position, size and facing).

**Training data.** Every training window (a *source*) is kept together with
``n_augment`` random variants (:mod:`models.augment`: crops, time warp, speed,
amplitude, torso yaw wobble) and, for mirrored classes, the mirror image of the source
and of each variant. ``mirror="one_armed"`` mirrors a class when most of its
demonstrations move one arm at least twice as much as the other (:func:`is_one_armed`);
``"all"`` mirrors every class (when no label depends on which arm is used); ``"none"``
never. (Mirroring a class whose mirror image is another taught class — "raise the left
hand" vs "raise the right hand" — merges them: use ``"none"`` or ``mirror=False``.)

**Base classifiers**, on the features standardised one by one (each feature's spread
floored at ``STD_FLOOR`` × its block's median, each block of
:func:`models.features.feature_blocks` weighted equally):

- *SVM*: one linear SVM per class against the rest (``LinearSVC``, squared hinge, ``C``;
  a class with fewer windows than the median class has its positives weighted up to
  it). Decision values become probabilities by a softmax with a temperature fitted on
  held-out decision values (temperature scaling, Guo et al. 2017): calibrated
  probabilities without the five Platt refits of ``SVC(probability=True)``.
- *NB*: Gaussian Naive Bayes on a discriminant projection of the features: PCA
  (``n_components``, whitened) then LDA (Ledoit–Wolf shrinkage) to K − 1 dimensions,
  where NB's Gaussian, independent-feature assumptions are reasonable; each class's
  variances are shrunk toward the pooled within-class variance (``nb_pooling``: a
  class has only a dozen sources, and its augmented variants are not independent);
  its log-likelihoods get a held-out temperature too. (Measured on MSR Action3D, inner
  leave-one-subject-out cross-validation over the five training subjects: NB on the
  raw standardised features 53 %, on 64 PCA scores 69 %,
  on this projection 76 % with per-class variances, 79 % with ``nb_pooling`` 0.8,
  75 % with fully pooled variances (values tried: 0, 0.5, 0.8, 1); on the test
  subjects 77.3 % → 83.2 %.)

- *Moving Pose NN* (``moving_pose=True``; off by default here, on in the product with
  ``mp_codebook`` 32: ``recognition.moving_pose`` of :mod:`app.config`): a non-parametric,
  frame-level member. Every frame of every training source (and of its mirror image,
  for mirrored classes; not of the augmented variants) is kept as a "Moving Pose"
  descriptor (:func:`models.features.moving_pose`: the 14 body-frame joint positions,
  their velocities and accelerations, Zanfir et al., ICCV 2013; each part divided by
  its mean absolute value over the training frames, velocity weighted
  ``MP_VELOCITY_WEIGHT``, acceleration ``MP_ACCEL_WEIGHT``). A window's score for a
  class is minus the mean, over its frames, of the squared distance to the nearest
  training frame of that class (naive-Bayes nearest neighbour, Boiman et al., CVPR
  2008): it matches each instant of the motion, where the other two see statistics of
  the whole window, and so errs on other windows. Its scores get a held-out
  temperature too. Learning a class is only storing its frames. Cost: one distance
  per (window frame, training frame). Measured (``bench/recognize.py``, one thread):
  ``classify`` 6.5–7.0 ms median per MSR window with it (10 800 training frames;
  3.5 ms of it the member), against 2.9 ms without; on the default library (5 s
  windows at 30 Hz) 88–92 ms with it, 4.2 ms without — far over the 5 ms budget, hence
  off by default (``add_class`` stays at 0.4–0.5 s either way).

  *Condensed* (``mp_codebook`` = n > 0): each class's scaled frames are replaced by at
  most n centres of a mini-batch k-means (sklearn ``MiniBatchKMeans``, seeded by
  ``random_state``; the raw frames stay stored for refits), in the held-out folds as in
  the final model; :meth:`add_class` condenses only the taught class and keeps the
  other codebooks; the distances are then computed in single precision. Measured on
  MSR Action3D, inner leave-one-subject-out cross-validation over the five training
  subjects (284 sequences, MSR settings of :mod:`app.evaluate`; member / DBMM): every
  frame 89.4 / 91.9 %; 128 centres 90.5 / 92.3 %; 64 centres 91.2 / 93.0 %; 32 centres
  89.4 / 92.3 % (32 and 64 in double and single precision: the same) — the accuracy
  holds. On Kinder-Gator (information only, not used to choose; 32 centres against
  every frame, member / DBMM): children leave-one-participant-out 69.6 / 75.4 % (73.7
  / 75.9), adults 73.2 / 78.1 % (82.1 / 77.7), adults → children 62.1 / 64.3 % (65.6 /
  67.9) — a class there has thousands of frames, and 32 centres lose some of the
  member's own accuracy. On the default library (``bench/recognize.py``, one thread, load ≈ 1): 64
  centres per class (512 in all, double precision) ``classify`` 6.2 ms median,
  ``add_class`` 1.04 s (it then rescaled every stored frame; now only the taught
  class's); 32 centres, single precision: ``classify`` 5.4–5.7 ms median (two runs)
  against 4.1–4.4 ms without the member (the same fitted model with the member switched
  off: 4.4–4.6 ms), ``add_class`` 0.53–0.61 s against 0.52–0.55 s. The member's own
  steps take ≈ 0.5 ms (descriptors 0.16 ms, distances and minima 0.35 ms); the window
  features of the DBMM's three steps then took ≈ 4 ms of the 5 ms budget. Since the
  per-frame work of those features is done once per window rather than once per step
  (:func:`models.features.subwindow_features_of`): ``classify`` 2.42 ms median without
  the member, 3.27 ms (p95 3.62) with 32 centres, ``add_class`` 0.39 / 0.41 s — so the
  product now turns the member on with 32 centres (:func:`app.library.new_classifier`;
  its first fit of the default library 15 s instead of 8 s at a peak of 0.51 GB
  instead of 0.35 GB, the cached classifier 55 MB instead of 25 MB: the raw frames are
  kept for refits).
  With the member the DBMM normalises each window once for both (≈ 0.4 ms saved).

**Feature views.** ``svm_view`` and ``nb_view`` (None: every block; else a list of
block names of :func:`models.features.feature_blocks`) restrict each base classifier
to some blocks: the SVM's weights outside its view are zero (its inputs there are
zeroed), and the NB gets its own PCA of its view's features (stored with the model, so
:meth:`add_class` keeps it as it keeps the shared one); the scaling, the novelty
embedding and the distance test still see every block. Two classifiers that see the
same features err together, and a mixture of them cannot beat the better one; on
different views they make different mistakes. The default (None, None) keeps the
former behaviour; ``naomi eval`` on MSR Action3D uses the views chosen by inner
cross-validation there (:mod:`app.evaluate`).

**DBMM** (:mod:`models.dbmm`): the two (three) posteriors are mixed with the published
entropy weights, estimated from their *held-out* posteriors, then updated over successive
sub-windows of the window (``n_sub`` sub-windows of ``sub_fraction`` of its length,
evenly spaced, then the whole window as the last step) with the previous step's
posterior as the prior (additive ``smoothing``). ``predict`` treats each window on its
own. Departures from the published form are listed in :mod:`models.dbmm`.

**Measured** (``naomi eval``, closed set; settings chosen by inner cross-validation on
the training subjects only, see :mod:`app.evaluate`): MSR Action3D cross-subject, both
members on every block: SVM 87.5 %, NB 83.2 %, DBMM 87.5 % (before: 85.3 / 77.3 /
85.3 %) — the two base classifiers saw the same features and erred together (on the
test subjects only 5 windows were wrong for the SVM and right for NB, so no mixture of
the two could exceed 89.4 %). With the feature views chosen by leave-one-subject-out
cross-validation over the five training subjects (SVM on all blocks but ``hod``, NB on
``speed`` + ``hod``; inner CV SVM / NB / DBMM 85.2 / 78.5 / 85.6 % → 83.8 / 78.9 /
88.0 %): test subjects SVM 86.8 %, NB 79.9 %, DBMM 87.5 % — the DBMM is now above
both its members but no better than before, and still under the published 89.5 %; the
inner-CV gain (+2.4 points, 7 of 284 sequences) did not carry over to the test
subjects. More or other feature blocks did not help either (:mod:`models.features`).
With the Moving Pose NN as a third member (``moving_pose=True``, chosen like the rest
by leave-one-subject-out cross-validation over the five training subjects only; inner
CV SVM / NB / Moving Pose / DBMM 83.8 / 78.9 / 89.4 / 91.9 %, against 88.0 % for the
two-member DBMM; the member right on 29 of the 46 sequences the SVM gets wrong, wrong
on 13 the SVM gets right): test subjects SVM 86.8 %, NB 79.9 %, Moving Pose NN 89.4 %,
DBMM **91.2 %** — above each member and the published 89.5 % (re-run with this code:
the same, and the same rejection figures). On Kinder-Gator with the MSR settings
untouched (every frame kept, nothing tuned there; :mod:`app.evaluate`): DBMM
leave-one-participant-out children 73.2 → 75.9 %, adults 75.0 → 77.7 %, adults →
children 60.3 → 67.9 % (member alone 73.7 / 82.1 / 65.6 %) — better, still far from
90 %; its unknown rule did not gain (false accepts at 90 % known recall 37.9 → 46.9 %).

*Third members tried and not kept* (same inner CV, same SVM / NB views): 1-NN DTW
(``dtaidistance``) on the body-frame joint trajectories 71.8 % alone, right on 19 of
the SVM's errors but wrong on 53 of its successes; an MLP (the published "ANN"
member) on the standardised window features 73.9–84.2 % (one hidden layer of 256 with
alpha 0.01 / 1 without the augmented variants 73.9 / 78.2 %, with them alpha 1 / 10
84.2 / 82.4 %; (128, 64) 81.3 %), right on only 15–19 of the SVM's errors — it errs
much as the SVM does; k-NN frame votes (k = 10) instead of the nearest-neighbour
distances 77.8–85.9 %. Moving Pose settings (member alone / DBMM; the DBMM figures
from a quick simulation of the mixture on the saved inner-CV posteriors, the
integrated classifier then gave 91.9 % at the kept setting): positions only 61.3 %
alone; velocity, acceleration weights (0.5, 0.25) 83.1 % alone, (0.75, 0.6) 89.8 /
90.8 %, (1, 0.5) 90.1 / 91.9 %, (1.5, 0.5) 89.4 / **92.3 %** (kept), (1, 1) 90.1 /
91.9 %, (1, 0.25) 89.4 / 91.2 %, (2, 0.5) 90.1 / 91.9 %; standard bone lengths 83.1–
88.4 % alone for the same weights; plain rather than squared distances 90.5 / 91.2 %
at (1, 0.5). With the member, the DBMM's dynamic weight update gave 92.3 % and
smoothing 0.3 91.9 % in inner CV — one sequence either way, so ``app.evaluate``'s
former settings were kept.

**Held-out data.** ``fit`` runs a ``cv_folds``-fold cross-validation grouped by source
(``groups`` if given, e.g. the participant; augmented variants always stay with their
source) for the held-out posteriors behind the temperatures, the DBMM weights and the
unknown rule. ``add_class``/``remove_class`` are incremental: they keep the feature
scaling, the PCA basis and that calibration, retrain only the binary SVMs the change
can affect (see :meth:`MovementClassifier.add_class`), each on a working set (the
likely support vectors, found from the previous solution or from the same SVM trained
in the 128-value PCA embedding, grown by the windows that violate the margin until none
does: the solution of training on every window), and refit the LDA/NB (cheap; the LDA
is computed here, as sklearn's eigen solver does, without its overhead). Measured on
the default library (8 movements × 40 synthetic users, 1800 training windows), one
process, 3 demonstrations: 0.5 s of CPU (was 0.75 s; 1–1.6 s wall on a loaded
machine). :meth:`recalibrate` redoes everything as ``fit`` does.

**Unknown.** Three tests, each a number that grows as a window looks less like the
taught movements:

- *distance*: the distance, in the PCA embedding of the standardised features, to the
  nearest training window of the predicted class, divided by that class's typical
  nearest-neighbour distance (the median, over its sources, of the distance to the
  nearest window of the class from *another* source). It catches movements unlike
  anything taught (e.g. full-body motions);
- *doubt*: 1 − the largest full-window posterior (SVM, NB, or their static DBMM
  mixture for ``dbmm``). It catches movements between taught ones;
- *density*: − the largest NB class-conditional log-density log p(x | class) in the
  discriminant space (a generative score: how probable the window is under any taught
  movement; without the class priors, so a movement taught from a few demonstrations
  is not less probable for being rare).

All three are measured on *held-out* data — every training source scored by the
models of the cross-validation fold that did not see its group (with ``groups`` = the
participant, as a new person's window would be) — and each is normalised by its
held-out median and ``NORM_QUANTILE`` quantile (floored by ``SPREAD_FLOOR``). The
novelty is the largest normalised test; its threshold is the ``known_recall``
quantile of the held-out novelty of known movements (the operating point, chosen on
data: 90 % of known movements accepted by default, the issue's operating point). The
former rule (distance and doubt, each at a union-bound quantile, no density) let
through 43 % of the unknown movements on Kinder-Gator and 90 % on MSR Action3D.
:meth:`novelty` returns 1 + (novelty − threshold): above 1, unknown. With fewer than
``MIN_CALIBRATION`` held-out sources only the distance test is used, at
``DEFAULT_THRESHOLD``. A class with fewer than ``MIN_CALIBRATION`` sources (a movement
just taught from a few demonstrations, usually one person's) has a distance scale of
at least the median scale of the well-sampled classes: its own demonstrations only
tell how alike one person's repetitions are, and later windows of other people were
answered unknown. After :meth:`add_class` the calibration is kept (the new class gets
its distance scale).

``mp_novelty=True`` (with ``moving_pose``; off by default) adds a fourth test for the
DBMM: the Moving Pose member's nearest-frame distance (minus its best class score: the
mean squared distance of the window's frames to the nearest training frames of the
closest class), calibrated on the same held-out sources. Measured on MSR Action3D
(``naomi eval``'s rejection protocol, every frame kept): DBMM false accepts 79.5 →
79.9 %, ROC AUC 0.820 → 0.808, false accepts at 90 % known recall 66.7 → 71.1 % —
worse, so not adopted (Kinder-Gator not run).

**Persistence without pickle.** :meth:`MovementClassifier.to_arrays` returns plain
arrays (training features as float32, labels, groups, mirror flags, the Moving Pose
member's training frames as float32 with the training row of each, the parameters as
JSON text, and the fitted model as arrays); :meth:`from_arrays` restores a classifier
that predicts exactly like the saved one without refitting (loading costs reading the
arrays: 20 MB for 1600 training windows) and that can learn further classes.
``FORMAT_VERSION`` 5: the unknown rule's arrays have a fourth column (the frame-distance
test); ``mp_codebook`` is a parameter (the centres are ``model_mp_train``).
``np.savez`` / ``np.load(..., allow_pickle=False)`` store them; :meth:`save` and
:meth:`load` do that.
"""

from __future__ import annotations

import json
import zlib
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Final, Literal, NamedTuple

import numpy as np
from numpy.typing import NDArray

from models.augment import augment_window, mirror_window
from models.body import INDEX, FloatArray, check_window
from models.dbmm import dbmm, entropy_weights, mean_entropy
from models.features import (
    FEATURES_VERSION,
    feature_blocks,
    feature_size,
    moving_pose,
    moving_pose_of,
    moving_pose_size,
    normalise_window,
    subwindow_features_of,
    subwindow_slices,
    window_features,
)

Method = Literal["dbmm", "svm", "nb"]
#: The DBMM's members, for :meth:`MovementClassifier.member_proba`.
Member = Literal["svm", "nb", "moving_pose"]
MirrorMode = Literal["none", "one_armed", "all"]
IntArray = NDArray[np.int64]

#: Version of the :meth:`MovementClassifier.to_arrays` layout.
FORMAT_VERSION: Final[int] = 5
#: Fewest calibration sources for a data-driven rejection threshold.
MIN_CALIBRATION: Final[int] = 5
#: Floor of a feature's spread, as a fraction of its block's median spread.
STD_FLOOR: Final[float] = 0.25
#: Smallest doubt threshold: a window whose best class has a posterior of at least
#: 1 − MIN_DOUBT is never rejected for doubt (when the held-out posteriors are all
#: near-certain, their quantile would otherwise be ~0 and every new window "doubtful").
MIN_DOUBT: Final[float] = 0.05
#: Incremental SVM refits start from the windows whose margin under the previous
#: solution is below this (the support vectors, margin < 1, and a little more).
WARM_MARGIN: Final[float] = 1.2
#: Rounds of the SVM working set before falling back to training on every window.
WORKING_SET_ROUNDS: Final[int] = 10
#: Most margin violators added to the SVM working set per round (or half its size).
WORKING_SET_SEED: Final[int] = 100
#: Rejection threshold (distance / class scale) used only when there are too few
#: held-out sources to calibrate the unknown rule.
DEFAULT_THRESHOLD: Final[float] = 2.0
#: Each test of the unknown rule is normalised by the median and this quantile of its
#: held-out values on known movements.
NORM_QUANTILE: Final[float] = 0.9
#: Smallest spread of each test's normalisation (distance, doubt, density): when the
#: held-out values hardly vary, slightly unusual windows must not look novel.
SPREAD_FLOOR: Final[FloatArray] = np.array([0.25, MIN_DOUBT, 1.0, 1e-9])
#: Weights of the velocity and acceleration parts of the Moving Pose descriptor (each
#: part first divided by its mean absolute value over the training frames; the pose
#: part has weight 1), chosen by inner cross-validation on MSR Action3D (module
#: docstring).
MP_VELOCITY_WEIGHT: Final[float] = 1.5
MP_ACCEL_WEIGHT: Final[float] = 0.5

_EPS: Final[float] = 1e-12


class Recognition(NamedTuple):
    """One window's answer: ``label`` (None = unknown), the ``best`` class and the
    method's posterior ``confidence`` in it (0–1)."""

    label: str | None
    best: str
    confidence: float


@dataclass
class _Model:
    """The fitted state, as arrays only (what inference needs)."""

    mean: FloatArray  # (D,) feature means
    inv: FloatArray  # (D,) 1 / (std · sqrt(block size))
    svm_coef: FloatArray  # (K, D) (K = 1: zeros)
    svm_intercept: FloatArray  # (K,)
    nb_proj: FloatArray  # (D, m): standardised features → discriminant space
    nb_offset: FloatArray  # (m,)
    nb_theta: FloatArray  # (K, m)
    nb_var: FloatArray  # (K, m)
    nb_logprior: FloatArray  # (K,)
    emb_proj: FloatArray  # (D, q): standardised features → PCA embedding
    emb_offset: FloatArray  # (q,)
    pca_var: FloatArray  # (q,) variance of each PCA score (whitening of the NB input)
    emb_train: FloatArray  # (n, q) embedding of every training window
    train_class: IntArray  # (n,) class index of every training window
    class_scale: FloatArray  # (K,) typical leave-source-out NN distance of each class
    nb_pca_proj: FloatArray  # (D, q'): standardised features → the NB's PCA scores
    nb_pca_offset: FloatArray  # (q',)
    nb_pca_var: FloatArray  # (q',) variance of each of them (whitening)
    # Moving Pose member (empty when off): descriptor scaling and the training frames'
    # scaled descriptors, sorted by class
    mp_inv: FloatArray  # (P,) per-value factor of the raw Moving Pose descriptor
    mp_train: FloatArray  # (F, P) every training frame, scaled
    mp_class: IntArray  # (F,) its class index (non-decreasing)
    mp_sq: FloatArray  # (F,) squared norm of each row of mp_train
    # unknown rule, per method (rows: svm, nb, dbmm) and test (columns: distance, doubt,
    # density): test value → (value − loc) / spread (spread inf: test off); the novelty
    # is the largest of them, unknown above ``nov_threshold``
    nov_loc: FloatArray = field(default_factory=lambda: np.zeros((3, 4)))
    nov_spread: FloatArray = field(
        default_factory=lambda: np.array([[1.0, np.inf, np.inf, np.inf]] * 3)
    )
    nov_threshold: FloatArray = field(default_factory=lambda: np.full(3, DEFAULT_THRESHOLD))
    temperature_svm: float = 1.0
    temperature_nb: float = 1.0
    temperature_mp: float = 1.0
    weights: FloatArray = field(default_factory=lambda: np.array([0.5, 0.5]))


_MODEL_ARRAYS: Final[tuple[str, ...]] = (
    "mean",
    "inv",
    "svm_coef",
    "svm_intercept",
    "nb_proj",
    "nb_offset",
    "nb_theta",
    "nb_var",
    "nb_logprior",
    "emb_proj",
    "emb_offset",
    "pca_var",
    "emb_train",
    "train_class",
    "class_scale",
    "nb_pca_proj",
    "nb_pca_offset",
    "nb_pca_var",
    "mp_inv",
    "mp_train",
    "mp_class",
    "mp_sq",
    "weights",
    "nov_loc",
    "nov_spread",
    "nov_threshold",
)
_MODEL_SCALARS: Final[tuple[str, ...]] = ("temperature_svm", "temperature_nb", "temperature_mp")
#: The methods in the order of the rows of the unknown rule's arrays.
_METHODS: Final[tuple[Method, ...]] = ("svm", "nb", "dbmm")


def _softmax(z: FloatArray) -> FloatArray:
    z = z - z.max(axis=-1, keepdims=True)
    e = np.exp(z)
    return np.asarray(e / e.sum(axis=-1, keepdims=True))


def _shrunk_cov(X: FloatArray) -> FloatArray:
    """Ledoit–Wolf shrunk covariance of the standardised columns of X, scaled back
    (``sklearn.discriminant_analysis``'s ``shrinkage="auto"``, without its overhead)."""
    Xc = X - X.mean(axis=0)
    scale = Xc.std(axis=0)
    scale[scale == 0.0] = 1.0
    Xc = Xc / scale
    n, p = Xc.shape
    emp = Xc.T @ Xc / n
    if p == 1:
        return np.asarray(emp * scale[:, None] * scale[None, :])
    X2 = Xc**2
    trace = X2.sum(axis=0) / n
    mu = float(trace.sum()) / p
    beta_ = float((X2.T @ X2).sum())
    delta_ = float((emp**2).sum())
    beta = (beta_ / n - delta_) / (p * n)
    delta = (delta_ - 2.0 * mu * float(trace.sum()) + p * mu**2) / p
    beta = min(beta, delta)
    shrink = 0.0 if beta == 0 else beta / delta
    cov = (1.0 - shrink) * emp
    cov.flat[:: p + 1] += shrink * mu
    return np.asarray(cov * scale[:, None] * scale[None, :])


def _lda_scalings(Z: FloatArray, y: IntArray, k: int) -> FloatArray:
    """Discriminant directions (columns, best first) of Z labelled y in 0..k−1: the
    eigen solver of ``LinearDiscriminantAnalysis(solver="eigen", shrinkage="auto")``
    (within-class scatter: the class-prior-weighted Ledoit–Wolf covariances)."""
    from scipy import linalg

    prior = np.bincount(y, minlength=k) / len(y)
    Sw = sum(prior[c] * _shrunk_cov(Z[y == c]) for c in range(k) if prior[c] > 0)
    Sb = _shrunk_cov(Z) - Sw
    evals, evecs = linalg.eigh(Sb, Sw)
    return np.asarray(evecs[:, np.argsort(evals)[::-1]], dtype=np.float64)


def is_one_armed(window: FloatArray, ratio: float = 2.0) -> bool:
    """Whether one arm (hand and elbow, relative to its shoulder, in the body frame)
    moves at least ``ratio`` times as much as the other in a window (T, 15, 3)."""
    p = normalise_window(window)
    energy = []
    for side in ("left", "right"):
        s = p[:, INDEX[f"{side}_shoulder"]]
        rel = p[:, [INDEX[f"{side}_hand"], INDEX[f"{side}_elbow"]]] - s[:, None]
        energy.append(float(rel.std(axis=0).sum()))
    lo, hi = sorted(energy)
    return hi >= ratio * max(lo, 1e-9)


def _check_view(view: Sequence[str] | None, name: str) -> tuple[str, ...] | None:
    """A feature view: None (every block) or block names of
    :func:`models.features.feature_blocks`, in the vector's order."""
    if view is None:
        return None
    blocks = feature_blocks()
    if isinstance(view, str | bytes) or not view or any(b not in blocks for b in view):
        raise ValueError(
            f"{name} must be None or a non-empty list of feature blocks {list(blocks)}, "
            f"got {view!r}"
        )
    return tuple(b for b in blocks if b in view)


def _view_mask(view: tuple[str, ...] | None) -> FloatArray | None:
    """1 on the features of the view's blocks, 0 elsewhere (None: every feature)."""
    if view is None:
        return None
    mask = np.zeros(feature_size())
    for name, sl in feature_blocks().items():
        if name in view:
            mask[sl] = 1.0
    return mask


def _check_windows(windows: object, name: str) -> list[FloatArray]:
    if isinstance(windows, np.ndarray) and windows.ndim == 4:
        seq: Sequence[object] = list(windows)
    elif isinstance(windows, Sequence) and not isinstance(windows, str | bytes):
        seq = windows
    else:
        raise ValueError(
            f"{name} must be a sequence of arrays (T, 15, 3), got {type(windows).__name__}"
        )
    if len(seq) == 0:
        raise ValueError(f"{name} is empty (expected at least one window (T, 15, 3))")
    return [check_window(w, f"{name}[{i}]") for i, w in enumerate(seq)]


class MovementClassifier:
    """Recognise movements from skeleton windows; see the module docstring.

    Parameters: ``method`` ("dbmm", "svm" or "nb"), ``random_state`` (everything is
    deterministic given it), ``rate_hz`` (frame rate of the windows), ``facing``
    (normalise the body's facing), ``proportions`` (standard bone lengths, see
    :mod:`models.features`), ``mirror`` (see the module docstring),
    ``n_augment`` (variants per source), ``C`` (SVM regularisation), ``n_sub`` and
    ``sub_fraction`` (DBMM sub-windows), ``smoothing`` (DBMM prior smoothing),
    ``dynamic_weights`` (DBMM weight update), ``known_recall`` (operating point of the
    unknown rule), ``cv_folds`` (folds of the calibration), ``n_components`` (PCA size
    of the NB projection and of the novelty embedding), ``nb_pooling`` (NB variance
    pooling), ``svm_view`` and ``nb_view`` (feature blocks each base classifier sees;
    None: all), ``moving_pose`` (add the Moving Pose nearest-neighbour member to the
    DBMM).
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
        moving_pose: bool = False,
        mp_codebook: int = 0,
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
        views = [_check_view(v, name) for v, name in ((svm_view, "svm_view"), (nb_view, "nb_view"))]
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
        # training data: one row per training window (sources and their variants)
        self._X = np.empty((0, feature_size()))
        self._label: list[str] = []
        self._group: IntArray = np.empty(0, dtype=np.int64)  # source group (CV, novelty)
        self._is_source: NDArray[np.bool_] = np.empty(0, dtype=bool)
        self._mirrored: dict[str, bool] = {}
        # Moving Pose member: raw descriptors of the frames of the source windows (and
        # of their mirror images), with the training row each belongs to
        self._F = np.empty((0, moving_pose_size()))
        self._F_row: IntArray = np.empty(0, dtype=np.int64)
        self._model: _Model | None = None

    # ------------------------------------------------------------------ parameters

    def get_params(self) -> dict[str, object]:
        """The constructor parameters."""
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

    # ------------------------------------------------------------------ training

    def fit(
        self,
        windows: Sequence[FloatArray],
        labels: Sequence[str],
        groups: Sequence[object] | None = None,
    ) -> MovementClassifier:
        """Train on ``windows`` (sequence of (T_i, 15, 3)) labelled ``labels``.

        ``groups`` (optional, one per window): which windows belong together for the
        held-out calibration (e.g. the participant); by default every window is its own
        group. Replaces any previous training.
        """
        ws = _check_windows(windows, "windows")
        labs = self._check_labels(labels, len(ws))
        if groups is None:
            gid = np.arange(len(ws), dtype=np.int64)
        else:
            if isinstance(groups, str | bytes) or len(groups) != len(ws):
                raise ValueError(f"groups must have one entry per window ({len(ws)})")
            _, inverse = np.unique(np.array([str(g) for g in groups]), return_inverse=True)
            gid = inverse.astype(np.int64)
        self._X = np.empty((0, feature_size()))
        self._label = []
        self._group = np.empty(0, dtype=np.int64)
        self._is_source = np.empty(0, dtype=bool)
        self._mirrored = {}
        self._F = np.empty((0, moving_pose_size()))
        self._F_row = np.empty(0, dtype=np.int64)
        self._model = None
        rng = np.random.default_rng([self.random_state, 0])
        for name in sorted(set(labs)):
            idx = [i for i, lab in enumerate(labs) if lab == name]
            self._append(name, [ws[i] for i in idx], gid[idx], rng, None, positions=idx)
        self._refit(full=True)
        return self

    def add_class(
        self, name: str, windows: Sequence[FloatArray], mirror: bool | None = None
    ) -> MovementClassifier:
        """Learn a new movement ``name`` from demonstrations (sequence of (T_i, 15, 3)),
        or add demonstrations to a known one. ``mirror``: also learn their mirror images
        (None: the classifier's ``mirror`` mode decides).

        Incremental: the feature scaling, PCA basis and calibration of the last
        :meth:`fit` are kept; of the one-vs-rest SVMs only the new class's and those
        for which a new window falls inside the margin are retrained (the others'
        optimum cannot change: the new windows add no hinge loss to them).
        """
        if not isinstance(name, str) or not name:
            raise ValueError(f"name must be a non-empty string, got {name!r}")
        ws = _check_windows(windows, "windows")
        start = int(self._group.max()) + 1 if self._group.size else 0
        rng = np.random.default_rng([self.random_state, 1, zlib.crc32(name.encode())])
        n_before = len(self._label)
        self._append(name, ws, np.arange(start, start + len(ws), dtype=np.int64), rng, mirror)
        if self._model is None or len(self.classes_) < 2:
            self._refit(full=True)
        else:
            self._refit(full=False, changed=self._X[n_before:], grown={name})
        return self

    def remove_class(self, name: str) -> MovementClassifier:
        """Forget movement ``name`` (ValueError if it is not known) and refit
        incrementally (as :meth:`add_class`)."""
        if name not in self.classes_:
            raise ValueError(f"name {name!r} is not a known class (known: {self.classes_})")
        keep = np.array([lab != name for lab in self._label])
        removed = self._X[~keep]
        new_row = np.cumsum(keep) - 1
        frames = keep[self._F_row]
        self._F = self._F[frames]
        self._F_row = new_row[self._F_row[frames]].astype(np.int64)
        self._X = self._X[keep]
        self._label = [lab for lab, k in zip(self._label, keep, strict=True) if k]
        self._group = self._group[keep]
        self._is_source = self._is_source[keep]
        self._mirrored.pop(name, None)
        if not self._label:
            self._model = None
            self.classes_ = []
            return self
        if len(set(self._label)) < 2:
            self._refit(full=True)
        else:
            self._refit(full=False, changed=removed, grown=set())
        return self

    def rename_class(self, old: str, new: str) -> MovementClassifier:
        """Rename class ``old`` to ``new`` (no refit needed; ValueError if ``old`` is
        unknown or ``new`` is taken)."""
        if old not in self.classes_:
            raise ValueError(f"old {old!r} is not a known class (known: {self.classes_})")
        if not isinstance(new, str) or not new or (new in self.classes_ and new != old):
            raise ValueError(f"new must be a non-empty name not already used, got {new!r}")
        if new == old:
            return self
        model = self._fitted()
        old_classes = list(self.classes_)
        self._label = [new if lab == old else lab for lab in self._label]
        self._mirrored[new] = self._mirrored.pop(old, False)
        renamed = [new if c == old else c for c in old_classes]
        order = np.argsort(np.array(renamed, dtype=str), kind="stable")
        perm = {int(src): dst for dst, src in enumerate(order)}
        for attr in (
            "svm_coef",
            "svm_intercept",
            "nb_theta",
            "nb_var",
            "nb_logprior",
            "class_scale",
        ):
            setattr(model, attr, np.asarray(getattr(model, attr))[order])
        model.train_class = np.array([perm[int(c)] for c in model.train_class], dtype=np.int64)
        mp_class = np.array([perm[int(c)] for c in model.mp_class], dtype=np.int64)
        by_class = np.argsort(mp_class, kind="stable")
        model.mp_train, model.mp_class = model.mp_train[by_class], mp_class[by_class]
        model.mp_sq = model.mp_sq[by_class]
        self.classes_ = [renamed[i] for i in order]
        return self

    def recalibrate(self) -> MovementClassifier:
        """Refit everything from the stored training windows, with a new held-out
        calibration (temperatures, DBMM weights), as :meth:`fit` does."""
        if not self._label:
            raise RuntimeError("MovementClassifier is not fitted")
        self._refit(full=True)
        return self

    def with_method(self, method: Method) -> MovementClassifier:
        """A copy answering with another ``method`` (the fitted models are shared
        read-only; no refit)."""
        arrays = self.to_arrays()
        params = json.loads(str(arrays["params"]))
        params["method"] = method
        arrays["params"] = np.array(json.dumps(params))
        return MovementClassifier.from_arrays(arrays)

    def _check_labels(self, labels: Sequence[str], n: int) -> list[str]:
        if isinstance(labels, str | bytes) or len(labels) != n:
            raise ValueError(f"labels must have one entry per window ({n})")
        out = [str(lab) for lab in labels]
        if any(not lab for lab in out):
            raise ValueError("labels must be non-empty strings")
        return out

    def _append(
        self,
        name: str,
        windows: list[FloatArray],
        groups: IntArray,
        rng: np.random.Generator,
        mirror: bool | None,
        *,
        positions: Sequence[int] | None = None,
    ) -> None:
        """Add the windows of class ``name`` with their variants; ``positions``: their
        indices in the caller's ``windows`` (for error messages)."""
        if mirror is None:
            if self.mirror == "all":
                mirror = True
            elif self.mirror == "one_armed":
                votes = [is_one_armed(w) for w in windows]
                mirror = sum(votes) * 2 > len(votes)
            else:
                mirror = False
        mirror = bool(mirror) or self._mirrored.get(name, False)
        rows: list[FloatArray] = []
        grp: list[int] = []
        src: list[bool] = []
        frames: list[FloatArray] = []
        frame_rows: list[IntArray] = []

        def add_frames(v: FloatArray, row: int) -> None:
            mp = moving_pose(v, self.rate_hz, self.facing, self.proportions)
            frames.append(mp)
            frame_rows.append(np.full(len(mp), row, dtype=np.int64))

        for i, (w, g) in enumerate(zip(windows, groups, strict=True)):
            try:
                base = window_features(w, self.rate_hz, self.facing, self.proportions)
            except ValueError as err:
                where = positions[i] if positions is not None else i
                raise ValueError(f"windows[{where}]: {err}") from err
            first = len(self._X) + len(rows)  # this source's training row
            if self.moving_pose:
                add_frames(w, first)
            feats = [base]
            variants = [augment_window(w, rng) for _ in range(self.n_augment)]
            if mirror:
                variants += [mirror_window(v) for v in [w, *variants]]
            for j, v in enumerate(variants):
                try:
                    feats.append(window_features(v, self.rate_hz, self.facing, self.proportions))
                except ValueError:
                    continue  # a variant lost the body (e.g. a crop of untracked frames)
                if self.moving_pose and mirror and j == self.n_augment:
                    add_frames(v, first + len(feats) - 1)  # the source's mirror image
            rows += feats
            grp += [int(g)] * len(feats)
            src += [True] + [False] * (len(feats) - 1)
        self._X = np.vstack([self._X, np.stack(rows)])
        self._label += [name] * len(rows)
        self._group = np.concatenate([self._group, np.array(grp, dtype=np.int64)])
        self._is_source = np.concatenate([self._is_source, np.array(src, dtype=bool)])
        self._mirrored[name] = mirror
        if frames:
            self._F = np.vstack([self._F, *frames])
            self._F_row = np.concatenate([self._F_row, *frame_rows])

    # ------------------------------------------------------------------ fitting

    def _labels_index(self) -> tuple[list[str], IntArray]:
        classes = sorted(set(self._label))
        y = np.searchsorted(np.array(classes, dtype=str), np.array(self._label, dtype=str))
        return classes, y.astype(np.int64)

    def _refit(
        self,
        full: bool,
        changed: FloatArray | None = None,
        grown: set[str] | None = None,
    ) -> None:
        import warnings

        from sklearn.exceptions import ConvergenceWarning

        with warnings.catch_warnings():
            # few groups per class (StratifiedGroupKFold) and slow liblinear convergence
            # on tiny training sets are expected here, not errors
            warnings.simplefilter("ignore", ConvergenceWarning)
            warnings.filterwarnings(
                "ignore", message="The least populated class", category=UserWarning
            )
            classes, y = self._labels_index()
            k = len(classes)
            if full or self._model is None:
                model = self._fit_models(self._X, y, k)
                self._class_scales(model, y, k)
                self._calibrate(model, y, k)
            else:
                old = self._model
                reuse = self._reusable_svms(old, classes, changed, grown or set())
                # the Moving Pose frames of a class that gained no demonstrations are
                # unchanged: its codebook is kept (new class index → old class index)
                same = {
                    classes.index(name): i_old
                    for i_old, name in enumerate(self.classes_)
                    if name in classes and name not in (grown or set())
                }
                model = self._fit_models(self._X, y, k, base=old, reuse=reuse, mp_same=same)
                model.temperature_svm = old.temperature_svm
                model.temperature_nb = old.temperature_nb
                model.temperature_mp = old.temperature_mp
                model.weights = old.weights.copy()
                model.nov_loc = old.nov_loc.copy()
                model.nov_spread = old.nov_spread.copy()
                model.nov_threshold = old.nov_threshold.copy()
                self._class_scales(model, y, k)
        self._model = model
        self.classes_ = classes

    def _reusable_svms(
        self,
        old: _Model,
        classes: list[str],
        changed: FloatArray | None,
        grown: set[str],
    ) -> dict[int, tuple[FloatArray, float, bool]]:
        """Binary SVMs of the old model, by new class index, with a flag: True when the
        change cannot move its optimum (the class gained no positives and every added or
        removed window lies beyond its margin), False when it must be retrained (the old
        solution then only tells which windows to start from)."""
        out: dict[int, tuple[FloatArray, float, bool]] = {}
        dec = None
        if changed is not None and len(changed):
            dec = ((changed - old.mean) * old.inv) @ old.svm_coef.T + old.svm_intercept
        for i_old, name in enumerate(self.classes_):
            if name in grown or name not in classes:
                continue
            exact = dec is None or not (dec[:, i_old] > -1.0 + 1e-6).any()
            out[classes.index(name)] = (old.svm_coef[i_old], float(old.svm_intercept[i_old]), exact)
        return out

    def _scaler(self, X: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Per-feature centring and scaling; each block's spread is floored at
        ``STD_FLOOR`` × its median (a feature almost constant in the training data —
        e.g. the legs of synthetic arm movements — must not dominate on new data), and
        each block is weighted by 1/sqrt(its size)."""
        mean = X.mean(axis=0)
        std = X.std(axis=0)
        inv = np.empty_like(std)
        for sl in feature_blocks().values():
            block = std[sl]
            floor = max(STD_FLOOR * float(np.median(block)), 1e-9)
            inv[sl] = 1.0 / np.maximum(block, floor) / np.sqrt(sl.stop - sl.start)
        return mean, inv

    def _fit_svm(
        self,
        Xs: FloatArray,
        y: IntArray,
        c: int,
        start: tuple[FloatArray, float] | None = None,
        seed: NDArray[np.intp] | None = None,
    ) -> tuple[FloatArray, float]:
        """One-vs-rest binary linear SVM for class ``c``. A class with fewer training
        windows than the median class (a movement just taught from a few
        demonstrations) has its positives weighted up to the median's count.

        Incremental changes use a working set: the SVM is trained on a few windows
        first — those inside (or near) the margin of ``start``, a previous solution for
        almost the same data, or the ``seed`` rows — and every window left out that
        falls inside the new margin is added before training again. When none does, the
        windows left out add no loss (squared hinge, margin ≥ 1), so the solution is the
        one for all windows. Same answer as training on all of them (up to the solver's
        tolerance), several times faster."""
        from sklearn.svm import LinearSVC

        t = (y == c).astype(np.int64)
        counts = np.bincount(y)
        pos_weight = max(1.0, float(np.median(counts[counts > 0])) / max(int(t.sum()), 1))
        sign = 2.0 * t - 1.0

        def train(rows: NDArray[np.intp] | slice) -> tuple[FloatArray, float]:
            svm = LinearSVC(
                C=self.C,
                tol=1e-2,
                max_iter=5000,
                random_state=self.random_state,
                class_weight={0: 1.0, 1: pos_weight},
            )
            svm.fit(Xs[rows], t[rows])
            return np.asarray(svm.coef_[0], dtype=np.float64), float(svm.intercept_[0])

        if start is not None:
            margin = sign * (Xs @ start[0] + start[1])
            active = np.flatnonzero(margin < WARM_MARGIN)
        elif seed is not None:
            active = np.union1d(seed, np.flatnonzero(t))
        else:
            return train(slice(None))
        for _ in range(WORKING_SET_ROUNDS):
            if not (0 < active.size < len(t) and 0 < t[active].sum() < active.size):
                break
            w, b = train(active)
            margin = sign * (Xs @ w + b)
            margin[active] = np.inf
            inside = np.flatnonzero(margin < 1.0)
            if inside.size == 0:
                return w, b
            # the worst violators first: most of them are outside the final margin
            worst = inside[np.argsort(margin[inside], kind="stable")]
            active = np.union1d(active, worst[: max(WORKING_SET_SEED, active.size // 2)])
        return train(slice(None))

    def _seed_rows(self, Xs: FloatArray, y: IntArray, c: int, base: _Model) -> NDArray[np.intp]:
        """Likely support vectors of class ``c``'s one-vs-rest SVM: the windows inside
        the margin of the same SVM trained in ``base``'s PCA embedding (128 values
        instead of thousands: a few milliseconds)."""
        from sklearn.svm import LinearSVC

        E = Xs @ base.emb_proj + base.emb_offset
        t = (y == c).astype(np.int64)
        counts = np.bincount(y)
        pos_weight = max(1.0, float(np.median(counts[counts > 0])) / max(int(t.sum()), 1))
        svm = LinearSVC(
            C=self.C,
            tol=1e-2,
            max_iter=2000,
            random_state=self.random_state,
            class_weight={0: 1.0, 1: pos_weight},
        ).fit(E, t)
        margin = (2.0 * t - 1.0) * svm.decision_function(E)
        return np.flatnonzero(margin < WARM_MARGIN)

    def _pca(self, Xs: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """PCA of the rows of Xs: (projection (D, q), offset (q,), score variances (q,))."""
        from sklearn.decomposition import PCA

        n, d = Xs.shape
        if n < 2:
            return np.zeros((d, 1)), np.zeros(1), np.ones(1)
        q = max(1, min(self.n_components, n - 1, d))
        pca = PCA(n_components=q, svd_solver="randomized", random_state=self.random_state)
        pca.fit(Xs)
        comps = np.asarray(pca.components_, dtype=np.float64)
        offset = -np.asarray(pca.mean_, dtype=np.float64) @ comps.T
        pvar = np.maximum(np.asarray(pca.explained_variance_, dtype=np.float64), 1e-12)
        return comps.T, offset, pvar

    def _fit_models(
        self,
        X: FloatArray,
        y: IntArray,
        k: int,
        base: _Model | None = None,
        reuse: Mapping[int, tuple[FloatArray, float, bool]] | None = None,
        *,
        rows: IntArray | None = None,
        mp_same: Mapping[int, int] | None = None,
    ) -> _Model:
        """Fit every model on (X, y); with ``base``, keep its scaler and PCA basis and
        the ``reuse``d binary SVMs (class index → (coef, intercept)). ``rows``: which
        training rows X holds (None: all), for the Moving Pose member's frames."""

        n, d = X.shape
        if base is None:
            mean, inv = self._scaler(X)
        else:
            mean, inv = base.mean, base.inv
        Xs = (X - mean) * inv
        svm_mask = _view_mask(self.svm_view)
        Xsvm = Xs if svm_mask is None else Xs * svm_mask
        # SVM: one binary classifier per class (features outside its view are zero, so
        # their weights stay zero)
        coef, intercept = np.zeros((k, d)), np.zeros(k)
        if k >= 2:
            for c in range(k):
                old = reuse.get(c) if reuse is not None else None
                if old is not None and old[2]:
                    coef[c], intercept[c] = old[0], old[1]
                elif old is not None:
                    coef[c], intercept[c] = self._fit_svm(Xsvm, y, c, (old[0], old[1]))
                elif base is not None:
                    # a new class: start from the likely support vectors
                    coef[c], intercept[c] = self._fit_svm(
                        Xsvm, y, c, seed=self._seed_rows(Xsvm, y, c, base)
                    )
                else:
                    coef[c], intercept[c] = self._fit_svm(Xsvm, y, c)
        # PCA: the novelty embedding and the first stage of the NB projection
        if base is not None:
            emb_proj, emb_offset, pvar = base.emb_proj, base.emb_offset, base.pca_var
        else:
            emb_proj, emb_offset, pvar = self._pca(Xs)
        E = Xs @ emb_proj + emb_offset
        # NB on the LDA projection of the whitened PCA scores of its view
        nb_mask = _view_mask(self.nb_view)
        if nb_mask is None:
            nb_pproj, nb_poff, nb_pvar = emb_proj, emb_offset, pvar
        elif base is not None:
            nb_pproj, nb_poff, nb_pvar = base.nb_pca_proj, base.nb_pca_offset, base.nb_pca_var
        else:
            nb_pproj, nb_poff, nb_pvar = self._pca(Xs * nb_mask)
            nb_pproj = nb_pproj * nb_mask[:, None]  # exactly blind outside the view
        Z = (E if nb_mask is None else Xs @ nb_pproj + nb_poff) / np.sqrt(nb_pvar)
        if k >= 2 and n > k:
            scal = _lda_scalings(Z, y, k)[:, : min(k - 1, Z.shape[1])]
        else:
            scal = np.eye(Z.shape[1])
        nb_proj = (nb_pproj / np.sqrt(nb_pvar)) @ scal
        nb_offset = (nb_poff / np.sqrt(nb_pvar)) @ scal
        U = Z @ scal
        theta = np.stack([U[y == c].mean(axis=0) for c in range(k)])
        var = np.stack([U[y == c].var(axis=0) for c in range(k)])
        # each class's variances shrunk toward the pooled within-class variance
        pooled = ((U - theta[y]) ** 2).mean(axis=0)
        var = (1.0 - self.nb_pooling) * var + self.nb_pooling * pooled[None]
        var = var + 1e-9 * max(float(U.var(axis=0).max()), 1e-12)  # GaussianNB's var_smoothing
        prior = np.bincount(y, minlength=k) / n
        mp_inv, mp_train, mp_class = self._fit_moving_pose(y, base, rows, mp_same)
        mp_sq = (mp_train**2).sum(axis=1)
        n_members = 3 if self.moving_pose else 2
        return _Model(
            mean=mean,
            inv=inv,
            svm_coef=coef,
            svm_intercept=intercept,
            nb_proj=nb_proj,
            nb_offset=nb_offset,
            nb_theta=theta,
            nb_var=var,
            nb_logprior=np.log(prior),
            emb_proj=emb_proj,
            emb_offset=emb_offset,
            pca_var=pvar,
            emb_train=E,
            train_class=y,
            class_scale=np.ones(k),
            nb_pca_proj=nb_pproj,
            nb_pca_offset=nb_poff,
            nb_pca_var=nb_pvar,
            mp_inv=mp_inv,
            mp_train=mp_train,
            mp_class=mp_class,
            mp_sq=mp_sq,
            # uniform until the held-out calibration sets them (none without folds)
            weights=np.full(n_members, 1.0 / n_members),
        )

    def _fit_moving_pose(
        self,
        y: IntArray,
        base: _Model | None,
        rows: IntArray | None,
        same: Mapping[int, int] | None = None,
    ) -> tuple[FloatArray, FloatArray, IntArray]:
        """The Moving Pose member: the scaled descriptors of the frames of the training
        ``rows`` (labelled ``y``), sorted by class — with ``mp_codebook``, each class's
        frames condensed to at most that many k-means centres. Each part (pose,
        velocity, acceleration) is divided by its mean absolute value (the pose's about
        its mean) over these frames, or ``base``'s scaling is kept; ``same`` (class
        index → ``base``'s class index): classes whose frames did not change, whose
        codebook ``base`` already holds."""
        p = moving_pose_size()
        if not self.moving_pose:
            return np.zeros(p), np.empty((0, p)), np.empty(0, dtype=np.int64)
        n_rows = len(self._label)
        local = np.full(n_rows, -1, dtype=np.int64)
        if rows is None:
            local[:] = np.arange(n_rows)
        else:
            local[rows] = np.arange(len(rows))
        keep = local[self._F_row] >= 0
        cls_all = np.full(len(self._F_row), -1, dtype=np.int64)
        cls_all[keep] = y[local[self._F_row[keep]]]
        kept: Mapping[int, int] = {}
        if self.mp_codebook and base is not None and same:
            # classes whose codebook base holds: their frames need not be scaled again
            kept = same
            keep &= ~np.isin(cls_all, np.fromiter(same, dtype=np.int64))
        F = self._F[keep]
        cls = cls_all[keep]
        if base is not None:
            inv = base.mp_inv
        else:
            third = p // 3
            inv = np.zeros(p)
            if len(F):
                parts = (
                    np.abs(F[:, :third] - F[:, :third].mean(axis=0)).mean(),
                    np.abs(F[:, third : 2 * third]).mean(),
                    np.abs(F[:, 2 * third :]).mean(),
                )
                for i, (part, weight) in enumerate(
                    zip(parts, (1.0, MP_VELOCITY_WEIGHT, MP_ACCEL_WEIGHT), strict=True)
                ):
                    inv[i * third : (i + 1) * third] = weight / max(float(part), 1e-9)
        order = np.argsort(cls, kind="stable")
        train, label = np.asarray(F[order] * inv), cls[order].astype(np.int64)
        if self.mp_codebook == 0:
            return inv, train, label
        books: list[FloatArray] = []
        labels: list[IntArray] = []
        for c in np.union1d(label, np.fromiter(kept, dtype=np.int64)):
            old = kept.get(int(c))
            if old is not None and base is not None:
                centres = base.mp_train[base.mp_class == old]
            else:
                centres = self._codebook(train[label == c], int(c))
            books.append(centres)
            labels.append(np.full(len(centres), c, dtype=np.int64))
        if not books:
            return inv, np.empty((0, p)), np.empty(0, dtype=np.int64)
        return inv, np.vstack(books), np.concatenate(labels)

    def _codebook(self, frames: FloatArray, c: int) -> FloatArray:
        """At most ``mp_codebook`` representatives of one class's scaled frames: the
        centres of a mini-batch k-means (every frame when there are no more)."""
        if len(frames) <= self.mp_codebook:
            return frames
        from sklearn.cluster import MiniBatchKMeans

        km = MiniBatchKMeans(
            n_clusters=self.mp_codebook,
            random_state=self.random_state + c,
            n_init=1,
            batch_size=1024,
            max_no_improvement=5,
        ).fit(frames)
        return np.asarray(km.cluster_centers_, dtype=np.float64)

    def _folds(self, y: IntArray) -> list[tuple[IntArray, IntArray]]:
        """Held-out folds over source groups (variants stay with their source)."""
        from sklearn.model_selection import StratifiedGroupKFold

        src = np.flatnonzero(self._is_source)
        n_groups = len(np.unique(self._group))
        # sklearn refuses more folds than the best-populated class has groups (e.g. every
        # movement taught from one demonstration): then fewer folds, or none
        per_class = max(len(np.unique(self._group[src][y[src] == c])) for c in np.unique(y[src]))
        n_splits = min(self.cv_folds, n_groups, per_class)
        if n_splits < 2:
            return []
        cv = StratifiedGroupKFold(n_splits=n_splits, shuffle=True, random_state=self.random_state)
        folds = []
        for _, test_src in cv.split(src, y[src], self._group[src]):
            test_groups = np.unique(self._group[src[test_src]])
            test = np.isin(self._group, test_groups)
            folds.append((np.flatnonzero(~test), np.flatnonzero(test & self._is_source)))
        return folds

    def _calibrate(self, model: _Model, y: IntArray, k: int) -> None:
        """Temperatures, DBMM weights and the unknown rule from held-out data: every
        source is scored by models fitted without its group (:meth:`_folds`)."""
        from scipy.optimize import minimize_scalar

        if k < 2:
            return
        dec_parts, ll_parts, y_parts, held_parts, train_parts = [], [], [], [], []
        dens_parts: list[FloatArray] = []
        mp_parts: list[FloatArray] = []
        for train, held in self._folds(y):
            present = np.unique(y[train])
            if len(present) < 2:
                continue
            sub = self._fit_models(
                self._X[train], np.searchsorted(present, y[train]), len(present), rows=train
            )
            test = held[np.isin(y[held], present)]
            if test.size == 0:
                continue
            Xt = self._X[test]
            dec = np.full((len(test), k), -np.inf)
            ll = np.full((len(test), k), -np.inf)
            dec[:, present] = self._svm_decision(sub, Xt)
            ll[:, present] = self._nb_loglik(sub, Xt)
            if self.moving_pose:
                mps = np.full((len(test), k), -np.inf)
                mps[:, present] = np.stack(
                    [
                        self._mp_scores(
                            sub,
                            self._F[self._F_row == r] * sub.mp_inv,
                            0,
                            single=self.mp_codebook > 0,
                        )[-1]
                        for r in test
                    ]
                )
                mp_parts.append(mps)
            dens = np.full((len(test), k), -np.inf)
            dens[:, present] = ll[:, present] - sub.nb_logprior
            dens_parts.append(dens.max(axis=1))
            dec_parts.append(dec)
            ll_parts.append(ll)
            y_parts.append(y[test])
            held_parts.append(test)
            train_parts += [train] * len(test)
        if not y_parts:
            return
        dec = np.vstack(dec_parts)
        ll = np.vstack(ll_parts)
        yt = np.concatenate(y_parts)
        rows = np.arange(len(yt))

        def nll(scores: FloatArray) -> Callable[[float], float]:
            def f(t: float) -> float:
                p = _softmax(np.where(np.isfinite(scores), scores * t, -np.inf))
                return float(-np.log(np.maximum(p[rows, yt], _EPS)).mean())

            return f

        model.temperature_svm = float(
            minimize_scalar(nll(dec), bounds=(1e-3, 1e3), method="bounded").x
        )
        model.temperature_nb = float(
            minimize_scalar(nll(ll), bounds=(1e-4, 10.0), method="bounded").x
        )
        p_svm = _softmax(np.where(np.isfinite(dec), dec * model.temperature_svm, -np.inf))
        p_nb = _softmax(np.where(np.isfinite(ll), ll * model.temperature_nb, -np.inf))
        members = [p_svm, p_nb]
        if self.moving_pose:
            mps = np.vstack(mp_parts)
            # the scores' scale depends on the descriptor (squared distances of 126
            # values): a coarse search over log t first, as the bounded search alone
            # can stop on the plateau where every posterior is saturated
            f = nll(mps)
            grid = np.exp(np.linspace(np.log(1e-5), np.log(1e3), 41))
            best = int(np.argmin([f(float(t)) for t in grid]))
            lo, hi = grid[max(best - 1, 0)], grid[min(best + 1, len(grid) - 1)]
            model.temperature_mp = float(
                minimize_scalar(f, bounds=(float(lo), float(hi)), method="bounded").x
            )
            members.append(
                _softmax(np.where(np.isfinite(mps), mps * model.temperature_mp, -np.inf))
            )
        model.weights = entropy_weights(np.array([mean_entropy(p) for p in members]))
        if len(yt) < MIN_CALIBRATION:
            return
        mix = np.einsum("m,mnk->nk", model.weights, np.stack(members))
        held_rows = np.concatenate(held_parts)
        density = -np.concatenate(dens_parts)
        # the Moving Pose member's nearest-frame distance: minus its best class score
        frame_dist = -np.vstack(mp_parts).max(axis=1) if self.moving_pose else density * np.nan
        for m, p in enumerate((p_svm, p_nb, mix)):
            pred = p.argmax(axis=1)
            dist = np.array(
                [
                    self._nearest(model, model.emb_train[i], c, train_rows)
                    for i, c, train_rows in zip(held_rows, pred, train_parts, strict=True)
                ]
            )
            values = np.stack([dist, 1.0 - p.max(axis=1), density, frame_dist], axis=1)
            on = np.ones(values.shape[1], dtype=bool)
            # the frame-distance test only for the DBMM, which runs the member
            on[3] = self.mp_novelty and self.moving_pose and m == _METHODS.index("dbmm")
            loc = np.where(on, np.median(values, axis=0), 0.0)
            spread = np.where(on, np.quantile(values, NORM_QUANTILE, axis=0) - loc, np.inf)
            model.nov_loc[m] = loc
            model.nov_spread[m] = np.maximum(spread, SPREAD_FLOOR)
            z = ((values[:, on] - loc[on]) / model.nov_spread[m][on]).max(axis=1)
            model.nov_threshold[m] = float(np.quantile(z, self.known_recall))

    @staticmethod
    def _nearest(model: _Model, e: FloatArray, c: int, rows: IntArray | None = None) -> float:
        """Distance in the embedding from ``e`` to the nearest training window of class
        ``c`` (among ``rows`` if given), in units of the class's scale."""
        members = model.train_class == c
        if rows is not None:
            keep = np.zeros(len(members), dtype=bool)
            keep[rows] = True
            members &= keep
        if not members.any():
            return float("inf")
        d2 = ((model.emb_train[members] - e) ** 2).sum(axis=1)
        return float(np.sqrt(d2.min())) / float(model.class_scale[c])

    def _class_scales(self, model: _Model, y: IntArray, k: int) -> None:
        """Each class's scale: the median, over its sources, of the distance to the
        nearest window of the class from *another* source (own variants excluded)."""
        emb = model.emb_train
        src = np.flatnonzero(self._is_source)
        nn = np.full(len(src), np.inf)
        for c in range(k):
            members = np.flatnonzero(y == c)
            mine = np.flatnonzero(y[src] == c)
            if mine.size == 0:
                continue
            a, b = emb[src[mine]], emb[members]
            d2 = np.maximum((a**2).sum(1)[:, None] + (b**2).sum(1)[None, :] - 2.0 * a @ b.T, 0.0)
            same = self._group[src[mine]][:, None] == self._group[members][None, :]
            d2[same] = np.inf
            nn[mine] = np.sqrt(d2.min(axis=1))
        scales = np.full(k, np.nan)
        n_src = np.zeros(k, dtype=np.int64)
        for c in range(k):
            vals = nn[(y[src] == c) & np.isfinite(nn)]
            n_src[c] = vals.size
            if vals.size:
                scales[c] = max(float(np.median(vals)), 1e-9)
        fallback = float(np.nanmedian(scales)) if np.isfinite(scales).any() else 1.0
        well = n_src >= MIN_CALIBRATION
        if well.any():
            # a class taught from a few demonstrations (often one person's) measures only
            # how alike they are: at least the typical scale of the well-sampled classes
            typical = float(np.median(scales[well]))
            scales = np.where(well, scales, np.fmax(scales, typical))
        model.class_scale = np.where(np.isfinite(scales), scales, fallback)

    # ------------------------------------------------------------------ inference

    def _fitted(self) -> _Model:
        if self._model is None:
            raise RuntimeError("MovementClassifier is not fitted (call fit or add_class first)")
        return self._model

    @staticmethod
    def _svm_decision(model: _Model, X: FloatArray) -> FloatArray:
        Xs = (X - model.mean) * model.inv
        return np.asarray(Xs @ model.svm_coef.T + model.svm_intercept)

    @staticmethod
    def _nb_loglik(model: _Model, X: FloatArray) -> FloatArray:
        U = ((X - model.mean) * model.inv) @ model.nb_proj + model.nb_offset
        diff = U[:, None, :] - model.nb_theta[None]
        ll = -0.5 * (np.log(2 * np.pi * model.nb_var)[None] + diff**2 / model.nb_var[None]).sum(-1)
        return np.asarray(ll + model.nb_logprior)

    @staticmethod
    def _mp_scores(
        model: _Model, D: FloatArray, n_sub: int, fraction: float = 1.0, single: bool = False
    ) -> FloatArray:
        """Moving Pose member's scores (n_sub + 1, K) of a window's scaled per-frame
        descriptors ``D`` (T, P), one row per DBMM step (:func:`subwindow_slices`, the
        whole window last): for every class, minus the mean over the step's frames of
        the squared distance to the nearest training frame of the class (-inf for a
        class without frames). Naive-Bayes nearest neighbour (Boiman et al., CVPR 2008)
        on Moving Pose frames: non-parametric, it sees each instant of the motion.
        ``single``: the distances in single precision (half the time of the product;
        used with ``mp_codebook``)."""
        k = len(model.svm_intercept)
        steps = subwindow_slices(len(D), n_sub, fraction)
        counts = np.bincount(model.mp_class, minlength=k)
        present = np.flatnonzero(counts)
        out = np.full((len(steps), k), -np.inf)
        if present.size == 0 or len(D) == 0:
            return out
        if single:
            D32 = D.astype(np.float32)
            d2 = (
                (D32**2).sum(axis=1)[:, None]
                + model.mp_sq.astype(np.float32)[None, :]
                - 2.0 * (D32 @ model.mp_train.astype(np.float32).T)
            )
        else:
            d2 = (D**2).sum(axis=1)[:, None] + model.mp_sq[None, :] - 2.0 * D @ model.mp_train.T
        starts = (np.cumsum(counts) - counts)[present]
        nearest = np.maximum(np.minimum.reduceat(d2, starts, axis=1), 0.0)  # (T, present)
        for i, sl in enumerate(steps):
            out[i, present] = -nearest[sl].mean(axis=0)
        return out

    def _mp_window_scores(self, model: _Model, window: FloatArray, n_sub: int) -> FloatArray:
        """The Moving Pose member's scores (n_sub + 1, K) of a window at each DBMM step."""
        D = moving_pose(window, self.rate_hz, self.facing, self.proportions) * model.mp_inv
        return self._mp_scores(model, D, n_sub, self.sub_fraction, self.mp_codebook > 0)

    def _mp_probs(self, model: _Model, window: FloatArray, n_sub: int) -> FloatArray:
        """The Moving Pose member's posterior (n_sub + 1, K) at each DBMM step."""
        return _softmax(self._mp_window_scores(model, window, n_sub) * model.temperature_mp)

    def _base_probs(self, model: _Model, X: FloatArray) -> tuple[FloatArray, FloatArray]:
        p_svm = _softmax(self._svm_decision(model, X) * model.temperature_svm)
        p_nb = _softmax(self._nb_loglik(model, X) * model.temperature_nb)
        return p_svm, p_nb

    def _window_proba(
        self, model: _Model, window: FloatArray
    ) -> tuple[FloatArray, FloatArray, float, float]:
        """(posterior (K,), full-window features (D,), 1 − max of the full-window
        posterior the confidence test is calibrated on, the Moving Pose member's
        nearest-frame distance — minus its best full-window class score, NaN without
        the member) of one window."""
        if self.method == "dbmm":
            # normalised once for the window features and the Moving Pose descriptors
            p = normalise_window(window, self.facing, self.proportions)
            F = subwindow_features_of(p, self.n_sub, self.sub_fraction, self.rate_hz)
            members = list(self._base_probs(model, F))
            frame_dist = float("nan")
            if self.moving_pose:
                D = moving_pose_of(p, self.rate_hz) * model.mp_inv
                scores = self._mp_scores(
                    model, D, self.n_sub, self.sub_fraction, self.mp_codebook > 0
                )
                frame_dist = -float(scores[-1].max())
                members.append(_softmax(scores * model.temperature_mp))
            steps = np.stack(members, axis=1)  # (S, N, K)
            res = dbmm(steps, model.weights, self.smoothing, self.dynamic_weights)
            mix = model.weights @ steps[-1]
            return res.posterior, F[-1], 1.0 - float(mix.max()), frame_dist
        x = window_features(window, self.rate_hz, self.facing, self.proportions)[None]
        p_svm, p_nb = self._base_probs(model, x)
        post = p_svm[0] if self.method == "svm" else p_nb[0]
        return post, x[0], 1.0 - float(post.max()), float("nan")

    def _novelty(
        self, model: _Model, x: FloatArray, c: int, doubt: float, frame_dist: float
    ) -> float:
        """The unknown rule's score of one window: 1 + (largest normalised test value −
        its calibrated threshold); above 1: unknown."""
        m = _METHODS.index(self.method)
        e = ((x - model.mean) * model.inv) @ model.emb_proj + model.emb_offset
        density = -float((self._nb_loglik(model, x[None])[0] - model.nb_logprior).max())
        values = np.array([self._nearest(model, e, c), doubt, density, frame_dist])
        spread = model.nov_spread[m]
        on = np.isfinite(spread)
        z = float(((values[on] - model.nov_loc[m][on]) / spread[on]).max())
        return 1.0 + z - float(model.nov_threshold[m])

    def _evaluate(self, windows: object) -> list[tuple[FloatArray, float]]:
        model = self._fitted()
        ws = _check_windows(windows, "windows")
        out = []
        for i, w in enumerate(ws):
            try:
                post, x, doubt, frame_dist = self._window_proba(model, w)
            except ValueError as err:
                raise ValueError(f"windows[{i}]: {err}") from err
            out.append((post, self._novelty(model, x, int(np.argmax(post)), doubt, frame_dist)))
        return out

    def predict_proba(self, windows: Sequence[FloatArray]) -> FloatArray:
        """Posterior (n, len(classes_)) of the method for each window (rows sum to 1)."""
        return np.stack([post for post, _ in self._evaluate(windows)])

    def member_proba(self, windows: Sequence[FloatArray], member: Member) -> FloatArray:
        """Full-window posterior (n, len(classes_)) of one DBMM member: ``"svm"``,
        ``"nb"`` or ``"moving_pose"`` (ValueError unless the classifier was built with
        ``moving_pose=True``)."""
        if member not in ("svm", "nb", "moving_pose"):
            raise ValueError(f"member must be 'svm', 'nb' or 'moving_pose', got {member!r}")
        if member == "moving_pose" and not self.moving_pose:
            raise ValueError("member 'moving_pose' needs MovementClassifier(moving_pose=True)")
        model = self._fitted()
        ws = _check_windows(windows, "windows")
        out = []
        for i, w in enumerate(ws):
            try:
                if member == "moving_pose":
                    out.append(self._mp_probs(model, w, 0)[-1])
                else:
                    x = window_features(w, self.rate_hz, self.facing, self.proportions)[None]
                    out.append(self._base_probs(model, x)[0 if member == "svm" else 1][0])
            except ValueError as err:
                raise ValueError(f"windows[{i}]: {err}") from err
        return np.stack(out)

    def novelty(self, windows: Sequence[FloatArray]) -> FloatArray:
        """Novelty (n,) of each window: the larger of its two rejection tests, each in
        units of its calibrated threshold; above 1 the window is answered unknown."""
        return np.array([nov for _, nov in self._evaluate(windows)])

    @property
    def thresholds_(self) -> dict[str, float]:
        """The calibrated unknown rule of this method: for each test (``distance``:
        nearest training window of the class / class scale; ``doubt``: 1 − max posterior
        on the whole window; ``density``: − largest NB class log-density; with
        ``mp_novelty``, ``frame_distance``: the Moving Pose member's mean nearest-frame
        squared distance to its best class) the value at which it alone makes a window
        unknown (inf: test off)."""
        model = self._fitted()
        m = _METHODS.index(self.method)
        t = float(model.nov_threshold[m])
        names = ["distance", "doubt", "density"]
        if self.mp_novelty and self.moving_pose:
            names.append("frame_distance")
        return {
            name: float(model.nov_loc[m, i] + t * model.nov_spread[m, i])
            for i, name in enumerate(names)
        }

    @property
    def weights_(self) -> FloatArray:
        """The static DBMM weights (SVM, NB, and Moving Pose when on) from the held-out
        entropies."""
        return self._fitted().weights.copy()

    def predict_with_confidence(self, windows: Sequence[FloatArray]) -> list[Recognition]:
        """One :class:`Recognition` (label or None, best class, confidence) per window."""
        out = []
        for post, nov in self._evaluate(windows):
            c = int(np.argmax(post))
            best = str(self.classes_[c])
            out.append(Recognition(None if nov > 1.0 else best, best, float(post[c])))
        return out

    def classify(self, window: FloatArray) -> Recognition:
        """The answer for one window (T, 15, 3): (label or None, best class, confidence)."""
        return self.predict_with_confidence([window])[0]

    def predict(self, windows: Sequence[FloatArray]) -> list[str | None]:
        """A class name per window, or None for a movement it was never taught."""
        return [r.label for r in self.predict_with_confidence(windows)]

    # ------------------------------------------------------------------ persistence

    def to_arrays(self) -> dict[str, NDArray[np.generic]]:
        """Everything needed to restore this classifier, as plain arrays (no objects):
        ``params`` (JSON text), ``classes``, training ``X`` (float32), ``label``
        (class index per row), ``group``, ``is_source``, ``mirrored`` (class flags),
        and the fitted model as ``model_*`` arrays."""
        model = self._fitted()
        label_idx = np.searchsorted(np.array(self.classes_), np.array(self._label, dtype=str))
        out: dict[str, NDArray[np.generic]] = {
            "format_version": np.array([FORMAT_VERSION], dtype=np.int64),
            "features_version": np.array([FEATURES_VERSION], dtype=np.int64),
            "params": np.array(json.dumps(self.get_params())),
            "classes": np.array(self.classes_, dtype=str),
            "X": self._X.astype(np.float32),
            "label": label_idx.astype(np.int64),
            "group": self._group.copy(),
            "is_source": self._is_source.copy(),
            "mirrored": np.array([self._mirrored.get(c, False) for c in self.classes_]),
            "F": self._F.astype(np.float32),
            "F_row": self._F_row.copy(),
        }
        for name in _MODEL_ARRAYS:
            out[f"model_{name}"] = np.asarray(getattr(model, name)).copy()
        for name in _MODEL_SCALARS:
            out[f"model_{name}"] = np.array([getattr(model, name)], dtype=np.float64)
        return out

    @classmethod
    def from_arrays(cls, arrays: Mapping[str, NDArray[np.generic]]) -> MovementClassifier:
        """Restore a classifier saved by :meth:`to_arrays` (no refit)."""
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
            params = json.loads(str(np.asarray(arrays["params"])))
            clf = cls(**params)
            classes = np.asarray(arrays["classes"]).astype(str)
            X = np.asarray(arrays["X"], dtype=np.float64)
            label = np.asarray(arrays["label"], dtype=np.int64)
            if X.ndim != 2 or X.shape[1] != feature_size() or label.shape != (len(X),):
                raise ValueError(
                    f"arrays: X must be (n, {feature_size()}) with one label per row, "
                    f"got X {X.shape}, label {label.shape}"
                )
            clf._X = X
            clf._label = [str(classes[i]) for i in label]
            clf._group = np.asarray(arrays["group"], dtype=np.int64)
            clf._is_source = np.asarray(arrays["is_source"], dtype=bool)
            F = np.asarray(arrays["F"], dtype=np.float64)
            F_row = np.asarray(arrays["F_row"], dtype=np.int64)
            if (
                F.ndim != 2
                or F.shape[1] != moving_pose_size()
                or F_row.shape != (len(F),)
                or (F_row.size and not 0 <= F_row.min() <= F_row.max() < len(X))
            ):
                raise ValueError(
                    f"arrays: F must be (f, {moving_pose_size()}) with one training row "
                    f"index per frame, got F {F.shape}, F_row {F_row.shape}"
                )
            clf._F, clf._F_row = F, F_row
            mirrored = np.asarray(arrays["mirrored"], dtype=bool)
            clf._mirrored = {str(c): bool(m) for c, m in zip(classes, mirrored, strict=True)}
            fields: dict[str, object] = {
                name: np.asarray(arrays[f"model_{name}"]) for name in _MODEL_ARRAYS
            }
            fields.update(
                {
                    name: float(np.asarray(arrays[f"model_{name}"]).ravel()[0])
                    for name in _MODEL_SCALARS
                }
            )
            fields["train_class"] = np.asarray(fields["train_class"], dtype=np.int64)
            fields["mp_class"] = np.asarray(fields["mp_class"], dtype=np.int64)
            clf._model = _Model(**fields)  # type: ignore[arg-type]
            clf.classes_ = [str(c) for c in classes]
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
        with np.load(Path(path), allow_pickle=False) as data:
            return cls.from_arrays({k: data[k] for k in data.files})

    def training_size(self) -> dict[str, int]:
        """Training windows per class (sources and their variants)."""
        return {c: self._label.count(str(c)) for c in self.classes_}
