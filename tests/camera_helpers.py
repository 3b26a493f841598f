"""Helpers of the camera tests: real photographs of people (shipped by scikit-image and
matplotlib) and short video files made of them."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("cv2", reason="the camera extra (opencv) is not installed")


def photo(name: str) -> np.ndarray:
    """A real photograph of a person as RGB (H, W, 3) uint8: ``astronaut`` (Eileen
    Collins, scikit-image), ``cameraman`` (scikit-image, grey) or ``grace_hopper``
    (matplotlib's sample data)."""
    if name == "astronaut":
        from skimage import data

        return np.asarray(data.astronaut())  # type: ignore[no-untyped-call]
    if name == "cameraman":
        from skimage import data

        grey = np.asarray(data.camera())  # type: ignore[no-untyped-call]
        return np.stack([grey] * 3, axis=-1)
    if name == "grace_hopper":
        import matplotlib.cbook
        from PIL import Image

        path = matplotlib.cbook.get_sample_data("grace_hopper.jpg", asfileobj=False)
        return np.asarray(Image.open(path).convert("RGB"))
    raise ValueError(f"unknown photo {name!r}")


def on_canvas(rgb: np.ndarray, width: int = 640, height: int = 480, dx: int = 0) -> np.ndarray:
    """``rgb`` scaled to the canvas height and pasted in the middle of a grey
    ``width`` × ``height`` RGB canvas, shifted ``dx`` pixels to the right."""
    import cv2

    h, w = rgb.shape[:2]
    scale = height / h
    small = cv2.resize(rgb, (max(1, round(w * scale)), height))
    canvas = np.full((height, width, 3), 90, dtype=np.uint8)
    x0 = (width - small.shape[1]) // 2 + dx
    lo, hi = max(x0, 0), min(x0 + small.shape[1], width)
    if hi > lo:
        canvas[:, lo:hi] = small[:, lo - x0 : hi - x0]
    return canvas


def write_video(path: Path, frames: list[np.ndarray], fps: float = 30.0) -> Path:
    """RGB frames → a Motion-JPEG AVI file that OpenCV reads back."""
    import cv2

    h, w = frames[0].shape[:2]
    out = cv2.VideoWriter(str(path), cv2.VideoWriter.fourcc(*"MJPG"), fps, (w, h))
    if not out.isOpened():
        raise RuntimeError(f"OpenCV cannot write {path}")
    for f in frames:
        out.write(cv2.cvtColor(f, cv2.COLOR_RGB2BGR))
    out.release()
    return path


def person_video(
    path: Path, seconds: float = 2.0, fps: float = 30.0, gap: tuple[float, float] | None = None
) -> Path:
    """A video of the astronaut swaying a few pixels; with ``gap`` (start, end) seconds,
    nobody in view in between (an empty room)."""
    img = photo("astronaut")
    frames = []
    for i in range(round(seconds * fps)):
        t = i / fps
        if gap is not None and gap[0] <= t < gap[1]:
            frames.append(np.full((480, 640, 3), 90, dtype=np.uint8))
        else:
            frames.append(on_canvas(img, dx=round(6 * np.sin(2 * np.pi * t))))
    return write_video(path, frames, fps)
