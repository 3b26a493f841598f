"""Editing JSGF grammar text: its words, phrases left out, a grammar from a phrase list."""

from __future__ import annotations

import re
from collections.abc import Iterable
from typing import Final

from adapters.base import FatalAdapterError

_RULE_REF: Final = re.compile(r"<[^>]*>")
_WEIGHT: Final = re.compile(r"/[^/]*/")


def grammar_words(grammar: str) -> list[str]:
    """The words (terminals) of a JSGF text, in order, with repeats."""
    words: list[str] = []
    for raw in grammar.splitlines():
        line = raw.strip()
        if "=" not in line or line.startswith(("#", "//")):
            continue
        body = line.split("=", 1)[1]
        body = _WEIGHT.sub(" ", _RULE_REF.sub(" ", body))
        words.extend(w for w in re.split(r"[\s|()\[\];*+]+", body) if w)
    return words


def drop_words(grammar: str, unknown: set[str]) -> str:
    """``grammar`` without the alternatives of simple rules (``<r> = a b | c;``) that
    use a word of ``unknown``; a word in a rule with groups cannot be dropped safely
    (``FatalAdapterError``), nor every alternative of a rule."""
    out = []
    for line in grammar.splitlines():
        m = re.match(r"^(\s*(?:public\s+)?<[^>]+>\s*=\s*)(.*);\s*$", line)
        if m and unknown & set(grammar_words(line)):
            head, body = m.groups()
            if any(c in body for c in "()[]"):
                raise FatalAdapterError(
                    f"grammar rule {line.strip()!r} uses word(s) "
                    f"{sorted(unknown & set(grammar_words(line)))} missing from the "
                    "dictionary; add them under speech_in.pronunciations"
                )
            alts = [a.strip() for a in body.split("|")]
            kept = [a for a in alts if not unknown & set(grammar_words("<x> = " + a + ";"))]
            if not kept:
                raise FatalAdapterError(
                    f"every phrase of grammar rule {head.strip()!r} uses words missing "
                    f"from the dictionary: {sorted(unknown)}"
                )
            out.append(head + " | ".join(kept) + ";")
        else:
            out.append(line)
    return "\n".join(out) + "\n"


def grammar_from_phrases(phrases: Iterable[str]) -> str:
    """A JSGF grammar of fixed phrases (slot phrases, with ``{…}``, are skipped); ``""``
    when none is left."""
    alts = []
    for p in phrases:
        if "{" in p or not p.strip():
            continue
        words = re.findall(r"[^\W_]+(?:'[^\W_]+)*", p.lower())
        if words:
            alts.append(" ".join(words))
    if not alts:
        return ""
    return "#JSGF V1.0;\n\ngrammar naomi_phrases;\n\npublic <command> = " + " | ".join(
        dict.fromkeys(alts)
    ) + ";\n"
