"""Gaps in joint tracks (NaN = not tracked) filled for computations that need every
frame."""

from __future__ import annotations

import numpy as np

from models.body import FloatArray


def fill_nan_columns(x: FloatArray) -> FloatArray:
    """A copy of ``x`` (T, D) with each column's NaN gaps filled by linear
    interpolation over the frame index (held flat at the ends); a column with no finite
    value becomes 0."""
    out = np.array(x, dtype=np.float64, copy=True)
    t = np.arange(out.shape[0])
    for c in range(out.shape[1]):
        col = out[:, c]
        ok = np.isfinite(col)
        if not ok.all():
            col[:] = np.interp(t, t[ok], col[ok]) if ok.any() else 0.0
    return out
