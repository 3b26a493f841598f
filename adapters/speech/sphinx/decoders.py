"""The pocketsphinx searches run over each utterance: the command grammar and a free
phone loop of the same acoustic model (the yardstick of the rejection)."""

from __future__ import annotations

import logging
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from adapters.base import FatalAdapterError, import_optional
from adapters.speech.sphinx.audio import SAMPLE_RATE
from adapters.speech.sphinx.automaton import GrammarState, is_filler
from adapters.speech.sphinx.jsgf import drop_words, grammar_words
from adapters.speech.sphinx.settings import SphinxSettings

log = logging.getLogger(__name__)

#: Seed of the dither noise (the same audio always gives the same result).
DITHER_SEED = 1


@dataclass(frozen=True)
class Segment:
    """One word (grammar) or phone (phone loop) of a best path: frames ``start`` to
    ``end`` inclusive (10 ms), ``score`` its acoustic log-likelihood (the model's
    log base, see ``Decoder.get_logmath``)."""

    word: str
    start: int
    end: int
    score: float

    @property
    def frames(self) -> int:
        return self.end - self.start + 1


@dataclass(frozen=True)
class Decoded:
    """The two best paths over one utterance: ``text`` the grammar's words (empty when
    the search found none), ``words`` its segments with silences and fillers,
    ``phones`` the phone loop's; ``frames`` the utterance's feature frames;
    ``word_phones`` the number of phones of each of ``words`` in the dictionary (0 for
    silences and fillers; empty when not known)."""

    text: str
    words: tuple[Segment, ...]
    phones: tuple[Segment, ...]
    frames: int
    word_phones: tuple[int, ...] = ()


def _segments(logmath: Any, decoder: Any) -> tuple[Segment, ...]:
    out = []
    for seg in decoder.seg() or ():
        if seg.word.startswith("(") or seg.end_frame < seg.start_frame:
            continue  # (NULL) transitions
        score = float(logmath.log(seg.ascore)) if seg.ascore > 0 else -1e9
        out.append(Segment(seg.word, int(seg.start_frame), int(seg.end_frame), score))
    return tuple(out)


def fsg_text(fsg: Any) -> str:
    """The text form of a pocketsphinx ``FsgModel`` (it can only write to a file)."""
    with tempfile.TemporaryDirectory(prefix="naomi-fsg-") as tmp:
        path = os.path.join(tmp, "grammar.fsg")
        fsg.writefile(path)
        return Path(path).read_text(encoding="utf-8", errors="replace")


class Searches:
    """The grammar search and the phone loop, fed the same audio.

    ``start()``, ``process(pcm)`` (any number of times), ``end()`` → :class:`Decoded`;
    ``partial()`` is the grammar's best words so far. ``batch(pcm)`` decodes a whole
    utterance at once (normalised on itself). :meth:`setup` loads the model and the
    grammar (``FatalAdapterError`` when they are wrong).
    """

    def __init__(self, settings: SphinxSettings, grammar: str) -> None:
        self.settings = settings
        self.grammar = grammar
        self.dropped_words: list[str] = []
        self.state: GrammarState | None = None
        self._grammar: Any = None
        self._phones: Any = None
        self._logmath: Any = None

    def _options(self) -> dict[str, Any]:
        s = self.settings
        # The model's feat.params asks for batch CMN: pocketsphinx then normalises a whole
        # utterance on itself (process_raw with full_utt) and keeps a running estimate
        # when audio is streamed.
        kwargs: dict[str, Any] = {
            "lm": None,
            "loglevel": "FATAL",
            "bestpath": False,
            "samprate": SAMPLE_RATE,
            "compallsen": True,  # every senone each frame: the scores compare two searches
            "dither": s.dither,
            "seed": DITHER_SEED,
        }
        kwargs.update(s.decoder_options)
        if s.model_dir:
            if not (Path(s.model_dir) / "mdef").is_file():
                raise FatalAdapterError(
                    f"speech_in.model_dir {s.model_dir!r} is not an acoustic model directory "
                    "(expected a folder holding mdef, means, variances, feat.params)"
                )
            kwargs["hmm"] = s.model_dir
        if s.dictionary:
            if not Path(s.dictionary).is_file():
                raise FatalAdapterError(
                    f"speech_in.dictionary {s.dictionary!r} does not exist (expected a "
                    "pronunciation dictionary: one 'word PH O NE S' per line)"
                )
            kwargs["dict"] = s.dictionary
        return kwargs

    def setup(self) -> None:
        ps: Any = import_optional("pocketsphinx", "asr")
        kwargs = self._options()
        try:
            decoder = ps.Decoder(**kwargs)
        except (RuntimeError, ValueError) as err:
            raise FatalAdapterError(f"pocketsphinx could not load its model: {err}") from err
        self.grammar = self._prepare(decoder, self.grammar)
        try:
            decoder.add_jsgf_string("naomi", self.grammar)
            decoder.activate_search("naomi")
        except (RuntimeError, ValueError) as err:
            raise FatalAdapterError(f"pocketsphinx refused the command grammar: {err}") from err
        self.state = GrammarState(fsg_text(decoder.get_fsg("naomi")))
        try:
            phones = ps.Decoder(**kwargs)
            phones.add_allphone_file("naomi_phones", None)
            phones.activate_search("naomi_phones")
        except (RuntimeError, ValueError) as err:
            raise FatalAdapterError(
                f"pocketsphinx could not build the phone loop of its model: {err}"
            ) from err
        self._grammar = decoder
        self._phones = phones
        self._logmath = decoder.get_logmath()

    def _prepare(self, decoder: Any, grammar: str) -> str:
        """Add missing pronunciations and drop the phrases with unknown words."""
        s = self.settings
        words = set(grammar_words(grammar))
        for word in sorted(words):
            if decoder.lookup_word(word) is None and word in s.pronunciations:
                try:
                    decoder.add_word(word, s.pronunciations[word], False)
                except RuntimeError as err:
                    raise FatalAdapterError(
                        f"speech_in.pronunciations[{word!r}] = {s.pronunciations[word]!r} "
                        f"is not valid for this acoustic model: {err}"
                    ) from err
        unknown = sorted(w for w in words if decoder.lookup_word(w) is None)
        if unknown:
            log.warning(
                "grammar words not in the pronunciation dictionary (their phrases are left "
                "out; add them under speech_in.pronunciations): %s", ", ".join(unknown)
            )
            grammar = drop_words(grammar, set(unknown))
            self.dropped_words = unknown
        return grammar

    # one utterance -------------------------------------------------------------

    def start(self) -> None:
        self._grammar.start_utt()
        self._phones.start_utt()

    def process(self, pcm: bytes) -> None:
        if pcm:
            self._grammar.process_raw(pcm, False, False)
            self._phones.process_raw(pcm, False, False)

    def partial(self) -> list[str]:
        """The grammar's best words so far (fillers included)."""
        hyp = self._grammar.hyp()
        return hyp.hypstr.split() if hyp is not None else []

    def end(self) -> Decoded:
        self._grammar.end_utt()
        self._phones.end_utt()
        return self._result()

    def abort(self) -> None:
        """End the utterance in progress without a result."""
        self._grammar.end_utt()
        self._phones.end_utt()

    def batch_grammar(self, pcm: bytes) -> list[str]:
        """The grammar's words for ``pcm`` decoded whole (a trial before the end)."""
        d = self._grammar
        d.start_utt()
        if pcm:
            d.process_raw(pcm, False, True)
        d.end_utt()
        return self.partial()

    def batch(self, pcm: bytes, *, grammar: bool = True) -> Decoded:
        """Both searches over ``pcm`` decoded whole; ``grammar=False`` keeps the
        grammar's result of the last :meth:`batch_grammar` of the same audio."""
        for d in (self._grammar, self._phones) if grammar else (self._phones,):
            d.start_utt()
            if pcm:
                d.process_raw(pcm, False, True)
            d.end_utt()
        return self._result()

    def _result(self) -> Decoded:
        hyp = self._grammar.hyp()
        text = " ".join(hyp.hypstr.split()) if hyp is not None else ""
        words = _segments(self._logmath, self._grammar) if hyp is not None else ()
        return Decoded(
            text=text,
            words=words,
            phones=_segments(self._logmath, self._phones),
            frames=int(self._grammar.n_frames()),
            word_phones=tuple(self.phone_count(w.word) for w in words),
        )

    def phone_count(self, word: str) -> int:
        """Phones of ``word`` (a variant such as ``recording(2)`` included) in the
        dictionary; 0 for silences, fillers and unknown words."""
        if is_filler(word) or self._grammar is None:
            return 0
        pron = self._grammar.lookup_word(word)
        return len(pron.split()) if pron else 0
