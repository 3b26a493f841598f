"""Reading .npy / .npz data under one lock (:mod:`models.npy`): numpy parses headers
with ``ast.literal_eval``, which CPython 3.11 cannot run in two threads at once."""

from __future__ import annotations

import io
import threading
from pathlib import Path

import numpy as np
import pytest

from models import npy


def _npy(arr: np.ndarray) -> bytes:
    buf = io.BytesIO()
    np.save(buf, arr, allow_pickle=False)
    return buf.getvalue()


def test_a_read_waits_for_the_lock_and_then_returns_the_array() -> None:
    data = _npy(np.arange(12.0).reshape(3, 4))
    out: list[np.ndarray] = []
    with npy.LOCK:
        reader = threading.Thread(target=lambda: out.append(npy.load_npy(data)))
        reader.start()
        reader.join(timeout=0.5)
        assert reader.is_alive() and not out  # parsing waits while another thread holds it
    reader.join(timeout=30)
    assert not reader.is_alive()
    np.testing.assert_array_equal(out[0], np.arange(12.0).reshape(3, 4))


def test_an_npz_file_is_read_whole_and_pickles_are_refused(tmp_path: Path) -> None:
    path = tmp_path / "a.npz"
    np.savez(path, x=np.ones(3), y=np.zeros((2, 2), dtype=np.int32))
    arrays = npy.load_npz(path)
    assert sorted(arrays) == ["x", "y"] and arrays["y"].dtype == np.int32
    assert not npy.LOCK.locked()
    pickled = tmp_path / "p.npz"
    np.savez(pickled, o=np.array([{"a": 1}], dtype=object))
    with pytest.raises(ValueError, match="pickle"):
        npy.load_npz(pickled)
    assert not npy.LOCK.locked()  # released after an error too
    with pytest.raises(FileNotFoundError):
        npy.load_npz(tmp_path / "missing.npz")
