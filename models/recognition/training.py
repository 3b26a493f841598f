"""The training set of the recogniser: one feature row per training window, and the
per-frame descriptors of the members that use frames.

Every taught window (a *source*) is kept with ``n_augment`` random variants
(:func:`models.augment.augment_window`) and, for a mirrored class, the mirror image of
the source and of each variant (:func:`models.augment.mirror_window`). The frames of a
source (and of its mirror image) are kept as raw Moving Pose descriptors, each with the
training row it belongs to. Rows carry a *group* (the held-out calibration keeps a
group's rows together; variants share their source's group) and a source flag.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from models.augment import augment_window, mirror_window
from models.body import INDEX, FloatArray, check_window
from models.features import feature_size, moving_pose_size, normalise_window
from models.recognition.extract import Extractor
from models.recognition.types import Arrays, BoolArray, IntArray, MirrorMode


def is_one_armed(window: FloatArray, ratio: float = 2.0) -> bool:
    """Whether one arm moves at least ``ratio`` times as much as the other.

    Parameters
    ----------
    window : (T, 15, 3)
    ratio : float

    Returns
    -------
    bool
        The summed spread over time of the hand and elbow, relative to their shoulder
        in the body frame, of one side is at least ``ratio`` times the other side's.
    """
    p = normalise_window(window)
    energy = []
    for side in ("left", "right"):
        s = p[:, INDEX[f"{side}_shoulder"]]
        rel = p[:, [INDEX[f"{side}_hand"], INDEX[f"{side}_elbow"]]] - s[:, None]
        energy.append(float(rel.std(axis=0).sum()))
    lo, hi = sorted(energy)
    return hi >= ratio * max(lo, 1e-9)


def mirror_decision(mode: MirrorMode, windows: Sequence[FloatArray]) -> bool:
    """Whether a class taught from ``windows`` is mirrored: always (``"all"``), never
    (``"none"``), or when most of them move one arm (``"one_armed"``, :func:`is_one_armed`)."""
    if mode == "all":
        return True
    if mode == "one_armed":
        votes = [is_one_armed(w) for w in windows]
        return sum(votes) * 2 > len(votes)
    return False


def check_windows(windows: object, name: str) -> list[FloatArray]:
    """A non-empty sequence (or a 4-d array) of windows (T, 15, 3) as float64 arrays.

    Raises
    ------
    ValueError
        Naming ``name`` (and the index of a bad window) and the expected shape.
    """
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


def check_labels(labels: Sequence[str], n: int) -> list[str]:
    """``labels`` as n non-empty strings (ValueError otherwise)."""
    if isinstance(labels, str | bytes) or len(labels) != n:
        raise ValueError(f"labels must have one entry per window ({n})")
    out = [str(lab) for lab in labels]
    if any(not lab for lab in out):
        raise ValueError("labels must be non-empty strings")
    return out


@dataclass
class TrainingSet:
    """Training rows and frames.

    Attributes
    ----------
    X : (n, D)
        Feature row of every training window (sources, variants, mirror images).
    label : list of n str
        Class of each row.
    group : (n,)
        Group of each row (its source's).
    is_source : (n,)
        Whether the row is a taught window rather than a variant.
    mirrored : dict
        Class → whether its mirror images are trained.
    frames : (f, P)
        Raw Moving Pose descriptors of the kept frames (sources and their mirror
        images), when frames are kept.
    frame_row : (f,)
        Training row of each frame.
    """

    X: FloatArray = field(default_factory=lambda: np.empty((0, feature_size())))
    label: list[str] = field(default_factory=list)
    group: IntArray = field(default_factory=lambda: np.empty(0, dtype=np.int64))
    is_source: BoolArray = field(default_factory=lambda: np.empty(0, dtype=bool))
    mirrored: dict[str, bool] = field(default_factory=dict)
    frames: FloatArray = field(default_factory=lambda: np.empty((0, moving_pose_size())))
    frame_row: IntArray = field(default_factory=lambda: np.empty(0, dtype=np.int64))

    def __len__(self) -> int:
        return len(self.label)

    def next_group(self) -> int:
        """A group id not used yet."""
        return int(self.group.max()) + 1 if self.group.size else 0

    def classes(self) -> tuple[list[str], IntArray]:
        """(sorted class names, class index (n,) of every row)."""
        classes = sorted(set(self.label))
        y = np.searchsorted(np.array(classes, dtype=str), np.array(self.label, dtype=str))
        return classes, y.astype(np.int64)

    def append(
        self,
        name: str,
        windows: Sequence[FloatArray],
        groups: IntArray,
        rng: np.random.Generator,
        *,
        extractor: Extractor,
        n_augment: int,
        mirror: bool,
        keep_frames: bool,
        positions: Sequence[int] | None = None,
    ) -> None:
        """Add the windows (T_i, 15, 3) of class ``name`` with their variants.

        Parameters
        ----------
        groups : (len(windows),)
            Group of each window.
        rng : numpy.random.Generator
            Source of the augmentation's randomness.
        mirror : bool
            Also train the mirror images (a class once mirrored stays mirrored).
        keep_frames : bool
            Keep the frames' descriptors (a member uses frames).
        positions : sequence of int, optional
            Index of each window in the caller's input, for error messages.

        Raises
        ------
        ValueError
            ``windows[i]: ...`` when a window has no body to normalise.
        """
        mirror = bool(mirror) or self.mirrored.get(name, False)
        rows: list[FloatArray] = []
        grp: list[int] = []
        src: list[bool] = []
        frames: list[FloatArray] = []
        frame_rows: list[IntArray] = []

        def add_frames(v: FloatArray, row: int) -> None:
            mp = extractor.frames(v)
            frames.append(mp)
            frame_rows.append(np.full(len(mp), row, dtype=np.int64))

        for i, (w, g) in enumerate(zip(windows, groups, strict=True)):
            try:
                base = extractor.features(w)
            except ValueError as err:
                where = positions[i] if positions is not None else i
                raise ValueError(f"windows[{where}]: {err}") from err
            first = len(self.X) + len(rows)  # this source's training row
            if keep_frames:
                add_frames(w, first)
            feats = [base]
            variants = [augment_window(w, rng) for _ in range(n_augment)]
            if mirror:
                variants += [mirror_window(v) for v in [w, *variants]]
            for j, v in enumerate(variants):
                try:
                    feats.append(extractor.features(v))
                except ValueError:
                    continue  # a variant lost the body (e.g. a crop of untracked frames)
                if keep_frames and mirror and j == n_augment:
                    add_frames(v, first + len(feats) - 1)  # the source's mirror image
            rows += feats
            grp += [int(g)] * len(feats)
            src += [True] + [False] * (len(feats) - 1)
        self.X = np.vstack([self.X, np.stack(rows)])
        self.label += [name] * len(rows)
        self.group = np.concatenate([self.group, np.array(grp, dtype=np.int64)])
        self.is_source = np.concatenate([self.is_source, np.array(src, dtype=bool)])
        self.mirrored[name] = mirror
        if frames:
            self.frames = np.vstack([self.frames, *frames])
            self.frame_row = np.concatenate([self.frame_row, *frame_rows])

    def remove(self, name: str) -> FloatArray:
        """Drop every row and frame of class ``name``; returns the removed rows (m, D)."""
        keep = np.array([lab != name for lab in self.label])
        removed: FloatArray = self.X[~keep]
        new_row = np.cumsum(keep) - 1
        frames = keep[self.frame_row]
        self.frames = self.frames[frames]
        self.frame_row = new_row[self.frame_row[frames]].astype(np.int64)
        self.X = self.X[keep]
        self.label = [lab for lab, k in zip(self.label, keep, strict=True) if k]
        self.group = self.group[keep]
        self.is_source = self.is_source[keep]
        self.mirrored.pop(name, None)
        return removed

    def rename(self, old: str, new: str) -> None:
        """Relabel class ``old`` as ``new``."""
        self.label = [new if lab == old else lab for lab in self.label]
        self.mirrored[new] = self.mirrored.pop(old, False)

    def frames_of(self, y: IntArray, rows: IntArray | None = None) -> tuple[FloatArray, IntArray]:
        """The kept frames of training ``rows`` (all when None) and their class.

        Parameters
        ----------
        y : (len(rows),)
            Class index of each of those rows.

        Returns
        -------
        frames : (f, P)
            Not a copy when ``rows`` is None: do not modify.
        frame_class : (f,)
        """
        if rows is None:  # every frame: no copy
            return self.frames, y[self.frame_row].astype(np.int64)
        n_rows = len(self.label)
        local = np.full(n_rows, -1, dtype=np.int64)
        local[rows] = np.arange(len(rows))
        keep = local[self.frame_row] >= 0
        frames: FloatArray = self.frames[keep]
        return frames, y[local[self.frame_row[keep]]].astype(np.int64)

    def frames_of_row(self, row: int) -> FloatArray:
        """The kept frames (t, P) of one training row."""
        frames: FloatArray = self.frames[self.frame_row == row]
        return frames

    def size(self, classes: Sequence[str]) -> dict[str, int]:
        """Training rows of each of ``classes``."""
        return {c: self.label.count(str(c)) for c in classes}

    def to_arrays(self, classes: Sequence[str]) -> Arrays:
        """``X`` (float32), ``label`` (index into ``classes``), ``group``,
        ``is_source``, ``mirrored`` (one flag per class), ``F`` (float32), ``F_row``."""
        label_idx = np.searchsorted(np.array(classes), np.array(self.label, dtype=str))
        return {
            "X": self.X.astype(np.float32),
            "label": label_idx.astype(np.int64),
            "group": self.group.copy(),
            "is_source": self.is_source.copy(),
            "mirrored": np.array([self.mirrored.get(c, False) for c in classes]),
            "F": self.frames.astype(np.float32),
            "F_row": self.frame_row.copy(),
        }

    @classmethod
    def from_arrays(
        cls, arrays: Mapping[str, NDArray[np.generic]], classes: Sequence[str]
    ) -> TrainingSet:
        """The training set saved by :meth:`to_arrays`.

        Raises
        ------
        ValueError
            When ``X``, ``label``, ``F`` or ``F_row`` have the wrong shapes.
        KeyError
            When an array is missing.
        """
        X = np.asarray(arrays["X"], dtype=np.float64)
        label = np.asarray(arrays["label"], dtype=np.int64)
        if X.ndim != 2 or X.shape[1] != feature_size() or label.shape != (len(X),):
            raise ValueError(
                f"arrays: X must be (n, {feature_size()}) with one label per row, "
                f"got X {X.shape}, label {label.shape}"
            )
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
        mirrored = np.asarray(arrays["mirrored"], dtype=bool)
        return cls(
            X=X,
            label=[str(classes[i]) for i in label],
            group=np.asarray(arrays["group"], dtype=np.int64),
            is_source=np.asarray(arrays["is_source"], dtype=bool),
            mirrored={str(c): bool(m) for c, m in zip(classes, mirrored, strict=True)},
            frames=F,
            frame_row=F_row,
        )
