"""The sensor model's Kinect-like terms: jitter that grows with speed, glitches, feet as
noisy as hands, and profiles of noise ranges (models.human.sensor)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from scipy.ndimage import gaussian_filter1d
from scipy.stats import kurtosis

from models.body import INDEX
from models.human import Body, SensorNoise, perform
from models.human.sensor import KINECT_V1, LEGACY_PROFILE, SensorProfile

BODY = Body.from_height(1.3)


def _residual(frames: np.ndarray, joint: str) -> np.ndarray:
    x = frames[:, INDEX[joint]]
    return np.asarray(np.linalg.norm(x - gaussian_filter1d(x, 3, axis=0, mode="nearest"), axis=1))


def test_the_new_terms_off_give_the_former_stream_bit_for_bit() -> None:
    old = perform("goodbye", BODY, rng=3, jitter_m=0.006, drift_m=0.01)[1]
    new = perform(
        "goodbye", BODY, rng=3, noise=SensorNoise(jitter_m=0.006, drift_m=0.01, dropout=0.0)
    )[1]
    assert np.array_equal(old, new)


def test_speed_jitter_adds_noise_where_the_limb_moves_fast() -> None:
    quiet = SensorNoise(jitter_m=0.002, drift_m=0.0)
    fast = SensorNoise(jitter_m=0.002, drift_m=0.0, speed_jitter=0.05)
    clean = perform("goodbye", BODY, rng=1, jitter_m=0.0, drift_m=0.0)[1]
    speed = np.linalg.norm(np.gradient(clean[:, INDEX["right_hand"]], axis=0), axis=1) * 30
    moving = speed > 0.5
    assert moving.sum() > 20 and (~moving).sum() > 20
    r_quiet = _residual(perform("goodbye", BODY, rng=1, noise=quiet)[1], "right_hand")
    r_fast = _residual(perform("goodbye", BODY, rng=1, noise=fast)[1], "right_hand")
    # on the moving hand the residual grows several times; still, it hardly changes
    assert r_fast[moving].mean() > 2.0 * r_quiet[moving].mean()
    assert r_fast[~moving].mean() < 1.5 * r_quiet[~moving].mean() + 0.002


def test_glitches_give_the_jitter_heavy_tails() -> None:
    still = SensorNoise(jitter_m=0.004, drift_m=0.0)
    glitchy = SensorNoise(jitter_m=0.004, drift_m=0.0, glitch_rate=1.0, glitch_m=0.04)
    a = perform("still", BODY, duration_s=20.0, rng=2, noise=still)[1]
    b = perform("still", BODY, duration_s=20.0, rng=2, noise=glitchy)[1]
    ka = kurtosis((a - gaussian_filter1d(a, 3, axis=0))[:, INDEX["left_hand"], 1])
    kb = kurtosis((b - gaussian_filter1d(b, 3, axis=0))[:, INDEX["left_hand"], 1])
    assert abs(ka) < 1.5 and kb > 3.0


def test_foot_jitter_scales_the_feet() -> None:
    def foot_noise(w: float) -> float:
        f = perform("still", BODY, duration_s=10.0, rng=4,
                    noise=SensorNoise(jitter_m=0.01, drift_m=0.0, foot_jitter=w))[1]
        return float(_residual(f, "left_foot").mean())

    assert foot_noise(1.0) > 1.6 * foot_noise(0.5)


@pytest.mark.parametrize(
    ("kwargs", "word"),
    [
        ({"speed_jitter": -0.1}, "speed_jitter"),
        ({"tail_df": 2.0}, "tail_df"),
        ({"foot_jitter": math.nan}, "foot_jitter"),
        ({"glitch_rate": 20.0}, "glitch_rate"),
        ({"glitch_m": 1.0}, "glitch_m"),
    ],
)
def test_bad_noise_is_refused_with_the_field_named(kwargs: dict[str, Any], word: str) -> None:
    with pytest.raises(ValueError, match=word):
        SensorNoise(**kwargs)


def test_profiles_draw_within_their_ranges() -> None:
    g = np.random.default_rng(0)
    for profile in (KINECT_V1, LEGACY_PROFILE):
        for _ in range(50):
            n = profile.draw(g)
            assert profile.jitter_m[0] <= n.jitter_m <= profile.jitter_m[1]
            assert profile.speed_jitter[0] <= n.speed_jitter <= profile.speed_jitter[1]
            assert n.foot_jitter == profile.foot_jitter
    with pytest.raises(ValueError, match="jitter_m"):
        SensorProfile(jitter_m=(0.01, 0.001))
    with pytest.raises(ValueError, match="speed_jitter"):
        SensorProfile(speed_jitter=(0.0, 0.9))  # draws a SensorNoise out of its range
