"""The pocketsphinx searches run over each utterance: the command grammar, a free phone
loop of the same acoustic model and a search over everyday English words (the general
language model restricted to its most frequent words and the grammar's: the
yardsticks of the rejection)."""

from __future__ import annotations

import functools
import logging
import os
import re
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Final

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
    """The best paths over one utterance: ``text`` the grammar's words (empty when
    the search found none), ``words`` its segments with silences and fillers,
    ``phones`` the phone loop's, ``english`` the everyday-word search's (empty when it
    is off, ``word_search: 0``); ``frames`` the utterance's feature frames;
    ``word_phones`` the number of phones of each of ``words`` in the dictionary (0 for
    silences and fillers; empty when not known)."""

    text: str
    words: tuple[Segment, ...]
    phones: tuple[Segment, ...]
    frames: int
    word_phones: tuple[int, ...] = ()
    english: tuple[Segment, ...] = ()


def _segments(logmath: Any, decoder: Any) -> tuple[Segment, ...]:
    out = []
    for seg in decoder.seg() or ():
        if seg.word.startswith("(") or seg.end_frame < seg.start_frame:
            continue  # (NULL) transitions
        score = float(logmath.log(seg.ascore)) if seg.ascore > 0 else -1e9
        out.append(Segment(seg.word, int(seg.start_frame), int(seg.end_frame), score))
    return tuple(out)


def default_lm() -> str:
    """The general US English language model that ships with pocketsphinx."""
    ps: Any = import_optional("pocketsphinx", "asr")
    return os.path.join(ps.get_model_path(), "en-us", "en-us.lm.bin")


def default_dictionary() -> str:
    """The pronunciation dictionary that ships with pocketsphinx."""
    ps: Any = import_optional("pocketsphinx", "asr")
    return os.path.join(ps.get_model_path(), "en-us", "cmudict-en-us.dict")


_VARIANT = re.compile(r"\(\d+\)$")


def base_word(word: str) -> str:
    """A dictionary word without its variant mark (``read(2)`` → ``read``)."""
    return _VARIANT.sub("", word)


#: The shipped list: the most frequent words of the default model and dictionary
#: (:func:`write_english_words`), so that no start-up ranks 130 000 words again.
ENGLISH_WORDS: Final = Path(__file__).with_name("english_words.txt")


@functools.lru_cache(maxsize=4)
def frequent_words(lm_path: str, dict_path: str, n: int) -> tuple[str, ...]:
    """The ``n`` words of the dictionary at ``dict_path`` that the n-gram model at
    ``lm_path`` finds most probable alone (unigram), most probable first (ties in
    alphabetical order)."""
    ps: Any = import_optional("pocketsphinx", "asr")
    try:
        lm = ps.NGramModel(ps.Config(loglevel="FATAL"), ps.LogMath(), lm_path)
    except (RuntimeError, ValueError) as err:
        raise FatalAdapterError(
            f"speech_in.general_lm {lm_path!r} is not an n-gram language model: {err}"
        ) from err
    text = Path(dict_path).read_text(encoding="utf-8", errors="replace")
    words = {base_word(line.split(None, 1)[0]) for line in text.splitlines()
             if line.strip() and not line.startswith(";")}
    probs = sorted(((lm.prob([w]), w) for w in words if not w.startswith("<")),
                   key=lambda t: (-t[0], t[1]))
    return tuple(w for p, w in probs[:n] if p > _UNKNOWN_PROB)


#: What ``NGramModel.prob`` returns for a word the model does not know.
_UNKNOWN_PROB: Final = -536870912


def english_words(lm_path: str, dict_path: str, n: int) -> tuple[str, ...]:
    """:func:`frequent_words`, read from :data:`ENGLISH_WORDS` for pocketsphinx's own
    model and dictionary (``n`` up to its length)."""
    own = (os.path.samefile(lm_path, default_lm())
           and os.path.samefile(dict_path, default_dictionary()))
    if own and ENGLISH_WORDS.is_file():
        shipped = [w for w in ENGLISH_WORDS.read_text(encoding="utf-8").split("\n")
                   if w and not w.startswith("#")]
        if n <= len(shipped):
            return tuple(shipped[:n])
    return frequent_words(lm_path, dict_path, n)


def write_english_words(n: int = 5000) -> None:
    """Write :data:`ENGLISH_WORDS` from pocketsphinx's own model and dictionary."""
    words = frequent_words(default_lm(), default_dictionary(), n)
    ENGLISH_WORDS.write_text(
        f"# The {len(words)} words of pocketsphinx's en-us.lm.bin most probable alone "
        "(unigram) that\n# cmudict-en-us.dict holds, most probable first: written by\n"
        "# adapters.speech.sphinx.decoders.write_english_words (the word search,\n"
        "# word_search: N, takes the first N).\n" + "\n".join(words) + "\n",
        encoding="utf-8")


def fsg_text(fsg: Any) -> str:
    """The text form of a pocketsphinx ``FsgModel`` (it can only write to a file)."""
    with tempfile.TemporaryDirectory(prefix="naomi-fsg-") as tmp:
        path = os.path.join(tmp, "grammar.fsg")
        fsg.writefile(path)
        return Path(path).read_text(encoding="utf-8", errors="replace")


class Searches:
    """The grammar search and the phone loop, fed the same audio.

    With ``word_search`` > 0 a third search runs alongside: the general language model
    (``general_lm``) over its ``word_search`` most frequent words and the grammar's.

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
        self._english: Any = None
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
        if self.settings.word_search > 0:
            self._english = self._word_search(ps, kwargs, decoder)

    def _word_search(self, ps: Any, kwargs: dict[str, Any], grammar: Any) -> Any:
        """The everyday-word search: the general language model over a dictionary of
        its most frequent words and the grammar's (first pass only: it is a
        yardstick, and it runs while the child speaks)."""
        s = self.settings
        lm_path = s.general_lm or default_lm()
        dict_path = s.dictionary or default_dictionary()
        if not Path(lm_path).is_file():
            raise FatalAdapterError(
                f"speech_in.general_lm {lm_path!r} does not exist (expected an n-gram "
                "language model such as pocketsphinx's en-us.lm.bin; word_search: 0 "
                "turns the everyday-word search off)")
        chosen = set(english_words(lm_path, dict_path, s.word_search))
        chosen |= {base_word(w) for w in grammar_words(self.grammar)}
        lines = []
        for line in Path(dict_path).read_text(encoding="utf-8", errors="replace").splitlines():
            parts = line.split(None, 1)
            if len(parts) == 2 and base_word(parts[0]) in chosen:
                lines.append(line)
        known = {base_word(ln.split(None, 1)[0]) for ln in lines}
        for word in sorted(chosen - known):  # e.g. speech_in.pronunciations
            pron = grammar.lookup_word(word)
            if pron:
                lines.append(f"{word} {pron}")
        opts = dict(kwargs)
        opts.update({"lm": lm_path, "fwdflat": False, "bestpath": False})
        with tempfile.TemporaryDirectory(prefix="naomi-words-") as tmp:
            path = os.path.join(tmp, "words.dict")
            Path(path).write_text("\n".join(lines) + "\n", encoding="utf-8")
            opts["dict"] = path
            try:
                english = ps.Decoder(**opts)
            except (RuntimeError, ValueError) as err:
                raise FatalAdapterError(
                    f"pocketsphinx could not load the everyday-word search ({lm_path}): {err}"
                ) from err
        return english

    def _all(self) -> tuple[Any, ...]:
        return tuple(d for d in (self._grammar, self._phones, self._english) if d is not None)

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
        for d in self._all():
            d.start_utt()

    def process(self, pcm: bytes) -> None:
        if pcm:
            for d in self._all():
                d.process_raw(pcm, False, False)

    def partial(self, before: int | None = None) -> list[str]:
        """The grammar's best words so far (fillers included); with ``before``, only
        the words that began before that frame of the utterance (the best path of the
        moment may already be matching the silence after speech to the next word of a
        longer command: "let's play" + "the")."""
        hyp = self._grammar.hyp()
        if hyp is None:
            return []
        if before is None:
            return [str(w) for w in hyp.hypstr.split()]
        return [s.word for s in _segments(self._logmath, self._grammar)
                if s.start < before]

    def end(self) -> Decoded:
        for d in self._all():
            d.end_utt()
        return self._result()

    def abort(self) -> None:
        """End the utterance in progress without a result."""
        for d in self._all():
            d.end_utt()

    def batch_grammar(self, pcm: bytes) -> list[str]:
        """The grammar's words for ``pcm`` decoded whole (a trial before the end)."""
        d = self._grammar
        d.start_utt()
        if pcm:
            d.process_raw(pcm, False, True)
        d.end_utt()
        return self.partial()

    def batch(self, pcm: bytes, *, grammar: bool = True) -> Decoded:
        """All searches over ``pcm`` decoded whole; ``grammar=False`` keeps the
        grammar's result of the last :meth:`batch_grammar` of the same audio."""
        for d in self._all() if grammar else self._all()[1:]:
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
            english=_segments(self._logmath, self._english) if self._english is not None else (),
        )

    def phone_count(self, word: str) -> int:
        """Phones of ``word`` (a variant such as ``recording(2)`` included) in the
        dictionary; 0 for silences, fillers and unknown words."""
        if is_filler(word) or self._grammar is None:
            return 0
        pron = self._grammar.lookup_word(word)
        return len(pron.split()) if pron else 0
