"""Choose and check the copy-me score's praise thresholds on real people (Kinder-Gator).

The copy-me game scores a child's copy of a movement against the movement's signature
(:func:`models.copying.copy_score`). Here the signatures are learned as the robot learns
a movement — :func:`models.generalize.generalize` on three demonstrations, in the
library's body space (:func:`app.library.torso_relative`) — from three *teacher*
participants' trials of each arm motion of the shared Kinder-Gator recordings (the
demonstrations turned to one side first, when a motion may be done with either hand).
Every other participant's trial of a motion is then scored against the signature of the
same motion (*same*) and of every other motion (*different*).

* Separation: ROC AUC of the scores (same vs different), for children and adults, on
  the tuning participants (where the thresholds are chosen) and the held-out ones.
* Thresholds, chosen on the tuning participants: ``GOOD`` at the best separation
  (Youden's J), ``GREAT`` the smallest score that at most 2 % of different-motion
  performances reach. Held-out rates are reported for both.
* The game's own setting: Kinder-Gator motions that are library movements (waves →
  ``goodbye``, "fly like an airplane" → ``airplane``, hands on hips → ``hands_on_hips``,
  the letter Y → ``raise_arms``) scored against the default library's signatures.

    .venv/bin/python bench/copy_me.py --data ../shared/data/kinder-gator            # one line
    .venv/bin/python bench/copy_me.py --data ../shared/data/kinder-gator --verbose

Prints ONE line: the AUCs, the chosen thresholds and their held-out rates.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from models import copying
from models.datasets import list_kinder_gator, read_kinder_gator

#: Arm motions of Kinder-Gator, grouped into families: trials of one family are the
#: same movement for a copy (the "other hand" variants are mirror images, and a copy
#: with the other arm counts).
FAMILIES: dict[str, tuple[str, ...]] = {
    "raise_hand": ("Raise-your-hand", "Raise-your-other-hand"),
    "wave": ("Wave-your-hand", "Wave-your-other-hand"),
    "arm_to_side": ("Raise-your-arm-to-one-side", "Raise-your-arm-to-the-other-side"),
    "push_button": ("Push-an-imaginary-button-in-front-of-you",),
    "swipe_right_to_left": (
        "Swipe-across-an-imaginary-screen-in-front-of-you-from-right-to-left",),
    "swipe_left_to_right": (
        "Swipe-across-an-imaginary-screen-in-front-of-you-from-left-to-right",),
    "bird": ("Fly-like-a-bird",),
    "airplane": ("Fly-like-an-airplane",),
    "swim": ("Swim",),
    "throw": ("Throw-a-ball", "Throw-a-ball-as-far-as-you-can",
              "Throw-a-ball-with-your-other-arm",
              "Throw-a-ball-as-far-as-you-can-with-the-other-arm"),
    "punch": ("Punch",),
    "ladder": ("Climb-and-imaginary-ladder",),
    "point": ("Point-at-the-camera",),
    "signal_stop": ("Signal-someone-to-stop",),
    "come_here": ("Signal-someone-to-come-here",),
    "circle": ("Draw-a-circle",),
    "square": ("Draw-a-square",),
    "triangle": ("Draw-a-triangle",),
    "letter_y": ("Make-the-letter-Y",),
    "letter_t": ("Make-the-letter-T",),
    "letter_m": ("Make-the-letter-M",),
    "hips_lean": ("Put-your-hands-on-your-hips-and-lean-to-the-side",
                  "Put-your-hands-on-your-hips-and-lean-to-the-other-side"),
    "hips_twist": ("Put-your-hands-on-your-hips-and-twist",),
}
#: Kinder-Gator families that are default-library movements.
LIBRARY: dict[str, str] = {
    "wave": "goodbye",
    "airplane": "airplane",
    "hips_lean": "hands_on_hips",
    "hips_twist": "hands_on_hips",
    "letter_y": "raise_arms",
}
#: Participants thresholds are chosen on (the split of app/eval_library.py: four
#: children, four adults); the others are held out.
TUNING = frozenset({"103", "169", "342", "595", "565", "604", "876", "934"})
#: The teachers: tuning participants whose trials the signatures are learned from
#: (a child, a child and an adult); never scored.
TEACHERS = ("103", "342", "604")
#: Largest share of different-motion performances allowed to reach GREAT.
GREAT_MAX_DIFFERENT = 0.02


def auc(pos: np.ndarray[Any, Any], neg: np.ndarray[Any, Any]) -> float:
    """P(a positive scores above a negative), ties counting half (Mann–Whitney)."""
    if len(pos) == 0 or len(neg) == 0:
        return float("nan")
    allv = np.concatenate([pos, neg])
    order = allv.argsort(kind="mergesort")
    ranks = np.empty(len(allv))
    ranks[order] = np.arange(1, len(allv) + 1)
    # average ranks of ties
    _, inv, counts = np.unique(allv, return_inverse=True, return_counts=True)
    sums = np.bincount(inv, weights=ranks)
    ranks = (sums / counts)[inv]
    r_pos = ranks[: len(pos)].sum()
    return float((r_pos - len(pos) * (len(pos) + 1) / 2) / (len(pos) * len(neg)))


def youden(pos: np.ndarray[Any, Any], neg: np.ndarray[Any, Any]) -> float:
    """The threshold maximising TPR − FPR (a score ≥ it counts as the same movement)."""
    candidates = np.unique(np.concatenate([pos, neg]))
    best, best_t = -1.0, float(candidates[0])
    for t in candidates:
        j = float(np.mean(pos >= t) - np.mean(neg >= t))
        if j > best:
            best, best_t = j, float(t)
    return best_t


def signature_frames(demos: list[np.ndarray[Any, Any]]) -> np.ndarray[Any, Any]:
    """Generalise demonstrations (T_i, 15, 3) as the library learns a movement, after
    turning each to the side of the first (a mirror image if it matches better)."""
    from app.library import body_frames, torso_relative
    from models.generalize import generalize

    ref = copying.arm_directions(demos[0])
    turned = [demos[0]]
    for d in demos[1:]:
        x = copying.arm_directions(d)
        same = copying.direction_dissimilarity(x, ref)
        flip = copying.direction_dissimilarity(copying.mirror_directions(x), ref)
        turned.append(_mirror_frames(d) if flip < same else d)
    sig = generalize([torso_relative(d) for d in turned], rate_hz=30.0, random_state=0)
    return body_frames(sig.trajectory)


def _mirror_frames(frames: np.ndarray[Any, Any]) -> np.ndarray[Any, Any]:
    from models.body import MIRROR_INDEX

    out = frames[:, list(MIRROR_INDEX), :].copy()
    out[..., 0] *= -1.0
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--data", default=str(Path(__file__).resolve().parents[2] / "shared"
                                         / "data" / "kinder-gator"))
    p.add_argument("--verbose", action="store_true")
    args = p.parse_args(argv)
    t0 = time.perf_counter()
    family_of = {m: f for f, ms in FAMILIES.items() for m in ms}
    trials: dict[tuple[str, str], list[Any]] = defaultdict(list)  # (participant, family)
    groups: dict[str, str] = {}
    for e in list_kinder_gator(args.data):
        fam = family_of.get(e.motion)
        if fam is None:
            continue
        rec = read_kinder_gator(e.path)
        trials[(e.participant, fam)].append(rec.frames)
        groups[e.participant] = e.group

    signatures: dict[str, np.ndarray[Any, Any]] = {}
    for fam, motions in FAMILIES.items():
        demos = [trials[(t, fam)][0] for t in TEACHERS if trials.get((t, fam))]
        signatures[fam] = signature_frames(demos)
        del motions
    refs = {f: copying.arm_directions(s) for f, s in signatures.items()}

    rows: list[tuple[str, str, str, float, float]] = []  # participant, family, ref, score, d
    for (pid, fam), frames_list in sorted(trials.items()):
        if pid in TEACHERS:
            continue
        for frames in frames_list:
            x = copying.arm_directions(frames)
            xm = copying.mirror_directions(x)
            for ref_fam, y in refs.items():
                d = min(copying.direction_dissimilarity(x, y),
                        copying.direction_dissimilarity(xm, y))
                rows.append((pid, fam, ref_fam, copying.score_of(d), d))

    def split(part: set[str] | frozenset[str], group: str | None = None) -> tuple[Any, Any]:
        same = np.array([r[3] for r in rows if r[0] in part and r[1] == r[2]
                         and (group is None or groups[r[0]] == group)])
        diff = np.array([r[3] for r in rows if r[0] in part and r[1] != r[2]
                         and (group is None or groups[r[0]] == group)])
        return same, diff

    scored = {r[0] for r in rows}
    tuning = scored & TUNING
    held = scored - TUNING
    s_t, d_t = split(tuning)
    good = youden(s_t, d_t)
    great = float(np.quantile(d_t, 1.0 - GREAT_MAX_DIFFERENT))
    s_h, d_h = split(held)
    out: dict[str, float] = {
        "auc_tuning": auc(s_t, d_t),
        "auc_held": auc(s_h, d_h),
        "auc_held_children": auc(*split(held, "child")),
        "auc_held_adults": auc(*split(held, "adult")),
    }
    # the rank of the right signature among all (1 = it scores best)
    ranks = []
    by_trial: dict[tuple[str, str], dict[str, float]] = defaultdict(dict)
    for pid, fam, ref_fam, score, _ in rows:
        if pid in held:
            by_trial[(pid, fam)][ref_fam] = max(score, by_trial[(pid, fam)].get(ref_fam, 0.0))
    for (_, fam), scores in by_trial.items():
        ranks.append(1 + sum(1 for f, v in scores.items() if f != fam and v > scores[fam]))

    # the game's setting: library signatures
    lib_same, lib_diff = _library_check(trials, held | tuning)

    if args.verbose:
        print(f"trials scored: {len({(r[0], r[1]) for r in rows})} (participant, family) "
              f"pairs, {len(rows)} scores; families: {len(FAMILIES)}")
        for name, (s, d) in (("tuning", (s_t, d_t)), ("held-out", (s_h, d_h))):
            print(f"{name}: same    percentiles 5/25/50/75/95: "
                  + " ".join(f"{v:.0f}" for v in np.percentile(s, [5, 25, 50, 75, 95])))
            print(f"{name}: different percentiles 5/25/50/75/95: "
                  + " ".join(f"{v:.0f}" for v in np.percentile(d, [5, 25, 50, 75, 95])))
        print(f"chosen on tuning: GOOD {good:.1f} (Youden), GREAT {great:.1f} "
              f"(<= {GREAT_MAX_DIFFERENT:.0%} of different reach it)")
        for k, v in out.items():
            print(f"{k}: {v:.3f}")
        print(f"held-out: the right signature scores best in "
              f"{np.mean(np.array(ranks) == 1):.1%} of trials (median rank "
              f"{np.median(ranks):.0f} of {len(FAMILIES)})")
        confusions: dict[tuple[str, str], list[float]] = defaultdict(list)
        for pid, fam, ref_fam, score, _ in rows:
            if pid in held and fam != ref_fam:
                confusions[(fam, ref_fam)].append(score)
        worst = sorted(confusions.items(), key=lambda kv: -float(np.median(kv[1])))[:8]
        for (a, b), pair_scores in worst:
            print(f"  hardest: {a} copied, scored against {b}: median "
                  f"{np.median(pair_scores):.0f}")
        if len(lib_same):
            print(f"library signatures: same median {np.median(lib_same):.0f}, different "
                  f"median {np.median(lib_diff):.0f}, AUC {auc(lib_same, lib_diff):.3f}")
    rate = {
        "held_same_good": float(np.mean(s_h >= good)),
        "held_same_great": float(np.mean(s_h >= great)),
        "held_diff_good": float(np.mean(d_h >= good)),
        "held_diff_great": float(np.mean(d_h >= great)),
    }
    print(
        f"copy_me: ROC AUC same vs different motion, held-out {out['auc_held']:.3f} "
        f"(children {out['auc_held_children']:.3f}, adults {out['auc_held_adults']:.3f}; "
        f"tuning {out['auc_tuning']:.3f}); GOOD {good:.0f}: held-out same "
        f"{rate['held_same_good']:.0%} / different {rate['held_diff_good']:.0%}; GREAT "
        f"{great:.0f}: same {rate['held_same_great']:.0%} / different "
        f"{rate['held_diff_great']:.1%}; library signatures AUC "
        f"{auc(lib_same, lib_diff):.3f} ({time.perf_counter() - t0:.0f} s)"
    )
    return 0


def _library_check(trials: dict[tuple[str, str], list[Any]],
                   scored: set[str]) -> tuple[Any, Any]:
    """Scores of Kinder-Gator library motions against the default library's
    signatures: same (its movement) and different (the other library movements)."""
    from app.library import body_frames, build_builtin
    from app.store import Store
    from models.human import LIBRARY_MOVEMENTS

    with tempfile.TemporaryDirectory() as tmp, Store(Path(tmp) / "lib.db") as store:
        build_builtin(store)
        refs = {}
        for n in LIBRARY_MOVEMENTS:
            stored = store.get(n)
            assert stored is not None
            refs[n] = copying.arm_directions(body_frames(stored.signature["trajectory"]))
    same: list[float] = []
    diff: list[float] = []
    for (pid, fam), frames_list in trials.items():
        if pid not in scored or fam not in LIBRARY:
            continue
        for frames in frames_list:
            x = copying.arm_directions(frames)
            xm = copying.mirror_directions(x)
            for name, y in refs.items():
                d = min(copying.direction_dissimilarity(x, y),
                        copying.direction_dissimilarity(xm, y))
                (same if name == LIBRARY[fam] else diff).append(copying.score_of(d))
    return np.array(same), np.array(diff)


if __name__ == "__main__":
    sys.exit(main())
