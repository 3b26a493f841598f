"""Out-of-grammar rejection: the scores of a decoded utterance and the decision.

A grammar forces every sound onto some command, so its best path alone says nothing.
The yardstick is a free phone loop of the same acoustic model over the same audio: it
explains any speech at least as well as the grammar does. How much worse the grammar's
path is tells how much the grammar had to force what was heard:

* ``phone_ratio``: (grammar path − phone loop path) acoustic log-likelihood per frame
  over the frames of the grammar's words (first word to last: not the pre-roll, the
  silences around the command or the noise they hold), mapped to a confidence in
  [0, 1] by a logistic curve (``score_mid`` ↦ 0.5, ``score_scale`` per logit);
* ``worst_word``: the same ratio for each word of the grammar's path against the phone
  loop over that word's frames; the lowest one. A sentence that ends in a command
  word ("let's start over there") may score well as a whole and still force one word;
* ``unexplained``: the share of the utterance's loud frames (within :data:`LOUD_DB` of
  its loudest: the speaker's voice, not the babble under it or the faint end of a
  word), from the first word on, that the search explained as silence or noise:
  out-of-grammar speech hides there ("please give me the red crayon" → "freeze" then a
  second of "silence");
* ``outside``: the share of the loud frames before the first word or after the last
  one (beyond :data:`EDGE_FRAMES`): speech around the command that the grammar left out
  ("i'm done with lunch" → "done" amid speech);
* ``phones``: how many phones the words hold. A long command forced onto chatter
  scores badly; a one-syllable command needs little to be matched, so the same ratio
  means less; ``frames_per_phone``: the words' span over their phones (a command
  stretched over a longer sentence is slow);
* ``english_ratio``: (grammar path − everyday-word path) acoustic log-likelihood per
  frame over the grammar's words, the second yardstick: a search over the general
  language model's most frequent words (``word_search``) explains chatter with the
  words that were said, and a command with the command's own words (they are in its
  vocabulary), so chatter scores far under 0 and a command near it;
* ``english_overlap``: the share of the grammar's words that the everyday-word search
  also heard within their frames (give or take :data:`EDGE_FRAMES`);
* ``english_total``: (grammar path − everyday-word path) per frame over the whole
  utterance, silences included: speech the grammar calls silence counts here.

The confidence is a logistic function of all of them: ``(phone_ratio − score_mid) /
score_scale + Σ score_weights[name] · value`` (the weights are fitted on the tuning
set, ``bench/asr.py --tune``; the strict intents have a curve of their own,
``strict_score_*``). An utterance is accepted when its words parse to an
intent, ``unexplained`` and ``outside`` stay within the gates ``max_unexplained`` and
``max_outside`` (a right command leaves almost no loud speech around its words; a
linear curve weighs a little of it like a lot), the confidence reaches
``min_confidence`` and the worst word ``min_word_score``; the intents that change the
lesson (``strict_intents``) have thresholds of their own.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Final

import numpy as np

from adapters.speech.sphinx.automaton import is_filler
from adapters.speech.sphinx.decoders import Decoded, Segment, base_word
from adapters.speech.sphinx.settings import WEIGHABLE, SphinxSettings


@dataclass(frozen=True)
class Scores:
    """What the rejection judges (see the module docstring). ``speech_frames`` is the
    length of the words' span (10 ms frames); ``word_scores`` holds (word, ratio) for
    each word of the grammar's path."""

    speech_frames: int
    phone_ratio: float
    worst_word: float
    unexplained: float
    word_scores: tuple[tuple[str, float], ...] = ()
    outside: float = 0.0
    phones: int = 0
    english_ratio: float = 0.0
    english_overlap: float = 0.0
    english_total: float = 0.0

    @classmethod
    def empty(cls) -> Scores:
        return cls(0, -math.inf, -math.inf, 1.0, outside=1.0)

    @property
    def frames_per_phone(self) -> float:
        """The words' span over their phones (10 ms frames a phone): a command
        stretched over longer speech is slow."""
        return self.speech_frames / max(1, self.phones)

    def feature(self, name: str) -> float:
        """The value of one of :data:`~adapters.speech.sphinx.settings.WEIGHABLE`."""
        if name not in WEIGHABLE:
            raise ValueError(f"unknown rejection feature {name!r}; expected one of {WEIGHABLE}")
        return float(getattr(self, name))



def _per_frame(segments: tuple[Segment, ...], frames: int) -> np.ndarray:
    """Each segment's score spread evenly over its frames, shape (frames,)."""
    out = np.zeros(frames)
    for seg in segments:
        out[seg.start : seg.end + 1] = seg.score / seg.frames
    return out


#: Silence frames this close to a word (10 ms frames, either side) are not counted as
#: unexplained: the level is smoothed over 50 ms (it lags the voice by as much) and a
#: word's edges (a nasal's or a fricative's decay, a stop's closure) are where the
#: search and the level disagree by a few frames. Chosen on the tuning set
#: (docs/speech.md).
EDGE_FRAMES: Final = 8

#: A frame is *loud* when its level is within this many dB of the utterance's loudest
#: frame: the speaker's own voice, not the babble 20 dB under it nor the faint decay of
#: the last word (which a grammar rightly calls silence).
LOUD_DB: Final = 20.0


def score(decoded: Decoded, levels: Sequence[float], *, edge: int = EDGE_FRAMES,
          phone_count: Callable[[str], int] | None = None) -> Scores:
    """The :class:`Scores` of ``decoded``; ``levels`` are the frame levels (dB) of the
    decoded audio, frame by frame from its first sample (10 ms frames; a few more or
    fewer frames than the decoder counted are fine).

    The ratios are taken over the frames the grammar's path gives to words, from its
    first word to its last (the pre-roll, the silences around the command and whatever
    noise they hold say nothing about the words); ``unexplained`` is the share of the
    loud frames (:data:`LOUD_DB`) of the whole audio that the path explains as silence
    or noise after its first word began: speech the grammar had no words for, not
    counting the ``edge`` frames next to a word (:data:`EDGE_FRAMES`); ``outside`` the
    share of them before the first word or after the last (beyond ``edge``).
    ``phones`` comes from ``decoded.word_phones``, or ``phone_count(word)`` when the
    decode does not hold them."""
    if not decoded.text or not decoded.words:
        return Scores.empty()
    spoken = [s for s in decoded.words if not is_filler(s.word)]
    if not spoken:
        return Scores.empty()
    frames = max(decoded.frames, max(s.end for s in decoded.words) + 1,
                 max((s.end for s in decoded.phones), default=0) + 1,
                 max((s.end for s in decoded.english), default=0) + 1, len(levels))
    loop = _per_frame(decoded.phones, frames)
    path = _per_frame(decoded.words, frames)
    lo, hi = spoken[0].start, spoken[-1].end + 1
    n = max(1, hi - lo)
    ratio = float(path[lo:hi].sum() - loop[lo:hi].sum()) / n
    word_scores = tuple(
        (s.word, round((s.score - float(loop[s.start : s.end + 1].sum())) / s.frames, 2))
        for s in spoken
    )
    worst = min(r for _, r in word_scores)
    lv = np.full(frames, -np.inf)
    lv[: min(frames, len(levels))] = np.asarray(levels, dtype=float)[:frames]
    loud = lv > (np.max(lv) - LOUD_DB if lv.size and np.isfinite(np.max(lv)) else np.inf)
    silent = np.zeros(frames, dtype=bool)
    for s in decoded.words:
        if is_filler(s.word) and s.end >= lo:
            silent[max(s.start, lo) : s.end + 1] = True
    if edge > 0:  # frames within ``edge`` of a word are the word's own edges
        near = np.zeros(frames + 1, dtype=int)
        for s in spoken:
            near[max(0, s.start - edge)] += 1
            near[min(frames, s.end + 1 + edge)] -= 1
        silent &= np.cumsum(near)[:frames] == 0
    n_loud = max(1, int(np.sum(loud)))
    unexplained = float(np.sum(loud & silent)) / n_loud
    around = np.ones(frames, dtype=bool)
    around[max(0, lo - edge) : hi + edge] = False
    outside = float(np.sum(loud & around)) / n_loud
    english_ratio, english_overlap, english_total = 0.0, 0.0, 0.0
    if decoded.english:
        english = _per_frame(decoded.english, frames)
        english_ratio = float(path[lo:hi].sum() - english[lo:hi].sum()) / n
        english_total = float(path.sum() - english.sum()) / frames
        heard = {base_word(e.word) for e in decoded.english
                 if not is_filler(e.word) and e.end >= lo - edge and e.start < hi + edge}
        english_overlap = sum(base_word(w.word) in heard for w in spoken) / len(spoken)
    if decoded.word_phones:
        phones = sum(decoded.word_phones)
    elif phone_count is not None:
        phones = sum(phone_count(s.word) for s in spoken)
    else:
        phones = 0
    return Scores(n, ratio, worst, unexplained, word_scores, outside, phones,
                  english_ratio, english_overlap, english_total)


@dataclass(frozen=True)
class Decision:
    """``accepted`` or not, the ``confidence`` (0..1) and the ``reason`` in words."""

    accepted: bool
    confidence: float
    reason: str


class Rejection:
    """The decision rule with the thresholds of :class:`SphinxSettings`."""

    def __init__(self, settings: SphinxSettings) -> None:
        self.settings = settings

    def confidence(self, scores: Scores, *, strict: bool = False) -> float:
        """The logistic map of the scores (see the module docstring; 0 when there is
        no path); ``strict``: the strict intents' curve (``strict_score_*``, each one
        falling back on the common one when not set)."""
        if not (math.isfinite(scores.phone_ratio) and math.isfinite(scores.worst_word)):
            return 0.0
        s = self.settings
        mid, scale, weights = s.score_mid, s.score_scale, s.score_weights
        if strict:
            mid = s.strict_score_mid if s.strict_score_mid is not None else mid
            scale = s.strict_score_scale if s.strict_score_scale is not None else scale
            weights = s.strict_score_weights if s.strict_score_weights is not None else weights
        z = (scores.phone_ratio - mid) / scale
        z += sum(w * scores.feature(name) for name, w in weights.items())
        return 1.0 / (1.0 + math.exp(-max(-50.0, min(50.0, z))))

    def gated(self, scores: Scores, *, strict: bool) -> str | None:
        """Why ``scores`` fail a gate (``max_unexplained``, ``max_outside``; the
        ``strict_`` ones with ``strict``), or None."""
        s = self.settings
        max_unexp = s.strict_max_unexplained if strict else s.max_unexplained
        max_out = s.strict_max_outside if strict else s.max_outside
        kind = "strict " if strict else ""
        if scores.unexplained > max_unexp:
            return f"unexplained {scores.unexplained:.2f} > {kind}{max_unexp:g}"
        if scores.outside > max_out:
            return f"outside {scores.outside:.2f} > {kind}{max_out:g}"
        return None

    def decide(self, text: str, intent: str | None, scores: Scores) -> Decision:
        s = self.settings
        strict = intent in s.strict_intents
        conf = self.confidence(scores, strict=strict)
        if not text:
            return Decision(False, conf, "no words")
        if intent is None:
            return Decision(False, conf, f"{text!r} is no command")
        gate = self.gated(scores, strict=strict)
        if gate is not None:
            return Decision(False, conf, gate)
        min_conf = s.strict_min_confidence if strict else s.min_confidence
        min_word = s.strict_min_word_score if strict else s.min_word_score
        kind = "strict " if strict else ""
        if conf < min_conf:
            return Decision(False, conf, f"confidence {conf:.2f} < {kind}{min_conf:g}")
        if scores.worst_word < min_word:
            return Decision(False, conf, f"worst word {scores.worst_word:.1f} < "
                                         f"{kind}{min_word:g}")
        return Decision(True, conf, "accepted")
