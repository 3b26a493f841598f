"""Audio in the recogniser's format: 16 kHz, 16-bit signed little-endian, mono.

WAV (and any other format libsndfile reads: FLAC, OGG, AIFF…) is read with
``soundfile``; other rates are resampled with ``scipy.signal.resample_poly`` and
several channels are averaged, so no external tool is needed.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Final

import numpy as np

from adapters.base import FatalAdapterError, import_optional

#: The audio format the acoustic model was trained on.
SAMPLE_RATE: Final = 16000
SAMPLE_WIDTH: Final = 2
CHANNELS: Final = 1

#: Samples of context on each side of a resampled block (no seams between blocks).
_CONTEXT: Final = 4096


def resample(x: np.ndarray, rate: int, target: int = SAMPLE_RATE) -> np.ndarray:
    """``x`` (shape (n,), any float) from ``rate`` to ``target`` Hz by polyphase
    filtering (``scipy.signal.resample_poly``); shape (round(n * target / rate),)."""
    if rate <= 0 or target <= 0:
        raise ValueError(f"sample rates must be positive, got {rate} -> {target}")
    if rate == target:
        return np.asarray(x, dtype=np.float64)
    from scipy.signal import resample_poly

    g = math.gcd(rate, target)
    return np.asarray(resample_poly(x, target // g, rate // g), dtype=np.float64)


def to_pcm(x: np.ndarray) -> bytes:
    """Float samples in [-1, 1] (shape (n,)) as 16-bit little-endian PCM bytes."""
    y = np.clip(np.round(np.asarray(x, dtype=np.float64) * 32768.0), -32768, 32767)
    return y.astype("<i2").tobytes()


@dataclass(frozen=True)
class AudioInfo:
    """What a sound file holds: ``rate`` Hz, ``channels``, ``frames`` per channel,
    libsndfile's ``format`` and ``subtype`` names (e.g. ``WAV``, ``PCM_16``)."""

    rate: int
    channels: int
    frames: int
    format: str
    subtype: str

    @property
    def native(self) -> bool:
        """Whether the file is already 16 kHz 16-bit mono PCM (read without conversion)."""
        return (self.rate, self.channels, self.subtype) == (SAMPLE_RATE, CHANNELS, "PCM_16")


def _soundfile() -> Any:
    return import_optional("soundfile", "asr")


def audio_info(path: str | Path) -> AudioInfo:
    """The header of the sound file at ``path`` (``FatalAdapterError`` when it does not
    exist or is no sound file libsndfile can read)."""
    sf = _soundfile()
    p = Path(path)
    if not p.is_file():
        raise FatalAdapterError(f"audio file {str(path)!r} does not exist")
    try:
        info = sf.info(str(p))
    except (RuntimeError, sf.LibsndfileError) as err:
        raise FatalAdapterError(
            f"{str(path)!r} is not a readable sound file ({err}); expected a WAV file "
            "(any rate and channel count; 16 kHz 16-bit mono needs no conversion)"
        ) from err
    if info.frames <= 0 or info.samplerate <= 0 or info.channels <= 0:
        raise FatalAdapterError(f"sound file {str(path)!r} holds no audio")
    return AudioInfo(int(info.samplerate), int(info.channels), int(info.frames),
                     str(info.format), str(info.subtype))


def read_chunks(path: str | Path, chunk_s: float = 0.03) -> Iterator[bytes]:
    """The audio of ``path`` as 16 kHz 16-bit mono PCM, in chunks of ``chunk_s``
    (converted on the fly: channels averaged, rate resampled in blocks with enough
    context on each side that the blocks join without seams)."""
    sf = _soundfile()
    info = audio_info(path)
    n = max(1, int(chunk_s * SAMPLE_RATE))
    try:
        if info.native:
            with sf.SoundFile(str(path)) as f:
                while True:
                    block = f.read(n, dtype="int16", always_2d=True)
                    if block.shape[0] == 0:
                        return
                    yield block[:, 0].astype("<i2").tobytes()
        pcm = b"".join(_converted(sf, str(path), info))
    except (RuntimeError, sf.LibsndfileError) as err:
        raise FatalAdapterError(f"reading {str(path)!r} failed: {err}") from err
    step = n * SAMPLE_WIDTH
    for i in range(0, len(pcm), step):
        yield pcm[i : i + step]


def _converted(sf: Any, path: str, info: AudioInfo) -> Iterator[bytes]:
    """16 kHz mono PCM of a file of another format, block by block."""
    g = math.gcd(info.rate, SAMPLE_RATE)
    up, down = SAMPLE_RATE // g, info.rate // g
    block = down * max(1, (10 * info.rate) // down)  # about 10 s, a multiple of `down`
    ctx = down * max(1, _CONTEXT // down)
    with sf.SoundFile(path) as f:
        start = 0
        while start < info.frames:
            lo = max(0, start - ctx)
            f.seek(lo)
            x = f.read(min(info.frames, start + block + ctx) - lo, dtype="float64",
                       always_2d=True).mean(axis=1)
            y = resample(x, info.rate)
            a = (start - lo) * up // down
            b = a + min(block, info.frames - start) * up // down
            yield to_pcm(y[a:b])
            start += block


def read_pcm(path: str | Path) -> bytes:
    """The whole of ``path`` as 16 kHz 16-bit mono PCM bytes."""
    return b"".join(read_chunks(path, chunk_s=1.0))
