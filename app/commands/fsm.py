"""``naomi fsm``: the interaction state machine, generated from its table."""

from __future__ import annotations

import argparse

NAME = "fsm"
HELP = "print the interaction state machine (--mermaid: as a Mermaid diagram)"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--mermaid", action="store_true", help="Mermaid stateDiagram-v2 source")


def _names(value: object) -> str:
    return ", ".join(_list(value))


def run(args: argparse.Namespace) -> int:
    from fsm.table import HINTS, TRANSITIONS, mermaid

    if args.mermaid:
        print(mermaid())
        return 0
    for t in TRANSITIONS:
        trig = _names(t["trigger"]).replace(", ", "|")
        src = _names(t["source"]).replace(", ", ",")
        cond = [c for c in (_names(t.get("conditions")),) if c]
        if t.get("unless"):
            cond.append("not " + _names(t["unless"]))
        dest = t["dest"] or "(internal)"
        does = _names([*_list(t.get("before")), *_list(t.get("after"))])
        line = f"{trig:<15} {src} -> {dest}"
        line += f"  [{'; '.join(cond)}]" if cond else ""
        line += f"  does: {does}" if does else ""
        print(line)
    print()
    print("hints for a command that does nothing (intent, state -> line):")
    for (intent, state), hint in HINTS.items():
        print(f"  {intent:<15} {state:<12} -> {hint}")
    return 0


def _list(value: object) -> list[str]:
    if not value:
        return []
    if isinstance(value, str):
        return [value]
    assert isinstance(value, (list, tuple))
    return [str(v) for v in value]
