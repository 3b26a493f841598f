"""Measuring a command recogniser on synthetic speech: corpus, clips, outcomes, rates.

Used by ``bench/asr.py`` (the whole corpus) and the audio tests (a few dozen clips).
A *clip* is one utterance spoken by an espeak-ng :class:`~adapters.speech.synthetic.Voice`
in one *condition*: ``babble20`` (babble of six other talkers at 20 dB SNR over the
whole clip; ``babble10``, ``pink20``, ``white20``: other noises and SNRs, see
:func:`parse_condition`) or ``quiet`` (only a microphone's self-noise, 50 dB under the
speech),
with 0.5 s of leading silence or none (``lead_s`` 0: speech at the first sample, the
noise too). Every clip also gets the self-noise and a random level (peak −20 to −3
dBFS). Commands are the grammar's phrases (slot phrases with :data:`SLOT_EXAMPLES`);
chatter comes from the corpus files (``tests/data/chatter``: ``tune.txt`` chooses the
thresholds, ``heldout.txt`` is only ever measured, ``babble.txt`` only mixed into noise).
Nothing here imports the application: the phrase table and the parser are arguments.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Final

import numpy as np

from adapters.speech import synthetic as syn
from adapters.speech.sphinx.audio import SAMPLE_RATE
from adapters.speech.sphinx.recognizer import CommandRecognizer, Recognition
from adapters.speech.sphinx.rejection import Rejection, Scores, score
from adapters.speech.sphinx.settings import REJECTION_FEATURES, SphinxSettings

#: Voices the thresholds are chosen with (male, female, child-like pitch).
TUNE_VOICES: Final = (
    syn.Voice("en-us", 160, 50, "male"),
    syn.Voice("en-gb+f3", 175, 55, "female"),
    syn.Voice("en-us+f4", 165, 80, "child"),
)
#: Voices of the held-out measurement (none of them tunes anything).
HELDOUT_VOICES: Final = (
    syn.Voice("en-gb", 145, 45, "male"),
    syn.Voice("en-us+f2", 190, 60, "female"),
    syn.Voice("en-gb+f4", 170, 82, "child"),
)
#: Voices of the babble talkers.
BABBLE_VOICES: Final = (
    syn.Voice("en-gb-x-rp+m3", 150, 45, "male"),
    syn.Voice("en-us+m2", 170, 40, "male"),
    syn.Voice("en-gb-scotland+f1", 165, 60, "female"),
    syn.Voice("en-us+f5", 175, 65, "female"),
)
SLOT_EXAMPLES: Final = ("big wave", "airplane")
#: (condition, leading silence) of each kind of clip: commands in quiet and in babble,
#: with 0.5 s of leading silence and with none; chatter in babble and in quiet.
COMMAND_CONDITIONS: Final = (("quiet", 0.5), ("quiet", 0.0), ("babble20", 0.5),
                             ("babble20", 0.0))
CHATTER_CONDITIONS: Final = (("babble20", 0.5), ("quiet", 0.5))
#: The scores the fitted confidence weighs besides the path ratio: every one but those
#: the gates judge (``unexplained``, ``outside``: within a gate of 0.02 they say
#: nothing more, and a fit gives them weights of either sign).
CURVE_FEATURES: Final = tuple(f for f in REJECTION_FEATURES
                              if f not in ("unexplained", "outside"))
SNR_DB: Final = 20.0
SELF_NOISE_DB: Final = 50.0
TAIL_S: Final = 0.8

Parse = Callable[[str], tuple[str | None, str | None]]
#: (text, intent, argument) of an utterance to speak; intent None: chatter.
Item = tuple[str, str | None, str | None]


def read_corpus(path: str | Path) -> list[tuple[str, str]]:
    """(sentence, category) for each line of a corpus file (``# name`` lines name the
    category of the lines that follow; the first comment block is the file's header)."""
    out: list[tuple[str, str]] = []
    category = ""
    for raw in Path(path).read_text(encoding="utf-8").splitlines():
        line = raw.strip()
        if not line:
            continue
        if line.startswith("#"):
            category = line.lstrip("#").strip()
            continue
        out.append((line, category))
    return out


def command_items(table: Mapping[str, Sequence[str]], per_intent: int | None = None,
                  slot: str = "{name}") -> list[tuple[str, str, str | None]]:
    """(text, intent, argument) for the phrases of ``table`` (intent → phrases),
    ``per_intent`` of each (all by default); slot phrases once per example name."""
    out: list[tuple[str, str, str | None]] = []
    for intent, phrases in table.items():
        for phrase in list(phrases)[:per_intent]:
            if phrase.endswith(slot):
                out.extend((phrase.replace(slot, n), intent, n) for n in SLOT_EXAMPLES)
            else:
                out.append((phrase, intent, None))
    return out


@dataclass(frozen=True)
class Clip:
    """One synthetic utterance (see the module docstring); ``intent`` None: chatter."""

    text: str
    intent: str | None
    argument: str | None
    voice: syn.Voice
    condition: str
    lead_s: float
    pcm: np.ndarray
    speech_start: int
    speech_end: int
    length: int  # samples (pcm may be dropped from a kept outcome)

    @property
    def duration_s(self) -> float:
        return self.length / SAMPLE_RATE

    @property
    def speech_end_s(self) -> float:
        return self.speech_end / SAMPLE_RATE


class Noises:
    """The noise tracks: babble of :data:`BABBLE_VOICES` saying ``babble_sentences``,
    white noise (also the self-noise) and pink noise (power falling 3 dB an octave, as
    the previous benchmark's), 60 s each at 16 kHz; ``seed`` makes them repeatable."""

    def __init__(self, babble_sentences: Sequence[str], seed: int = 1) -> None:
        self.babble = syn.babble(babble_sentences, BABBLE_VOICES, 60.0, talkers=6, seed=seed)
        self.white = np.random.default_rng(seed + 1).normal(0.0, 0.1, 60 * SAMPLE_RATE)
        self.pink = pink_noise(60 * SAMPLE_RATE, np.random.default_rng(seed + 2))

    def track(self, kind: str) -> np.ndarray:
        """The track of a condition's noise kind (``babble``, ``white``, ``pink``)."""
        if kind not in ("babble", "white", "pink"):
            raise ValueError(f"unknown noise {kind!r}; expected babble, white or pink")
        track: np.ndarray = getattr(self, kind)
        return track


def pink_noise(n: int, rng: np.random.Generator) -> np.ndarray:
    """``n`` samples of pink noise (power spectral density ∝ 1/f above 20 Hz), RMS 0.1."""
    spectrum = np.fft.rfft(rng.normal(0.0, 1.0, n))
    f = np.fft.rfftfreq(n, 1.0 / SAMPLE_RATE)
    spectrum /= np.sqrt(np.maximum(f, 20.0))
    x = np.fft.irfft(spectrum, n)
    out: np.ndarray = 0.1 * x / (np.sqrt(np.mean(x**2)) + 1e-12)
    return out


def parse_condition(condition: str) -> tuple[str, float | None]:
    """``quiet`` → (``quiet``, None); ``babble20`` → (``babble``, 20.0): a noise kind of
    :class:`Noises` and its SNR in dB (``pink10``, ``white20``, ``babble15``, …)."""
    if condition == "quiet":
        return "quiet", None
    for kind in ("babble", "pink", "white"):
        rest = condition[len(kind):]
        if condition.startswith(kind) and rest.lstrip("-").isdigit():
            return kind, float(rest)
    raise ValueError(f"unknown condition {condition!r}; expected quiet, babble20, pink20, …")


def make_clips(
    items: Iterable[tuple[str, str | None, str | None]], voices: Sequence[syn.Voice],
    conditions: Sequence[tuple[str, float]], noises: Noises, *, seed: int = 0,
) -> Iterator[Clip]:
    """Every item × voice × condition as a :class:`Clip` (made lazily)."""
    rng = np.random.default_rng(seed)
    for text, intent, argument in items:
        for voice in voices:
            speech = syn.speak(text, voice)
            for condition, lead in conditions:
                self_noise = syn.mix(speech, lead_s=lead, tail_s=TAIL_S, noise=noises.white,
                                     snr_db=SELF_NOISE_DB, peak_dbfs=0.0, rng=rng)
                x = self_noise.pcm.astype(np.float64) / 32768.0
                peak = float(rng.uniform(-20.0, -3.0))
                kind, snr = parse_condition(condition)
                if snr is not None:
                    m = syn.mix(speech, lead_s=lead, tail_s=TAIL_S, noise=noises.track(kind),
                                snr_db=snr, peak_dbfs=0.0, rng=rng)
                    x = x + m.pcm.astype(np.float64) / 32768.0 - _padded(speech, lead)
                scale = 10 ** (peak / 20.0)
                pcm = np.clip(np.round(x * scale * 32767.0), -32768, 32767).astype(np.int16)
                start = self_noise.speech_start
                yield Clip(text, intent, argument, voice, condition, lead, pcm, start,
                           start + speech.size, pcm.size)


def _padded(speech: np.ndarray, lead_s: float) -> np.ndarray:
    """``speech`` at peak 0 dBFS placed as :func:`syn.mix` places it (to take it out of
    one of two mixes, keeping only their noises)."""
    lead = round(lead_s * SAMPLE_RATE)
    x = np.zeros(lead + speech.size + round(TAIL_S * SAMPLE_RATE))
    x[lead : lead + speech.size] = speech / (np.max(np.abs(speech)) + 1e-12) * 32767 / 32768
    return x


@dataclass
class Outcome:
    """A clip and what the recogniser made of it (every utterance, accepted or not)."""

    clip: Clip
    results: list[Recognition]
    wall_s: float

    def accepted(self, rejection: Rejection | None = None, parse: Parse | None = None,
                 ) -> list[tuple[str | None, Recognition]]:
        """(intent, result) of the accepted utterances; with ``rejection`` and
        ``parse``, judged again by that rule (thresholds being chosen)."""
        if rejection is None or parse is None:
            return [(r.intent, r) for r in self.results if r.accepted]
        out = []
        for r in self.results:
            intent = parse(r.hypothesis)[0] if r.hypothesis else None
            if rejection.decide(r.hypothesis, intent, r.scores).accepted:
                out.append((intent, r))
        return out


def rescore(outcomes: Iterable[Outcome],
            phone_count: Callable[[str], int] | None = None) -> list[Outcome]:
    """``outcomes`` with every utterance's scores computed again from its decoded paths
    and levels (:func:`~adapters.speech.sphinx.rejection.score`: kept decodes judged by
    the scoring of now); ``phone_count`` for decodes kept without their phone counts."""
    out = []
    for o in outcomes:
        results = [
            dataclasses.replace(r, scores=score(r.decoded, r.levels, phone_count=phone_count))
            if r.decoded is not None and r.hypothesis else r
            for r in o.results
        ]
        out.append(Outcome(o.clip, results, o.wall_s))
    return out


def dictionary_phone_count(settings: SphinxSettings | None = None) -> Callable[[str], int]:
    """Phones of a word in the recogniser's dictionary (pocketsphinx's default one and
    ``settings.pronunciations``), for :func:`rescore`."""
    import functools

    import pocketsphinx

    s = settings or SphinxSettings()
    dec = pocketsphinx.Decoder(lm=None, loglevel="FATAL", **(
        {"dict": s.dictionary} if s.dictionary else {}))
    for word, pron in s.pronunciations.items():
        if dec.lookup_word(word) is None:
            dec.add_word(word, pron, False)

    @functools.lru_cache(maxsize=4096)
    def count(word: str) -> int:
        if word.startswith(("<", "[", "++")):
            return 0
        pron = dec.lookup_word(word)
        return len(pron.split()) if pron else 0

    return count


def decode(rec: CommandRecognizer, clips: Iterable[Clip]) -> Iterator[Outcome]:
    """Each clip as its own stream (30 ms chunks, then its end), one after the other
    through the same recogniser (its running normalisation carries over)."""
    for clip in clips:
        t0 = time.perf_counter()
        results = rec.decode_pcm(clip.pcm.astype("<i2").tobytes())
        yield Outcome(clip, results, time.perf_counter() - t0)


@dataclass
class Summary:
    """Rates over outcomes (see :func:`summarise`)."""

    commands: int = 0
    correct: int = 0
    wrong: int = 0
    chatter: int = 0
    chatter_accepted: int = 0
    chatter_strict: int = 0
    latencies: list[float] = field(default_factory=list)
    audio_s: float = 0.0
    wall_s: float = 0.0
    false_alarms: list[str] = field(default_factory=list)
    missed: list[str] = field(default_factory=list)

    @property
    def accuracy(self) -> float:
        return self.correct / self.commands if self.commands else math.nan

    @property
    def chatter_rate(self) -> float:
        return self.chatter_accepted / self.chatter if self.chatter else math.nan

    @property
    def strict_rate(self) -> float:
        return self.chatter_strict / self.chatter if self.chatter else math.nan

    def latency_ms(self, q: float) -> float:
        return 1000.0 * float(np.percentile(self.latencies, q)) if self.latencies else math.nan

    @property
    def rtf(self) -> float:
        return self.wall_s / self.audio_s if self.audio_s else math.nan


def summarise(
    outcomes: Iterable[Outcome], strict_intents: Sequence[str], *,
    rejection: Rejection | None = None, parse: Parse | None = None,
) -> Summary:
    """Command accuracy (the expected intent accepted and no other), wrong commands,
    chatter taken as any command and as one of ``strict_intents``, latency after the
    end of speech (audio from the true end of speech to the end of the chunk after which
    the result was ready, plus the compute time of that chunk: what it is when audio
    arrives in real time) and the real-time factor; ``rejection``/``parse``: judged
    again with other thresholds (see :meth:`Outcome.accepted`)."""
    s = Summary()
    for o in outcomes:
        s.audio_s += o.clip.duration_s
        s.wall_s += o.wall_s
        acc = o.accepted(rejection, parse)
        label = f"{o.clip.text!r}/{o.clip.voice.kind}/{o.clip.condition}/lead{o.clip.lead_s:g}"
        if o.clip.intent is None:
            s.chatter += 1
            if acc:
                s.chatter_accepted += 1
                s.chatter_strict += any(i in strict_intents for i, _ in acc)
                s.false_alarms.append(f"{label}->{acc[0][1].hypothesis!r}")
            continue
        s.commands += 1
        right = bool(acc) and all(i == o.clip.intent for i, _ in acc)
        s.correct += right
        s.wrong += any(i != o.clip.intent for i, _ in acc)
        if not right:
            s.missed.append(f"{label}->{[r.hypothesis for r in o.results]}")
        for i, r in acc:
            if i == o.clip.intent:
                s.latencies.append(r.decided_s - o.clip.speech_end_s + r.compute_s)
                break
    return s


@dataclass(frozen=True)
class Separation:
    """How far one score of the right commands' utterances lies above the chatter's
    forced onto a command (see :func:`separation`): the right ones' median and 10th
    percentile, the chatter's median and 90th percentile, and how many of each."""

    right_median: float
    right_p10: float
    chatter_median: float
    chatter_p90: float
    n_right: int
    n_chatter: int


def separation(outcomes: Iterable[Outcome], parse: Parse, feature: str = "phone_ratio",
               voice: str | None = None) -> Separation:
    """``feature`` (one of the scores, e.g. ``phone_ratio``, ``english_ratio``) of every
    utterance whose hypothesis parses to its clip's intent (right commands) against every
    chatter utterance whose hypothesis parses to any intent (chatter forced onto a
    command), no threshold applied (the grammar alone); ``voice``: only clips of that
    voice kind. Non-finite scores are left out; NaN where a side has none."""
    right: list[float] = []
    chatter: list[float] = []
    for o in outcomes:
        if voice is not None and o.clip.voice.kind != voice:
            continue
        for r in o.results:
            intent = parse(r.hypothesis)[0] if r.hypothesis else None
            if intent is None:
                continue
            value = r.scores.feature(feature)
            if not math.isfinite(value):
                continue
            if o.clip.intent is None:
                chatter.append(value)
            elif intent == o.clip.intent:
                right.append(value)

    def pct(x: list[float], q: float) -> float:
        return float(np.percentile(x, q)) if x else math.nan

    return Separation(pct(right, 50), pct(right, 10), pct(chatter, 50), pct(chatter, 90),
                      len(right), len(chatter))


@dataclass(frozen=True)
class _Table:
    """Every utterance with a parsable hypothesis, as arrays: its clip, whether its
    intent is strict, right for its clip, and its scores (``x``: phone_ratio then
    ``features``, one row each)."""

    clip: np.ndarray
    strict: np.ndarray
    right: np.ndarray
    x: np.ndarray
    scores: list[Scores]
    is_command: np.ndarray  # per clip
    n_clips: int


def _table(outcomes: Sequence[Outcome], parse: Parse, strict: Sequence[str],
           gates: Rejection | None = None,
           features: Sequence[str] = CURVE_FEATURES) -> _Table:
    """The :class:`_Table` of ``outcomes``; with ``gates``, only the utterances that
    pass its gates (:meth:`Rejection.gated`)."""
    rows, xs, scores = [], [], []
    for c, o in enumerate(outcomes):
        for r in o.results:
            intent = parse(r.hypothesis)[0] if r.hypothesis else None
            if intent is None:
                continue
            if gates is not None and gates.gated(r.scores, strict=intent in strict):
                continue
            rows.append((c, intent in strict, intent == o.clip.intent))
            xs.append([r.scores.phone_ratio] + [r.scores.feature(n) for n in features])
            scores.append(r.scores)
    cols = list(zip(*rows, strict=True)) if rows else [()] * 3
    return _Table(
        np.array(cols[0], dtype=int), np.array(cols[1], dtype=bool),
        np.array(cols[2], dtype=bool), np.array(xs, dtype=float).reshape(-1, 1 + len(features)),
        scores, np.array([o.clip.intent is not None for o in outcomes]), len(outcomes),
    )


def fit_weights(outcomes: Sequence[Outcome], base: SphinxSettings, parse: Parse, *,
                strict: bool = False,
                features: Sequence[str] = CURVE_FEATURES) -> SphinxSettings:
    """``base`` with a confidence curve over the path ratio and ``features``
    (``score_mid``, ``score_scale``,
    ``score_weights``; with ``strict`` the ``strict_score_*`` ones, fitted on the
    hypotheses of strict intents only) fitted on ``outcomes`` (decoded with every
    threshold open): a logistic regression of right hypotheses against the chatter's
    among those that pass ``base``'s gates (``max_unexplained``, ``max_outside``;
    classes weighted equally; scores clipped to ±100 and standardised for the fit).
    When the path ratio's own coefficient comes out negative (another score carries
    its information), the curve is written with ``score_scale`` 1 and the rest of the
    ratio's coefficient as ``score_weights["phone_ratio"]``."""
    from sklearn.linear_model import LogisticRegression

    t = _table(outcomes, parse, base.strict_intents, Rejection(base), features)
    chatter = ~t.is_command[t.clip]
    keep = (t.right | chatter) & np.all(np.isfinite(t.x), axis=1)
    if strict:
        keep &= t.strict
    if len(set(t.right[keep])) < 2:
        raise ValueError("fitting the confidence needs right commands and chatter")
    x = np.clip(t.x[keep], -100.0, 100.0)
    mu, sd = x.mean(axis=0), x.std(axis=0)
    sd[sd < 1e-9] = 1.0
    lr = LogisticRegression(C=1.0, class_weight="balanced", max_iter=5000)
    lr.fit((x - mu) / sd, t.right[keep])
    a = lr.coef_[0] / sd
    b = float(lr.intercept_[0]) - float(np.dot(a, mu))
    weights = {n: round(float(w), 5) for n, w in zip(features, a[1:], strict=True)}
    if a[0] > 1e-6:
        mid, scale = -b / a[0], 1.0 / a[0]
    else:
        mid, scale = -b, 1.0
        weights["phone_ratio"] = round(float(a[0]) - 1.0, 5)
    prefix = "strict_" if strict else ""
    return base.model_copy(update={
        f"{prefix}score_mid": round(float(mid), 3),
        f"{prefix}score_scale": round(float(scale), 4),
        f"{prefix}score_weights": weights,
    })


def tune_settings(
    outcomes: Sequence[Outcome], base: SphinxSettings, parse: Parse, *,
    max_chatter: float = 0.005, max_strict: float = 0.0025,
    features: Sequence[str] = CURVE_FEATURES,
) -> tuple[SphinxSettings, Summary]:
    """The rejection, chosen on ``outcomes`` (decoded with every threshold open): the
    confidence's curves by :func:`fit_weights` (one on every hypothesis, one on the
    strict intents' only), then the two confidence thresholds
    (``min_confidence`` for most intents, ``strict_min_confidence`` for the strict ones)
    that hear the most commands while chatter is taken as a command at most
    ``max_chatter`` of the time and as a strict intent at most ``max_strict``: every
    candidate threshold of each group (the confidences seen) is tried, and the best
    feasible pair of the two groups' Pareto fronts (chatter accepted against commands
    heard) wins. ``base``'s gates (``max_unexplained``, ``max_outside``) are kept: only
    what passes them is fitted and counted; the worst-word threshold is left open (the
    curve weighs it). Returns the settings and their summary on ``outcomes``."""
    fitted = fit_weights(outcomes, base, parse, features=features)
    fitted = fit_weights(outcomes, fitted, parse, strict=True,
                         features=features).model_copy(update={
        "min_word_score": -1e9, "strict_min_word_score": -1e9,
    })
    t = _table(outcomes, parse, base.strict_intents, Rejection(base))
    rule = Rejection(fitted)
    conf = np.array([rule.confidence(sc, strict=bool(st))
                     for sc, st in zip(t.scores, t.strict, strict=True)])
    chatter = int(np.sum(~t.is_command))

    def front(group: np.ndarray) -> list[tuple[float, np.ndarray]]:
        scored = []
        for thr in np.unique(np.concatenate([conf[group], [1.01]])):
            acc = group & (conf >= thr)
            fa = len(set(t.clip[acc & ~t.is_command[t.clip]]))
            right = len(set(t.clip[acc & t.right]))
            scored.append((fa, -right, float(thr), acc))
        scored.sort(key=lambda x: (x[0], x[1]))
        out, best = [], 1
        for fa, neg_right, thr, acc in scored:
            if -neg_right > -best or best == 1:
                out.append((thr, acc))
                best = neg_right
            if fa > max_chatter * chatter:
                break
        return out

    best: tuple[int, float, float] | None = None
    for tn, an in front(~t.strict):
        for ts, as_ in front(t.strict):
            acc = an | as_
            fa_clips = set(t.clip[acc & ~t.is_command[t.clip]])
            fa_strict = set(t.clip[as_ & ~t.is_command[t.clip]])
            if len(fa_clips) > max_chatter * chatter or len(fa_strict) > max_strict * chatter:
                continue
            wrong = set(t.clip[acc & ~t.right])
            right = set(t.clip[acc & t.right]) - wrong
            if best is None or len(right) > best[0]:
                best = (len(right), tn, ts)
    assert best is not None  # accepting nothing (threshold 1.01) always meets the limits
    _, tn, ts = best
    chosen = fitted.model_copy(update={"min_confidence": min(1.0, round(tn, 6)),
                                       "strict_min_confidence": min(1.0, round(ts, 6))})
    return chosen, summarise(outcomes, base.strict_intents, rejection=Rejection(chosen),
                             parse=parse)


#: The settings :func:`tune_settings` chooses.
TUNED: Final = ("score_mid", "score_scale", "score_weights", "min_confidence",
                "strict_score_mid", "strict_score_scale", "strict_score_weights",
                "strict_min_confidence")
