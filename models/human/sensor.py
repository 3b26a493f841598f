"""What a depth sensor adds to a moving body: jitter, drift, dropped joints, lost tracking."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Final

import numpy as np

from models.body import N_JOINTS, FloatArray

#: Relative jitter per joint (hands and feet shake most, the torso least).
_JITTER_WEIGHT: Final[FloatArray] = np.array(
    [0.35, 0.25, 0.15, 0.3, 0.6, 1.0, 0.3, 0.6, 1.0, 0.3, 0.3, 0.5, 0.3, 0.3, 0.5]
)
#: Relative chance per joint of being dropped (occlusion hits hands, elbows, feet).
_DROP_WEIGHT: Final[FloatArray] = np.array(
    [0.5, 0.2, 0.1, 0.5, 1.5, 2.2, 0.5, 1.5, 2.2, 0.5, 1.0, 1.6, 0.5, 1.0, 1.6]
)
_DROP_WEIGHT_N: Final[FloatArray] = _DROP_WEIGHT / _DROP_WEIGHT.mean()


@dataclass(frozen=True)
class SensorNoise:
    """What the depth sensor adds.

    ``jitter_m``: std of a hand's fast position noise (m; other joints less; correlated
    over a few frames like a Kinect's smoothed output). ``drift_m``: std of the slow
    errors of the skeleton fit (m, time constant ≈ 1 s) that make a Kinect's bone
    lengths vary by 4–8 % within a few seconds (measured on Kinder-Gator).
    ``dropout``: fraction of joint-frames missing, in bursts of ~0.2 s.
    ``lost_tracking``: tracking losses per minute, each lasting ``lost_s`` seconds."""

    jitter_m: float = 0.005
    drift_m: float = 0.012
    dropout: float = 0.0
    lost_tracking: float = 0.0
    lost_s: tuple[float, float] = (0.5, 4.0)

    def __post_init__(self) -> None:
        if not (math.isfinite(self.jitter_m) and 0.0 <= self.jitter_m <= 0.2):
            raise ValueError(f"jitter_m must be in [0, 0.2] m, got {self.jitter_m}")
        if not (math.isfinite(self.drift_m) and 0.0 <= self.drift_m <= 0.2):
            raise ValueError(f"drift_m must be in [0, 0.2] m, got {self.drift_m}")
        if not 0.0 <= self.dropout < 0.9:
            raise ValueError(f"dropout must be in [0, 0.9), got {self.dropout}")
        if not 0.0 <= self.lost_tracking <= 60.0:
            raise ValueError(
                f"lost_tracking must be in [0, 60] per minute, got {self.lost_tracking}"
            )
        lo, hi = self.lost_s
        if not 0.0 < lo <= hi:
            raise ValueError(f"lost_s must be (lo, hi) with 0 < lo <= hi, got {self.lost_s}")


#: Relative size per joint of the slow skeleton-fit errors.
_DRIFT_WEIGHT: Final[FloatArray] = np.array(
    [0.4, 0.5, 0.4, 0.7, 1.2, 1.2, 0.7, 1.2, 1.2, 0.25, 0.2, 0.2, 0.25, 0.2, 0.2]
)


@dataclass
class _SensorState:
    jitter: FloatArray = field(default_factory=lambda: np.zeros((N_JOINTS, 3)))
    drift: FloatArray | None = None
    dropped: FloatArray = field(default_factory=lambda: np.zeros(N_JOINTS))  # frames left
    lost: int = 0  # frames of lost tracking left
