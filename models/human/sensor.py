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
#: A hand or elbow this close (m) to the torso or a hip joint touches the body.
CONTACT_M: Final[float] = 0.15
#: Limb joints (elbows, hands) and the trunk joints they may touch (torso, hips).
CONTACT_LIMBS: Final[tuple[int, ...]] = (4, 5, 7, 8)
CONTACT_TRUNK: Final[tuple[int, ...]] = (2, 9, 12)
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
    ``lost_tracking``: tracking losses per minute, each lasting ``lost_s`` seconds.
    ``speed_jitter``: extra jitter std per m/s of a joint's own speed (s; a skeleton fit
    lags and errs most on fast limbs). ``tail_df``: degrees of freedom of the jitter's
    innovations (Student t scaled to the same variance; ``inf``: Gaussian) — real fits
    jump now and then. ``foot_jitter``: the feet's jitter relative to the hands'.
    The last three default to the former model (0, ``inf``, 0.5); :data:`KINECT_V1`
    holds values measured on the shared Kinect v1 recordings."""

    jitter_m: float = 0.005
    drift_m: float = 0.012
    dropout: float = 0.0
    lost_tracking: float = 0.0
    lost_s: tuple[float, float] = (0.5, 4.0)
    speed_jitter: float = 0.0
    tail_df: float = math.inf
    foot_jitter: float = 0.5
    glitch_rate: float = 0.0
    glitch_m: float = 0.0
    contact_jitter_m: float = 0.0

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
        if not (math.isfinite(self.speed_jitter) and 0.0 <= self.speed_jitter <= 0.5):
            raise ValueError(f"speed_jitter must be in [0, 0.5] s, got {self.speed_jitter}")
        if not self.tail_df > 2.0:
            raise ValueError(f"tail_df must be > 2 (finite variance), got {self.tail_df}")
        if not (math.isfinite(self.foot_jitter) and 0.0 <= self.foot_jitter <= 3.0):
            raise ValueError(f"foot_jitter must be in [0, 3], got {self.foot_jitter}")
        if not (math.isfinite(self.glitch_rate) and 0.0 <= self.glitch_rate <= 10.0):
            raise ValueError(f"glitch_rate must be in [0, 10] per s, got {self.glitch_rate}")
        if not (math.isfinite(self.glitch_m) and 0.0 <= self.glitch_m <= 0.5):
            raise ValueError(f"glitch_m must be in [0, 0.5] m, got {self.glitch_m}")
        if not (math.isfinite(self.contact_jitter_m) and 0.0 <= self.contact_jitter_m <= 0.2):
            raise ValueError(
                f"contact_jitter_m must be in [0, 0.2] m, got {self.contact_jitter_m}"
            )

    def jitter_weights(self) -> FloatArray:
        """Relative jitter per joint (15,): the hands 1, the feet ``foot_jitter``."""
        w = _JITTER_WEIGHT.copy()
        w[[11, 14]] = self.foot_jitter
        return w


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
    previous: FloatArray | None = None  # the last noise-free frame (joint speeds)
    glitch: FloatArray = field(default_factory=lambda: np.zeros((N_JOINTS, 3)))
    glitch_left: FloatArray = field(default_factory=lambda: np.zeros(N_JOINTS))  # frames


@dataclass(frozen=True)
class SensorProfile:
    """How a kind of sensor's noise varies over people, rooms and sessions: a range
    (lo, hi) for each :class:`SensorNoise` parameter, drawn uniformly by :meth:`draw`."""

    jitter_m: tuple[float, float] = (0.002, 0.012)
    drift_m: tuple[float, float] = (0.004, 0.02)
    dropout: tuple[float, float] = (0.0, 0.02)
    speed_jitter: tuple[float, float] = (0.0, 0.0)
    tail_df: float = math.inf
    foot_jitter: float = 0.5
    glitch_rate: tuple[float, float] = (0.0, 0.0)
    glitch_m: float = 0.0
    contact_jitter_m: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self) -> None:
        for name in (
            "jitter_m", "drift_m", "dropout", "speed_jitter", "glitch_rate", "contact_jitter_m"
        ):
            lo, hi = getattr(self, name)
            if not (math.isfinite(lo) and math.isfinite(hi) and 0.0 <= lo <= hi):
                raise ValueError(f"{name} must be a range (lo, hi) with 0 <= lo <= hi")
        for end in (0, 1):  # both ends of every range must make a valid SensorNoise
            SensorNoise(
                jitter_m=self.jitter_m[end],
                drift_m=self.drift_m[end],
                dropout=self.dropout[end],
                speed_jitter=self.speed_jitter[end],
                tail_df=self.tail_df,
                foot_jitter=self.foot_jitter,
                glitch_rate=self.glitch_rate[end],
                glitch_m=self.glitch_m,
                contact_jitter_m=self.contact_jitter_m[end],
            )

    def draw(self, rng: np.random.Generator) -> SensorNoise:
        """One sensor's noise (a session's), its parameters uniform in the ranges."""
        return SensorNoise(
            jitter_m=float(rng.uniform(*self.jitter_m)),
            drift_m=float(rng.uniform(*self.drift_m)),
            dropout=float(rng.uniform(*self.dropout)),
            speed_jitter=float(rng.uniform(*self.speed_jitter)),
            tail_df=self.tail_df,
            foot_jitter=self.foot_jitter,
            glitch_rate=float(rng.uniform(*self.glitch_rate)),
            glitch_m=self.glitch_m,
            contact_jitter_m=float(rng.uniform(*self.contact_jitter_m)),
        )


#: The noise the classifier's training data had before it was compared with real
#: recordings (hand jitter independent of speed, feet half as noisy as hands).
LEGACY_PROFILE: Final[SensorProfile] = SensorProfile()
#: A Kinect v1 skeleton fit, measured on the shared Kinder-Gator recordings (children
#: and adults; the residual of the hands, elbows, feet, head and shoulders about a
#: 0.1 s smoothing, by speed, and its tails while still; ``docs/results-synthetic.md``):
#: jitter that grows with a limb's speed, feet as noisy as hands, occasional glitches.
KINECT_V1: Final[SensorProfile] = SensorProfile(
    jitter_m=(0.002, 0.008),
    speed_jitter=(0.01, 0.05),
    foot_jitter=1.0,
    glitch_rate=(0.2, 0.8),
    glitch_m=0.03,
    contact_jitter_m=(0.008, 0.02),
)
