"""The classifier cache folder: one base per key, the former cache's files removed."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from app.classifier_cache import ClassifierCache


class _Arrays:
    """Stands in for a classifier: what the cache writes is its array form."""

    def to_arrays(self) -> dict[str, np.ndarray]:
        return {"x": np.arange(3.0)}


def test_a_new_base_replaces_other_bases_and_the_former_single_file_cache(
    tmp_path: Path,
) -> None:
    (tmp_path / "base-old.npz").write_bytes(b"old base")
    (tmp_path / "classifier-3c1c95acdae8fa2a.npz").write_bytes(b"former cache")
    (tmp_path / "current.json").write_text("{}")
    ClassifierCache(tmp_path).save_base("new", _Arrays())
    names = sorted(p.name for p in tmp_path.iterdir())
    assert names == ["base-new.npz", "current.json"]
    with np.load(tmp_path / "base-new.npz") as data:
        assert data["x"].tolist() == [0.0, 1.0, 2.0]
