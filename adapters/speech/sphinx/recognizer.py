"""Commands in a stream of audio: endpointer → grammar search → rejection.

:class:`CommandRecognizer` has no bus and no threads; the adapter, ``naomi listen``,
the audio tests and ``bench/asr.py`` all go through it. From the onset on, audio goes
to the decoders as it arrives, so that little is left to compute when speech stops.
The trailing silence that ends an utterance depends on the grammar's partial
hypothesis: ``command_silence_s`` after a whole command that no longer one continues,
``prefix_silence_s`` after a whole command that a longer one does ("stop" → "stop the
robot"), ``end_silence_s`` otherwise (out-of-grammar speech then stays one utterance
for the rejection). While the noise floor is not settled (speech from the first sample of
a stream), only a whole command ends after ``prefix_silence_s``, anything else after
``end_silence_s``. Cepstral mean normalisation (``cmn: live``) runs across
utterances; the first ``warmup_utterances`` are decoded whole at their end to seed it;
``cmn: batch`` decodes every utterance that way.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path

from adapters.base import FatalAdapterError
from adapters.speech.sphinx.audio import SAMPLE_RATE, SAMPLE_WIDTH, read_chunks
from adapters.speech.sphinx.automaton import GrammarState, is_filler
from adapters.speech.sphinx.decoders import Decoded, Searches
from adapters.speech.sphinx.endpoint import (
    FRAME_BYTES,
    FRAME_S,
    FRAME_SAMPLES,
    Endpointer,
    Frame,
    Opened,
)
from adapters.speech.sphinx.jsgf import grammar_from_phrases
from adapters.speech.sphinx.rejection import Rejection, Scores, score
from adapters.speech.sphinx.settings import SphinxSettings

log = logging.getLogger(__name__)

ParseIntent = Callable[[str], tuple[str | None, str | None]]


@dataclass(frozen=True)
class Recognition:
    """One decoded utterance.

    ``hypothesis`` is the grammar's best path, ``text`` the same when accepted and ``""``
    when rejected; ``intent``/``argument`` come from the grammar's parser (None when
    rejected); ``reason`` says why (``"accepted"`` or the threshold that failed). Times
    are seconds of audio from the start of the stream: ``start_s`` / ``end_s`` the
    speech the endpointer found, ``decided_s`` the end of the chunk after which the
    result was ready; ``compute_s`` is the wall time spent on that last chunk and the
    search's end (the latency after the endpoint when audio arrives in real time).
    ``scores`` are what the rejection judged; ``frames`` counts 10 ms feature frames;
    ``decoded`` holds both searches' paths, ``region`` the endpointer's speech frames
    within them and ``levels`` the level of each of their frames (to score them again).
    """

    text: str
    hypothesis: str
    intent: str | None
    argument: str | None
    confidence: float
    accepted: bool
    start_s: float
    end_s: float
    decided_s: float
    compute_s: float
    frames: int
    scores: Scores
    reason: str = ""
    decoded: Decoded | None = dataclasses.field(default=None, repr=False)
    region: tuple[int, int] = (0, 0)
    levels: tuple[float, ...] = dataclasses.field(default=(), repr=False)

    @property
    def waited_s(self) -> float:
        """Audio heard after the end of speech before the result was decided."""
        return self.decided_s - self.end_s

    def explain(self) -> dict[str, object]:
        """The scores behind the decision, for people (``naomi listen --explain``)."""
        sc = self.scores
        return {
            "hypothesis": self.hypothesis,
            "accepted": self.accepted,
            "reason": self.reason,
            "confidence": round(self.confidence, 4),
            "phone_ratio": _round(sc.phone_ratio),
            "worst_word": _round(sc.worst_word),
            "unexplained": round(sc.unexplained, 3),
            "outside": round(sc.outside, 3),
            "phones": sc.phones,
            "english_ratio": _round(sc.english_ratio),
            "english_overlap": round(sc.english_overlap, 3),
            "english_total": _round(sc.english_total),
            "english": " ".join(e.word for e in self.decoded.english
                                if not is_filler(e.word)) if self.decoded else "",
            "words": [{"word": w, "score": r} for w, r in sc.word_scores],
            "speech_s": [round(self.start_s, 3), round(self.end_s, 3)],
            "decided_s": round(self.decided_s, 3),
        }


def _round(x: float) -> float | None:
    return round(x, 2) if math.isfinite(x) else None


class CommandRecognizer:
    """Endpointing + grammar decoding + rejection over a stream of 16 kHz S16_LE mono.

    ``feed(pcm)`` takes any amount of audio and returns the utterances decided in it;
    ``finish()`` ends the stream; ``hold(pcm)`` takes audio that may not open an
    utterance (the robot's echo) but may be its pre-roll; ``reset()`` drops the
    utterance in progress (the robot speaks). The grammar is ``jsgf`` (from
    ``fsm/commands.py``) or, when empty, one built from the keyword list ``phrases``;
    ``parse_intent`` maps the words heard to (intent, argument).
    """

    def __init__(
        self,
        settings: SphinxSettings,
        *,
        jsgf: str = "",
        phrases: Iterable[str] = (),
        parse_intent: ParseIntent | None = None,
    ) -> None:
        self.settings = settings
        self._jsgf = jsgf
        self._phrases = tuple(phrases)
        self._parse = parse_intent
        self.rejection = Rejection(settings)
        self._searches: Searches | None = None
        self._ep = self._endpointer()
        self._buf = b""
        self._batch = False
        self._decoded = 0
        self._audio = bytearray()  # batch: the utterance so far; live: not yet decoded
        self._trial: tuple[int, str] | None = None  # batch: (bytes decoded, status)
        self._trials = 0  # batch: silence thresholds decoded at since the last speech

    def _endpointer(self) -> Endpointer:
        s = self.settings
        return Endpointer(
            energy_margin_db=s.energy_margin_db, onset_margin_db=s.onset_margin_db,
            noise_window_s=s.noise_window_s, preroll_s=s.preroll_s, end_ratio=s.end_ratio,
            max_utterance_s=s.max_utterance_s, max_silence_s=s.end_silence_s,
        )

    @property
    def grammar(self) -> str:
        """The grammar as loaded (phrases with unknown words left out)."""
        return self._searches.grammar if self._searches is not None else ""

    @property
    def dropped_words(self) -> list[str]:
        return self._searches.dropped_words if self._searches is not None else []

    # setup ---------------------------------------------------------------------

    def setup(self) -> None:
        """Load the model and the grammar (``FatalAdapterError`` if they are wrong)."""
        s = self.settings
        if not s.command_silence_s <= s.prefix_silence_s <= s.end_silence_s:
            raise FatalAdapterError(
                f"speech_in.end_silence_s={s.end_silence_s} is too short: the silences must "
                f"grow command_silence_s ({s.command_silence_s}) <= prefix_silence_s "
                f"({s.prefix_silence_s}) <= end_silence_s"
            )
        if math.ceil(s.end_ratio * round(s.command_silence_s / FRAME_S)) < 2:
            raise FatalAdapterError(
                f"speech_in.command_silence_s={s.command_silence_s} with end_ratio="
                f"{s.end_ratio} is too short (less than two 10 ms frames of silence)"
            )
        grammar = self._jsgf or grammar_from_phrases(self._phrases)
        if not grammar.strip():
            raise FatalAdapterError(
                "no command grammar: the application must hand the recogniser "
                "AdapterContext.grammar_jsgf or grammar_phrases (from fsm/commands.py)"
            )
        searches = Searches(s, grammar)
        searches.setup()
        self._searches = searches

    # streaming -----------------------------------------------------------------

    @property
    def in_utterance(self) -> bool:
        return self._ep.in_utterance

    @property
    def noise_floor_db(self) -> float:
        """The current noise floor (dB re 1 LSB², NaN before any audio was heard)."""
        return self._ep.floor.value

    def _ready(self) -> Searches:
        if self._searches is None:
            raise RuntimeError("CommandRecognizer used before setup()")
        return self._searches

    def feed(self, pcm: bytes) -> list[Recognition]:
        """Feed audio; return the utterances decided in it. Their ``decided_s`` is the end
        of ``pcm`` (a chunk arrives whole) and ``compute_s`` the wall time from this
        call until the result was ready."""
        searches = self._ready()
        t0 = time.perf_counter()
        out: list[Recognition] = []
        self._buf += pcm
        n = len(self._buf) - len(self._buf) % FRAME_BYTES
        frames, self._buf = self._buf[:n], self._buf[n:]
        for frame in Endpointer.frames_of(frames):
            result = self._frame(frame, t0)
            if result is not None:
                out.append(result)
        if self._ep.in_utterance and not self._batch and self._audio:
            searches.process(bytes(self._audio))  # keep the search up to date
            self._audio = bytearray()
        chunk_end = self._ep.samples / SAMPLE_RATE
        return [dataclasses.replace(r, decided_s=chunk_end) for r in out]

    def hold(self, pcm: bytes) -> None:
        """Audio heard just after the robot spoke: pre-roll only (see the endpointer)."""
        self._ready()
        if self._ep.in_utterance:
            self.reset()
        self._buf += pcm
        n = len(self._buf) - len(self._buf) % FRAME_BYTES
        frames, self._buf = self._buf[:n], self._buf[n:]
        for frame in Endpointer.frames_of(frames):
            self._ep.hold(frame)

    def finish(self) -> list[Recognition]:
        """End of the stream: decide the utterance in progress (if any)."""
        if self._searches is None:
            return []
        t0 = time.perf_counter()
        out: list[Recognition] = []
        rest, self._buf = self._buf, b""
        if self._ep.in_utterance:
            self._audio += rest
            self._ep.skip(len(rest) // SAMPLE_WIDTH)
            out.append(self._end(t0))
        else:
            self._ep.skip(len(rest) // SAMPLE_WIDTH)
        self._ep.reset()
        return out

    def reset(self) -> None:
        """Drop the utterance in progress and any buffered audio (the robot speaks)."""
        if self._ep.in_utterance and not self._batch and self._searches is not None:
            self._searches.abort()
        self._audio = bytearray()
        self._buf = b""
        self._ep.reset()

    # frames --------------------------------------------------------------------

    def _frame(self, pcm: bytes, t0: float) -> Recognition | None:
        s = self.settings
        ev = self._ep.push(pcm)
        if ev is None:
            return None
        if isinstance(ev, Opened):
            self._open(ev)
            return None
        assert isinstance(ev, Frame)
        self._audio += pcm
        if not self._ep.last_quiet():
            self._trials = 0  # batch: new speech, the trial decodes are stale
        if self._ep.too_long():
            return self._end(t0, learn=True)
        if not self._ep.last_quiet() or not self._ep.quiet_for(s.command_silence_s):
            return None
        status = self._status()
        if self._ep.floor.settled:
            need = {
                GrammarState.COMPLETE: s.command_silence_s,
                GrammarState.EXTENDABLE: s.prefix_silence_s,
            }.get(status, s.end_silence_s)
        else:  # speech from the start of the stream: the floor may still be too high, a
            # dip inside a word may look like silence, so a whole command waits longer
            need = (s.prefix_silence_s
                    if status in (GrammarState.COMPLETE, GrammarState.EXTENDABLE)
                    else s.end_silence_s)
        if self._ep.quiet_for(need):
            return self._end(t0)
        return None

    def _open(self, ev: Opened) -> None:
        s = self.settings
        self._audio = bytearray(ev.pcm)
        self._trial = None
        self._trials = 0
        self._batch = s.cmn == "batch" or self._decoded < s.warmup_utterances
        if not self._batch:
            searches = self._ready()
            searches.start()
            searches.process(bytes(self._audio))
            self._audio = bytearray()

    def _status(self) -> str:
        """Where the grammar's best hypothesis so far stands in it."""
        searches = self._ready()
        assert searches.state is not None
        if not self._batch:
            if self._audio:
                searches.process(bytes(self._audio))
                self._audio = bytearray()
            status = searches.state.status(searches.partial())
            if status in (GrammarState.PARTIAL, GrammarState.NONE):
                # the best path of the moment may be matching the silence after the
                # speech to the next word of a longer command: judge the words that
                # began while there was speech
                ep = self._ep
                spoken = searches.partial(before=round((ep.speech_end - ep.first)
                                                       / FRAME_SAMPLES))
                status = searches.state.status(spoken)
            return status
        # batch: decode what there is, once per silence threshold reached since the
        # last speech frame
        due = 2 if self._ep.quiet_for(self.settings.prefix_silence_s) else 1
        if self._trials < due or self._trial is None:
            self._trials = due
            words = searches.batch_grammar(bytes(self._audio))
            self._trial = (len(self._audio), searches.state.status(words))
        return self._trial[1]

    def _end(self, t0: float, *, learn: bool = False) -> Recognition:
        searches = self._ready()
        ep = self._ep
        if self._batch:  # the whole utterance at once, normalised on itself
            fresh = self._trial is not None and self._trial[0] == len(self._audio)
            decoded = searches.batch(bytes(self._audio), grammar=not fresh)
        else:
            if self._audio:
                searches.process(bytes(self._audio))
            decoded = searches.end()
        self._audio = bytearray()
        self._decoded += 1
        first, onset, speech_end = ep.first, ep.onset, max(ep.speech_end, ep.onset)
        levels = tuple(ep.levels)
        ep.close(learn=learn)
        region = (round((onset - first) / FRAME_SAMPLES),
                  round((speech_end - first) / FRAME_SAMPLES))
        return self._judge(decoded, region=region, levels=levels, onset=onset,
                           speech_end=speech_end, t0=t0)

    def _judge(
        self, decoded: Decoded, *, region: tuple[int, int], levels: tuple[float, ...],
        onset: int, speech_end: int, t0: float,
    ) -> Recognition:
        text = " ".join(w for w in decoded.text.split() if not is_filler(w))
        scores = score(decoded, levels) if text else Scores.empty()
        intent, argument = self._parse(text) if (self._parse and text) else (None, None)
        if self._parse is None and text:
            intent = text  # no parser: the phrase itself
        decision = self.rejection.decide(text, intent, scores)
        ok = decision.accepted
        return Recognition(
            text=text if ok else "",
            hypothesis=text,
            intent=intent if ok and self._parse is not None else None,
            argument=argument if ok else None,
            confidence=decision.confidence,
            accepted=ok,
            start_s=onset / SAMPLE_RATE,
            end_s=speech_end / SAMPLE_RATE,
            decided_s=self._ep.samples / SAMPLE_RATE,
            compute_s=time.perf_counter() - t0,
            frames=decoded.frames,
            scores=scores,
            reason=decision.reason,
            decoded=decoded,
            region=region,
            levels=levels,
        )

    # whole files ---------------------------------------------------------------

    def new_stream(self) -> None:
        """Forget the stream heard so far (noise floor included): the next audio is
        another recording. The decoders' running normalisation stays."""
        self.reset()
        self._ep = self._endpointer()

    def decode_pcm(self, pcm: bytes, chunk_s: float = 0.03) -> list[Recognition]:
        """Every utterance of ``pcm`` (16 kHz S16_LE mono), a new stream
        (:meth:`new_stream`), fed in chunks of ``chunk_s``; times are seconds from the
        start of ``pcm``."""
        self.new_stream()
        offset = self._ep.samples / SAMPLE_RATE
        step = max(SAMPLE_WIDTH, int(chunk_s * SAMPLE_RATE) * SAMPLE_WIDTH)
        out: list[Recognition] = []
        for i in range(0, len(pcm), step):
            out.extend(self.feed(pcm[i : i + step]))
        out.extend(self.finish())
        return [_shift(r, offset) for r in out]

    def decode_wav(self, path: str | Path) -> list[Recognition]:
        """Every utterance of a sound file (any rate, channels: converted), a new stream,
        decoded as fast as possible; times are seconds from the start of the file."""
        self.new_stream()
        offset = self._ep.samples / SAMPLE_RATE
        out: list[Recognition] = []
        for chunk in read_chunks(path):
            out.extend(self.feed(chunk))
        out.extend(self.finish())
        return [_shift(r, offset) for r in out]


def _shift(r: Recognition, offset: float) -> Recognition:
    return dataclasses.replace(
        r, start_s=r.start_s - offset, end_s=r.end_s - offset, decided_s=r.decided_s - offset
    )
