"""Whole lessons on real people: how often the agreement check lets a lesson finish,
and how often it lets an odd demonstration into what is learned.

``bench/agreement_real.py`` judges pairs of demonstrations. A lesson is a sequence of
them, judged as the FSM does (``fsm/machine.py``: ``_agrees``,
``drop_disagreeing_demo``; :func:`lesson` below follows it): each new take is compared
with the kept ones and the last one left out, by :func:`models.agreement.odd_one`,
until :data:`DEMOS_TO_LEARN` (the shipped ``fsm.demos_to_learn``) are kept. The rule is
run twice: as shipped (:data:`models.agreement.RELATIVE`) and with the threshold alone
(``relative=0``, the rule before the seventh session of 2026-12-18).

Real repeats (``$NAOMI_SHARED_DATA`` or ``../shared/data``):

- *MSR Action3D*: a subject's three repetitions of one action (every order); the odd
  take is the same subject's first repetition of another action.
- *Kinder-Gator* (children and adults apart, by the tuning / held-out split of
  :data:`app.eval_library.KG_TUNING_PARTICIPANTS`): nobody repeats a motion there, so a
  person's four throws (a ball, with the other arm, as far as they can, both) and four
  kicks stand in for four takes of one movement (every order), the other side's
  mirrored; they differ more than repeats would. The odd take is one of the person's
  other motions. Each trial's first second (the T-pose) is left out.

For each set, :data:`ODD_PER_SET` odd takes (seeded) are put second and third. A
lesson *finishes* when it keeps three takes from the set's pool (3 for MSR, 4 for
Kinder-Gator); *odd learned* is a lesson that ends with the odd take among the kept.

    .venv/bin/python bench/agreement_lessons.py   # about 90 s; one result line (last)
    .venv/bin/python bench/agreement_lessons.py --relative 1.2 1.3 1.4 1.5

``--relative`` also prints, for each value given, the tuning people's figures: how
:data:`models.agreement.RELATIVE` was chosen (the largest value whose children's odd
learned stays within :data:`MAX_MORE_ODD` of the threshold alone).
"""

from __future__ import annotations

import argparse
import itertools
import os
import sys
import time
from collections import Counter, defaultdict
from collections.abc import Iterator, Sequence
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from app.config import load_config  # noqa: E402
from app.eval_library import KG_TUNING_PARTICIPANTS, RECORDING_START_S  # noqa: E402
from models import agreement  # noqa: E402
from models.augment import mirror_window  # noqa: E402
from models.datasets import (  # noqa: E402
    DatasetError,
    list_kinder_gator,
    list_msr_action3d,
    read_kinder_gator,
    read_msr_action3d,
)

DEMOS_TO_LEARN = load_config().fsm.demos_to_learn  # as config.yaml ships it
ODD_PER_SET = 8
MSR_CALIBRATION = frozenset({1, 3, 5, 7, 9})
#: Kinder-Gator motion families whose four trials stand in for four takes.
FAMILIES = ("Throw-a-ball", "Kick-a-ball")
#: The other-side trials, mirrored before they are compared.
OTHER_SIDE = ("other-arm", "other-leg")
GROUPS = {"child": "children", "adult": "adults"}
#: How much more often (absolute share of lessons) an odd take may be learned than with
#: the threshold alone, on the tuning children, for a value of ``relative``.
MAX_MORE_ODD = 0.05

Matrix = np.ndarray
Set = tuple[str, Matrix, list[int], list[int]]  # (group, dissimilarities, pool, odd ones)


def msr_sets(root: Path) -> Iterator[Set]:
    by: dict[int, list[tuple[int, np.ndarray]]] = defaultdict(list)
    for e in sorted(list_msr_action3d(root, protocol=False), key=lambda e: e.repetition):
        try:
            by[e.subject].append((e.action, read_msr_action3d(e.path).frames))
        except DatasetError:
            continue
    for subject, items in sorted(by.items()):
        d = agreement.dissimilarities([f for _, f in items])
        actions = [a for a, _ in items]
        half = "tuning" if subject in MSR_CALIBRATION else "held-out"
        for a in sorted(set(actions)):
            pool = [i for i, x in enumerate(actions) if x == a][:3]
            odd = [actions.index(b) for b in sorted(set(actions)) if b != a]
            if len(pool) == 3:
                yield f"MSR adults, {half}", d, pool, odd


def kinder_gator_sets(root: Path) -> Iterator[Set]:
    by: dict[tuple[str, str], list[tuple[str, np.ndarray]]] = defaultdict(list)
    for e in list_kinder_gator(root):
        rec = read_kinder_gator(e.path)
        frames = rec.frames[rec.times - rec.times[0] >= RECORDING_START_S]
        if any(s in e.motion for s in OTHER_SIDE):
            frames = mirror_window(frames)
        by[(e.participant, e.group)].append((e.motion, frames))
    for (person, group), items in sorted(by.items()):
        d = agreement.dissimilarities([f for _, f in items])
        motions = [m for m, _ in items]
        half = "tuning" if person in KG_TUNING_PARTICIPANTS else "held-out"
        for family in FAMILIES:
            pool = [i for i, m in enumerate(motions) if m.startswith(family)]
            odd = [i for i, m in enumerate(motions) if not m.startswith(family)]
            if len(pool) == 4:
                yield f"Kinder-Gator {GROUPS[group]}, {half}", d, pool, odd


def lesson(d: Matrix, takes: Sequence[int], relative: float) -> tuple[bool, list[int], int]:
    """One lesson as the FSM runs it: (finished, the kept takes, takes turned down)."""
    kept: list[int] = []
    aside: int | None = None
    turned_down = 0
    for new in takes:
        if not kept:
            kept.append(new)
            continue
        values = kept + ([aside] if aside is not None else []) + [new]
        odd = agreement.odd_one(d[np.ix_(values, values)], agreement.BODY_THRESHOLD, relative)
        if odd is None or (aside is not None and odd == len(kept)):
            kept.append(new)  # (the one left out before is forgotten)
            aside = None
        else:
            turned_down += 1
            if odd == len(values) - 1:
                aside = new
            else:
                kept.pop(odd)
                kept += ([aside] if aside is not None else []) + [new]
                aside = None
        if len(kept) >= DEMOS_TO_LEARN:
            return True, kept, turned_down
    return False, kept, turned_down


def score(sets: Sequence[Set], relative: float) -> dict[str, Counter[str]]:
    rng = np.random.default_rng(0)
    out: dict[str, Counter[str]] = defaultdict(Counter)
    for group, d, pool, odds in sets:
        c = out[group]
        for same in itertools.permutations(pool):
            done, _, turned = lesson(d, same, relative)
            c["same"] += 1
            c["finished"] += done
            c["asked_again"] += turned > 0
        for odd in rng.choice(odds, size=min(ODD_PER_SET, len(odds)), replace=False):
            for position in (1, 2):
                takes = [int(i) for i in rng.permutation(pool)]
                takes.insert(position, int(odd))
                _, kept, _ = lesson(d, takes, relative)
                c["odd"] += 1
                c["odd_learned"] += int(odd) in kept
    return out


def pct(c: Counter[str], k: str, n: str) -> str:
    return f"{100 * c[k] / c[n]:.0f} %"


def compare(sets: Sequence[Set], values: Sequence[float], before: dict[str, Counter[str]]) -> None:
    """The tuning people's figures for each value of ``relative``."""
    tuning = [g for g in sorted(before) if g.endswith("tuning")]
    for r in values:
        got = score(sets, r)
        parts = [
            f"{g.removesuffix(', tuning')} finished {pct(got[g], 'finished', 'same')}, "
            f"odd learned {pct(got[g], 'odd_learned', 'odd')}"
            for g in tuning
        ]
        kids = "Kinder-Gator children, tuning"
        more = (got[kids]["odd_learned"] - before[kids]["odd_learned"]) / before[kids]["odd"]
        ok = "within" if more <= MAX_MORE_ODD else "over"
        print(f"relative {r}: " + "; ".join(parts) + f" ({ok} the odd budget)")


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--relative", type=float, nargs="*", default=[], help="values to compare")
    args = p.parse_args()
    data = Path(os.environ.get("NAOMI_SHARED_DATA", ROOT.parent / "shared" / "data"))
    t0 = time.perf_counter()
    try:
        sets = [*msr_sets(data / "msr-action3d"), *kinder_gator_sets(data / "kinder-gator")]
    except DatasetError as err:
        print(f"agreement lessons: {err}")
        return 1
    before, shipped = score(sets, 0.0), score(sets, agreement.RELATIVE)
    compare(sets, args.relative, before)
    for group in sorted(shipped):
        b, s = before[group], shipped[group]
        print(
            f"{group}: lessons {s['same']}, finished {pct(b, 'finished', 'same')} → "
            f"{pct(s, 'finished', 'same')}, asked again {pct(b, 'asked_again', 'same')} → "
            f"{pct(s, 'asked_again', 'same')}; with an odd take {s['odd']}, odd learned "
            f"{pct(b, 'odd_learned', 'odd')} → {pct(s, 'odd_learned', 'odd')}"
        )
    kids, adults, msr = (
        (before[g], shipped[g])
        for g in (
            "Kinder-Gator children, held-out",
            "Kinder-Gator adults, held-out",
            "MSR adults, held-out",
        )
    )
    print(
        f"agreement lessons (threshold {agreement.BODY_THRESHOLD}, threshold alone → "
        f"relative {agreement.RELATIVE} as shipped; held-out people): Kinder-Gator "
        f"children finished {pct(kids[0], 'finished', 'same')} → "
        f"{pct(kids[1], 'finished', 'same')}, odd learned "
        f"{pct(kids[0], 'odd_learned', 'odd')} → {pct(kids[1], 'odd_learned', 'odd')}; "
        f"adults finished {pct(adults[0], 'finished', 'same')} → "
        f"{pct(adults[1], 'finished', 'same')}, odd learned "
        f"{pct(adults[0], 'odd_learned', 'odd')} → {pct(adults[1], 'odd_learned', 'odd')}; "
        f"MSR finished {pct(msr[0], 'finished', 'same')} → {pct(msr[1], 'finished', 'same')}, "
        f"odd learned {pct(msr[0], 'odd_learned', 'odd')} → "
        f"{pct(msr[1], 'odd_learned', 'odd')} ({time.perf_counter() - t0:.0f} s)"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
