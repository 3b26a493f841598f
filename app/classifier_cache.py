"""The trained classifier on disk, so that a start is ready in seconds.

Two files in the library's cache folder (no pickle: the classifier's own array form,
:meth:`models.recognition.MovementClassifier.to_arrays`):

- ``base-<key>.npz``: the classifier of the built-in movements and the background,
  trained from synthetic people; ``key`` hashes everything it was made from (code
  versions, recognition settings, which built-ins). Training it takes a minute or two
  and happens once per key.
- ``current.npz`` with ``current.json``: the base plus every movement taught since, as
  the daemon left it; the manifest names the base key and each taught movement
  (name, created, demonstrations). When the store still holds exactly those, the
  daemon starts from it; otherwise it starts from the base and adds the taught
  movements incrementally (well under a second each).

Every write goes to a temporary file first and is renamed into place, so a crash
leaves the previous file, never half of one.
"""

from __future__ import annotations

import functools
import hashlib
import json
import logging
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from models.npy import load_npz

log = logging.getLogger(__name__)

#: The code that makes the base classifier's training windows (the synthetic people,
#: which have no version number): any change to it makes a new base key. The
#: recogniser's and the features' changes are marked by their FORMAT_VERSION and
#: FEATURES_VERSION, also in the key.
TRAINING_CODE = ("models/human", "models/body.py")


@functools.cache
def code_digest(paths: tuple[str, ...] = TRAINING_CODE) -> str:
    """SHA-256 (16 hex digits) of the Python sources under ``paths`` (relative to the
    package root), in sorted order: the version of the code that trains the base (read
    once per process: the code that is running, not an edit made since)."""
    root = Path(__file__).resolve().parent.parent
    h = hashlib.sha256()
    for rel in paths:
        p = root / rel
        files = sorted(p.rglob("*.py")) if p.is_dir() else [p]
        for f in files:
            h.update(f.relative_to(root).as_posix().encode())
            h.update(f.read_bytes())
    return h.hexdigest()[:16]


#: One taught movement in the manifest: (name, created, demonstrations).
Taught = tuple[str, float, int]


class ClassifierCache:
    """The classifier files of one cache folder."""

    def __init__(self, folder: Path) -> None:
        self.folder = Path(folder)

    # ------------------------------------------------------------------ base

    def base_path(self, key: str) -> Path:
        return self.folder / f"base-{key}.npz"

    def load_base(self, key: str) -> Any | None:
        """The base classifier of ``key``, or None (missing or unusable: logged)."""
        return self._load(self.base_path(key))

    def save_base(self, key: str, clf: Any) -> None:
        """Store the base of ``key``; bases of other keys are removed, and so are the
        ``classifier-<key>.npz`` files of the former single-file cache (tens of MB
        each, never read since)."""
        for pattern in ("base-*.npz", "classifier-*.npz"):
            for old in self.folder.glob(pattern):
                if old != self.base_path(key):
                    old.unlink(missing_ok=True)
        self._save(self.base_path(key), clf)

    # ------------------------------------------------------------------ current

    def load_current(self, key: str, taught: Sequence[Taught]) -> Any | None:
        """The current classifier if it was made from base ``key`` and exactly the
        ``taught`` movements, else None."""
        manifest = self.folder / "current.json"
        try:
            meta = json.loads(manifest.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            return None
        if meta.get("base") != key or _taught(meta.get("taught", [])) != _taught(taught):
            return None
        return self._load(self.folder / "current.npz")

    def save_current(self, key: str, taught: Sequence[Taught], clf: Any) -> None:
        """Store the classifier made from base ``key`` and the ``taught`` movements."""
        self._save(self.folder / "current.npz", clf)
        self._write(
            self.folder / "current.json",
            json.dumps({"base": key, "taught": [list(t) for t in taught]}, indent=1).encode(),
        )

    # ------------------------------------------------------------------ files

    def _load(self, path: Path) -> Any | None:
        from models.recognition import MovementClassifier

        if not path.is_file():
            return None
        try:
            return MovementClassifier.from_arrays(load_npz(path))
        except (OSError, ValueError, KeyError) as err:
            log.warning("classifier cache %s unusable (%s); it will be rebuilt", path, err)
            return None

    def _save(self, path: Path, clf: Any) -> None:
        try:
            self.folder.mkdir(parents=True, exist_ok=True)
            tmp = path.with_name(path.stem + f".tmp-{os.getpid()}.npz")
            with tmp.open("wb") as fh:
                np.savez(fh, **clf.to_arrays())
            tmp.replace(path)
        except OSError as err:
            log.warning("could not cache the classifier at %s: %s", path, err)

    def _write(self, path: Path, data: bytes) -> None:
        try:
            self.folder.mkdir(parents=True, exist_ok=True)
            tmp = path.with_name(path.name + f".tmp-{os.getpid()}")
            tmp.write_bytes(data)
            tmp.replace(path)
        except OSError as err:
            log.warning("could not write %s: %s", path, err)


def _taught(items: Sequence[Sequence[Any]]) -> list[tuple[str, float, int]]:
    return [(str(n), round(float(c), 6), int(d)) for n, c, d in items]
