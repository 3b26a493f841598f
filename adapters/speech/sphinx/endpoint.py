"""Where utterances begin and end in a stream of 16 kHz audio: an energy endpointer.

Audio is cut in 10 ms frames; a frame's level is its power averaged over the last
:data:`SMOOTH_FRAMES` frames (dB re 1 LSB²). The noise floor is the median level of the
last ``noise_window_s`` of audio heard outside utterances, so stationary noise (a fan,
the robot's motors, a room's babble) moves it and speech does not. Until enough noise
has been heard (the first :data:`MIN_NOISE_FRAMES` frames of a stream, which may
already be speech: a file that starts with a word), the floor is a low percentile of
every frame heard so far (:data:`COLD_PERCENTILE`); frames louder than the floor plus
the onset margin are never learned as noise. The floor is also never more than
:data:`QUIET_HEADROOM_DB` over that percentile of the last 3 s: noise learned from
speech at the start of a stream is overruled as soon as a pause is heard.

An utterance opens when :data:`ONSET_MIN` of the last :data:`ONSET_FRAMES` frames are
``onset_margin_db`` over the floor (judged against the floor of now, so frames heard
before the floor was known count too). Its audio starts up to ``preroll_s`` before the
onset (soft onsets such as the "s" of "stop"), never before the end of the previous
utterance or the start of the stream, and not inside the robot's voice: frames pushed
with :meth:`Endpointer.hold` (the echo after the robot spoke) are included only from
the last quiet one on, so a child who starts speaking the moment the robot stops is
heard from the start. The caller decides when it ends, from :meth:`Endpointer.quiet_for`
(the share ``end_ratio`` of the last seconds under ``energy_margin_db`` over the floor).
"""

from __future__ import annotations

import collections
import itertools
import math
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Final

import numpy as np

from adapters.speech.sphinx.audio import SAMPLE_RATE, SAMPLE_WIDTH

#: Endpointing works on 10 ms frames (the decoder's frame rate).
FRAME_S: Final = 0.01
FRAME_SAMPLES: Final = 160
FRAME_BYTES: Final = FRAME_SAMPLES * SAMPLE_WIDTH
#: Frame power is averaged over the last 50 ms before it is compared with the floor.
SMOOTH_FRAMES: Final = 5
#: An utterance opens when ONSET_MIN of the last ONSET_FRAMES frames are over the onset
#: margin (70 ms of speech within 100 ms).
ONSET_FRAMES: Final = 10
ONSET_MIN: Final = 7
#: The noise floor is this percentile of the recent levels heard outside utterances.
FLOOR_PERCENTILE: Final = 50.0
#: Noise frames needed before that floor is used (0.3 s).
MIN_NOISE_FRAMES: Final = 30
#: The floor is never above this percentile of every frame heard (speech included)
#: over the last COLD_WINDOW_FRAMES, plus QUIET_HEADROOM_DB; this is the floor, from
#: COLD_MIN_FRAMES frames on, until enough noise was heard.
COLD_PERCENTILE: Final = 10.0
QUIET_HEADROOM_DB: Final = 3.0
COLD_MIN_FRAMES: Final = 10
COLD_WINDOW_FRAMES: Final = 300
#: Within an utterance a frame is speech when it is ``energy_margin_db`` over the floor,
#: with two bounds relative to the loudest frame of the utterance so far: while the floor
#: is not settled (it may come from speech) a frame within COLD_PEAK_DROP_DB of the peak
#: is speech in any case; once it is (a quiet room's floor is far under any voice) a frame
#: more than TAIL_PEAK_DROP_DB under the peak is silence in any case (the faint decay
#: of the last word).
COLD_PEAK_DROP_DB: Final = 22.0
TAIL_PEAK_DROP_DB: Final = 40.0


@dataclass(frozen=True)
class Frame:
    """One 10 ms frame: ``sample`` its first sample's position in the stream, ``pcm``
    its bytes, ``level`` (dB re 1 LSB², smoothed), ``held`` pushed while muted."""

    sample: int
    pcm: bytes
    level: float
    held: bool = False


@dataclass(frozen=True)
class Opened:
    """An utterance began: ``frames`` from its first decoded sample (pre-roll) on;
    ``onset`` is the stream sample where speech was detected."""

    frames: tuple[Frame, ...]
    onset: int

    @property
    def first(self) -> int:
        return self.frames[0].sample if self.frames else self.onset

    @property
    def pcm(self) -> bytes:
        return b"".join(f.pcm for f in self.frames)


class NoiseFloor:
    """The noise floor (dB re 1 LSB²) from levels heard outside utterances (see the
    module docstring); NaN before :data:`COLD_MIN_FRAMES` frames were heard."""

    def __init__(self, window_s: float, onset_margin_db: float) -> None:
        self._noise: collections.deque[tuple[int, float]] = collections.deque(
            maxlen=max(MIN_NOISE_FRAMES, round(window_s / FRAME_S))
        )
        self._all: collections.deque[float] = collections.deque(maxlen=COLD_WINDOW_FRAMES)
        self._margin = onset_margin_db
        self._value = math.nan
        self._stale = True

    def heard(self, level: float) -> None:
        """Any frame of the stream (speech included): the floor never exceeds the
        quiet part of what was heard lately."""
        self._all.append(level)
        self._stale = True

    def learn(self, level: float, *, sample: int = -1, force: bool = False) -> None:
        """A frame heard outside an utterance (``sample``: its position in the stream):
        noise, unless it is louder than the floor plus the onset margin (speech that did
        not open an utterance yet) or the floor is not known yet; ``force``: noise in any
        case."""
        if not force:
            floor = self.value
            if math.isnan(floor) or level > floor + self._margin:
                return
        self._noise.append((sample, level))
        self._stale = True

    def forget_since(self, sample: int) -> None:
        """Frames learned from ``sample`` on were speech after all (an onset found when
        the ring was judged again): they are not noise."""
        kept = [(s, lv) for s, lv in self._noise if s < sample]
        if len(kept) != len(self._noise):
            self._noise.clear()
            self._noise.extend(kept)
            self._stale = True

    @property
    def settled(self) -> bool:
        """Whether the floor comes from noise heard outside utterances."""
        return len(self._noise) >= MIN_NOISE_FRAMES

    @property
    def value(self) -> float:
        if self._stale:
            values = []
            if self.settled:
                values.append(float(np.percentile([lv for _, lv in self._noise],
                                                  FLOOR_PERCENTILE)))
            if len(self._all) >= COLD_MIN_FRAMES:
                values.append(float(np.percentile(np.fromiter(self._all, float),
                                                  COLD_PERCENTILE)) + QUIET_HEADROOM_DB)
            self._value = min(values) if values else math.nan
            self._stale = False
        return self._value


class Endpointer:
    """Frames in, utterance boundaries out (see the module docstring).

    :meth:`push` takes one 10 ms frame and returns an :class:`Opened` when an utterance
    begins, the frame itself while one is in progress, ``None`` otherwise. The caller
    ends the utterance with :meth:`close` (after :meth:`quiet_for` says the speech
    stopped, or :meth:`too_long`).
    """

    def __init__(
        self, *, energy_margin_db: float, onset_margin_db: float, noise_window_s: float,
        preroll_s: float, end_ratio: float, max_utterance_s: float, max_silence_s: float,
    ) -> None:
        self.energy_margin_db = energy_margin_db
        self.onset_margin_db = onset_margin_db
        self.preroll = round(preroll_s * SAMPLE_RATE)
        self.end_ratio = end_ratio
        self.max_utterance = round(max_utterance_s * SAMPLE_RATE)
        self.floor = NoiseFloor(noise_window_s, onset_margin_db)
        self._power: collections.deque[float] = collections.deque(maxlen=SMOOTH_FRAMES)
        ring = max(ONSET_FRAMES, round(max(1.0, 2 * preroll_s) / FRAME_S))
        self._ring: collections.deque[Frame] = collections.deque(maxlen=ring)
        self._silent: collections.deque[bool] = collections.deque(
            maxlen=max(2, round(max_silence_s / FRAME_S))
        )
        self._levels: list[float] = []
        self.samples = 0  # stream position after the last frame pushed
        self.in_utterance = False
        self.first = 0  # stream sample of the utterance's first decoded sample
        self.onset = 0
        self.speech_end = 0  # stream sample after its last speech frame
        self.last_end = 0  # stream sample where the previous utterance ended
        self._judged = math.nan  # the lowest floor the ring has been judged against
        self._peak = -math.inf  # the loudest frame of the utterance in progress

    # levels --------------------------------------------------------------------

    def _level(self, pcm: bytes) -> float:
        x = np.frombuffer(pcm, dtype="<i2").astype(np.float64)
        self._power.append(float(np.dot(x, x)) / max(1, x.size))
        return 10.0 * math.log10(sum(self._power) / len(self._power) + 1.0)

    def _over(self, level: float, margin: float) -> bool:
        floor = self.floor.value
        return not math.isnan(floor) and level > floor + margin

    def _speech(self, level: float) -> bool:
        """Whether a frame of the utterance in progress is speech: over the floor plus
        ``energy_margin_db``, bounded by the utterance's peak (see
        :data:`COLD_PEAK_DROP_DB`, :data:`TAIL_PEAK_DROP_DB`)."""
        floor = self.floor.value
        if math.isnan(floor):
            return level > self._peak - COLD_PEAK_DROP_DB
        threshold = floor + self.energy_margin_db
        if self.floor.settled:
            threshold = max(threshold, self._peak - TAIL_PEAK_DROP_DB)
        else:
            threshold = min(threshold, self._peak - COLD_PEAK_DROP_DB)
        return level > threshold

    # frames --------------------------------------------------------------------

    def hold(self, pcm: bytes) -> None:
        """A frame heard while the robot's voice may still echo: kept for the pre-roll,
        never noise, never an onset."""
        self._push(pcm, held=True)

    def push(self, pcm: bytes) -> Opened | Frame | None:
        """One frame (:data:`FRAME_BYTES` bytes) of the stream."""
        frame = self._push(pcm, held=False)
        if self.in_utterance:
            self._peak = max(self._peak, frame.level)
            speech = self._speech(frame.level)
            self._silent.append(not speech)
            self._levels.append(frame.level)
            if speech:
                self.speech_end = self.samples
            return frame
        onset = self._onset()
        if onset is not None:
            return self._open(onset)
        self.floor.learn(frame.level, sample=frame.sample)
        return None

    def _onset(self) -> int | None:
        """The first loud frame of an onset window, or None. Normally only the latest
        window is judged; when the floor has dropped since the ring was last judged
        (it was unknown, or learned from speech at the start of the stream), every
        window of the ring since the last utterance is judged again."""
        floor = self.floor.value
        if math.isnan(floor):
            return None
        if math.isnan(self._judged) or floor < self._judged - 1.0:
            frames = [f for f in self._ring if f.sample >= self.last_end]
        else:
            frames = list(self._ring)[-ONSET_FRAMES:]
        self._judged = floor if math.isnan(self._judged) else min(self._judged, floor)
        loud = [not f.held and f.level > floor + self.onset_margin_db for f in frames]
        for i in range(max(0, len(frames) - ONSET_FRAMES) + 1):
            window = loud[i : i + ONSET_FRAMES]
            if sum(window) >= ONSET_MIN:
                return frames[i + window.index(True)].sample
        return None

    def _push(self, pcm: bytes, *, held: bool) -> Frame:
        if len(pcm) != FRAME_BYTES:
            raise ValueError(f"a frame is {FRAME_BYTES} bytes, got {len(pcm)}")
        frame = Frame(self.samples, pcm, self._level(pcm), held)
        self.samples += FRAME_SAMPLES
        self._ring.append(frame)
        if not held:
            self.floor.heard(frame.level)
        return frame

    def _open(self, onset: int) -> Opened:
        self.floor.forget_since(onset)
        # Before the floor is settled the onset may be late (the floor came from speech):
        # everything since the previous utterance is decoded.
        first = max(self.last_end, onset - self.preroll) if self.floor.settled else self.last_end
        frames = [f for f in self._ring if f.sample >= first]
        quiet_held = [i for i, f in enumerate(frames) if f.held and f.sample < onset
                      and not self._over(f.level, self.energy_margin_db)]
        if quiet_held:  # the robot's echo: start after its last quiet frame
            frames = frames[quiet_held[-1] + 1 :]
        self.in_utterance = True
        self.onset = onset
        self.first = frames[0].sample if frames else onset
        self._peak = max((f.level for f in frames), default=-math.inf)
        self._silent.clear()
        self._silent.extend(not self._speech(f.level) for f in frames if f.sample >= onset)
        self._levels = [f.level for f in frames]
        self.speech_end = self.samples
        return Opened(tuple(frames), onset)

    # the utterance in progress -------------------------------------------------

    @property
    def levels(self) -> list[float]:
        """The level of each frame of the utterance in progress, from its first decoded
        sample on (dB re 1 LSB², smoothed)."""
        return list(self._levels)

    def quiet_for(self, seconds: float) -> bool:
        """Whether ``end_ratio`` of the last ``seconds`` of the utterance were quiet."""
        n = max(1, round(seconds / FRAME_S))
        if len(self._silent) < n:
            return False
        quiet = sum(itertools.islice(reversed(self._silent), n))
        return quiet >= math.ceil(self.end_ratio * n - 1e-9)

    def last_quiet(self) -> bool:
        """Whether the last frame of the utterance was quiet."""
        return bool(self._silent) and self._silent[-1]

    def too_long(self) -> bool:
        """Whether the utterance has lasted ``max_utterance_s``."""
        return self.samples - self.first > self.max_utterance

    def close(self, *, learn: bool = False) -> None:
        """End the utterance; ``learn``: its levels were noise after all (an utterance
        that never ended is a change of the background)."""
        if learn:
            for lv in self._levels:
                self.floor.learn(lv, force=True)
        self.in_utterance = False
        self._levels = []
        self.last_end = self.samples
        self._judged = self.floor.value

    def reset(self) -> None:
        """Forget the utterance in progress and the audio heard so far (the noise floor
        stays): the robot speaks."""
        self.in_utterance = False
        self._levels = []
        self._ring.clear()
        self._power.clear()
        self.last_end = self.samples
        self._judged = self.floor.value

    def skip(self, samples: int) -> None:
        """Advance the stream position by ``samples`` not pushed (a partial frame)."""
        self.samples += samples

    @staticmethod
    def frames_of(pcm: bytes) -> Iterable[bytes]:
        for i in range(0, len(pcm) - FRAME_BYTES + 1, FRAME_BYTES):
            yield pcm[i : i + FRAME_BYTES]
