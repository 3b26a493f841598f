"""Synthetic speech for measuring a recogniser: espeak-ng voices, babble, noisy clips.

:func:`speak` renders a sentence with espeak-ng (``espeak-ng --stdout``), resampled to
16 kHz and trimmed so that speech starts at the first sample and ends at the last.
:func:`babble` overlaps several talkers (other sentences, other voices) into a noise
track; :func:`mix` puts an utterance into a clip: optional leading silence, trailing
silence, noise at a signal-to-noise ratio, a gain, 16-bit samples. Nothing here needs
sox: files are read and written with ``soundfile`` and resampled with
``scipy.signal.resample_poly``.

Signal-to-noise ratio: the RMS of the trimmed utterance over the RMS of the noise added
to the clip, in dB.
"""

from __future__ import annotations

import functools
import io
import shutil
import subprocess
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Final

import numpy as np

from adapters.speech.sphinx.audio import SAMPLE_RATE, resample

#: espeak-ng's native output rate.
ESPEAK_RATE: Final = 22050
#: A sample is speech when its 10 ms envelope is over this share of the peak envelope.
TRIM_RATIO: Final = 0.02


@dataclass(frozen=True)
class Voice:
    """One espeak-ng voice setting: ``voice`` (e.g. ``en-us+f3``), words per minute,
    pitch 0..99 (espeak-ng's default is 50; a child-like voice is about 80–95), and
    ``kind`` for reports (``male``, ``female``, ``child``)."""

    voice: str
    wpm: int
    pitch: int = 50
    kind: str = "male"

    @property
    def label(self) -> str:
        return f"{self.voice}/{self.wpm}wpm/p{self.pitch}"


def espeak_missing() -> str | None:
    """Why :func:`speak` cannot run here (None when espeak-ng is installed)."""
    if shutil.which("espeak-ng") is None:
        return "espeak-ng is not installed (apt install espeak-ng)"
    return None


@functools.lru_cache(maxsize=4096)
def _speak_cached(text: str, voice: str, wpm: int, pitch: int) -> np.ndarray:
    import soundfile

    cmd = ["espeak-ng", "-v", voice, "-s", str(wpm), "-p", str(pitch), "--stdout", text]
    try:
        out = subprocess.run(cmd, check=True, capture_output=True, timeout=60).stdout
    except subprocess.CalledProcessError as err:
        raise ValueError(
            f"espeak-ng failed for voice {voice!r}: {err.stderr.decode(errors='replace')}"
        ) from err
    x, rate = soundfile.read(io.BytesIO(out), dtype="float64", always_2d=True)
    y = resample(x.mean(axis=1), int(rate), SAMPLE_RATE)
    y = trim(y)
    y.setflags(write=False)
    return y


def speak(text: str, voice: Voice) -> np.ndarray:
    """``text`` spoken by ``voice``: float samples in [-1, 1] at 16 kHz, shape (n,),
    starting and ending with speech (:func:`trim`)."""
    if not text.strip():
        raise ValueError("text is empty; expected words to speak")
    return _speak_cached(text, voice.voice, voice.wpm, voice.pitch)


def envelope(x: np.ndarray, window: int = SAMPLE_RATE // 100) -> np.ndarray:
    """The moving average of ``|x|`` over ``window`` samples, shape (n,)."""
    if x.size == 0:
        return x.astype(np.float64)
    return np.convolve(np.abs(x), np.ones(window) / window, mode="same")


def trim(x: np.ndarray) -> np.ndarray:
    """``x`` without its leading and trailing silence (envelope under
    :data:`TRIM_RATIO` of its peak)."""
    env = envelope(x)
    if env.size == 0 or env.max() <= 0:
        return x[:0].copy()
    active = np.flatnonzero(env > TRIM_RATIO * env.max())
    return x[active[0] : active[-1] + 1].copy()


def babble(
    sentences: Sequence[str], voices: Sequence[Voice], seconds: float, *,
    talkers: int = 6, seed: int = 0,
) -> np.ndarray:
    """A babble track ``seconds`` long (16 kHz, shape (n,), RMS 0.1): ``talkers``
    voices at once, each saying random ``sentences`` with random ``voices`` and short
    pauses, summed."""
    if not sentences or not voices:
        raise ValueError("babble needs sentences and voices")
    if talkers < 1:
        raise ValueError(f"talkers must be >= 1, got {talkers}")
    rng = np.random.default_rng(seed)
    n = int(seconds * SAMPLE_RATE)
    out = np.zeros(n)
    for _ in range(talkers):
        track = np.zeros(n)
        pos = int(rng.integers(0, SAMPLE_RATE))
        while pos < n:
            s = speak(sentences[int(rng.integers(len(sentences)))],
                      voices[int(rng.integers(len(voices)))])
            s = s / (np.sqrt(np.mean(s**2)) + 1e-12)
            end = min(n, pos + s.size)
            track[pos:end] += s[: end - pos]
            pos = end + int(rng.uniform(0.05, 0.4) * SAMPLE_RATE)
        out += track
    scaled: np.ndarray = 0.1 * out / (np.sqrt(np.mean(out**2)) + 1e-12)
    return scaled


@dataclass(frozen=True)
class Mixed:
    """A clip: ``pcm`` 16-bit samples at 16 kHz, shape (n,); speech from sample
    ``speech_start`` to ``speech_end`` (exclusive)."""

    pcm: np.ndarray
    speech_start: int
    speech_end: int

    @property
    def duration_s(self) -> float:
        return self.pcm.size / SAMPLE_RATE


def mix(
    speech: np.ndarray, *, lead_s: float = 0.5, tail_s: float = 0.8,
    noise: np.ndarray | None = None, snr_db: float | None = None, peak_dbfs: float = -6.0,
    rng: np.random.Generator | None = None,
) -> Mixed:
    """``speech`` (float, shape (n,)) between ``lead_s`` and ``tail_s`` of silence, plus a
    random stretch of ``noise`` at ``snr_db`` (over the whole clip; none when either is
    None), scaled so that the utterance peaks at ``peak_dbfs``; 16-bit samples."""
    if speech.ndim != 1 or speech.size == 0:
        raise ValueError(f"speech must be a non-empty 1-D array, got shape {speech.shape}")
    if lead_s < 0 or tail_s < 0:
        raise ValueError(f"lead_s and tail_s must be >= 0, got {lead_s}, {tail_s}")
    rng = rng if rng is not None else np.random.default_rng(0)
    lead = round(lead_s * SAMPLE_RATE)
    x = np.concatenate([np.zeros(lead), speech, np.zeros(round(tail_s * SAMPLE_RATE))])
    if noise is not None and snr_db is not None:
        if noise.size < x.size:
            noise = np.tile(noise, x.size // noise.size + 1)
        start = int(rng.integers(0, noise.size - x.size + 1))
        seg = noise[start : start + x.size]
        gain = np.sqrt(np.mean(speech**2)) / (
            (np.sqrt(np.mean(seg**2)) + 1e-12) * 10 ** (snr_db / 20.0)
        )
        x = x + gain * seg
    scale = 10 ** (peak_dbfs / 20.0) / (np.max(np.abs(speech)) + 1e-12)
    pcm = np.clip(np.round(x * scale * 32767.0), -32768, 32767).astype(np.int16)
    return Mixed(pcm, lead, lead + speech.size)


def write_wav(path: str, pcm: np.ndarray, rate: int = SAMPLE_RATE) -> None:
    """Write 16-bit mono samples (shape (n,)) as a WAV file."""
    import soundfile

    soundfile.write(path, np.asarray(pcm, dtype=np.int16), rate, subtype="PCM_16")
