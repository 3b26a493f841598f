"""The command grammar: utterance text → :class:`Intent`, in English and Portuguese.

The tables below are the one place the command phrases live. Everything else is
generated from them: :func:`parse` (typed text, bus utterances, ASR output),
:func:`phrases` (keyword lists for recognisers) and :func:`jsgf` (the grammar handed to
pocketsphinx). Never write a phrase list a second time elsewhere.

Matching is deliberately strict, so that chatter near the robot does not become a
command: after normalisation (lower case, accents and punctuation dropped, hyphens and
apostrophes folded: "Pára!" → ``para``, "chama-lhe" → ``chama lhe``, "it's" → ``its``)
an utterance, or one of its comma/full-stop separated clauses, must *be* a phrase of the
table once leading vocatives/fillers ("hello robot", "please", "ok", "nao", "olá robô",
"por favor", …) and trailing fillers ("please", "now", "por favor", "agora", …) are
removed. Phrases with a slot (``{name}``) take the rest of the clause as the argument
("call it Big Wave!" → ``Intent("name", "Big Wave")``; a leading article is dropped:
"show me the airplane" → ``"airplane"``), unless it cannot be a name: it begins with a
word of :data:`NOT_NAME_WORDS` ("show me your hands", "name it after me") or the clause
is an idiom of :data:`SLOT_IDIOMS` ("call it a day"). Arbitrary words give ``None``.

When several clauses match ("no, stop", "yes, call it big wave") safety wins first
(``freeze`` anywhere), then the last command that is not a bare yes/no, then the last
yes/no. As a last resort a ``freeze`` phrase found *anywhere* in an utterance that matched
nothing else still freezes the robot ("I said freeze!"): a spurious freeze costs a
"resume", a missed one could hurt.

"stop" (end a demonstration) and "emergency stop" / "freeze" (halt everything) are
distinct phrases of distinct intents, so they never collide. The word ``nao`` is both
the robot's name and Portuguese "não": a clause that is exactly "não" means ``no``
(Portuguese active), elsewhere a leading "nao" is a vocative and dropped ("nao, para" →
``stop``).
"""

from __future__ import annotations

import functools
import re
import unicodedata
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import Final

from adapters.messages import INTENTS

# --------------------------------------------------------------------------- tables

#: Placeholder of the argument in slot phrases (always the last word of a phrase).
SLOT: Final = "{name}"

#: Command phrases per language and intent. The first phrase of each intent is its
#: canonical form (used in help texts and the ASR test corpus). Written as people write
#: them (accents, apostrophes, hyphens); matching normalises both sides.
PHRASES: Final[Mapping[str, Mapping[str, tuple[str, ...]]]] = {
    "en": {
        "query": (
            "do you know this movement",
            "do you know this one",
            "do you know this",
            "do you know what this is",
            "do you know this move",
            "what movement is this",
            "what is this movement",
            "what am i doing",
            "guess this movement",
            "guess what this is",
            "do you recognize this movement",
            "do you recognise this movement",
        ),
        "start": (
            "start",
            "begin",
            "go",
            "start recording",
            "let's start",
            "let's go",
            "i'm ready",
            "i am ready",
            "ready",
        ),
        "stop": (
            "stop",
            "stop recording",
            "end",
            "that's it",
            "that is it",
        ),
        "done": (
            "done",
            "i'm done",
            "i am done",
            "we are done",
            "finished",
            "i'm finished",
            "i am finished",
            "that's all",
            "that is all",
            "no more",
        ),
        "name": (
            "call it {name}",
            "its name is {name}",
            "it's called {name}",
            "it is called {name}",
            "name it {name}",
            "the name is {name}",
            "call this {name}",
        ),
        "teach": (
            "learn this movement",
            "learn this",
            "learn this one",
            "learn this move",
            "learn a new movement",
            "learn my movement",
            "let me teach you",
            "i will teach you",
            "i want to teach you",
            "teach",
            "learn",
        ),
        "teach_by_touch": (
            "learn by touch",
            "learn by touching",
            "learn by hand",
            "teach by touch",
            "i will move your arms",
            "let me move your arms",
        ),
        "show": (
            "show me {name}",
            "show {name}",
            "do the {name}",
            "let me see {name}",
        ),
        "cancel": (
            "cancel",
            "never mind",
            "nevermind",
            "forget it",
            "forget about it",
            "call it off",
            "abort",
        ),
        "yes": (
            "yes",
            "yeah",
            "yep",
            "sure",
            "ok",
            "okay",
            "yes please",
        ),
        "no": (
            "no",
            "nope",
            "no thanks",
            "no thank you",
            "not now",
        ),
        "freeze": (
            "freeze",
            "emergency stop",
            "emergency",
            "stop everything",
            "stop moving",
            "stop the robot",
            "halt",
        ),
        # resume lifts an emergency stop: only long, distinctive phrases ("go on" was
        # heard for "done" in the audio benchmark)
        "resume": (
            "resume",
            "continue",
            "carry on",
            "keep going",
            "unfreeze",
            "you can move again",
        ),
        "play": (
            "let's play copy me",
            "play copy me",
            "let's play the copy game",
            "play the copy game",
            "copy me",
            "let's play",
        ),
        "stop_game": (
            "end the game",
            "the game is over",
            "no more games",
            "stop the game",
            "game over",
        ),
    },
    "pt": {
        "query": (
            "conheces este movimento",
            "conheces este",
            "conheces isto",
            "conheces esse movimento",
            "sabes este movimento",
            "sabes que movimento é este",
            "sabes o que é isto",
            "que movimento é este",
            "reconheces este movimento",
            "adivinha este movimento",
            "adivinha o que é isto",
        ),
        "start": (
            "começa",
            "começar",
            "vamos começar",
            "podes começar",
            "inicia",
            "iniciar",
            "vai",
        ),
        "stop": (
            "pára",
            "para",
            "parar",
            "acabou",
            "chega",
            "pára de gravar",
        ),
        "done": (
            "pronto",
            "terminei",
            "já terminei",
            "acabei",
            "já acabei",
            "já está",
            "está feito",
            "terminámos",
            "terminamos",
            "é tudo",
        ),
        "name": (
            "chama-lhe {name}",
            "chama-se {name}",
            "o nome é {name}",
            "o nome dele é {name}",
            "dá-lhe o nome {name}",
            "põe-lhe o nome {name}",
        ),
        "teach": (
            "aprende este movimento",
            "aprende este",
            "aprende isto",
            "aprende um movimento novo",
            "aprende um novo movimento",
            "vou ensinar-te",
            "vou-te ensinar",
            "quero ensinar-te",
            "ensina",
            "aprende",
        ),
        "teach_by_touch": (
            "aprende pelo toque",
            "aprende por toque",
            "aprender pelo toque",
            "aprende com as mãos",
            "vou mexer nos teus braços",
        ),
        "show": (
            "mostra-me {name}",
            "mostra {name}",
            "faz {name}",
            "quero ver {name}",
        ),
        "cancel": (
            "cancela",
            "cancelar",
            "esquece",
            "esquece isso",
            "deixa estar",
            "deixa",
        ),
        "yes": (
            "sim",
            "claro",
            "está bem",
            "pode ser",
            "sim por favor",
        ),
        "no": (
            "não",
            "não obrigado",
            "não obrigada",
            "agora não",
        ),
        "freeze": (
            "congela",
            "paragem de emergência",
            "emergência",
            "pára tudo",
            "para tudo",
            "não te mexas",
            "fica quieto",
            "estátua",
        ),
        "resume": (
            "continua",
            "continuar",
            "podes continuar",
            "recomeça",
            "retoma",
            "descongela",
            "podes mexer-te",
        ),
        "play": (
            "vamos jogar",
            "vamos jogar ao imita-me",
            "jogar ao imita-me",
            "imita-me",
            "joga comigo",
        ),
        "stop_game": (
            "parar o jogo",
            "pára o jogo",
            "acabou o jogo",
            "fim do jogo",
            "chega de jogar",
        ),
    },
}

#: Vocatives and fillers dropped at the start of a clause (all active languages apply).
#: Not "well": "well done" is praise, not ``done``.
LEADING_FILLERS: Final[Mapping[str, tuple[str, ...]]] = {
    "en": (
        "hello robot", "hey robot", "hi robot", "hello", "hey", "hi", "robot", "nao",
        "naomi", "please", "ok", "okay", "so", "now", "and", "um", "uh", "er",
        "can you", "could you", "would you", "will you", "you can", "now you can",
    ),
    "pt": (
        "olá robô", "olá", "ei", "eh", "robô", "nao", "naomi",
        "por favor", "então", "bem", "agora", "e", "hum", "podes", "consegues", "vá",
    ),
}

#: Fillers dropped at the end of a clause.
TRAILING_FILLERS: Final[Mapping[str, tuple[str, ...]]] = {
    "en": ("please", "now", "robot", "nao", "naomi", "then", "for me", "thanks", "thank you"),
    "pt": ("por favor", "se faz favor", "agora", "robô", "nao", "naomi", "lá", "então"),
}

#: Articles dropped at the start of an argument ("show me the airplane").
ARTICLES: Final[Mapping[str, tuple[str, ...]]] = {
    "en": ("the", "a", "an"),
    "pt": ("o", "a", "os", "as", "um", "uma"),
}

#: Words that cannot begin a movement name: a slot phrase whose argument starts with one
#: is everyday talk ("show me your hands", "name it after me", "mostra-me isso"), not a
#: command. Pronouns, possessives, demonstratives, question words, prepositions.
NOT_NAME_WORDS: Final[Mapping[str, tuple[str, ...]]] = {
    "en": (
        "me", "you", "your", "yours", "my", "mine", "our", "ours", "his", "her", "hers",
        "their", "theirs", "him", "us", "them", "it", "its", "this", "that", "these",
        "those", "how", "what", "whatever", "where", "when", "why", "who", "which", "after",
        "before", "about", "for", "with", "to", "at", "on", "in", "off", "up", "out",
        "again", "some", "something", "anything", "everything", "nothing", "same",
        "more", "another",
    ),
    "pt": (
        "me", "te", "nos", "vos", "lhe", "lhes", "eu", "tu", "ele", "ela", "eles", "elas",
        "meu", "minha", "teu", "tua", "seu", "sua", "nosso", "nossa", "isso", "isto",
        "aquilo", "como", "que", "onde", "quando", "porque", "quem", "qual", "depois",
        "antes", "outra", "outro", "mais",
    ),
}

#: Whole clauses that a slot phrase would take, but are idioms (after fillers).
SLOT_IDIOMS: Final[Mapping[str, tuple[str, ...]]] = {
    "en": ("call it a day", "call it a night", "call it quits", "call it even",
           "call it a draw", "let's call it a day", "lets call it a day"),
    "pt": (),
}

#: Names a speech recogniser may hear in a ``{name}`` slot besides the movements it is
#: told about (a grammar-constrained recogniser needs a closed list; typed names are free).
SLOT_NAMES: Final[Mapping[str, tuple[str, ...]]] = {
    "en": ("big wave", "little wave", "wave", "dance", "robot dance", "star", "bird", "jump"),
    "pt": ("onda grande", "onda pequena", "onda", "dança", "dança do robô", "estrela",
           "pássaro", "salto"),
}

#: Fillers a speech recogniser's grammar may include (see :func:`jsgf`).
SPOKEN_FILLERS: Final[Mapping[str, tuple[tuple[str, ...], tuple[str, ...]]]] = {
    "en": (("hello robot", "hey robot", "robot", "please"), ("please", "robot")),
    "pt": (("olá robô", "robô", "por favor"), ("por favor", "robô")),
}

#: Intents that only answer a question; a real command in the same utterance wins.
_ANSWERS: Final = frozenset({"yes", "no"})

#: Longest movement name (characters, after normalisation).
MAX_NAME_CHARS: Final = 48
#: Most words a spoken name may have (the grammar's ``{name}`` slot).
MAX_NAME_WORDS: Final = 6

# --------------------------------------------------------------------------- API


@dataclass(frozen=True)
class Intent:
    """A recognised command: ``name`` is one of :data:`adapters.messages.INTENTS`;
    ``argument`` the raw text of the slot (``name``/``show``), ``lang`` the language of
    the phrase that matched."""

    name: str
    argument: str | None = None
    lang: str = "en"


def parse(text: str, languages: Sequence[str] = ("en", "pt")) -> Intent | None:
    """The intent of ``text`` in any of ``languages``, or ``None`` if it is no command.

    >>> parse("Hello robot, do you know this movement?")
    Intent(name='query', argument=None, lang='en')
    >>> parse("Nao, chama-lhe Onda Grande!")
    Intent(name='name', argument='Onda Grande', lang='pt')
    >>> parse("what a lovely day today") is None
    True
    """
    grammar = _grammar(_check_languages(languages))
    clauses = _clauses(text)
    matches = [m for m in (grammar.match(c) for c in clauses) if m is not None]
    if matches:
        for m in matches:
            if m.name == "freeze":
                return m
        commands = [m for m in matches if m.name not in _ANSWERS]
        return (commands or matches)[-1]
    whole = [tok for clause in clauses for tok in clause]
    if len(clauses) > 1:
        found = grammar.match(whole)
        if found is not None:
            return found
    return grammar.find_freeze(whole)


def phrases(languages: Sequence[str] = ("en", "pt")) -> list[str]:
    """Every command phrase of ``languages``, normalised (lower case, no accents or
    punctuation), in table order without repeats. Slot phrases keep the placeholder
    ``{name}`` as their last word (a keyword spotter cannot use them as they are)."""
    out: list[str] = []
    seen: set[str] = set()
    for lang in _check_languages(languages):
        for intent_phrases in PHRASES[lang].values():
            for phrase in intent_phrases:
                norm = _phrase_text(phrase)
                if norm not in seen:
                    seen.add(norm)
                    out.append(norm)
    return out


def intent_phrases(intent: str, lang: str = "en") -> tuple[str, ...]:
    """The phrases of one intent as written in the table (first = canonical)."""
    _check_languages((lang,))
    if intent not in PHRASES[lang]:
        raise ValueError(f"intent {intent!r} is unknown; expected one of {list(INTENTS)}")
    return PHRASES[lang][intent]


def jsgf(lang: str = "en", names: Sequence[str] = (), *, fillers: bool = False) -> str:
    """The grammar of ``lang`` as JSGF text, generated from the tables.

    The top rule is ``public <command>``: one intent rule (``<query>``, ``<start>``, …),
    with ``fillers=True`` between an optional leading and trailing filler of
    :data:`SPOKEN_FILLERS` (off by default: in the audio tests, optional fillers were
    inserted on noise and cost accuracy). Slot phrases end in ``<slot>``: the default
    movement library's names, :data:`SLOT_NAMES` and ``names`` (e.g. the movements the
    robot has learned, ``big_wave`` → ``big wave``). Words are lower case as written in
    the table (apostrophes and accents kept, hyphens split), i.e. dictionary words of a
    pronunciation lexicon. A recogniser may embed the grammar in its own rules (a
    garbage model) by renaming the public rule.
    """
    _check_languages((lang,))
    table = PHRASES[lang]
    intents = [i for i in INTENTS if i in table]
    body = "(" + " | ".join(f"<{i}>" for i in intents) + ")"
    if fillers:
        body = f"[<lead>] {body} [<trail>]"
    lines = ["#JSGF V1.0;", "", f"grammar naomi_{lang};", "", f"public <command> = {body};"]
    for intent in intents:
        alts = [_jsgf_phrase(p) for p in table[intent]]
        lines.append(f"<{intent}> = " + " | ".join(_unique(alts)) + ";")
    if fillers:
        lead, trail = SPOKEN_FILLERS[lang]
        lines.append("<lead> = " + " | ".join(_unique(_jsgf_words(f) for f in lead)) + ";")
        lines.append("<trail> = " + " | ".join(_unique(_jsgf_words(f) for f in trail)) + ";")
    slot = [_jsgf_words(n) for n in (*_library_names(lang), *SLOT_NAMES[lang], *names)]
    lines.append("<slot> = " + " | ".join(_unique(slot)) + ";")
    return "\n".join(lines) + "\n"


def _library_names(lang: str) -> tuple[str, ...]:
    """The default library's movements, as spoken (English names only)."""
    if lang != "en":
        return ()
    from models.human import LIBRARY_MOVEMENTS

    return tuple(display_name(n) for n in LIBRARY_MOVEMENTS)


def validate_name(name: object) -> str:
    """Return ``name`` if it is a movement name as stored, else raise ``ValueError``
    saying what is wrong. The one rule of the whole system (speech, store, CLI, wire):

    1 to :data:`MAX_NAME_CHARS` characters, each a lower-case letter of any alphabet
    (accents kept: ``avião``), a digit or ``_``, the first one not ``_``; in Unicode
    normal form NFC. So no spaces, dots, slashes, capitals, control characters or emoji:
    a name is safe as a file name and a Zenoh key chunk, and the robot can say it back
    (:func:`display_name`). :func:`normalise_name` turns free text into one.
    """
    if not isinstance(name, str):
        raise ValueError(f"movement name must be a string, got {type(name).__name__}")
    if not name:
        raise ValueError("movement name is empty")
    if len(name) > MAX_NAME_CHARS:
        raise ValueError(
            f"movement name is {len(name)} characters long; at most {MAX_NAME_CHARS} are "
            "allowed"
        )
    for ch in name:
        if not _name_char(ch):
            raise ValueError(
                f"movement name {name!r} contains {ch!r}: a name is lower-case letters, "
                "digits and '_' (e.g. big_wave or avião)"
            )
    if name[0] == "_":
        raise ValueError(f"movement name {name!r} must start with a letter or a digit, not '_'")
    if unicodedata.normalize("NFC", name) != name:
        raise ValueError(f"movement name {name!r} is not in Unicode normal form NFC")
    return name


def _name_char(ch: str) -> bool:
    if ch == "_":
        return True
    category = unicodedata.category(ch)
    return category == "Nd" or (category.startswith("L") and ch == ch.lower())


def normalise_name(text: str) -> str:
    """Free text (spoken, typed) → a movement name as stored (:func:`validate_name`).

    Lower case, words joined by ``_``: "Big Wave!" → ``big_wave``, "  Onda   Grande " →
    ``onda_grande``. Letters keep their accents ("Avião" → ``avião``); anything that is
    not a letter or digit separates words, so path tricks ("../x") cannot survive.
    Raises ``ValueError`` for text without a letter or digit, or a name longer than
    :data:`MAX_NAME_CHARS` characters.
    """
    if not isinstance(text, str):
        raise ValueError(f"movement name must be a string, got {type(text).__name__}")
    lowered = unicodedata.normalize("NFC", unicodedata.normalize("NFC", text).lower())
    name = "_".join(re.findall(r"[^\W_]+", lowered))
    if not name:
        raise ValueError(f"name {text[:60]!r} has no letters or digits; expected e.g. 'big wave'")
    if len(name) > MAX_NAME_CHARS:
        raise ValueError(
            f"name {text[:60]!r} is {len(name)} characters long; at most {MAX_NAME_CHARS}"
        )
    try:
        return validate_name(name)
    except ValueError as err:  # a letter that has no lower case form of its own, …
        raise ValueError(f"cannot make a movement name of {text[:60]!r}: {err}") from None


def display_name(name: str) -> str:
    """How a stored name is spoken: ``big_wave`` → ``big wave``."""
    return name.replace("_", " ")


# --------------------------------------------------------------------------- internals

_CLAUSE_SPLIT: Final = re.compile(r"[,.;:!?¡¿…\"“”«»()\[\]]+|\s[-–—]\s")
_TOKEN: Final = re.compile(r"[^\W_]+(?:['’][^\W_]+)*")

Tokens = list[tuple[str, str]]  # (normalised, original) per word


def _fold(word: str) -> str:
    """Normalised form of one word: lower case, accents and apostrophes dropped."""
    decomposed = unicodedata.normalize("NFKD", word.lower())
    return "".join(ch for ch in decomposed if ch.isalnum())


def _tokens(text: str) -> Tokens:
    return [(_fold(m.group()), m.group().replace("’", "'")) for m in _TOKEN.finditer(text)]


def _clauses(text: str) -> list[Tokens]:
    if not isinstance(text, str):
        raise ValueError(f"text must be a string, got {type(text).__name__}")
    return [toks for part in _CLAUSE_SPLIT.split(text) if (toks := _tokens(part))]


def _key(phrase: str) -> tuple[str, ...]:
    return tuple(norm for norm, _ in _tokens(phrase))


def _phrase_text(phrase: str) -> str:
    words = _key(phrase.replace(SLOT, ""))
    return " ".join(words) + (" " + SLOT if phrase.endswith(SLOT) else "")


def _jsgf_words(phrase: str) -> str:
    return " ".join(orig.lower() for _, orig in _tokens(phrase))


def _jsgf_phrase(phrase: str) -> str:
    if phrase.endswith(SLOT):
        return _jsgf_words(phrase[: -len(SLOT)]) + " <slot>"
    return _jsgf_words(phrase)


def _unique(items: Iterable[str]) -> list[str]:
    out: list[str] = []
    for item in items:
        if item and item not in out:
            out.append(item)
    return out


def _check_languages(languages: Sequence[str]) -> tuple[str, ...]:
    if isinstance(languages, str):
        languages = (languages,)
    langs = tuple(languages)
    if not langs:
        raise ValueError("languages is empty; expected some of " + str(sorted(PHRASES)))
    unknown = [lang for lang in langs if lang not in PHRASES]
    if unknown:
        raise ValueError(f"unknown language(s) {unknown}; expected some of {sorted(PHRASES)}")
    return langs


class _Grammar:
    """The tables of some languages compiled for matching token sequences."""

    def __init__(self, languages: tuple[str, ...]) -> None:
        self.fixed: dict[tuple[str, ...], tuple[str, str]] = {}
        self.slots: list[tuple[tuple[str, ...], str, str]] = []
        for lang in languages:
            for intent, table in PHRASES[lang].items():
                for phrase in table:
                    if phrase.endswith(SLOT):
                        self.slots.append((_key(phrase[: -len(SLOT)]), intent, lang))
                    else:
                        self.fixed.setdefault(_key(phrase), (intent, lang))
        self.slots.sort(key=lambda s: -len(s[0]))  # longest prefix first
        self.lead = sorted(
            {_key(f) for lang in languages for f in LEADING_FILLERS[lang]}, key=len, reverse=True
        )
        self.trail = sorted(
            {_key(f) for lang in languages for f in TRAILING_FILLERS[lang]}, key=len, reverse=True
        )
        self.articles = {_key(a) for lang in languages for a in ARTICLES[lang]}
        self.not_names = {_fold(w) for lang in languages for w in NOT_NAME_WORDS[lang]}
        self.idioms = {_key(i) for lang in languages for i in SLOT_IDIOMS[lang]}
        self.freeze = sorted(
            (k for k, (intent, _) in self.fixed.items() if intent == "freeze"),
            key=len,
            reverse=True,
        )

    @staticmethod
    def _peel(toks: Tokens, fillers: list[tuple[str, ...]], *, leading: bool) -> Iterator[Tokens]:
        """``toks``, then ``toks`` without its first (last) filler, and so on; never empty."""
        while toks:
            yield toks
            words = tuple(n for n, _ in toks)
            for f in fillers:  # longest first
                n = len(f)
                if n <= len(words) and (words[:n] == f if leading else words[-n:] == f):
                    toks = toks[n:] if leading else toks[:-n]
                    break
            else:
                return

    def _strip(self, toks: Tokens, fillers: list[tuple[str, ...]], *, leading: bool) -> Tokens:
        """``toks`` without any of its leading (trailing) fillers (possibly empty)."""
        last: Tokens = []
        for peeled in self._peel(toks, fillers, leading=leading):
            last = peeled
        words = tuple(n for n, _ in last)
        if any(words == f for f in fillers):
            return []
        return last

    def match(self, toks: Tokens) -> Intent | None:
        """The intent of one clause (exactly a phrase, fillers aside), or None."""
        # Peel fillers one at a time, so that a filler that is itself a phrase ("ok")
        # still matches once the fillers before it are gone ("um, ok").
        for lead in self._peel(toks, self.lead, leading=True):
            for cand in self._peel(lead, self.trail, leading=False):
                fixed = self.fixed.get(tuple(n for n, _ in cand))
                if fixed is not None:
                    return Intent(fixed[0], None, fixed[1])
        core = self._strip(self._strip(toks, self.lead, leading=True), self.trail, leading=False)
        words = tuple(n for n, _ in core)
        if words in self.idioms:
            return None
        for prefix, intent, lang in self.slots:
            n = len(prefix)
            if words[:n] != prefix:
                continue
            arg = core[n:]
            if arg and (arg[0][0],) in self.articles:
                arg = arg[1:]
            if not arg or len(arg) > MAX_NAME_WORDS or arg[0][0] in self.not_names:
                # "show me" alone: no shorter prefix ("show") may take "me"; "show me your
                # hands": no name
                return None
            return Intent(intent, " ".join(orig for _, orig in arg), lang)
        return None

    def find_freeze(self, toks: Tokens) -> Intent | None:
        """A freeze phrase anywhere in ``toks`` (the safety fallback)."""
        words = tuple(n for n, _ in toks)
        for phrase in self.freeze:
            n = len(phrase)
            for i in range(len(words) - n + 1):
                if words[i : i + n] == phrase:
                    return Intent("freeze", None, self.fixed[phrase][1])
        return None


@functools.lru_cache(maxsize=16)
def _grammar(languages: tuple[str, ...]) -> _Grammar:
    return _Grammar(languages)
