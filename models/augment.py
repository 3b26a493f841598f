"""Augmentation of demonstration windows for training the recogniser.

A few demonstrations of a new movement are not enough to train a classifier that must
recognise the next child doing it; each demonstration (T, 15, 3) is therefore turned
into several plausible variants:

- **crop**: a random contiguous part (at least ``crop`` of the frames) — the movement
  seen a little earlier or later inside the recording window;
- **time warp**: a smooth monotone re-timing (part of the movement faster, part slower);
- **speed**: the whole movement resampled to 0.8–1.25 × its length (performed faster or
  slower; the frame rate stays the same);
- **amplitude**: the motion around the window's mean posture scaled by 1 ± ``amp``
  (a bigger or smaller version of the same movement);
- **torso yaw wobble**: the whole body turned about its vertical axis by an angle that
  swings smoothly during the window (up to ``wobble_deg``) — people turn their torso
  while moving an arm, and the facing normalisation of :mod:`models.features` only
  removes the window's median facing;
- **mirror** (:func:`mirror_window`, only when asked): the mirror image — left and
  right swapped and reflected through the body's sagittal plane — for one-armed
  movements that may be done with either arm.

Time warp, speed and amplitude changes are small and keep the variants realistic (what
each contributed: ``docs/results-recognition.md``). All randomness comes from the
``numpy.random.Generator`` passed in.
"""

from __future__ import annotations

from typing import Final

import numpy as np

from models.body import INDEX, MIRROR_INDEX, FloatArray, check_window
from models.features import body_frame

_TORSO: Final = INDEX["torso"]


def mirror_window(window: FloatArray) -> FloatArray:
    """The mirror image of a window (T, 15, 3): left and right joints swapped and
    reflected through the body's sagittal plane (a left-arm wave becomes a right-arm
    wave), in the same sensor coordinates. NaN stays NaN."""
    w = check_window(window)
    origin, rot, _ = body_frame(w)
    local = (w - origin) @ rot.T
    local[..., 0] *= -1.0
    local = local[:, list(MIRROR_INDEX)]
    return np.asarray(local @ rot + origin)


def augment_window(
    window: FloatArray,
    rng: np.random.Generator,
    *,
    crop: float = 0.7,
    warp: float = 0.15,
    speed: tuple[float, float] = (0.8, 1.25),
    amp: float = 0.15,
    wobble_deg: float = 15.0,
) -> FloatArray:
    """One random variant (T', 15, 3) of a window (T, 15, 3); see the module docstring.

    ``crop`` in (0, 1]: the kept fraction is drawn in [crop, 1]; ``warp`` ≥ 0: the
    largest time shift as a fraction of the window; ``speed``: range of the length
    factor; ``amp`` in [0, 1): the amplitude factor is drawn in [1 − amp, 1 + amp].
    """
    w = check_window(window)
    if not 0.0 < crop <= 1.0:
        raise ValueError(f"crop must be in (0, 1], got {crop}")
    if not 0.0 <= amp < 1.0:
        raise ValueError(f"amp must be in [0, 1), got {amp}")
    if not 0.0 < speed[0] <= speed[1]:
        raise ValueError(f"speed must be a range (low, high) with 0 < low <= high, got {speed}")
    n_frames = len(w)
    if n_frames < 2:
        return w.copy()
    keep = max(2, round(n_frames * rng.uniform(crop, 1.0)))
    start = int(rng.integers(0, n_frames - keep + 1))
    x = w[start : start + keep]
    u = np.linspace(0.0, 1.0, keep)
    src = np.clip(u + rng.uniform(-warp, warp) * np.sin(np.pi * u), 0.0, 1.0) * (keep - 1)
    n_out = max(2, round(keep * rng.uniform(speed[0], speed[1])))
    src = np.interp(np.linspace(0.0, 1.0, n_out), u, src)
    i0 = np.minimum(np.floor(src).astype(int), keep - 2)
    frac = (src - i0)[:, None, None]
    x = x[i0] * (1.0 - frac) + x[i0 + 1] * frac
    if amp > 0.0:
        rel = x - x[:, [_TORSO]]
        ok = np.isfinite(rel)
        mean = np.where(ok, rel, 0.0).sum(axis=0) / np.maximum(ok.sum(axis=0), 1)
        x = mean + (rel - mean) * rng.uniform(1.0 - amp, 1.0 + amp) + x[:, [_TORSO]]
    if wobble_deg > 0.0:
        x = _wobble(x, rng, np.radians(wobble_deg))
    return np.asarray(x)


def _wobble(x: FloatArray, rng: np.random.Generator, max_rad: float) -> FloatArray:
    """Turn each frame about the body's vertical axis (through the torso) by
    a·sin(2π f t/T + φ), a ≤ max_rad, f in [0.3, 1.5] cycles per window."""
    try:
        origin, rot, _ = body_frame(x)
    except ValueError:
        return x
    n = len(x)
    yaw = rng.uniform(0.0, max_rad) * np.sin(
        2 * np.pi * rng.uniform(0.3, 1.5) * np.arange(n) / n + rng.uniform(0.0, 2 * np.pi)
    )
    c, s = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
    local = (x - origin) @ rot.T
    turned = np.stack(
        [
            local[..., 0] * c + local[..., 2] * s,
            local[..., 1],
            -local[..., 0] * s + local[..., 2] * c,
        ],
        axis=-1,
    )
    return np.asarray(turned @ rot + origin)
