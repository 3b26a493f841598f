"""Reading numpy's ``.npy`` and ``.npz`` data from several threads at once.

numpy parses every array's header with :func:`ast.literal_eval`. CPython 3.11 keeps
the AST constructor's recursion depth in state that the interpreter's threads share,
so two threads parsing at once can fail with "SystemError: AST constructor recursion
depth mismatch" (python/cpython#106905); it happened here to one of three threads
reading the store while another wrote to it. Every read of ``.npy`` data in naomi
goes through this module, which parses under one process-wide lock (:data:`LOCK`).
"""

from __future__ import annotations

import io
import threading
from pathlib import Path
from typing import Any, Final

import numpy as np
from numpy.typing import NDArray

#: Held while numpy parses ``.npy`` headers (see the module).
LOCK: Final[threading.Lock] = threading.Lock()


def load_npy(data: bytes) -> Any:
    """``np.load`` of in-memory ``.npy`` bytes (pickles refused), under :data:`LOCK`.

    Raises what ``np.load`` raises (ValueError, OSError, EOFError) for bad data."""
    with LOCK:
        return np.load(io.BytesIO(data), allow_pickle=False)


def load_npz(path: str | Path) -> dict[str, NDArray[Any]]:
    """Every array of the ``.npz`` file ``path`` (pickles refused), read under
    :data:`LOCK`.

    Raises what ``np.load`` raises (OSError for a missing or unreadable file,
    ValueError for bad data)."""
    with LOCK, np.load(Path(path), allow_pickle=False) as data:
        return {k: data[k] for k in data.files}
