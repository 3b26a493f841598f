"""The default library's movements seen through a webcam (BlazePose mapping and noise)
are recognised as those seen by a Kinect."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from models.blazepose import BLAZEPOSE_DEPTH_NOISE_M, BLAZEPOSE_NOISE, Tracker, synthesize
from models.human import LIBRARY_MOVEMENTS, Body, Handedness, perform

PEOPLE = 2  # per movement


def through_camera(frames: np.ndarray, times: np.ndarray, seed: int) -> np.ndarray:
    """What the camera path publishes for frames (T, 15, 3): NaN where nothing was."""
    tracker = Tracker()
    out = np.full_like(frames, np.nan)
    for i, (t, f) in enumerate(zip(times, frames, strict=True)):
        lm = synthesize(f, rng=seed * 10_000 + i, depth_noise_m=BLAZEPOSE_DEPTH_NOISE_M)
        tracked = tracker.update(lm, t)
        if tracked is not None:
            out[i] = tracked.frame
    return out


@pytest.fixture(scope="module")
def library(default_library: Path, tmp_path_factory: pytest.TempPathFactory):  # type: ignore[no-untyped-def]
    from app.config import config_from_dict
    from app.library import MovementLibrary
    from app.store import Store
    from tests.scenario_helpers import copy_library

    store_path, cache = copy_library(default_library, tmp_path_factory.mktemp("camlib"))
    cfg = config_from_dict({"store": {"path": str(store_path)},
                            "library": {"builtin": True, "cache": str(cache)}})  # fmt: skip
    store = Store(store_path)
    store.setup()
    lib = MovementLibrary(cfg, store)
    lib.setup()
    yield lib
    store.close()


def test_library_movements_through_the_camera_are_recognised(library) -> None:  # type: ignore[no-untyped-def]
    kinect, camera, labels = [], [], []
    nz = BLAZEPOSE_NOISE
    for m, movement in enumerate(LIBRARY_MOVEMENTS):
        for k in range(PEOPLE):
            seed = 100 * m + k
            # a random person, placed where the preview says the whole body is in view
            # (a 60° webcam at 1.8 m pitched up 10° does not see a child's hips)
            body = Body.random(seed)
            body = replace(body, distance_m=max(body.distance_m, 2.5), sensor_tilt_rad=0.0)
            hand: Handedness = "left" if k % 2 else "right"
            t, seen_by_kinect = perform(movement, body, handedness=hand, rng=seed)  # Kinect noise
            _, webcam = perform(movement, body, handedness=hand, rng=seed, jitter_m=nz.jitter_m,
                                drift_m=nz.drift_m, dropout=nz.dropout)  # fmt: skip
            kinect.append(library.classify(seen_by_kinect, t).best)
            camera.append(library.classify(through_camera(webcam, t, seed), t).best)
            labels.append(movement)
    acc_k = float(np.mean(np.array(kinect) == np.array(labels)))
    acc_c = float(np.mean(np.array(camera) == np.array(labels)))
    print(f"kinect {acc_k:.2f} camera {acc_c:.2f}", list(zip(labels, kinect, camera, strict=True)))
    assert acc_c >= 0.9
    assert acc_c >= acc_k - 0.07
