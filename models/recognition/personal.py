"""One user's own examples: confirmed windows that adapt the recogniser to that user.

When a child confirms "yes, it is goodbye", their window joins the class *for them*:
its per-frame Moving Pose descriptors join the class's training frames in the Moving
Pose member, and its embedding joins the class's training rows of the unknown rule's
distance test. Nothing is refitted (the SVM, the NB and the calibration stay as they
are), so adapting costs computing one window's descriptors, and the adapted state is
kept apart per user: another child's answers do not change.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from models.body import FloatArray
from models.recognition.moving_pose import MovingPoseMember
from models.recognition.novelty import NearestTraining
from models.recognition.types import IntArray


@dataclass(frozen=True)
class PersonalExamples:
    """A user's examples: for each, its class name, its raw per-frame Moving Pose
    descriptors (T, P) and its embedding (q,) in the classifier's feature space."""

    names: tuple[str, ...] = ()
    frames: tuple[FloatArray, ...] = ()
    embeddings: tuple[FloatArray, ...] = field(default_factory=tuple)

    def __len__(self) -> int:
        return len(self.names)

    def add(self, name: str, frames: FloatArray, embedding: FloatArray) -> PersonalExamples:
        """These examples and one more."""
        return PersonalExamples(
            (*self.names, name), (*self.frames, frames), (*self.embeddings, embedding)
        )

    def without(self, name: str) -> PersonalExamples:
        """These examples but those of class ``name``."""
        keep = [i for i, n in enumerate(self.names) if n != name]
        return PersonalExamples(
            tuple(self.names[i] for i in keep),
            tuple(self.frames[i] for i in keep),
            tuple(self.embeddings[i] for i in keep),
        )

    def renamed(self, old: str, new: str) -> PersonalExamples:
        """These examples with class ``old`` called ``new``."""
        return dataclasses.replace(self, names=tuple(new if n == old else n for n in self.names))


def extend_frames(
    member: MovingPoseMember, frames: list[FloatArray], classes: IntArray
) -> MovingPoseMember:
    """The member with more training frames: ``frames`` (raw descriptors, one (T_i, P)
    array per example) of class indices ``classes`` (one per example), scaled by the
    member's own factors (no codebook: they are kept as they are)."""
    if not frames:
        return member
    rows = np.vstack([f * member.inv for f in frames])
    cls = np.concatenate(
        [np.full(len(f), int(c), dtype=np.int64) for f, c in zip(frames, classes, strict=True)]
    )
    train = np.vstack([member.train, rows])
    label = np.concatenate([member.train_class, cls])
    order = np.argsort(label, kind="stable")
    train, label = train[order], label[order]
    return dataclasses.replace(member, train=train, train_class=label, sq=(train**2).sum(axis=1))


def extend_nearest(
    nearest: NearestTraining, embeddings: list[FloatArray], classes: IntArray
) -> NearestTraining:
    """The distance test's reference with more rows (``embeddings`` (q,) of class
    indices ``classes``); the class scales stay."""
    if not embeddings:
        return nearest
    return NearestTraining(
        np.vstack([nearest.embedding, np.stack(embeddings)]),
        np.concatenate([nearest.train_class, np.asarray(classes, dtype=np.int64)]),
        nearest.class_scale,
    )
