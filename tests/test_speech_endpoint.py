"""The endpointer on made-up signals (no decoder, no espeak-ng): where utterances open,
from the first sample of a stream, after the robot's echo, in changing noise."""

from __future__ import annotations

import numpy as np
import pytest

from adapters.speech.sphinx.endpoint import FRAME_BYTES, FRAME_SAMPLES, Endpointer, Frame, Opened

RATE = 16000


def endpointer(**kw: float) -> Endpointer:
    args = {"energy_margin_db": 4.0, "onset_margin_db": 8.0, "noise_window_s": 2.0,
            "preroll_s": 0.5, "end_ratio": 0.9, "max_utterance_s": 10.0, "max_silence_s": 0.4}
    args.update(kw)
    return Endpointer(**args)


def signal(*parts: tuple[float, float], seed: int = 0) -> bytes:
    """Concatenated stretches of (seconds, RMS) white noise as 16-bit PCM; RMS 3000 is
    "speech", 30 a quiet room."""
    rng = np.random.default_rng(seed)
    x = np.concatenate([rng.normal(0.0, rms, round(s * RATE)) for s, rms in parts])
    pcm: bytes = np.clip(x, -32768, 32767).astype("<i2").tobytes()
    return pcm


def run(ep: Endpointer, pcm: bytes, *, hold: bool = False) -> list[tuple[str, int]]:
    """Push ``pcm``; ("open", first sample) and ("close", stream sample) events, closing
    after 0.3 s of quiet as a caller would."""
    events: list[tuple[str, int]] = []
    for i in range(0, len(pcm) - FRAME_BYTES + 1, FRAME_BYTES):
        frame = pcm[i : i + FRAME_BYTES]
        if hold:
            ep.hold(frame)
            continue
        ev = ep.push(frame)
        if isinstance(ev, Opened):
            events.append(("open", ev.first))
        elif isinstance(ev, Frame) and ep.quiet_for(0.3):
            ep.close()
            events.append(("close", ep.samples))
    return events


def test_speech_at_the_first_sample_opens_an_utterance_from_sample_zero() -> None:
    ep = endpointer()
    events = run(ep, signal((0.6, 3000.0), (1.0, 30.0)))
    assert events[0] == ("open", 0)
    assert events[1][0] == "close"
    assert 0.6 * RATE < events[1][1] < 1.1 * RATE
    assert len(events) == 2


def test_leading_silence_sets_the_floor_and_the_preroll_reaches_back() -> None:
    ep = endpointer(preroll_s=0.2)
    events = run(ep, signal((1.0, 30.0), (0.5, 3000.0), (0.8, 30.0)))
    assert [e for e, _ in events] == ["open", "close"]
    assert events[0][1] == pytest.approx(0.8 * RATE, abs=3 * FRAME_SAMPLES)
    assert ep.floor.settled
    assert 25.0 < ep.floor.value < 35.0  # 10*log10(30**2) = 29.5 dB, no speech in it


def test_quiet_noise_alone_opens_nothing() -> None:
    ep = endpointer()
    assert run(ep, signal((3.0, 30.0), (3.0, 40.0))) == []


def test_a_louder_background_becomes_the_floor() -> None:
    """Endless "speech" is a change of noise: after max_utterance_s it is learned."""
    ep = endpointer(max_utterance_s=1.0)
    pcm = signal((1.0, 30.0), (4.0, 600.0), (0.6, 6000.0), (1.0, 600.0))
    events: list[str] = []
    for i in range(0, len(pcm) - FRAME_BYTES + 1, FRAME_BYTES):
        ev = ep.push(pcm[i : i + FRAME_BYTES])
        if isinstance(ev, Opened):
            events.append("open")
        elif isinstance(ev, Frame) and ep.too_long():
            ep.close(learn=True)
            events.append("too long")
        elif isinstance(ev, Frame) and ep.quiet_for(0.3):
            ep.close()
            events.append("close")
    assert events[:2] == ["open", "too long"]
    assert events[-2:] == ["open", "close"]  # the loud word over the new floor
    assert ep.floor.value > 50.0


def test_held_frames_never_open_and_the_preroll_starts_after_the_echo() -> None:
    ep = endpointer()
    run(ep, signal((1.0, 30.0)))
    # the robot's echo decays (held), then a child speaks right at the end of the tail
    echo = signal((0.1, 2000.0), (0.1, 30.0), (0.1, 3000.0), seed=1)
    assert run(ep, echo, hold=True) == []
    start_of_child = ep.samples - round(0.1 * RATE)
    events = run(ep, signal((0.4, 3000.0), (0.6, 30.0), seed=2))
    assert events[0][0] == "open"
    assert events[0][1] == pytest.approx(start_of_child, abs=2 * FRAME_SAMPLES)


def test_reset_keeps_the_floor() -> None:
    ep = endpointer()
    run(ep, signal((1.0, 30.0)))
    floor = ep.floor.value
    ep.reset()
    assert ep.floor.value == floor
    events = run(ep, signal((0.4, 3000.0), (0.6, 30.0), seed=3))
    assert events[0] == ("open", round(1.0 * RATE))


def test_frames_must_be_10_ms() -> None:
    with pytest.raises(ValueError, match="320 bytes"):
        endpointer().push(b"\0" * 100)
