"""Smooth signals: minimum-jerk ramps and slow random drift."""

from __future__ import annotations

import math

import numpy as np

from models.body import FloatArray


def min_jerk(x: FloatArray) -> FloatArray:
    """Minimum-jerk ramp 0→1 for x in [0, 1] (clipped outside)."""
    s = np.clip(x, 0.0, 1.0)
    return s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)


def _ramp(t: FloatArray, start: float, length: float) -> FloatArray:
    return min_jerk((t - start) / max(length, 1e-6))


def _drift(
    t: FloatArray, rng: np.random.Generator, amp: float, f_lo: float = 0.08, f_hi: float = 0.6
) -> FloatArray:
    """A smooth random signal (sum of 3 sinusoids), RMS ≈ ``amp``."""
    out = np.zeros_like(t)
    for _ in range(3):
        f = rng.uniform(f_lo, f_hi)
        out += (
            math.sqrt(2.0 / 3.0) * amp * np.sin(2 * math.pi * f * t + rng.uniform(0, 2 * math.pi))
        )
    return out
