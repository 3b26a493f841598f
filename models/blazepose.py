"""BlazePose landmarks ↔ the contract's 15 joints in the Kinect skeleton frame (pure).

MediaPipe's BlazePose gives, per image, 33 landmarks (:data:`LANDMARKS`) twice: *image*
landmarks (x, y normalised to the image width and height, x to the right, y down) and
*world* landmarks (metres, origin at the midpoint of the hips, x to the right of the
image, y down, z away from the camera), each with a *visibility* (0–1: in the image and
not hidden). This module maps them to the wire contract's skeleton (ARCHITECTURE.md §3:
sensor frame, right-handed, y up, z from the sensor toward the user, x to the sensor's
left = the user's right when they face it) and back.

Which is left and which is right
--------------------------------
BlazePose names the sides as for a person *facing the camera in a true (not mirrored)
image*: its ``left_*`` landmarks are the ones on the right half of the image (checked on
the photographs of the tests, flipped and not). A webcam read through OpenCV gives true
images, so there the names are the user's own sides. A *mirrored* image (a "selfie"
view: a front camera, a video flipped for display) shows the user's left hand on the
left of the image, where BlazePose calls it ``right_*``: with ``mirrored=True``,
:func:`unmirror` swaps every left/right landmark pair and flips x (world and image), so
that the user's own left arm is ``left_*`` again.

Contract joints from landmarks (:data:`JOINT_LANDMARKS`)
---------------------------------------------------------
Every joint is the mean of its landmarks; it is *absent* (NaN, left out of the frame)
when any of them has a visibility below ``min_visibility`` or lies outside the image —
never guessed.

=================  ==========================================================================
joint              from
=================  ==========================================================================
head               the midpoint of the ears (the centre of the head, like the Kinect's head)
neck               the midpoint of the shoulders, raised along the spine by ``NECK_RAISE``
                   shoulder widths (the Kinect puts its neck ~0.3 shoulder widths above the
                   line of its shoulder joints: Kinder-Gator medians, ``models.human``)
torso              ``TORSO_FRACTION`` of the way from the hips' midpoint to the neck (the
                   Kinect SDK's spine joint, as the synthetic users)
shoulders, elbows  the landmarks of the same name
hands              the mean of wrist, index and pinky knuckles (the palm, like the Kinect's)
hips               the hip landmarks pulled toward their midpoint by ``HIP_NARROWING``:
                   BlazePose's hips are ~0.7 shoulder widths apart, the Kinect's ~0.45
knees              the landmarks of the same name
feet               the midpoint of ankle and foot index (toe)
=================  ==========================================================================

Where the body is: world landmarks say nothing about the distance to the camera. It is
estimated from the image scale (a pinhole camera of horizontal field of view
``hfov_deg``: distance = focal length × world length / image length of the shoulders and
the two sides of the trunk) or set (``distance_m``); the hips' midpoint is then placed on
the ray through its image position (:func:`hip_position`).

The other way, :func:`synthesize` turns a 15-joint frame (e.g. from
:mod:`models.human`) into BlazePose-like landmarks seen by a virtual camera — with the
visibility a real tracker would give (out of the image, a hand hidden behind the trunk)
— so that the mapping and the whole camera path can be tested without the model.
:data:`BLAZEPOSE_NOISE` is the synthetic sensor's noise profile for a webcam tracker.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Final

import numpy as np

from models.body import INDEX, JOINTS, N_JOINTS, FloatArray
from models.human import SensorNoise

# --------------------------------------------------------------------------- vocabulary

#: BlazePose's 33 landmarks, in its index order (MediaPipe ``PoseLandmark``).
LANDMARKS: Final[tuple[str, ...]] = (
    "nose",
    "left_eye_inner",
    "left_eye",
    "left_eye_outer",
    "right_eye_inner",
    "right_eye",
    "right_eye_outer",
    "left_ear",
    "right_ear",
    "mouth_left",
    "mouth_right",
    "left_shoulder",
    "right_shoulder",
    "left_elbow",
    "right_elbow",
    "left_wrist",
    "right_wrist",
    "left_pinky",
    "right_pinky",
    "left_index",
    "right_index",
    "left_thumb",
    "right_thumb",
    "left_hip",
    "right_hip",
    "left_knee",
    "right_knee",
    "left_ankle",
    "right_ankle",
    "left_heel",
    "right_heel",
    "left_foot_index",
    "right_foot_index",
)
N_LANDMARKS: Final[int] = len(LANDMARKS)
LM: Final[Mapping[str, int]] = {n: i for i, n in enumerate(LANDMARKS)}


def _swap_side(name: str) -> str:
    for a, b in (("left", "right"), ("right", "left")):
        if name.startswith(a + "_"):
            return b + name[len(a) :]
        if name.endswith("_" + a):
            return name[: -len(a)] + b
    return name


#: For each landmark index, the index of its left/right counterpart (itself for the nose).
MIRROR_LANDMARKS: Final[tuple[int, ...]] = tuple(LM[_swap_side(n)] for n in LANDMARKS)

#: The landmarks each contract joint is the mean of (see the module docstring).
JOINT_LANDMARKS: Final[Mapping[str, tuple[str, ...]]] = {
    "head": ("left_ear", "right_ear"),
    "neck": ("left_shoulder", "right_shoulder"),
    "torso": ("left_shoulder", "right_shoulder", "left_hip", "right_hip"),
    "left_shoulder": ("left_shoulder",),
    "left_elbow": ("left_elbow",),
    "left_hand": ("left_wrist", "left_index", "left_pinky"),
    "right_shoulder": ("right_shoulder",),
    "right_elbow": ("right_elbow",),
    "right_hand": ("right_wrist", "right_index", "right_pinky"),
    "left_hip": ("left_hip", "right_hip"),
    "left_knee": ("left_knee",),
    "left_foot": ("left_ankle", "left_foot_index"),
    "right_hip": ("left_hip", "right_hip"),
    "right_knee": ("right_knee",),
    "right_foot": ("right_ankle", "right_foot_index"),
}
_JOINT_IDX: Final[tuple[tuple[int, ...], ...]] = tuple(
    tuple(LM[n] for n in JOINT_LANDMARKS[j]) for j in JOINTS
)

#: The neck lies this many shoulder widths above the midpoint of the shoulders.
NECK_RAISE: Final[float] = 0.3
#: The torso joint: this fraction of the way from the hips' midpoint to the neck.
TORSO_FRACTION: Final[float] = 0.3
#: Kinect hip joints = hips' midpoint + this × (BlazePose hip − midpoint).
HIP_NARROWING: Final[float] = 0.65
#: Visibility below which a landmark is treated as not seen.
MIN_VISIBILITY: Final[float] = 0.5

#: The synthetic sensor's noise for a webcam tracker (BlazePose full model): a hand's
#: jitter 12 mm, as measured on still photographs with camera noise (the model tracking
#: and smoothing, tests/test_camera_model.py: hands 10–15 mm, elbows ~9 mm, shoulders
#: 2–6 mm); the slow fit error as a Kinect's and 2 % of joint-frames dropped in short
#: bursts (assumed, not measured: no recording of a moving person with ground truth).
BLAZEPOSE_NOISE: Final[SensorNoise] = SensorNoise(jitter_m=0.012, drift_m=0.012, dropout=0.02)
#: Extra noise of BlazePose's world z (depth from one image), per landmark (m): measured
#: as above, 4–9 mm on seen joints.
BLAZEPOSE_DEPTH_NOISE_M: Final[float] = 0.01

#: Sensor frame (x left, y up, z toward the user) = this × MediaPipe's camera-aligned
#: frame (x right, y down, z away from the camera): a half turn about z.
_FLIP: Final[FloatArray] = np.array([-1.0, -1.0, 1.0])


# --------------------------------------------------------------------------- landmarks


@dataclass(frozen=True)
class Landmarks:
    """One BlazePose result: ``world`` (33, 3) metres (hip-centred, x right, y down,
    z away from the camera), ``image`` (33, 2) normalised image coordinates (x right,
    y down; inside the image in [0, 1]), ``visibility`` (33,) in [0, 1], and the size of
    the image in pixels (``width``, ``height``)."""

    world: FloatArray
    image: FloatArray
    visibility: FloatArray
    width: int
    height: int

    def __post_init__(self) -> None:
        for name, shape in (
            ("world", (N_LANDMARKS, 3)),
            ("image", (N_LANDMARKS, 2)),
            ("visibility", (N_LANDMARKS,)),
        ):
            arr = np.asarray(getattr(self, name), dtype=np.float64)
            if arr.shape != shape:
                raise ValueError(f"{name} must have shape {shape}, got {arr.shape}")
            object.__setattr__(self, name, arr)
        if self.width < 1 or self.height < 1:
            raise ValueError(f"width and height must be >= 1 pixel, got {self.width}x{self.height}")

    @classmethod
    def from_dict(cls, data: Mapping[str, object]) -> Landmarks:
        """From the JSON form of :meth:`to_dict` (the test fixtures)."""
        return cls(
            world=np.asarray(data["world"], dtype=np.float64),
            image=np.asarray(data["image"], dtype=np.float64),
            visibility=np.asarray(data["visibility"], dtype=np.float64),
            width=int(data["width"]),  # type: ignore[call-overload]
            height=int(data["height"]),  # type: ignore[call-overload]
        )

    def to_dict(self) -> dict[str, object]:
        """A JSON-ready dict (lists of floats rounded to 0.1 mm / 1e-4)."""
        return {
            "width": self.width,
            "height": self.height,
            "world": np.round(self.world, 4).tolist(),
            "image": np.round(self.image, 4).tolist(),
            "visibility": np.round(self.visibility, 4).tolist(),
        }

    def seen(self, min_visibility: float = MIN_VISIBILITY) -> np.ndarray:
        """(33,) bool: visible enough and inside the image."""
        inside = np.all((self.image >= 0.0) & (self.image <= 1.0), axis=1)
        return np.asarray((self.visibility >= min_visibility) & inside)


def unmirror(lm: Landmarks) -> Landmarks:
    """The landmarks of a mirrored image as those of the true view: every left/right
    pair swapped, x negated (world) and flipped (image, x → 1 − x)."""
    idx = list(MIRROR_LANDMARKS)
    world = lm.world[idx].copy()
    world[:, 0] *= -1.0
    image = lm.image[idx].copy()
    image[:, 0] = 1.0 - image[:, 0]
    return Landmarks(world, image, lm.visibility[idx].copy(), lm.width, lm.height)


def focal_px(width: int, hfov_deg: float) -> float:
    """Focal length in pixels of a pinhole camera ``width`` pixels wide with a
    horizontal field of view of ``hfov_deg`` degrees."""
    if not 10.0 <= hfov_deg <= 170.0:
        raise ValueError(f"hfov_deg must be in [10, 170] degrees, got {hfov_deg}")
    return 0.5 * width / math.tan(math.radians(hfov_deg) / 2.0)


#: Segments whose world/image length ratio gives the distance: shoulders, trunk sides.
_SCALE_SEGMENTS: Final[tuple[tuple[int, int], ...]] = (
    (LM["left_shoulder"], LM["right_shoulder"]),
    (LM["left_shoulder"], LM["left_hip"]),
    (LM["right_shoulder"], LM["right_hip"]),
)


def estimate_distance(
    lm: Landmarks, *, hfov_deg: float = 60.0, min_visibility: float = MIN_VISIBILITY
) -> float:
    """Distance (m) from the camera to the trunk, from the image scale: focal length ×
    Σ world lengths / Σ image lengths (pixels) of the visible shoulder and trunk-side
    segments (their world lengths projected on the image plane). NaN when none of them
    is seen."""
    seen = lm.seen(min_visibility)
    px = lm.image * np.array([lm.width, lm.height])
    world_len = img_len = 0.0
    for a, b in _SCALE_SEGMENTS:
        if seen[a] and seen[b]:
            world_len += float(np.linalg.norm(lm.world[a, :2] - lm.world[b, :2]))
            img_len += float(np.linalg.norm(px[a] - px[b]))
    if img_len < 2.0 or world_len <= 0.0:
        return math.nan
    return focal_px(lm.width, hfov_deg) * world_len / img_len


def hip_position(lm: Landmarks, distance_m: float, *, hfov_deg: float = 60.0) -> FloatArray:
    """(3,) where the hips' midpoint is in the sensor frame: on the camera ray through
    its image position, ``distance_m`` deep."""
    f = focal_px(lm.width, hfov_deg)
    u, v = (0.5 * (lm.image[LM["left_hip"]] + lm.image[LM["right_hip"]])) * np.array(
        [lm.width, lm.height]
    )
    xc = (u - 0.5 * lm.width) * distance_m / f
    yc = (v - 0.5 * lm.height) * distance_m / f
    return np.array([-xc, -yc, distance_m])


def to_joints(
    lm: Landmarks,
    *,
    hips_at: FloatArray | None = None,
    min_visibility: float = MIN_VISIBILITY,
) -> tuple[FloatArray, FloatArray]:
    """The 15 contract joints of one BlazePose result (already :func:`unmirror`-ed if
    the image was mirrored).

    Returns ``(frame (15, 3), confidence (15,))``: the frame in the sensor frame of
    ARCHITECTURE.md §3 (metres), NaN for an absent joint; its hips' midpoint at
    ``hips_at`` (3,) (default: the origin). ``confidence`` is the lowest visibility of
    each joint's landmarks (0 where absent).
    """
    if not 0.0 <= min_visibility <= 1.0:
        raise ValueError(f"min_visibility must be in [0, 1], got {min_visibility}")
    pts = lm.world * _FLIP  # sensor axes, hip-centred
    frame, conf = _combine(pts, lm.visibility, lm.seen(min_visibility))
    if hips_at is not None:
        frame = frame + np.asarray(hips_at, dtype=np.float64)
    return frame, conf


def image_joints(lm: Landmarks, *, min_visibility: float = MIN_VISIBILITY) -> FloatArray:
    """(15, 2) where the contract joints are in the image (pixels, x right, y down),
    by the rules of :func:`to_joints` applied to the image landmarks; NaN where absent."""
    px = lm.image * np.array([lm.width, lm.height])
    frame, _ = _combine(px, lm.visibility, lm.seen(min_visibility))
    return frame


def _combine(
    pts: FloatArray, visibility: FloatArray, seen: np.ndarray
) -> tuple[FloatArray, FloatArray]:
    """The joints (15, d) and their confidence (15,) from landmark points (33, d)."""
    dim = pts.shape[1]
    frame = np.full((N_JOINTS, dim), np.nan)
    conf = np.zeros(N_JOINTS)
    ls, rs, lh, rh = (LM[n] for n in ("left_shoulder", "right_shoulder", "left_hip", "right_hip"))
    mid_sh = 0.5 * (pts[ls] + pts[rs])
    mid_hip = 0.5 * (pts[lh] + pts[rh])
    spine = mid_sh - mid_hip
    spine_len = float(np.linalg.norm(spine))
    default_up = np.zeros(dim)
    default_up[1] = 1.0 if dim == 3 else -1.0  # sensor y is up; image y is down
    up = spine / spine_len if spine_len > 1e-6 else default_up
    neck = mid_sh + NECK_RAISE * float(np.linalg.norm(pts[ls] - pts[rs])) * up
    for j, idx in enumerate(_JOINT_IDX):
        if not all(seen[i] for i in idx):
            continue
        name = JOINTS[j]
        if name == "neck":
            p = neck
        elif name == "torso":
            p = mid_hip + TORSO_FRACTION * (neck - mid_hip)
        elif name in ("left_hip", "right_hip"):
            own = pts[lh] if name == "left_hip" else pts[rh]
            p = mid_hip + HIP_NARROWING * (own - mid_hip)
        else:
            p = pts[list(idx)].mean(axis=0)
        frame[j] = p
        conf[j] = float(visibility[list(idx)].min())
    return frame, conf


def missing_joints(frame: FloatArray) -> list[str]:
    """Names of the joints absent (NaN) from ``frame`` (15, 3)."""
    return [JOINTS[j] for j in range(N_JOINTS) if not np.isfinite(frame[j]).all()]


def framing_advice(frame: FloatArray) -> str:
    """What a therapist should change so that the whole body is seen, in words
    ("fully in view" when every joint is there)."""
    missing = set(missing_joints(frame))
    if not missing:
        return "fully in view"
    if len(missing) == N_JOINTS:
        return "nobody in view"
    low = {"left_knee", "right_knee", "left_foot", "right_foot"}
    parts = []
    if "head" in missing or "neck" in missing:
        parts.append("head not seen: step back or raise the camera")
    if missing & low:
        parts.append("legs/feet not seen: step back or lower the camera")
    sides = [s for s in ("left", "right") if any(m.startswith(s) and m not in low for m in missing)]
    if len(sides) == 1:
        parts.append(f"{sides[0]} arm not seen: move toward the centre or uncover it")
    elif sides:
        parts.append("arms not seen: step back")
    return "; ".join(parts) or f"missing {sorted(missing)}"


# --------------------------------------------------------------------------- placement


@dataclass
class Placement:
    """Where the body is, frame after frame: the distance from the image scale (or
    fixed ``distance_m``), smoothed with time constant ``tau_s`` (the image scale of a
    single frame jitters by a few percent), and the hips' position on their camera ray.
    ``fallback_m`` is used until a first distance could be estimated."""

    hfov_deg: float = 60.0
    distance_m: float | None = None
    tau_s: float = 0.5
    fallback_m: float = 2.5
    min_visibility: float = MIN_VISIBILITY
    _d: float | None = field(default=None, init=False)
    _t: float | None = field(default=None, init=False)

    def reset(self) -> None:
        self._d = self._t = None

    def update(self, lm: Landmarks, t: float) -> FloatArray:
        """(3,) the hips' midpoint in the sensor frame for the landmarks of time ``t``."""
        if self.distance_m is not None:
            d = self.distance_m
        else:
            est = estimate_distance(lm, hfov_deg=self.hfov_deg, min_visibility=self.min_visibility)
            if math.isfinite(est):
                est = min(max(est, 0.3), 10.0)
                if self._d is None or self._t is None:
                    self._d = est
                else:
                    a = 1.0 - math.exp(-max(t - self._t, 0.0) / max(self.tau_s, 1e-6))
                    self._d += a * (est - self._d)
                self._t = t
            d = self._d if self._d is not None else self.fallback_m
        return hip_position(lm, d, hfov_deg=self.hfov_deg)


# --------------------------------------------------------------------------- synthesis


@dataclass(frozen=True)
class VirtualCamera:
    """A pinhole camera at the sensor's origin looking along +z (the contract's sensor
    frame): ``width`` × ``height`` pixels, horizontal field of view ``hfov_deg``."""

    width: int = 640
    height: int = 480
    hfov_deg: float = 60.0

    def project(self, pts: FloatArray) -> FloatArray:
        """Sensor-frame points (N, 3) → normalised image coordinates (N, 2)."""
        f = focal_px(self.width, self.hfov_deg)
        xc, yc, zc = -pts[:, 0], -pts[:, 1], np.maximum(pts[:, 2], 1e-3)
        u = 0.5 * self.width + f * xc / zc
        v = 0.5 * self.height + f * yc / zc
        return np.stack([u / self.width, v / self.height], axis=1)


def _unit(v: FloatArray, fallback: FloatArray) -> FloatArray:
    n = float(np.linalg.norm(v))
    return v / n if n > 1e-9 and math.isfinite(n) else fallback


def _source_joints(name: str) -> tuple[str, ...]:
    """The contract joints a synthetic landmark is built from."""
    side = "left" if "left" in name else "right"
    part = name.replace("left_", "").replace("right_", "")
    if name == "nose" or part.startswith(("eye", "ear", "mouth")):
        return ("head",)
    if part in ("wrist", "index", "pinky", "thumb"):
        return (f"{side}_hand",)
    if part in ("ankle", "heel", "foot_index"):
        return (f"{side}_foot",)
    if part == "hip":
        return ("left_hip", "right_hip")
    return (f"{side}_{part}",)


_SOURCE_JOINTS: Final[Mapping[str, tuple[str, ...]]] = {n: _source_joints(n) for n in LANDMARKS}


def synthesize(
    frame: FloatArray,
    camera: VirtualCamera | None = None,
    *,
    rng: np.random.Generator | int | None = None,
    depth_noise_m: float = 0.0,
    occlusion: bool = True,
) -> Landmarks:
    """BlazePose-like landmarks of a contract frame (15, 3) in the sensor frame.

    The inverse of :func:`to_joints` for the joints it uses, plus the landmarks a body
    has around them (eyes, ears, mouth from the head and the facing direction; wrist and
    knuckles from the hand and forearm; heel and toe from the foot), seen by ``camera``
    (default: 640×480, 60°). Visibility is 0 for a landmark of an absent joint or
    outside the image, 0.2 for a hand behind the trunk as the camera sees it
    (``occlusion``), else 0.95. ``depth_noise_m`` adds independent noise to world z
    (monocular depth is BlazePose's weakest coordinate).
    """
    f = np.asarray(frame, dtype=np.float64)
    if f.shape != (N_JOINTS, 3):
        raise ValueError(f"frame must have shape (15, 3), got {f.shape}")
    cam = camera or VirtualCamera()
    g = np.random.default_rng(rng)
    J = {n: f[INDEX[n]] for n in JOINTS}
    ok = {n: bool(np.isfinite(J[n]).all()) for n in JOINTS}
    hips_ok = ok["left_hip"] and ok["right_hip"]
    if hips_ok:
        mid_hip = 0.5 * (J["left_hip"] + J["right_hip"])
    else:  # BlazePose still centres its world landmarks on (its guess of) the hips
        known = [J[n] for n in ("left_hip", "right_hip", "torso", "neck") if ok[n]]
        mid_hip = known[0] if known else np.nanmean(np.where(np.isfinite(f), f, np.nan), axis=0)
    sh_ok = ok["left_shoulder"] and ok["right_shoulder"]
    # toward the user's right (sensor +x when they face it)
    right = np.array([1.0, 0.0, 0.0])
    if sh_ok:
        right = _unit(J["right_shoulder"] - J["left_shoulder"], right)
    up = (
        _unit(J["neck"] - mid_hip, np.array([0.0, 1.0, 0.0]))
        if hips_ok and ok["neck"]
        else np.array([0.0, 1.0, 0.0])
    )
    fwd = _unit(np.cross(up, right), np.array([0.0, 0.0, -1.0]))  # where the user faces
    sw = float(np.linalg.norm(J["right_shoulder"] - J["left_shoulder"])) if sh_ok else 0.33
    k = sw / 0.33  # body scale relative to an adult's BlazePose shoulder width
    L = np.full((N_LANDMARKS, 3), np.nan)

    def put(name: str, p: FloatArray) -> None:
        L[LM[name]] = p

    head = J["head"]
    put("nose", head + k * (0.09 * fwd - 0.02 * up))
    for side, s in (("left", -1.0), ("right", 1.0)):
        put(f"{side}_ear", head + s * k * 0.075 * right)
        put(f"{side}_eye_inner", head + k * (0.07 * fwd + 0.03 * up + s * 0.015 * right))
        put(f"{side}_eye", head + k * (0.07 * fwd + 0.03 * up + s * 0.03 * right))
        put(f"{side}_eye_outer", head + k * (0.065 * fwd + 0.03 * up + s * 0.045 * right))
        put(f"mouth_{side}", head + k * (0.08 * fwd - 0.06 * up + s * 0.025 * right))
        put(f"{side}_shoulder", J[f"{side}_shoulder"])
        put(f"{side}_elbow", J[f"{side}_elbow"])
        hand, elbow = J[f"{side}_hand"], J[f"{side}_elbow"]
        u = _unit(hand - elbow, -up)
        across = _unit(np.cross(u, fwd), right)
        wrist = hand - k * 0.05 * u
        put(f"{side}_wrist", wrist)
        put(f"{side}_index", hand + k * (0.025 * u + s * 0.02 * across))
        put(f"{side}_pinky", hand + k * (0.025 * u - s * 0.02 * across))
        put(f"{side}_thumb", wrist + k * (0.03 * u + s * 0.03 * across))
        own_hip = J[f"{side}_hip"]
        put(f"{side}_hip", mid_hip + (own_hip - mid_hip) / HIP_NARROWING)
        put(f"{side}_knee", J[f"{side}_knee"])
        foot = J[f"{side}_foot"]
        put(f"{side}_ankle", foot + k * (0.03 * up - 0.05 * fwd))
        put(f"{side}_heel", foot + k * (0.0 * up - 0.09 * fwd))
        put(f"{side}_foot_index", foot + k * (-0.03 * up + 0.05 * fwd))
    # a landmark built from an absent joint is absent
    vis = np.full(N_LANDMARKS, 0.95)
    for i, name in enumerate(LANDMARKS):
        joints = _SOURCE_JOINTS[name]
        if not all(ok[j] for j in joints) or not np.isfinite(L[i]).all():
            vis[i] = 0.0
    image = cam.project(np.nan_to_num(L, nan=0.0))
    inside = np.all((image >= 0.0) & (image <= 1.0), axis=1) & (np.nan_to_num(L[:, 2]) > 0.05)
    vis[~inside] = 0.0
    if occlusion and sh_ok and hips_ok:
        _occlude_hands(L, image, vis)
    world = np.nan_to_num(L - mid_hip, nan=0.0) * _FLIP
    if depth_noise_m > 0:
        world[:, 2] += depth_noise_m * g.standard_normal(N_LANDMARKS)
    return Landmarks(world, image, vis, cam.width, cam.height)


def _occlude_hands(L: FloatArray, image: FloatArray, vis: FloatArray) -> None:
    """A hand (wrist, knuckles, thumb) behind the trunk as the camera sees it: inside
    the image quadrilateral of shoulders and hips and farther than the trunk."""
    quad = image[[LM["left_shoulder"], LM["right_shoulder"], LM["right_hip"], LM["left_hip"]]]
    trunk_z = float(np.nanmean(L[[LM["left_shoulder"], LM["right_shoulder"], LM["left_hip"],
                                  LM["right_hip"]], 2]))  # fmt: skip
    for side in ("left", "right"):
        idx = [LM[f"{side}_{p}"] for p in ("wrist", "index", "pinky", "thumb")]
        for i in idx:
            if vis[i] > 0 and L[i, 2] > trunk_z + 0.05 and _inside(image[i], quad):
                vis[i] = 0.2


def _inside(p: FloatArray, quad: FloatArray) -> bool:
    """Point ``p`` (2,) inside the convex quadrilateral ``quad`` (4, 2) (either winding)."""
    signs = []
    for a, b in zip(quad, np.roll(quad, -1, axis=0), strict=True):
        cross = (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0])
        signs.append(cross)
    s = np.array(signs)
    return bool(np.all(s >= 0) or np.all(s <= 0))


# --------------------------------------------------------------------------- tracking


@dataclass(frozen=True)
class TrackedFrame:
    """One frame of :class:`Tracker`: ``user`` id (≥ 1), ``frame`` (15, 3) in the sensor
    frame (NaN = absent joint), ``confidence`` (15,), and the landmarks it came from."""

    user: int
    frame: FloatArray
    confidence: FloatArray
    landmarks: Landmarks


class Tracker:
    """BlazePose results (one per camera image, ``None`` when nobody was found) → the
    contract's tracked user.

    The user keeps one id while seen; when nobody was found for more than
    ``lost_after_s`` seconds, the next person found gets a new id (the placement's
    smoothing restarts), as OpenNI does. ``mirrored`` images are :func:`unmirror`-ed
    first. :meth:`update` returns None when there is nothing to publish: nobody found,
    or no joint seen well enough.
    """

    def __init__(
        self,
        *,
        mirrored: bool = False,
        min_visibility: float = MIN_VISIBILITY,
        lost_after_s: float = 0.5,
        placement: Placement | None = None,
    ) -> None:
        if not (math.isfinite(lost_after_s) and lost_after_s > 0):
            raise ValueError(f"lost_after_s must be > 0 s, got {lost_after_s}")
        if not 0.0 <= min_visibility <= 1.0:
            raise ValueError(f"min_visibility must be in [0, 1], got {min_visibility}")
        self.mirrored = mirrored
        self.min_visibility = min_visibility
        self.lost_after_s = float(lost_after_s)
        self.placement = placement or Placement(min_visibility=min_visibility)
        self.user = 0  # 0 until someone is found
        self._last_seen: float | None = None

    @property
    def tracking(self) -> bool:
        """True while a user is tracked (seen within ``lost_after_s``)."""
        return self.user > 0 and self._last_seen is not None

    def update(self, lm: Landmarks | None, t: float) -> TrackedFrame | None:
        """The tracked frame of the image taken at ``t`` (seconds, not decreasing)."""
        if self._last_seen is not None and t - self._last_seen > self.lost_after_s:
            self._last_seen = None  # lost: the next person is a new user
        if lm is None:
            return None
        if self.mirrored:
            lm = unmirror(lm)
        hips = self.placement.update(lm, t) if self._last_seen is not None else None
        if hips is None:
            self.placement.reset()
            hips = self.placement.update(lm, t)
        frame, conf = to_joints(lm, hips_at=hips, min_visibility=self.min_visibility)
        if not np.isfinite(frame).all(axis=1).any():
            return None
        if self._last_seen is None:
            self.user += 1
        self._last_seen = t
        return TrackedFrame(self.user, frame, conf, lm)
