"""``naomi listen --wav FILE``: the commands spoken in a sound file, as JSON.

The file (WAV or any format libsndfile reads; other rates and several channels are
converted to 16 kHz mono) goes through the same recogniser as ``speech_in: {adapter:
pocketsphinx}`` — endpointing, the command grammar of ``fsm/commands.py``,
out-of-grammar rejection — with the configuration's ``speech_in`` settings when they
are pocketsphinx's. It prints one JSON line ``{"text", "intent", "argument",
"confidence"}`` for the first command heard; ``intent`` is null (and ``text`` empty)
when nothing in the grammar was said, ``confidence`` then being that of the best
rejected guess (0 for silence). ``--all`` prints one line per utterance instead.
``--explain`` adds ``"explain"``: for each utterance the line stands for, the grammar's
hypothesis, the scores the rejection judged and the reason of its decision.
"""

from __future__ import annotations

import argparse
import json
from typing import TYPE_CHECKING, Any

from app.commands.common import config_from_args

if TYPE_CHECKING:
    from adapters.speech.sphinx import Recognition

NAME = "listen"
HELP = "recognise the spoken commands of a sound file (e.g. WAV): one JSON line"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--wav", required=True, metavar="FILE",
                   help="sound file (WAV, any rate and channels; 16 kHz mono needs no conversion)")
    p.add_argument("--all", action="store_true", help="one JSON line per utterance")
    p.add_argument("--explain", action="store_true",
                   help="add the scores behind each decision (key 'explain')")
    p.add_argument(
        "--min-confidence", type=float, default=None, metavar="P",
        help="acceptance threshold 0..1 (default: speech_in.min_confidence or 0.5)",
    )


def run(args: argparse.Namespace) -> int:
    from adapters.speech.sphinx import CommandRecognizer, SphinxSettings
    from fsm import commands

    cfg = config_from_args(args)
    settings = cfg.speech_in if isinstance(cfg.speech_in, SphinxSettings) else SphinxSettings()
    if args.min_confidence is not None:
        if not 0.0 <= args.min_confidence <= 1.0:
            raise SystemExit("naomi listen: --min-confidence must be within 0..1")
        settings = settings.model_copy(update={"min_confidence": args.min_confidence})
    languages = tuple(cfg.languages)

    def parse(text: str) -> tuple[str | None, str | None]:
        intent = commands.parse(text, languages)
        return (intent.name, intent.argument) if intent else (None, None)

    recognizer = CommandRecognizer(
        settings, jsgf=commands.jsgf(settings.lang), parse_intent=parse
    )
    recognizer.setup()
    results = recognizer.decode_wav(args.wav)

    def line(r: Recognition | None, explained: list[Recognition]) -> str:
        out: dict[str, Any] = (
            {"text": "", "intent": None, "argument": None, "confidence": 0.0}
            if r is None else
            {"text": r.text, "intent": r.intent, "argument": r.argument,
             "confidence": round(r.confidence, 4)}
        )
        if args.explain:
            out["explain"] = [x.explain() for x in explained]
        return json.dumps(out, ensure_ascii=False)

    if args.all:
        for r in results:
            print(line(r, [r]))
        if not results:
            print(line(None, []))
        return 0
    accepted = [r for r in results if r.accepted]
    if accepted:
        print(line(accepted[0], results))
    elif results:
        print(line(max(results, key=lambda r: r.confidence), results))
    else:
        print(line(None, []))
    return 0
