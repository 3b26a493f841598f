"""Range of motion (models.rom) against the truth: synthetic people with known arm
angles (error in degrees, at the 10 Hz a session keeps), and plausible values on the
shared real Kinder-Gator recordings (one arm up for "raise your hand", both arms level
for the airplane, both high for the letter Y)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from models import rom
from models.body import INDEX
from models.datasets import list_kinder_gator, read_kinder_gator
from tests.rom_people import synthetic_session, true_rom

#: A session keeps the skeleton at about 10 Hz; the synthetic people move at 30 Hz.
STEP = 3


def _errors(seeds: range, *, noise: bool) -> dict[str, np.ndarray]:
    """Estimate minus truth (degrees) per measure, over both arms of each person."""
    errs: dict[str, list[float]] = {m: [] for m in rom.MEASURES}
    for seed in seeds:
        s = synthetic_session(seed, noise=noise)
        idx = np.arange(0, len(s.times), STEP)
        t = s.times[idx]
        est = rom.rom(s.frames[idx], t)
        for side in rom.SIDES:
            truth = true_rom(s, side, t, idx)
            for m in rom.MEASURES:
                value = getattr(est[side], m).deg
                assert value is not None, (seed, side, m)
                errs[m].append(value - truth[m])
    return {m: np.asarray(v) for m, v in errs.items()}


def test_without_sensor_noise_the_angles_are_recovered_within_a_degree_or_two() -> None:
    errs = _errors(range(100, 108), noise=False)
    for m, e in errs.items():
        assert np.abs(e).mean() <= 1.5, (m, e)
        assert np.abs(e).max() <= 5.0, (m, e)


def test_with_kinect_like_noise_the_mean_absolute_error_is_at_most_5_degrees() -> None:
    # the target: <= 5 degrees mean absolute on shoulder and elbow
    errs = _errors(range(20), noise=True)
    for m, e in errs.items():
        assert np.abs(e).mean() <= 5.0, (m, np.round(e, 1))
        assert abs(e.mean()) <= 3.0, (m, "biased", e.mean())


def test_each_measure_says_how_much_data_it_rests_on() -> None:
    s = synthetic_session(3)
    idx = np.arange(0, len(s.times), STEP)
    frames = s.frames[idx].copy()
    t = s.times[idx]
    whole = rom.rom(frames, t)
    span = t[-1] - t[0]
    # the elbow is measured whenever the arm is seen; flexion only while the arm hangs
    # or moves in front (abduction: to the side)
    assert whole["left"].elbow_flexion.seconds == pytest.approx(span, abs=0.5)
    flex, abd = whole["left"].shoulder_flexion, whole["left"].shoulder_abduction
    assert 0.2 * span < flex.seconds < span and 0.2 * span < abd.seconds < span
    assert whole["left"].elbow_flexion.reliability in ("good", "fair")
    # the left hand is lost for most of the session: less data, a lower grade
    frames[: int(0.8 * len(frames)), INDEX["left_hand"]] = np.nan
    part = rom.rom(frames, t)
    assert part["left"].elbow_flexion.seconds < 0.3 * whole["left"].elbow_flexion.seconds
    assert part["left"].elbow_flexion.reliability in ("poor", "fair")
    assert part["right"].elbow_flexion.seconds == whole["right"].elbow_flexion.seconds
    # never seen: no value, said so
    frames[:, INDEX["left_elbow"]] = np.nan
    gone = rom.rom(frames, t)["left"]
    assert gone.shoulder_flexion.deg is None and gone.shoulder_flexion.reliability == "none"
    assert gone.shoulder_flexion.seconds == 0.0


def test_bad_shapes_are_refused_naming_the_shape() -> None:
    with pytest.raises(ValueError, match=r"\(T, 15, 3\)"):
        rom.rom(np.zeros((10, 14, 3)), np.arange(10.0))
    with pytest.raises(ValueError, match="times must have shape"):
        rom.rom(np.zeros((10, 15, 3)), np.arange(9.0))


def _top(result: dict[str, rom.ArmRom]) -> dict[str, float]:
    """The highest each arm was raised (flexion or abduction), degrees."""
    return {
        side: max(result[side].shoulder_flexion.deg or 0.0,
                  result[side].shoulder_abduction.deg or 0.0)
        for side in rom.SIDES
    }


def test_plausible_values_on_real_children_and_adults(shared_data: Path) -> None:
    wanted = ("Raise-your-hand", "Fly-like-an-airplane", "Make-the-letter-Y")
    tops: dict[str, list[dict[str, float]]] = {m: [] for m in wanted}
    for entry in list_kinder_gator(shared_data / "kinder-gator"):
        if entry.motion not in wanted:
            continue
        rec = read_kinder_gator(entry.path)
        idx = np.arange(0, len(rec.times), STEP)
        tops[entry.motion].append(_top(rom.rom(rec.frames[idx], rec.times[idx])))
    assert all(len(v) >= 10 for v in tops.values()), {m: len(v) for m, v in tops.items()}
    # raise your hand: one arm well above the shoulder, clearly higher than the other
    raised = [max(t.values()) for t in tops["Raise-your-hand"]]
    apart = [abs(t["left"] - t["right"]) for t in tops["Raise-your-hand"]]
    assert np.mean(np.asarray(raised) >= 100) >= 0.8, raised
    assert np.mean(np.asarray(apart) >= 40) >= 0.75, apart
    # the airplane: both arms out, about level (not overhead, not hanging)
    for t in tops["Fly-like-an-airplane"]:
        assert 55 <= t["left"] <= 140 and 55 <= t["right"] <= 140, t
    # the letter Y: both arms high
    for t in tops["Make-the-letter-Y"]:
        assert min(t.values()) >= 110, t
    # the Y is higher than the airplane for both arms, on average
    for side in rom.SIDES:
        y = np.mean([t[side] for t in tops["Make-the-letter-Y"]])
        plane = np.mean([t[side] for t in tops["Fly-like-an-airplane"]])
        assert y > plane + 20, (side, y, plane)


def test_time_moving_ignores_the_cameras_jitter_and_counts_the_movements() -> None:
    from tests.rom_people import _noise

    clean = synthetic_session(10, noise=False)
    noisy = synthetic_session(10)
    idx = np.arange(0, len(clean.times), STEP)
    t = clean.times[idx]
    # a child holding still in front of a Kinect-like sensor is not moving
    still = _noise(np.repeat(clean.frames[:1], len(clean.times), axis=0),
                   np.random.default_rng(0))[idx]
    held = rom.activity(still, t)
    assert held.seconds_seen == pytest.approx(t[-1] - t[0], abs=0.5)
    assert held.seconds_moving <= 0.5 and held.bouts == 0
    # the routine's reaches (about half of it; the rest is holding poses) are counted
    # the same with and without sensor noise
    a, b = rom.activity(clean.frames[idx], t), rom.activity(noisy.frames[idx], t)
    assert 0.3 * a.seconds_seen < a.seconds_moving < 0.8 * a.seconds_seen
    assert b.seconds_moving == pytest.approx(a.seconds_moving, rel=0.2)
    assert 4 <= b.bouts <= 14
