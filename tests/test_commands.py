"""The command grammar (fsm/commands.py): both languages, synonyms, fillers,
punctuation, case, accents, slots, ambiguity, names, and the generated JSGF."""

from __future__ import annotations

import importlib.util
import re

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from adapters.messages import INTENTS
from fsm import commands
from fsm.commands import Intent, jsgf, normalise_name, parse, phrases

# --------------------------------------------------------------------------- tables


@pytest.mark.parametrize("lang", ["en", "pt"])
def test_every_intent_has_phrases_in_both_languages(lang: str) -> None:
    assert set(commands.PHRASES[lang]) == set(INTENTS)
    for intent in INTENTS:
        assert commands.PHRASES[lang][intent], (lang, intent)


@pytest.mark.parametrize("langs", [("en",), ("pt",), ("en", "pt")])
def test_no_phrase_belongs_to_two_intents(langs: tuple[str, ...]) -> None:
    owner: dict[str, str] = {}
    for lang in langs:
        for intent, table in commands.PHRASES[lang].items():
            for phrase in table:
                key = " ".join(commands._key(phrase))
                assert owner.setdefault(key, intent) == intent, (phrase, owner[key], intent)


@pytest.mark.parametrize(
    ("lang", "intent", "phrase"),
    [
        (lang, intent, phrase)
        for lang, table in commands.PHRASES.items()
        for intent, phrases_ in table.items()
        for phrase in phrases_
    ],
)
def test_every_table_phrase_parses_to_its_intent(lang: str, intent: str, phrase: str) -> None:
    text = phrase.replace(commands.SLOT, "big wave")
    got = parse(text, (lang,))
    assert got is not None, text
    assert (got.name, got.lang) == (intent, lang)
    if commands.SLOT in phrase:
        assert got.argument == "big wave"
    else:
        assert got.argument is None
    # and with both languages active (no cross-language collision)
    both = parse(text)
    assert both is not None
    assert both.name == intent


# --------------------------------------------------------------------------- English


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("do you know this movement?", Intent("query")),
        ("Hello robot, do you know this movement?", Intent("query")),
        ("DO YOU KNOW THIS MOVEMENT", Intent("query")),
        ("hey robot... what movement is this??", Intent("query")),
        ("Guess what this is!", Intent("query")),
        ("start", Intent("start")),
        ("ok, start please", Intent("start")),
        ("Let's go!", Intent("start")),
        ("I'm ready", Intent("start")),
        ("stop", Intent("stop")),
        ("Stop!", Intent("stop")),
        ("stop now, robot", Intent("stop")),
        ("that's it", Intent("stop")),
        ("done", Intent("done")),
        ("I'm done.", Intent("done")),
        ("we are done, thank you", Intent("done")),
        ("call it big wave", Intent("name", "big wave")),
        ("Call it Big Wave!", Intent("name", "Big Wave")),
        ("its name is Bolt", Intent("name", "Bolt")),
        ("it's called the windmill, please", Intent("name", "windmill")),
        ("learn this movement", Intent("teach")),
        ("please learn this one", Intent("teach")),
        ("let me teach you", Intent("teach")),
        ("learn by touch", Intent("teach_by_touch")),
        ("I will move your arms", Intent("teach_by_touch")),
        ("show me the airplane", Intent("show", "airplane")),
        ("Show me hands on hips!", Intent("show", "hands on hips")),
        ("can you show me big_wave please", Intent("show", "big wave")),
        ("do the goodbye", Intent("show", "goodbye")),
        ("cancel", Intent("cancel")),
        ("never mind", Intent("cancel")),
        ("call it off", Intent("cancel")),  # a phrase beats the "call it X" slot
        ("yes", Intent("yes")),
        ("Yeah!", Intent("yes")),
        ("ok", Intent("yes")),
        ("um, ok", Intent("yes")),
        ("no", Intent("no")),
        ("No thank you.", Intent("no")),
        ("freeze", Intent("freeze")),
        ("FREEZE!!!", Intent("freeze")),
        ("emergency stop", Intent("freeze")),
        ("Emergency stop, now!", Intent("freeze")),
        ("stop moving", Intent("freeze")),
        ("resume", Intent("resume")),
        ("you can move again", Intent("resume")),
        ("continue please", Intent("resume")),
    ],
)
def test_english(text: str, expected: Intent) -> None:
    assert parse(text) == expected


# --------------------------------------------------------------------------- Portuguese


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("conheces este movimento?", Intent("query", lang="pt")),
        ("Olá robô, conheces este movimento?", Intent("query", lang="pt")),
        ("Sabes que movimento é este?", Intent("query", lang="pt")),
        ("sabes que movimento e este", Intent("query", lang="pt")),  # typed without accents
        ("começa", Intent("start", lang="pt")),
        ("Comeca!", Intent("start", lang="pt")),
        ("vamos começar", Intent("start", lang="pt")),
        ("começa, por favor", Intent("start", lang="pt")),
        ("para", Intent("stop", lang="pt")),
        ("Pára!", Intent("stop", lang="pt")),
        ("nao, para", Intent("stop", lang="pt")),  # "nao" is the robot's name here
        ("Não, pára!", Intent("stop", lang="pt")),  # "no, stop": the command wins
        ("pronto", Intent("done", lang="pt")),
        ("Terminei.", Intent("done", lang="pt")),
        ("já está", Intent("done", lang="pt")),
        ("é tudo, robô", Intent("done", lang="pt")),
        ("chama-lhe onda grande", Intent("name", "onda grande", "pt")),
        ("Nao, chama-lhe Onda Grande!", Intent("name", "Onda Grande", "pt")),
        ("chama lhe avião", Intent("name", "avião", "pt")),
        ("o nome é a estrela", Intent("name", "estrela", "pt")),
        ("aprende este movimento", Intent("teach", lang="pt")),
        ("Aprende isto, por favor", Intent("teach", lang="pt")),
        ("vou ensinar-te", Intent("teach", lang="pt")),
        ("aprende pelo toque", Intent("teach_by_touch", lang="pt")),
        ("mostra-me o avião", Intent("show", "avião", "pt")),
        ("Mostra-me as mãos na anca!", Intent("show", "mãos na anca", "pt")),
        ("cancela", Intent("cancel", lang="pt")),
        ("esquece isso", Intent("cancel", lang="pt")),
        ("sim", Intent("yes", lang="pt")),
        ("Sim, por favor!", Intent("yes", lang="pt")),
        ("está bem", Intent("yes", lang="pt")),
        ("não", Intent("no", lang="pt")),
        ("nao", Intent("no", lang="pt")),
        ("Não, obrigado.", Intent("no", lang="pt")),
        ("congela", Intent("freeze", lang="pt")),
        ("paragem de emergência", Intent("freeze", lang="pt")),
        ("PARAGEM DE EMERGENCIA!", Intent("freeze", lang="pt")),
        ("pára tudo", Intent("freeze", lang="pt")),
        ("estátua!", Intent("freeze", lang="pt")),
        ("continua", Intent("resume", lang="pt")),
        ("podes continuar", Intent("resume", lang="pt")),
    ],
)
def test_portuguese(text: str, expected: Intent) -> None:
    assert parse(text) == expected


# --------------------------------------------------------------------------- ambiguity


def test_stop_and_emergency_stop_are_distinct() -> None:
    assert parse("stop") == Intent("stop")
    assert parse("emergency stop") == Intent("freeze")
    assert parse("stop, emergency stop!") == Intent("freeze")
    assert parse("stop recording") == Intent("stop")
    assert parse("stop everything") == Intent("freeze")
    assert parse("para") == Intent("stop", lang="pt")
    assert parse("para tudo") == Intent("freeze", lang="pt")


def test_safety_wins_and_answers_yield_to_commands() -> None:
    assert parse("no, freeze") == Intent("freeze")
    assert parse("freeze. no.") == Intent("freeze")
    assert parse("I said freeze now please") == Intent("freeze")  # freeze anywhere
    assert parse("yes, call it big wave") == Intent("name", "big wave")
    assert parse("ok. start!") == Intent("start")
    assert parse("yes. no.") == Intent("no")  # the last answer


def test_nothing_in_the_grammar_gives_none() -> None:
    for text in (
        "", "   ", "!!!", "what a lovely day today", "hello robot", "please", "big wave",
        "airplane", "I want to stop playing", "don't stop", "show me", "call it",
        "show me the", "do you know", "I like ice cream", "olá", "o avião",
        "não sei", "nao",  # "nao" alone is Portuguese "no": only when pt is active
    ):
        langs = ("en",) if text == "nao" else ("en", "pt")
        assert parse(text, langs) is None, text


def test_idioms_and_implausible_names_are_no_slot_command() -> None:
    """A slot takes a name, not any words: idioms and arguments that begin with a
    pronoun, a possessive, a question word or a preposition are everyday talk."""
    for text in (
        "show me your hands", "show me how", "show me what you got", "show me my picture",
        "call it a day", "let's call it a day", "call it quits", "call it even",
        "name it after me", "name it whatever you like", "let me see that", "do the same",
        "let me see it", "do it again", "mostra-me isso", "mostra-me como", "faz isso",
        "chama-lhe o que quiseres", "quero ver-te",
    ):
        assert parse(text) is None, text
    # names still go through, in both languages, articles dropped, unknown ones too (the
    # robot then says it does not know them)
    assert parse("show me your favourite") is None
    assert parse("show me the airplane") == Intent("show", "airplane")
    assert parse("show me tango") == Intent("show", "tango")
    assert parse("call it a big wave") == Intent("name", "big wave")
    assert parse("call it daisy") == Intent("name", "daisy")
    assert parse("mostra-me o avião") == Intent("show", "avião", "pt")
    assert parse("chama-lhe onda grande") == Intent("name", "onda grande", "pt")


def test_languages_restrict_the_grammar() -> None:
    assert parse("começa", ("en",)) is None
    assert parse("start", ("pt",)) is None
    assert parse("start", ("pt", "en")) == Intent("start")
    assert parse("começa", "pt") == Intent("start", lang="pt")
    with pytest.raises(ValueError, match="unknown language"):
        parse("start", ("en", "fr"))
    with pytest.raises(ValueError, match="empty"):
        parse("start", ())


def test_overlong_slot_is_not_a_name() -> None:
    assert parse("call it one two three four five six") == Intent(
        "name", "one two three four five six"
    )
    assert parse("call it one two three four five six seven") is None


@given(st.text(max_size=200))
@settings(max_examples=300, deadline=None)
def test_parse_never_raises(text: str) -> None:
    got = parse(text)
    assert got is None or (got.name in INTENTS and got.lang in ("en", "pt"))
    if got is not None and got.argument is not None:
        assert got.argument.strip()


# --------------------------------------------------------------------------- names


@pytest.mark.parametrize(
    ("text", "name"),
    [
        ("Big Wave!", "big_wave"),
        ("big wave", "big_wave"),
        ("  Onda   Grande ", "onda_grande"),
        ("Avião", "avião"),
        ("hands-on-hips", "hands_on_hips"),
        ("big_wave", "big_wave"),
        ("../../etc/passwd", "etc_passwd"),
        ("wave 2", "wave_2"),
    ],
)
def test_normalise_name(text: str, name: str) -> None:
    assert normalise_name(text) == name


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("", "no letters"),
        ("!!! ...", "no letters"),
        ("💃 ✨", "no letters"),
        ("x" * 49, "at most 48"),
    ],
)
def test_normalise_name_rejects_absurd_names(text: str, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        normalise_name(text)


def test_display_name() -> None:
    assert commands.display_name("big_wave") == "big wave"


# --------------------------------------------------------------------------- generated


def test_phrases_are_the_tables_normalised_without_repeats() -> None:
    en = phrases(["en"])
    assert len(en) == len(set(en))
    assert "do you know this movement" in en
    assert "call it {name}" in en
    assert "lets go" in en  # apostrophes folded like parse does
    both = phrases(["en", "pt"])
    assert "comeca" in both
    assert "paragem de emergencia" in both
    assert set(en) < set(both)
    n = sum(len(t) for t in commands.PHRASES["en"].values())
    assert len(en) <= n
    for p in both:
        assert parse(p.replace(commands.SLOT, "wave")) is not None, p


def _rules(text: str) -> dict[str, str]:
    out = {}
    for line in text.splitlines():
        m = re.match(r"^(?:public\s+)?<(\w+)>\s*=\s*(.*);$", line)
        if m:
            out[m.group(1)] = m.group(2)
    return out


def test_jsgf_is_generated_from_the_tables() -> None:
    text = jsgf("en")
    assert text.startswith("#JSGF V1.0;")
    rules = _rules(text)
    assert set(INTENTS) <= set(rules)
    for intent in INTENTS:
        for phrase in commands.PHRASES["en"][intent]:
            alt = " ".join(orig.lower() for _, orig in commands._tokens(
                phrase.replace(commands.SLOT, "")))
            alts = [a.strip().removesuffix("<slot>").strip() for a in rules[intent].split("|")]
            assert alt in alts, (intent, phrase)
    assert "<lead>" not in text  # fillers only on request
    assert "<lead>" in jsgf("en", fillers=True)
    # the default library's movements and the names handed over are in the slot
    assert "hands on hips" in rules["slot"]
    assert "big wave" in rules["slot"]
    assert "zig zag" in _rules(jsgf("en", ["zig_zag"]))["slot"]
    pt = jsgf("pt")
    assert "chama lhe <slot>" in pt
    assert "paragem de emergência" in pt
    with pytest.raises(ValueError, match="unknown language"):
        jsgf("fr")


@pytest.mark.skipif(importlib.util.find_spec("pocketsphinx") is None,
                    reason="pocketsphinx is not installed (pip install 'naomi[asr]')")
def test_jsgf_is_accepted_by_pocketsphinx_and_its_words_are_known() -> None:
    from pocketsphinx import Decoder

    from adapters.speech.sphinx import DEFAULT_PRONUNCIATIONS
    from adapters.speech.sphinx.jsgf import grammar_words as _grammar_words

    d = Decoder(lm=None, loglevel="FATAL")
    text = jsgf("en")
    missing = {w for w in _grammar_words(text) if d.lookup_word(w) is None}
    assert missing <= set(DEFAULT_PRONUNCIATIONS), missing
    for word in missing:
        d.add_word(word, DEFAULT_PRONUNCIATIONS[word], False)
    d.add_jsgf_string("naomi", text)  # raises on a grammar error
    d.activate_search("naomi")
