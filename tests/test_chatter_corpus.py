"""The chatter corpus (tests/data/chatter): what bench/asr.py measures rejection on."""

from __future__ import annotations

from collections import Counter

from adapters.speech.asr_eval import read_corpus
from fsm import commands
from tests.conftest import REPO

DATA = REPO / "tests" / "data" / "chatter"


def test_no_chatter_sentence_is_a_command_as_text() -> None:
    """Chatter measures the recogniser: a sentence the text grammar takes as a command
    would measure the grammar instead."""
    for part in ("tune", "heldout", "babble"):
        bad = [(t, i) for t, _ in read_corpus(DATA / f"{part}.txt")
               if (i := commands.parse(t, ("en", "pt"))) is not None]
        assert bad == [], part


def test_parts_are_large_disjoint_and_alike() -> None:
    tune = read_corpus(DATA / "tune.txt")
    held = read_corpus(DATA / "heldout.txt")
    babble = read_corpus(DATA / "babble.txt")
    assert len(tune) >= 180 and len(held) >= 180
    texts = [t for t, _ in tune], [t for t, _ in held], [t for t, _ in babble]
    assert not set(texts[0]) & set(texts[1])
    assert not (set(texts[0]) | set(texts[1])) & set(texts[2])
    for t in texts[:2]:
        assert len(set(t)) == len(t)  # no repeats
    cats_t, cats_h = Counter(c for _, c in tune), Counter(c for _, c in held)
    assert set(cats_t) == set(cats_h)
    for cat in ("requests", "names", "numbers", "single", "laughter",
                "command words in other meanings"):
        assert cats_t[cat] >= 5 and cats_h[cat] >= 5, cat


def test_praise_is_not_done() -> None:
    assert commands.parse("well done") is None
    assert commands.parse("well, done").name == "done"  # type: ignore[union-attr]
