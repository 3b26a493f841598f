"""Benchmark: spoken commands and children's chatter through the pocketsphinx recogniser.

The audio is synthetic speech (espeak-ng; three voices per set: male, female, child-like
pitch, each at its own speed), built by :mod:`adapters.speech.asr_eval`:

* commands: every English phrase of ``fsm/commands.py`` (slot phrases with "big wave"
  and "airplane"), in quiet and in babble of six other talkers at 20 dB SNR, each with
  0.5 s of leading silence and with none (speech at the first sample), and in pink
  noise at 20 dB (the previous benchmark's condition);
* chatter: the held-out part of the corpus (``tests/data/chatter/heldout.txt``:
  everyday sentences of a therapy session, none of them a command), in the same babble
  and in quiet.

Every clip is its own stream, decoded in 30 ms chunks through one
:class:`CommandRecognizer` (endpointer, grammar search, rejection) with the default
settings, its thresholds open so that the scores of every utterance are kept; each
utterance is then judged by the same rule (``Rejection.decide``) with the default
thresholds, which is what the recogniser decides (the thresholds change no boundary and
no hypothesis). ``--cache FILE`` keeps the decoded utterances to judge them again.
Measured: commands heard right (the expected intent accepted and no other),
wrong commands, chatter taken as a command and as one of the strict intents (start,
stop, done, cancel, yes, no, freeze, resume), latency after the end of speech (p50,
p95; as when audio arrives in real time), real-time factor.

``--tune`` runs the *tuning* set instead (``tune.txt`` and other voices; commands in
quiet and babble), decoded with every threshold open, fits the confidence's curve
(:func:`~adapters.speech.asr_eval.fit_weights`) and prints it with the two confidence
thresholds that hear the most commands with at most 0.5 % of chatter taken as a
command and 0.25 % as a strict intent (half the targets): that is how the defaults of
:class:`SphinxSettings` were chosen.

Targets (held-out): chatter as a command ≤ 1 %, as a strict intent ≤ 0.5 %; commands
right ≥ 95 % with and without leading silence; latency p95 < 250 ms. Prints one line.

``--settings JSON`` decodes and judges with :class:`SphinxSettings` fields changed
(e.g. ``'{"cmn": "batch"}'``, ``'{"decoder_options": {"warp_params": "1.1"}}'``: how
front-end options were measured, docs/speech.md); ``--detail`` also prints, per voice,
how the path ratios of the right commands lie against the chatter's forced onto a
command (the grammar alone).

    .venv/bin/python bench/asr.py [--tune] [--quick] [--misses] [--cache FILE[,FILE…]]
        [--conditions C:LEAD,…] [--detail] [--settings JSON]
"""

from __future__ import annotations

import argparse
import dataclasses
import functools
import json
import pickle
import sys
from collections.abc import Sequence
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from adapters.speech import asr_eval as ev  # noqa: E402
from adapters.speech.synthetic import espeak_missing  # noqa: E402

CORPUS = ROOT / "tests" / "data" / "chatter"


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--tune", action="store_true", help="choose the thresholds (tuning set)")
    ap.add_argument("--quick", action="store_true", help="two phrases per intent, 1/4 chatter")
    ap.add_argument("--misses", action="store_true", help="also list misses and false alarms")
    ap.add_argument("--cache", default=None, metavar="FILE[,FILE…]",
                    help="decoded utterances: read when it exists, else written; several "
                    "files (decoded by runs with other --conditions) are read together")
    ap.add_argument("--conditions", default=None, metavar="C:LEAD,…",
                    help="commands only, in these conditions (e.g. babble10:0.5,babble30:0); "
                    "'chatter' among them: the chatter too")
    ap.add_argument("--detail", action="store_true",
                    help="also print the rate per condition and voice, and the grammar's alone")
    ap.add_argument("--settings", default=None, metavar="JSON",
                    help="SphinxSettings fields to change, as a JSON object "
                    "(e.g. '{\"cmn\": \"batch\"}')")
    args = ap.parse_args(argv)
    reason = espeak_missing()
    if reason is None:
        try:
            import pocketsphinx  # noqa: F401
            import soundfile  # noqa: F401
        except ImportError as err:
            reason = f"{err.name} is not installed (pip install 'naomi[asr]')"
    if reason:
        print(f"asr: skipped: {reason}")
        return 0
    from adapters.speech.sphinx import CommandRecognizer, SphinxSettings
    from adapters.speech.sphinx.rejection import Rejection
    from fsm import commands

    @functools.lru_cache(maxsize=65536)
    def parse(text: str) -> tuple[str | None, str | None]:
        intent = commands.parse(text, ("en", "pt"))
        return (intent.name, intent.argument) if intent else (None, None)

    part = "tune" if args.tune else "heldout"
    voices = ev.TUNE_VOICES if args.tune else ev.HELDOUT_VOICES
    chatter = [t for t, _ in ev.read_corpus(CORPUS / f"{part}.txt")]
    cmds = ev.command_items(commands.PHRASES["en"], 2 if args.quick else None)
    if args.quick:
        chatter = chatter[::4]
    conditions = list(ev.COMMAND_CONDITIONS)
    if not args.tune:
        conditions.append(("pink20", 0.5))  # the previous benchmark's condition
    with_chatter = True
    if args.conditions:
        names = args.conditions.split(",")
        with_chatter = "chatter" in names
        conditions = [_condition(c) for c in names if c != "chatter"]
    noises = ev.Noises([t for t, _ in ev.read_corpus(CORPUS / "babble.txt")],
                       seed=11 if args.tune else 23)
    try:
        changed = json.loads(args.settings) if args.settings else {}
        if not isinstance(changed, dict):
            raise ValueError("expected a JSON object of SphinxSettings fields")
        defaults = SphinxSettings(**changed)
    except ValueError as err:  # pydantic's ValidationError and JSONDecodeError too
        ap.error(f"--settings: {err}")
    open_settings = defaults.model_copy(update={
        "min_confidence": 0.0, "score_mid": -1e6, "min_word_score": -1e12,
        "max_unexplained": 1.0, "max_outside": 1.0, "strict_min_confidence": 0.0,
        "strict_min_word_score": -1e12, "strict_max_unexplained": 1.0,
        "strict_max_outside": 1.0, "strict_score_mid": -1e6,
    })
    caches = [Path(c) for c in args.cache.split(",")] if args.cache else []
    cache = caches[0] if len(caches) == 1 else None
    if len(caches) > 1 and not all(c.exists() for c in caches):
        ap.error("--cache: several files are only read, and one is missing: "
                 + ", ".join(str(c) for c in caches if not c.exists()))
    if caches and all(c.exists() for c in caches):
        outcomes: list[ev.Outcome] = []
        phone_count = ev.dictionary_phone_count(defaults)
        for c in caches:
            with c.open("rb") as fin:
                outcomes += ev.rescore(pickle.load(fin), phone_count)
    else:
        rec = CommandRecognizer(open_settings, jsgf=commands.jsgf("en"), parse_intent=parse)
        rec.setup()
        seed = 3 if args.tune else 7
        outcomes = list(ev.decode(rec, ev.make_clips(cmds, voices, conditions, noises,
                                                     seed=seed)))
        if with_chatter:
            outcomes += list(ev.decode(rec, ev.make_clips(
                [(t, None, None) for t in chatter], voices, ev.CHATTER_CONDITIONS, noises,
                seed=seed + 1)))
        if cache is not None:
            light = [dataclasses.replace(o, clip=dataclasses.replace(o.clip, pcm=o.clip.pcm[:0]))
                     for o in outcomes]
            with cache.open("wb") as fout:
                pickle.dump(light, fout)
    strict = defaults.strict_intents
    chosen = defaults
    tunable = [o for o in outcomes if o.clip.intent is None
               or (o.clip.condition, o.clip.lead_s) in ev.COMMAND_CONDITIONS]
    if args.tune and len({o.clip.intent is None for o in tunable}) < 2:
        picked = "nothing (choosing needs commands and chatter: read all parts' caches)"
    elif args.tune:
        chosen, _ = ev.tune_settings(tunable, defaults, parse)
        picked = ", ".join(f"{n}={_value(getattr(chosen, n))}" for n in ev.TUNED)
    rule, grammar_alone = Rejection(chosen), Rejection(open_settings)

    def summary(condition: str | None = None, lead: float | None = None,
                voice: str | None = None, judge: Rejection = rule) -> ev.Summary:
        """Commands of one condition (lead, voice); everything when condition is None."""
        keep = [o for o in outcomes if condition is None or (
            o.clip.intent is not None and o.clip.condition == condition
            and lead in (None, o.clip.lead_s) and voice in (None, o.clip.voice.kind))]
        return ev.summarise(keep, strict, rejection=judge, parse=parse)

    s = summary()
    parts = []
    for kind in dict.fromkeys(c for c, _ in conditions):
        leads = [lead for c, lead in conditions if c == kind]
        text = f"{_label(kind)} {100 * summary(kind).accuracy:.1f}%"
        if len(leads) > 1:
            text += " (" + ", ".join(f"lead {lead:g} s {100 * summary(kind, lead).accuracy:.1f}%"
                                     for lead in leads) + ")"
        parts.append(text)
    line = (f"asr ({'tuning' if args.tune else 'held-out'} set, synthetic espeak-ng speech, "
            f"{len(voices)} voices)")
    if s.commands:
        line += (": commands right: " + "; ".join(parts)
                 + f"; all {100 * s.accuracy:.1f}% ({s.correct}/{s.commands}), wrong {s.wrong}")
    if s.chatter:
        line += (f"; chatter taken as a command {100 * s.chatter_rate:.2f}% "
                 f"({s.chatter_accepted}/{s.chatter}), as start/stop/done/cancel/yes/no/"
                 f"freeze/resume {100 * s.strict_rate:.2f}%")
    line += (f"; latency after speech p50 {s.latency_ms(50):.0f} ms "
             f"p95 {s.latency_ms(95):.0f} ms; RTF {s.rtf:.3f}")
    if args.tune:
        line += f"; chosen: {picked}"
    print(line)
    if args.detail:  # per condition, lead and voice: with the thresholds / grammar alone
        for kind, lead in conditions:
            for voice in voices:
                b = summary(kind, lead, voice.kind)
                g = summary(kind, lead, voice.kind, grammar_alone)
                print(f"  {_label(kind)} lead {lead:g} s {voice.kind}: right "
                      f"{100 * b.accuracy:.1f}% (grammar alone {100 * g.accuracy:.1f}%) "
                      f"of {b.commands}")
        if s.commands and s.chatter:
            for who in (None, *(v.kind for v in voices)):
                print(f"  {who or 'all voices'}: right commands against chatter forced "
                      "onto a command (median, p10 / median, p90): " + "; ".join(
                          _separation(ev.separation(outcomes, parse, f, who), f)
                          for f in ("phone_ratio", "english_ratio")))
    if args.misses:
        for m in s.missed:
            print("  missed", m)
        for f in s.false_alarms:
            print("  false alarm", f)
    return 0


def _value(v: object) -> str:
    """A chosen setting as it would be written in the config."""
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k}: {x:g}" for k, x in v.items()) + "}"
    return f"{v:g}" if isinstance(v, float) else str(v)


def _separation(sep: ev.Separation, name: str) -> str:
    return (f"{name} {sep.right_median:.1f}, {sep.right_p10:.1f} / {sep.chatter_median:.1f}, "
            f"{sep.chatter_p90:.1f} ({sep.n_right} / {sep.n_chatter})")


def _condition(text: str) -> tuple[str, float]:
    """``babble20:0.5`` → (``babble20``, 0.5) (condition, leading silence)."""
    cond, _, lead = text.partition(":")
    ev.parse_condition(cond)
    return cond, float(lead or 0.5)


def _label(kind: str) -> str:
    noise, snr = ev.parse_condition(kind)
    return "quiet" if snr is None else f"{noise} {snr:g} dB"


if __name__ == "__main__":
    sys.exit(main())
