"""Reference outputs of the recogniser, to prove that a refactoring changed nothing.

:func:`run_case` trains a classifier on a case's windows and records what its public API
answers — posteriors of every method, novelty, labels, member posteriors, thresholds,
DBMM weights, training sizes — before and after each incremental change (a new class,
more demonstrations of a known one, a rename, a removal, a recalibration) and for a
classifier built by ``add_class`` alone. :func:`cases` builds the inputs: small
synthetic training sets (:func:`models.human.synthetic_dataset`) and, when the shared
data is there, MSR Action3D and Kinder-Gator windows.

Run as a script to write a reference file (inputs and outputs together, so the
comparison does not depend on the generator staying the same)::

    .venv/bin/python -m tests.recognition_reference /tmp/recognition-reference.npz

or, with a ``.json`` name, the outputs of :func:`small_cases` (the permanent fixture
``tests/data/recognition_regression.json``, recorded from the code before the split
into :mod:`models.recognition`).

and compare the current code against it with
``NAOMI_RECOGNITION_REFERENCE=/tmp/recognition-reference.npz pytest
tests/test_recognition_identity.py``.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

Windows = list[NDArray[np.float64]]
Outputs = dict[str, NDArray[Any]]
#: Builds a classifier from keyword arguments (the code under test).
Factory = Callable[..., Any]


@dataclass
class Case:
    """One reference case: classifier parameters, training windows (with optional
    groups), probe windows, a class to teach (its demonstrations) and more
    demonstrations of a known class."""

    name: str
    params: dict[str, Any]
    train: Windows
    labels: list[str]
    probe: Windows
    new_name: str
    new_demos: Windows
    more_of: str
    more_demos: Windows
    groups: list[str] | None = None
    extra: dict[str, Any] = field(default_factory=dict)


def _answers(clf: Any, probe: Windows, prefix: str, out: Outputs) -> None:
    out[f"{prefix}/classes"] = np.array(clf.classes_, dtype=str)
    sizes = clf.training_size()
    out[f"{prefix}/training_size"] = np.array([sizes[c] for c in clf.classes_], dtype=np.int64)
    out[f"{prefix}/weights"] = np.asarray(clf.weights_, dtype=np.float64)
    for method in ("dbmm", "svm", "nb"):
        c = clf if clf.method == method else clf.with_method(method)
        out[f"{prefix}/{method}/proba"] = c.predict_proba(probe)
        out[f"{prefix}/{method}/novelty"] = c.novelty(probe)
        recs = c.predict_with_confidence(probe)
        out[f"{prefix}/{method}/label"] = np.array(
            ["" if r.label is None else r.label for r in recs], dtype=str
        )
        out[f"{prefix}/{method}/confidence"] = np.array([r.confidence for r in recs])
        th = c.thresholds_
        out[f"{prefix}/{method}/thresholds"] = np.array(
            [th[k] for k in sorted(th)], dtype=np.float64
        )
        out[f"{prefix}/{method}/threshold_names"] = np.array(sorted(th), dtype=str)
    members = ["svm", "nb"] + (["moving_pose"] if clf.moving_pose else [])
    for m in members:
        out[f"{prefix}/member/{m}"] = clf.member_proba(probe, m)


def run_case(case: Case, make: Factory) -> Outputs:
    """Everything the public API answers along the case's story (see the module
    docstring); ``make(**params)`` builds an untrained classifier."""
    out: Outputs = {}
    clf = make(**case.params).fit(case.train, case.labels, case.groups)
    _answers(clf, case.probe, "fit", out)
    clf.add_class(case.new_name, case.new_demos)
    _answers(clf, case.probe, "add", out)
    clf.add_class(case.more_of, case.more_demos)
    _answers(clf, case.probe, "more", out)
    clf.rename_class(case.new_name, "zz_renamed")
    _answers(clf, case.probe, "rename", out)
    clf.remove_class(case.more_of)
    _answers(clf, case.probe, "remove", out)
    clf.recalibrate()
    _answers(clf, case.probe, "recalibrate", out)
    # a classifier grown by add_class alone (what the daemon does without built-ins)
    grown = make(**case.params)
    first = sorted(set(case.labels))[:2]
    for name in first:
        grown.add_class(name, [w for w, lab in zip(case.train, case.labels, strict=True)
                               if lab == name][:3])
    _answers(grown, case.probe, "grown", out)
    return out


def _synthetic(n: int, seed: int, movements: Sequence[str]) -> tuple[Windows, list[str]]:
    from models.human import synthetic_dataset

    w, y = synthetic_dataset(list(movements), n, rng=seed)
    return [np.asarray(x, dtype=np.float64) for x in w], list(y)


def cases(shared: Path | None) -> list[Case]:
    """The reference cases (the shared-data ones only when ``shared`` is given)."""
    moves = ("goodbye", "clapping", "raise_arms", "hands_on_hips")
    train, labels = _synthetic(6, 1, moves)
    probe, _ = _synthetic(2, 2, (*moves, "punch"))
    punch, _ = _synthetic(3, 3, ("punch",))
    more, _ = _synthetic(2, 4, ("clapping",))
    product = {"mirror": "one_armed", "moving_pose": True, "mp_codebook": 32}
    syn: dict[str, Any] = {
        "train": train,
        "labels": labels,
        "probe": probe,
        "new_name": "punch",
        "new_demos": punch,
        "more_of": "clapping",
        "more_demos": more,
    }
    out = [
        Case(
            "synthetic-default",  # the defaults before the Moving Pose member was one
            {"method": "dbmm", "random_state": 0, "moving_pose": False, "mp_codebook": 0},
            **syn,
        ),
        Case("synthetic-product", {"random_state": 0, **product}, **syn),
        Case(
            "synthetic-every-frame-groups",
            {"random_state": 3, **product, "mp_codebook": 0, "mp_novelty": True},
            groups=[f"p{i % 5}" for i in range(len(train))],
            **syn,
        ),
        Case(
            "synthetic-variants",
            {
                "method": "svm",
                "random_state": 1,
                "facing": False,
                "mirror": "all",
                "n_augment": 2,
                "C": 0.3,
                "n_sub": 0,
                "smoothing": 0.3,
                "dynamic_weights": False,
                "known_recall": 0.8,
                "cv_folds": 2,
                "n_components": 16,
                "nb_pooling": 0.5,
            },
            **syn,
        ),
        Case(
            "synthetic-nb-views-proportions",
            {
                "method": "nb",
                "random_state": 2,
                "proportions": True,
                "n_sub": 4,
                "sub_fraction": 0.6,
                "svm_view": ["pose_mean", "covariance"],
                "nb_view": ["speed", "hod"],
                "moving_pose": True,
                "mp_codebook": 8,
            },
            **syn,
        ),
    ]
    if shared is not None:
        out += [_msr_case(shared / "msr-action3d"), _kg_case(shared / "kinder-gator")]
    return out


def _msr_case(root: Path) -> Case:
    from models.datasets import MSR_RATE_HZ, list_msr_action3d, read_msr_action3d

    actions = {1, 2, 3, 4, 5, 6}
    train: Windows = []
    labels: list[str] = []
    groups: list[str] = []
    probe: Windows = []
    new: Windows = []
    more: Windows = []
    more_of = ""
    for e in list_msr_action3d(root, protocol=True):
        if e.subject > 6 or e.action not in actions | {7}:
            continue
        rec = read_msr_action3d(e.path)
        if e.action == 7:
            if e.subject in (1, 3) and len(new) < 3:
                new.append(rec.frames)
        elif e.subject in (1, 3, 5):
            train.append(rec.frames)
            labels.append(rec.label)
            groups.append(str(e.subject))
        elif e.subject == 2 and e.action == 2 and len(more) < 2:
            more.append(rec.frames)
            more_of = rec.label
        elif e.subject in (4, 6):
            probe.append(rec.frames)
    return Case(
        "msr",
        {
            "method": "dbmm",
            "random_state": 0,
            "rate_hz": MSR_RATE_HZ,
            "C": 0.1,
            "dynamic_weights": False,
            "svm_view": ["pose_mean", "pose_std", "speed", "fourier", "covariance"],
            "nb_view": ["speed", "hod"],
            "moving_pose": True,
        },
        train,
        labels,
        probe,
        "msr_new",
        new,
        more_of,
        more,
        groups=groups,
    )


def _kg_case(root: Path) -> Case:
    from models.datasets import list_kinder_gator, read_kinder_gator

    known = {
        "Wave-your-hand": "wave",
        "Fly-like-an-airplane": "airplane",
        "Make-the-letter-Y": "letter_y",
        "Swim": "swim",
    }
    entries = list_kinder_gator(root)
    adults = sorted({e.participant for e in entries if e.group == "adult"})[:3]
    children = sorted({e.participant for e in entries if e.group == "child"})[:2]
    train: Windows = []
    labels: list[str] = []
    groups: list[str] = []
    probe: Windows = []
    new: Windows = []
    more: Windows = []
    for e in entries:
        if e.motion in known and e.participant in adults:
            train.append(read_kinder_gator(e.path).frames)
            labels.append(known[e.motion])
            groups.append(e.participant)
        elif e.motion in known and e.participant in children:
            probe.append(read_kinder_gator(e.path).frames)
        elif e.motion == "Punch" and e.participant in adults and len(new) < 3:
            new.append(read_kinder_gator(e.path).frames)
        elif e.motion == "Jump" and e.participant in children:
            probe.append(read_kinder_gator(e.path).frames)
    for e in entries:
        if e.motion == "Wave-your-other-hand" and e.participant in adults and len(more) < 2:
            more.append(read_kinder_gator(e.path).frames)
    return Case(
        "kinder-gator",
        {
            "method": "dbmm",
            "random_state": 0,
            "rate_hz": 30.0,
            "mirror": "all",
            "n_augment": 2,
            "moving_pose": True,
        },
        train,
        labels,
        probe,
        "punch",
        new,
        "wave",
        more,
        groups=groups,
    )


def small_cases() -> list[Case]:
    """Two small cases on the tests' own generator (:func:`tests.test_features.synthetic_window`)
    for the permanent regression test: the two-member DBMM, and the product's members
    (mirroring, the Moving Pose member with a codebook)."""
    from tests.test_features import MOVES, synthetic_window

    def windows(move: str, n: int, rng: np.random.Generator) -> Windows:
        return [synthetic_window(move, rng) for _ in range(n)]

    rng = np.random.default_rng(31)
    train: Windows = []
    labels: list[str] = []
    for m in MOVES:
        train += windows(m, 4, rng)
        labels += [m] * 4
    probe = [synthetic_window(m, rng) for m in ("wave_right", "clap", "t_pose", "squat")]
    syn: dict[str, Any] = {
        "train": train,
        "labels": labels,
        "probe": probe,
        "new_name": "circle_right",
        "new_demos": windows("circle_right", 3, rng),
        "more_of": "clap",
        "more_demos": windows("clap", 2, rng),
    }
    quick = {"random_state": 0, "n_augment": 1, "cv_folds": 2}
    return [
        Case("small-two-members", {**quick, "moving_pose": False}, **syn),
        Case(
            "small-product-members",
            {**quick, "mirror": "one_armed", "moving_pose": True, "mp_codebook": 16},
            **syn,
        ),
    ]


def outputs_to_json(out: Outputs) -> dict[str, Any]:
    """Outputs as JSON values (floats as Python floats, infinities as strings)."""

    def conv(v: Any) -> Any:
        if isinstance(v, float) and not np.isfinite(v):
            return repr(v)
        return v

    res: dict[str, Any] = {}
    for k, v in out.items():
        arr = np.asarray(v)
        vals = arr.ravel().tolist()
        res[k] = {
            "shape": list(arr.shape),
            "kind": arr.dtype.kind,
            "values": [conv(x) for x in vals],
        }
    return res


def outputs_from_json(data: dict[str, Any]) -> Outputs:
    """The inverse of :func:`outputs_to_json`."""
    out: Outputs = {}
    for k, v in data.items():
        if v["kind"] in "fc":
            vals = [float(x) for x in v["values"]]
            out[k] = np.array(vals, dtype=np.float64).reshape(v["shape"])
        elif v["kind"] in "iu":
            out[k] = np.array(v["values"], dtype=np.int64).reshape(v["shape"])
        else:
            out[k] = np.array(v["values"], dtype=str).reshape(v["shape"])
    return out


def _pack_windows(prefix: str, ws: Windows, out: Outputs) -> None:
    out[f"{prefix}/n"] = np.array([len(ws)])
    for i, w in enumerate(ws):
        out[f"{prefix}/{i}"] = np.asarray(w, dtype=np.float64)


def _unpack_windows(prefix: str, data: dict[str, NDArray[Any]]) -> Windows:
    return [data[f"{prefix}/{i}"] for i in range(int(data[f"{prefix}/n"][0]))]


def save_reference(path: Path, shared: Path | None, make: Factory) -> None:
    """Write every case's inputs and the outputs of ``make``'s classifier to ``path``."""
    blob: Outputs = {}
    names = []
    for case in cases(shared):
        names.append(case.name)
        meta = {
            "params": case.params,
            "labels": case.labels,
            "groups": case.groups,
            "new_name": case.new_name,
            "more_of": case.more_of,
        }
        blob[f"{case.name}/in/meta"] = np.array(json.dumps(meta))
        for part in ("train", "probe", "new_demos", "more_demos"):
            _pack_windows(f"{case.name}/in/{part}", getattr(case, part), blob)
        for key, value in run_case(case, make).items():
            blob[f"{case.name}/out/{key}"] = value
        print(f"{case.name}: done", file=sys.stderr)
    blob["cases"] = np.array(names, dtype=str)
    with path.open("wb") as fh:
        np.savez_compressed(fh, **blob)  # type: ignore[arg-type]


def load_reference(path: Path) -> list[tuple[Case, Outputs]]:
    """The cases and reference outputs of a file written by :func:`save_reference`."""
    with np.load(path, allow_pickle=False) as f:
        data = {k: f[k] for k in f.files}
    out = []
    for name in data["cases"].astype(str):
        meta = json.loads(str(data[f"{name}/in/meta"]))
        case = Case(
            str(name),
            meta["params"],
            _unpack_windows(f"{name}/in/train", data),
            meta["labels"],
            _unpack_windows(f"{name}/in/probe", data),
            meta["new_name"],
            _unpack_windows(f"{name}/in/new_demos", data),
            meta["more_of"],
            _unpack_windows(f"{name}/in/more_demos", data),
            groups=meta["groups"],
        )
        prefix = f"{name}/out/"
        ref = {k[len(prefix):]: v for k, v in data.items() if k.startswith(prefix)}
        out.append((case, ref))
    return out


if __name__ == "__main__":
    from models.recognize import MovementClassifier

    target = Path(sys.argv[1])
    if target.suffix == ".json":  # the small permanent fixture
        small = {c.name: outputs_to_json(run_case(c, MovementClassifier)) for c in small_cases()}
        target.write_text(json.dumps(small, sort_keys=True) + "\n")
    else:
        root = Path(__file__).resolve().parent.parent
        shared_dir = root.parent / "shared" / "data"
        save_reference(target, shared_dir if shared_dir.is_dir() else None, MovementClassifier)
