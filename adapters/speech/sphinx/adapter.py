"""The pocketsphinx speech-in adapter: audio source → recogniser → ``speech/heard``."""

from __future__ import annotations

import logging
import sys
import threading
import time
from collections.abc import Iterator
from typing import Any, BinaryIO

from adapters.base import AdapterContext, BusPort, FatalAdapterError, NotReady
from adapters.messages import SUFFIX_HEARD, SUFFIX_SPEAKING, Speaking, Utterance
from adapters.speech.sphinx.audio import (
    CHANNELS,
    SAMPLE_RATE,
    SAMPLE_WIDTH,
    audio_info,
    read_chunks,
)
from adapters.speech.sphinx.guard import OPEN, SPEAKING, SpeakingGuard
from adapters.speech.sphinx.recognizer import CommandRecognizer, Recognition
from adapters.speech.sphinx.settings import SphinxSettings

log = logging.getLogger(__name__)

#: Microphone block: 30 ms.
MIC_BLOCK = 480


class SphinxSpeechIn:
    """Hears commands in a microphone, a sound file or raw PCM on stdin and publishes
    them as ``Utterance(text, lang, confidence, source="pocketsphinx")``.

    Every source goes through the same :class:`CommandRecognizer`. While the robot
    speaks (``speech/speaking``) audio is dropped and an utterance in progress is
    abandoned; for ``speaking_tail_s`` after, audio is kept as pre-roll but opens no
    utterance (:meth:`CommandRecognizer.hold`).
    """

    def __init__(
        self,
        settings: SphinxSettings,
        bus: BusPort,
        ctx: AdapterContext,
        *,
        stream: BinaryIO | None = None,
    ) -> None:
        self.settings = settings
        self.bus = bus
        self.ctx = ctx
        self._stream = stream
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._mic: Any = None
        self.guard = SpeakingGuard(settings.speaking_tail_s, settings.max_speaking_s)
        self.recognizer = CommandRecognizer(
            settings,
            jsgf=ctx.grammar_jsgf,
            phrases=ctx.grammar_phrases,
            parse_intent=ctx.parse_intent,
        )
        self.published: int = 0
        self.rejected: int = 0
        self.finished = threading.Event()

    def setup(self) -> None:
        s = self.settings
        if s.source == "wav":
            if not s.wav:
                raise FatalAdapterError("speech_in.source is wav but speech_in.wav is not set")
            audio_info(s.wav)
        if s.source == "microphone":
            self._mic = self._open_microphone()
        self.recognizer.setup()
        self.bus.subscribe(SUFFIX_SPEAKING, Speaking, self.guard.on_speaking)
        self.bus.declare_alive("speech_in")
        self._thread = threading.Thread(target=self._run, name="naomi-sphinx", daemon=True)
        self._thread.start()

    def close(self) -> None:
        self._stop.set()
        if self._mic is not None:
            try:
                self._mic.stop()
                self._mic.close()
            except Exception as err:  # the device may already be gone
                log.debug("closing the microphone: %s", err)
        if self._thread is not None and self._thread is not threading.current_thread():
            # a blocking read on stdin cannot be interrupted; the thread is a daemon
            self._thread.join(timeout=2.0)
        self._thread = None

    # sources -------------------------------------------------------------------

    def _open_microphone(self) -> Any:
        try:
            import sounddevice  # type: ignore[import-untyped, import-not-found, unused-ignore]
        except ImportError as err:
            raise NotReady(
                "no microphone support: the sounddevice package is not installed "
                "(pip install sounddevice), or use source: stdin with arecord"
            ) from err
        except OSError as err:  # PortAudio missing
            raise NotReady(
                f"no microphone support ({err}); install PortAudio (apt install "
                "libportaudio2) or use source: stdin: arecord -f S16_LE -r 16000 -c 1 | "
                "naomi adapter speech-in --stdin"
            ) from err
        try:
            sounddevice.query_devices(self.settings.device, kind="input")
            return sounddevice.RawInputStream(
                samplerate=SAMPLE_RATE, channels=CHANNELS, dtype="int16",
                blocksize=MIC_BLOCK, device=self.settings.device,
            )
        except Exception as err:  # PortAudioError, ValueError: no such device
            raise NotReady(f"no sound input device ({err})") from err

    def _chunks(self) -> Iterator[bytes]:
        s = self.settings
        if s.source == "wav":
            assert s.wav is not None
            start = time.monotonic()
            fed = 0.0
            for chunk in read_chunks(s.wav):
                if self._stop.is_set():
                    return
                if s.realtime:
                    fed += len(chunk) / (SAMPLE_RATE * SAMPLE_WIDTH)
                    delay = start + fed - time.monotonic()
                    if delay > 0 and self._stop.wait(delay):
                        return
                yield chunk
        elif s.source == "stdin":
            stream = self._stream if self._stream is not None else sys.stdin.buffer
            while not self._stop.is_set():
                data = stream.read(2 * MIC_BLOCK * SAMPLE_WIDTH)
                if not data:
                    return
                yield data
        else:
            mic = self._mic
            mic.start()
            while not self._stop.is_set():
                data, overflowed = mic.read(MIC_BLOCK)
                if overflowed:
                    log.debug("microphone overflow")
                yield bytes(data)

    def _run(self) -> None:
        rec = self.recognizer
        try:
            for chunk in self._chunks():
                state = self.guard.state()
                if state == SPEAKING:
                    if rec.in_utterance:
                        log.debug("robot speaking: utterance in progress dropped")
                    rec.reset()
                    continue
                if state != OPEN:
                    rec.hold(chunk)  # the tail: pre-roll only
                    continue
                for r in rec.feed(chunk):
                    self._emit(r)
            if not self._stop.is_set():
                for r in rec.finish():
                    self._emit(r)
        except FatalAdapterError as err:
            log.error("speech input stopped: %s", err)
        except Exception:
            log.exception("speech input crashed")
        finally:
            self.finished.set()

    def _emit(self, r: Recognition) -> None:
        if not r.accepted:
            self.rejected += 1
            log.info("not a command (rejected %r: %s)", r.hypothesis, r.reason)
            return
        self.published += 1
        log.info("heard %r (%s, confidence %.2f)", r.text, r.intent, r.confidence)
        self.bus.publish(
            SUFFIX_HEARD,
            Utterance(
                text=r.text, lang=self.settings.lang, confidence=round(r.confidence, 4),
                source="pocketsphinx",
            ),
        )
