"""Pictures of what the camera skeleton source sees (``naomi camera preview``).

:func:`draw` paints, on the camera image, BlazePose's 33 landmarks (small dots, grey
when not seen well enough) and their skeleton lines, the 15 contract joints the daemon
receives (large rings, the user's left side in orange, right side in blue, the middle in
white, with their initials), and a banner: whether the whole body is in view (green) or
what to change (amber), the distance, the user id. :func:`capture` runs the camera path
for a while and returns the drawn images; :func:`save` writes a PNG (the last image) or
an animated GIF.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from adapters.skeleton.camera import BlazePose, CameraSettings, VideoSource, import_cv2
from models.blazepose import (
    LM,
    Landmarks,
    Placement,
    Tracker,
    framing_advice,
    image_joints,
    unmirror,
)
from models.body import JOINTS

#: BlazePose's skeleton lines (pairs of landmark names) drawn between the dots.
CONNECTIONS: tuple[tuple[str, str], ...] = (
    ("left_shoulder", "right_shoulder"),
    ("left_shoulder", "left_hip"),
    ("right_shoulder", "right_hip"),
    ("left_hip", "right_hip"),
    *(
        (f"{s}_{a}", f"{s}_{b}")
        for s in ("left", "right")
        for a, b in (
            ("shoulder", "elbow"),
            ("elbow", "wrist"),
            ("wrist", "index"),
            ("wrist", "pinky"),
            ("wrist", "thumb"),
            ("hip", "knee"),
            ("knee", "ankle"),
            ("ankle", "heel"),
            ("heel", "foot_index"),
            ("ankle", "foot_index"),
        )
    ),
    ("left_ear", "left_eye"),
    ("right_ear", "right_eye"),
)

# BGR colours
_LEFT = (0, 140, 255)  # orange: the user's left
_RIGHT = (255, 140, 0)  # blue: the user's right
_MIDDLE = (255, 255, 255)
_GOOD = (60, 170, 60)
_WARN = (0, 160, 230)
_DIM = (150, 150, 150)


@dataclass(frozen=True)
class Snapshot:
    """One drawn image (BGR, H × W × 3 uint8) and what it shows."""

    image: np.ndarray
    advice: str
    user: int
    joints: int


def draw(
    image: np.ndarray,
    lm: Landmarks | None,
    frame: np.ndarray | None,
    *,
    user: int = 0,
    min_visibility: float = 0.5,
    mirrored: bool = False,
) -> Snapshot:
    """Draw on a copy of the BGR ``image`` the landmarks ``lm`` (as the model gave
    them, for the image as it is) and the contract joints of ``frame`` (15, 3) (NaN =
    absent). With ``mirrored`` the image is a mirror image: the sides are named after
    :func:`models.blazepose.unmirror`."""
    cv2 = import_cv2()
    out = np.ascontiguousarray(image.copy())
    h, w = out.shape[:2]
    font = cv2.FONT_HERSHEY_SIMPLEX
    size = max(0.4, min(w, h) / 900.0)
    if lm is not None:
        px = lm.image * np.array([w, h])
        seen = lm.seen(min_visibility)
        for a, b in CONNECTIONS:
            i, j = LM[a], LM[b]
            colour = (200, 200, 200) if seen[i] and seen[j] else (110, 110, 110)
            cv2.line(out, _pt(px[i]), _pt(px[j]), colour, 1, cv2.LINE_AA)
        for i in range(len(px)):
            cv2.circle(out, _pt(px[i]), 3, (230, 230, 230) if seen[i] else _DIM, -1, cv2.LINE_AA)
        true_view = unmirror(lm) if mirrored else lm
        joints_px = image_joints(true_view, min_visibility=min_visibility)
        if mirrored:
            joints_px[:, 0] = w - joints_px[:, 0]  # back onto the mirrored image
        for name, p in zip(JOINTS, joints_px, strict=True):
            if not np.isfinite(p).all():
                continue
            side = name.split("_")[0]
            colour = {"left": _LEFT, "right": _RIGHT}.get(side, _MIDDLE)
            cv2.circle(out, _pt(p), 8, colour, 2, cv2.LINE_AA)
            label = "".join(part[0].upper() for part in name.split("_"))
            cv2.putText(out, label, _pt(p + np.array([9.0, -6.0])), font, 0.8 * size, colour, 1,
                        cv2.LINE_AA)  # fmt: skip
    advice = framing_advice(frame) if frame is not None else "nobody in view"
    n = 0 if frame is None else int(np.isfinite(frame).all(axis=1).sum())
    good = advice == "fully in view"
    banner = f"{advice}  |  {n}/15 joints"
    if frame is not None and np.isfinite(frame[JOINTS.index("torso")]).all():
        banner += f"  |  {frame[JOINTS.index('torso'), 2]:.1f} m away"
    if user:
        banner += f"  |  user {user}"
    bar = max(22, round(30 * size / 0.7))
    cv2.rectangle(out, (0, 0), (w, bar), _GOOD if good else _WARN, -1)
    cv2.putText(out, banner, (6, bar - 8), font, size, (0, 0, 0), 1, cv2.LINE_AA)
    legend = "orange = child's left, blue = child's right"
    if mirrored:
        legend += " (mirrored image)"
    cv2.putText(out, legend, (6, h - 8), font, 0.8 * size, (255, 255, 255), 1, cv2.LINE_AA)
    return Snapshot(out, advice, user, n)


def _pt(p: np.ndarray) -> tuple[int, int]:
    return round(float(p[0])), round(float(p[1]))


def capture(
    settings: CameraSettings,
    seconds: float,
    *,
    every: int = 1,
    on_image: Callable[[Snapshot], None] | None = None,
) -> list[Snapshot]:
    """Run the camera path (source → BlazePose → mapping) for ``seconds`` of images
    (wall-clock for live sources, of the file for a video) and return every
    ``every``-th image drawn. Raises the adapter's errors (NotReady, FatalAdapterError,
    MissingDependency)."""
    cv2 = import_cv2()
    source = VideoSource(settings)
    source.open()
    pose = BlazePose(
        min_detection_confidence=settings.min_detection_confidence,
        min_tracking_confidence=settings.min_tracking_confidence,
    )
    tracker = Tracker(
        mirrored=settings.mirrored,
        min_visibility=settings.min_visibility,
        lost_after_s=settings.lost_after_s,
        placement=Placement(hfov_deg=settings.hfov_deg, distance_m=settings.distance_m),
    )
    shots: list[Snapshot] = []
    start = time.monotonic()
    first_t: float | None = None
    n = 0
    try:
        while True:
            item = source.read()
            if item is None:
                break
            img, t = item
            first_t = t if first_t is None else first_t
            lm = pose.process(cv2.cvtColor(img, cv2.COLOR_BGR2RGB))
            tracked = tracker.update(lm, t)
            if n % every == 0:
                shot = draw(
                    img,
                    lm,
                    tracked.frame if tracked is not None else None,
                    user=tracked.user if tracked is not None else 0,
                    min_visibility=settings.min_visibility,
                    mirrored=settings.mirrored,
                )
                shots.append(shot)
                if on_image is not None:
                    on_image(shot)
            n += 1
            elapsed = (t - first_t) if settings.path is not None else time.monotonic() - start
            if elapsed >= seconds:
                break
    finally:
        pose.close()
        source.close()
    return shots


def save(shots: list[Snapshot], path: Path, fps: float = 10.0) -> Path:
    """Write the last snapshot as PNG (or JPEG), or all of them as an animated GIF."""
    if not shots:
        raise ValueError("no image to save (the source gave none)")
    from PIL import Image

    def rgb(s: Snapshot) -> Any:
        return Image.fromarray(np.ascontiguousarray(s.image[:, :, ::-1]))

    suffix = path.suffix.lower()
    if suffix == ".gif":
        images = [rgb(s) for s in shots]
        images[0].save(
            path, save_all=True, append_images=images[1:], duration=round(1000 / fps), loop=0
        )
    elif suffix in (".png", ".jpg", ".jpeg"):
        rgb(shots[-1]).save(path)
    else:
        raise ValueError(f"{path}: the output must end in .png, .jpg or .gif")
    return path
