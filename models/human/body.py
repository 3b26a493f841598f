"""The body: segment lengths from stature, and where the sensor sees it from."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Final

import numpy as np

from models.body import FloatArray
from models.human.vocabulary import _DEG, Handedness

# Segment ratios relative to the head-to-foot joint distance h (Kinect joints), for a
# young child (index 0, ~1.1 m) and an adult (index 1, ~1.7 m). Medians of the shared
# Kinder-Gator recordings (8 children, 8 adults).
_RATIOS: Final[dict[str, tuple[float, float]]] = {
    "head_neck": (0.138, 0.117),
    "shoulder_width": (0.234, 0.217),
    "shoulder_drop": (0.070, 0.065),
    "upper_arm": (0.181, 0.166),
    "forearm": (0.195, 0.202),
    "trunk": (0.337, 0.313),  # hip centre to neck
    "hip_width": (0.105, 0.097),
    "thigh": (0.280, 0.310),
    "shin": (0.265, 0.270),
}


def body_hip_width(height_m: float) -> float:
    """Average distance between the hip joints of a person of stature ``height_m``."""
    a = min(max((height_m - 1.15) / 0.5, 0.0), 1.0)
    c, ad = _RATIOS["hip_width"]
    return ((1.0 - a) * c + a * ad) * (0.882 + 0.018 * a) * height_m


@dataclass(frozen=True)
class Body:
    """A standing person and where the sensor sees them from.

    Lengths in metres. ``height_m`` is the stature; the other lengths are distances
    between skeleton joints (``trunk``: hip centre to neck; ``forearm``: elbow to the
    hand joint). ``torso_fraction`` places the torso joint between the hip centre (0)
    and the neck (1), ``torso_depth`` that far behind the hip–neck line (the Kinect SDK
    puts it on the spine: 0.3 and about 0.1 shoulder widths back). The feet are
    ``stance_width`` apart (centre to centre), ``foot_back`` behind the hips (as the
    Kinect sees people stand), the right one ``foot_stagger`` ahead of the left;
    ``shrug`` is how far a shoulder joint rises when its arm goes overhead, and
    ``knee_back`` how far behind the hip–foot line the knee joint is reported (a bias
    of the Kinect's skeleton fit seen in the Kinder-Gator recordings); ``stretch`` how
    far the torso joint is pulled up when both arms are overhead (the same).

    Placement: the point on the floor between the feet is ``distance_m`` in front of
    the sensor and ``lateral_m`` to the sensor's left (+x); the sensor is
    ``sensor_height_m`` above the floor, pitched up by ``sensor_tilt_rad``;
    ``facing_rad`` turns the person about the vertical (right-hand rule about +y;
    0 = facing the sensor).
    """

    height_m: float
    head_neck: float
    shoulder_width: float
    shoulder_drop: float
    upper_arm: float
    forearm: float
    trunk: float
    hip_width: float
    thigh: float
    shin: float
    foot_height: float
    torso_fraction: float = 0.3
    torso_depth: float = 0.025
    stance_width: float = 0.13
    foot_back: float = 0.1
    foot_stagger: float = 0.0
    shrug: float = 0.035
    knee_back: float = 0.05
    stretch: float = 0.04
    distance_m: float = 2.2
    lateral_m: float = 0.0
    facing_rad: float = 0.0
    sensor_height_m: float = 0.9
    sensor_tilt_rad: float = 0.0

    def __post_init__(self) -> None:
        for name in (
            "height_m",
            "head_neck",
            "shoulder_width",
            "upper_arm",
            "forearm",
            "trunk",
            "hip_width",
            "thigh",
            "shin",
        ):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a positive length in metres, got {value}")
        if not 0.0 <= self.torso_fraction <= 1.0:
            raise ValueError(f"torso_fraction must be in [0, 1], got {self.torso_fraction}")
        if not 0.3 <= self.distance_m <= 10.0:
            raise ValueError(f"distance_m must be in [0.3, 10] m, got {self.distance_m}")

    @classmethod
    def from_height(
        cls,
        height_m: float,
        rng: np.random.Generator | int | None = None,
        *,
        distance_m: float = 2.2,
        lateral_m: float = 0.0,
        facing_rad: float = 0.0,
        sensor_height_m: float = 0.9,
        sensor_tilt_rad: float = 0.0,
        torso_fraction: float = 0.3,
        torso_depth: float | None = None,
        stance_width: float | None = None,
    ) -> Body:
        """A body of stature ``height_m`` (0.9–2.1 m) with anthropometric proportions.

        ``torso_depth`` defaults to 0.11 shoulder widths (as the Kinect SDK's spine),
        ``stance_width`` to 1.2 hip widths.

        Proportions move from a young child's (≤ 1.15 m) to an adult's (≥ 1.65 m).
        With ``rng``, each segment varies by a few percent as between real people of
        the same height; without it the body is the deterministic average.
        """
        if not (math.isfinite(height_m) and 0.9 <= height_m <= 2.1):
            raise ValueError(f"height_m must be in [0.9, 2.1] m, got {height_m}")
        a = min(max((height_m - 1.15) / 0.5, 0.0), 1.0)
        r = {k: (1.0 - a) * c + a * ad for k, (c, ad) in _RATIOS.items()}
        if rng is not None:
            g = np.random.default_rng(rng)
            for name in r:
                sd = 0.05 if name in ("shoulder_width", "hip_width") else 0.03
                r[name] *= float(
                    np.clip(1.0 + sd * g.standard_normal(), 1 - 2.5 * sd, 1 + 2.5 * sd)
                )
        # head joint (centre of the head) ≈ H − ½ head height; foot joint ≈ 0.035 H
        h = (0.882 + 0.018 * a) * height_m
        vertical = r["shin"] + r["thigh"] + r["trunk"] + r["head_neck"]
        k = h / vertical  # the vertical chain spans exactly h
        return cls(
            height_m=height_m,
            head_neck=r["head_neck"] * k,
            shoulder_width=r["shoulder_width"] * h,
            shoulder_drop=r["shoulder_drop"] * h,
            upper_arm=r["upper_arm"] * h,
            forearm=r["forearm"] * h,
            trunk=r["trunk"] * k,
            hip_width=r["hip_width"] * h,
            thigh=r["thigh"] * k,
            shin=r["shin"] * k,
            foot_height=0.035 * height_m,
            torso_fraction=torso_fraction,
            torso_depth=(0.11 * r["shoulder_width"] * h) if torso_depth is None else torso_depth,
            stance_width=(1.2 * r["hip_width"] * h) if stance_width is None else stance_width,
            foot_back=0.07 * height_m,
            knee_back=0.035 * height_m,
            stretch=0.045 * height_m,
            shrug=0.045 * height_m,
            distance_m=distance_m,
            lateral_m=lateral_m,
            facing_rad=facing_rad,
            sensor_height_m=sensor_height_m,
            sensor_tilt_rad=sensor_tilt_rad,
        )

    @classmethod
    def random(
        cls,
        rng: np.random.Generator | int,
        height_range: tuple[float, float] = (1.05, 1.85),
        *,
        placement: bool = True,
    ) -> Body:
        """A random person (height uniform in ``height_range``) for training data.

        With ``placement``, also a random place and view: 1.8–3.5 m from the sensor,
        ±0.4 m to the side, turned ±20°, sensor 0.6–1.2 m high pitched −8…+12°, and a
        torso joint anywhere between the Kinect SDK's (low, on the back) and the
        OpenNI/NITE convention (mid-trunk).
        """
        g = np.random.default_rng(rng)
        lo, hi = height_range
        if not 0.9 <= lo <= hi <= 2.1:
            raise ValueError(
                f"height_range must satisfy 0.9 <= lo <= hi <= 2.1, got {height_range}"
            )
        h = float(g.uniform(lo, hi))
        if not placement:
            return cls.from_height(h, g)
        body = cls.from_height(
            h,
            g,
            distance_m=float(g.uniform(1.8, 3.5)),
            lateral_m=float(g.uniform(-0.4, 0.4)),
            facing_rad=float(g.uniform(-20, 20)) * _DEG,
            sensor_height_m=float(g.uniform(0.6, 1.2)),
            sensor_tilt_rad=float(g.uniform(-8, 12)) * _DEG,
            torso_fraction=float(g.uniform(0.26, 0.42)),
            torso_depth=float(g.uniform(0.0, 0.035)) * h,
            stance_width=float(g.uniform(0.7, 2.6)) * body_hip_width(h),
        )
        return replace(
            body,
            foot_back=float(g.uniform(0.02, 0.11)) * h,
            knee_back=float(g.uniform(0.0, 0.06)) * h,
            stretch=float(g.uniform(0.02, 0.07)) * h,
            foot_stagger=float(g.uniform(-0.08, 0.08)) * h,
            shrug=float(g.uniform(0.025, 0.06)) * h,
        )

    @property
    def arm_length(self) -> float:
        """Shoulder to hand joint with the elbow straight (m)."""
        return self.upper_arm + self.forearm

    @property
    def hip_y(self) -> float:
        """Height of the hip joints above the floor (m)."""
        return self.foot_height + self.shin + self.thigh

    def shoulder_offset(self, side: Handedness) -> FloatArray:
        """The shoulder joint relative to the hip centre, in the trunk frame
        (right, up, back), before any lean."""
        s = 1.0 if side == "right" else -1.0
        return np.array([s * self.shoulder_width / 2, self.trunk - self.shoulder_drop, 0.0])
