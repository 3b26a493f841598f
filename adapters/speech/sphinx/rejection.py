"""Out-of-grammar rejection: the scores of a decoded utterance and the decision.

A grammar forces every sound onto some command, so its best path alone says nothing.
The yardstick is a free phone loop of the same acoustic model over the same audio: it
explains any speech at least as well as the grammar does. How much worse the grammar's
path is tells how much the grammar had to force what was heard:

* ``phone_ratio``: (grammar path − phone loop path) acoustic log-likelihood per frame
  over the endpointer's speech region (not the pre-roll or the trailing silence),
  mapped to a confidence in [0, 1] by a logistic curve (``score_mid`` ↦ 0.5,
  ``score_scale`` per logit);
* ``worst_word``: the same ratio for each word of the grammar's path against the phone
  loop over that word's frames; the lowest one. A sentence that ends in a command
  word ("let's start over there") may score well as a whole and still force one word;
* ``unexplained``: the share of the speech region, after the first word, that the
  search explained as silence or noise: out-of-grammar speech hides there ("please give
  me the red crayon" → "freeze" then a second of "silence").

An utterance is accepted when its words parse to an intent and all three pass their
thresholds; the intents that change the lesson (``strict_intents``) have their own.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from adapters.speech.sphinx.automaton import is_filler
from adapters.speech.sphinx.decoders import Decoded, Segment
from adapters.speech.sphinx.settings import SphinxSettings


@dataclass(frozen=True)
class Scores:
    """What the rejection judges (see the module docstring). ``speech_frames`` is the
    length of the speech region (10 ms frames); ``word_scores`` holds (word, ratio) for
    each word of the grammar's path."""

    speech_frames: int
    phone_ratio: float
    worst_word: float
    unexplained: float
    word_scores: tuple[tuple[str, float], ...] = ()

    @classmethod
    def empty(cls) -> Scores:
        return cls(0, -math.inf, -math.inf, 1.0)


def _per_frame(segments: tuple[Segment, ...], frames: int) -> np.ndarray:
    """Each segment's score spread evenly over its frames, shape (frames,)."""
    out = np.zeros(frames)
    for seg in segments:
        out[seg.start : seg.end + 1] = seg.score / seg.frames
    return out


def score(decoded: Decoded, region: tuple[int, int]) -> Scores:
    """The :class:`Scores` of ``decoded``; ``region`` is the endpointer's speech as
    (first, end) frame indices of the decoded audio (end exclusive). The path ratio is
    taken over the region only: the pre-roll and the trailing silence (noise, babble)
    say nothing about the words."""
    lo, hi = region
    n = max(1, hi - lo)
    if not decoded.text or not decoded.words:
        return Scores(n, -math.inf, -math.inf, 1.0)
    frames = max(decoded.frames, max(s.end for s in decoded.words) + 1,
                 max((s.end for s in decoded.phones), default=0) + 1, hi)
    loop = _per_frame(decoded.phones, frames)
    path = _per_frame(decoded.words, frames)
    ratio = float(path[lo:hi].sum() - loop[lo:hi].sum()) / n
    worst = math.inf
    word_scores = []
    filler = 0
    seen_word = False
    for s in decoded.words:
        if is_filler(s.word):
            if seen_word:  # leading silence is the endpointer's business
                first, last = max(s.start, lo), min(s.end, hi - 1)
                filler += max(0, last - first + 1)
            continue
        seen_word = True
        r = (s.score - float(loop[s.start : s.end + 1].sum())) / s.frames
        word_scores.append((s.word, round(r, 2)))
        worst = min(worst, r)
    if not seen_word:
        return Scores(n, ratio, -math.inf, 1.0)
    return Scores(n, ratio, worst, filler / n, tuple(word_scores))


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

    def confidence(self, scores: Scores) -> float:
        """The logistic map of ``phone_ratio`` (0 when there is no path)."""
        if not math.isfinite(scores.phone_ratio):
            return 0.0
        s = self.settings
        z = (scores.phone_ratio - s.score_mid) / s.score_scale
        return 1.0 / (1.0 + math.exp(-max(-50.0, min(50.0, z))))

    def decide(self, text: str, intent: str | None, scores: Scores) -> Decision:
        s = self.settings
        conf = self.confidence(scores)
        if not text:
            return Decision(False, conf, "no words")
        if intent is None:
            return Decision(False, conf, f"{text!r} is no command")
        strict = intent in s.strict_intents
        min_conf = s.strict_min_confidence if strict else s.min_confidence
        min_word = s.strict_min_word_score if strict else s.min_word_score
        max_unexp = s.strict_max_unexplained if strict else s.max_unexplained
        kind = "strict " if strict else ""
        if conf < min_conf:
            return Decision(False, conf, f"confidence {conf:.2f} < {kind}{min_conf:g}")
        if scores.worst_word < min_word:
            return Decision(False, conf, f"worst word {scores.worst_word:.1f} < "
                                         f"{kind}{min_word:g}")
        if scores.unexplained > max_unexp:
            return Decision(False, conf, f"unexplained {scores.unexplained:.2f} > "
                                         f"{kind}{max_unexp:g}")
        return Decision(True, conf, "accepted")
