"""Where a word sequence stands in a compiled command grammar (for endpointing)."""

from __future__ import annotations

import collections
from collections.abc import Iterable
from typing import Final


def is_filler(word: str) -> bool:
    """Whether a decoder word is silence or noise (``<sil>``, ``[NOISE]``, ``++X++``)."""
    return word.startswith(("<", "[", "++"))


class GrammarState:
    """A finite-state grammar (pocketsphinx's text FSG format: the JSGF compiled, with
    its filler self-loops) that answers where a word sequence stands in it.

    :meth:`status` follows the words from the start state and says whether they make a
    whole command (:attr:`COMPLETE`), a whole command that a longer one continues
    (:attr:`EXTENDABLE`: "stop" → "stop the robot"), only the beginning of one
    (:attr:`PARTIAL`: "call it"), or nothing (:attr:`NONE`).
    """

    COMPLETE: Final = "complete"
    EXTENDABLE: Final = "extendable"
    PARTIAL: Final = "partial"
    NONE: Final = "none"

    def __init__(self, fsg_text: str) -> None:
        self.start = 0
        self.final = 1
        self._words: dict[int, dict[str, set[int]]] = collections.defaultdict(dict)
        self._nulls: dict[int, set[int]] = collections.defaultdict(set)
        for line in fsg_text.splitlines():
            parts = line.split()
            if not parts:
                continue
            if parts[0] == "START_STATE":
                self.start = int(parts[1])
            elif parts[0] == "FINAL_STATE":
                self.final = int(parts[1])
            elif parts[0] in ("TRANSITION", "T") and len(parts) >= 4:
                a, b = int(parts[1]), int(parts[2])
                if len(parts) == 4:
                    self._nulls[a].add(b)
                elif not is_filler(parts[4]):
                    self._words[a].setdefault(parts[4], set()).add(b)
        self._cache: dict[tuple[str, ...], str] = {}

    def _closure(self, states: set[int]) -> set[int]:
        todo = list(states)
        seen = set(states)
        while todo:
            for nxt in self._nulls.get(todo.pop(), ()):
                if nxt not in seen:
                    seen.add(nxt)
                    todo.append(nxt)
        return seen

    def status(self, words: Iterable[str]) -> str:
        """One of :attr:`COMPLETE`, :attr:`EXTENDABLE`, :attr:`PARTIAL`, :attr:`NONE`
        for ``words`` (fillers ignored; no words: :attr:`NONE`)."""
        key = tuple(w for w in words if not is_filler(w))
        cached = self._cache.get(key)
        if cached is not None:
            return cached
        states = self._closure({self.start})
        for word in key:
            states = self._closure(
                {b for a in states for b in self._words.get(a, {}).get(word, ())}
            )
            if not states:
                break
        if not states or not key:
            out = self.NONE
        else:
            more = any(self._words.get(a) for a in states)
            if self.final in states:
                out = self.EXTENDABLE if more else self.COMPLETE
            else:
                out = self.PARTIAL
        if len(self._cache) < 4096:
            self._cache[key] = out
        return out
