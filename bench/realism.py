"""Do the synthetic background movements cover real people? (Kinder-Gator, shared data)

For each generator movement with a Kinder-Gator counterpart
(:data:`models.human.realism.KINDER_GATOR_COUNTERPARTS`), ``--n`` synthetic
performances (``synthetic_dataset`` defaults, windows as long as the real trials,
``lead_in=(0.9, 0.05)``: the T-pose start of that protocol) are compared with every real
trial of the tuning participants (:data:`models.human.realism.TUNING_PARTICIPANTS`; the
others are held out for evaluating the shipped library): for each statistic of
:mod:`models.human.realism`, the share of real trials inside the synthetic 2–98 %
range. Prints ONE line (mean coverage of the key statistics over the movements, the
lowest movement and the lowest key statistic); ``--table`` prints the whole table
(key statistics marked *) with the medians of children, adults and synthetic;
``--figure PATH`` draws real and synthetic performances side by side as front-view
stick figures (thin skeleton lines, no numbers).

    .venv/bin/python bench/realism.py
    .venv/bin/python bench/realism.py --table --figure docs/synthetic-vs-real.png
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from models.body import INDEX, FloatArray  # noqa: E402
from models.datasets import Recording, list_kinder_gator, read_kinder_gator  # noqa: E402
from models.features import normalise_window  # noqa: E402
from models.human import Body, perform, synthetic_dataset  # noqa: E402
from models.human.realism import (  # noqa: E402
    KEY_STATISTICS,
    KINDER_GATOR_COUNTERPARTS,
    STATISTICS,
    TRIAL_DURATION_S,
    TUNING_PARTICIPANTS,
    coverage,
    statistics_table,
)
from models.human.sensor import KINECT_V1, SensorProfile  # noqa: E402

DATA = Path(os.environ.get("NAOMI_SHARED_DATA", ROOT.parent / "shared" / "data"))
BONES = (
    ("head", "neck"), ("neck", "left_shoulder"), ("left_shoulder", "left_elbow"),
    ("left_elbow", "left_hand"), ("neck", "right_shoulder"), ("right_shoulder", "right_elbow"),
    ("right_elbow", "right_hand"), ("neck", "torso"), ("torso", "left_hip"),
    ("torso", "right_hip"), ("left_hip", "right_hip"), ("left_hip", "left_knee"),
    ("left_knee", "left_foot"), ("right_hip", "right_knee"), ("right_knee", "right_foot"),
)  # fmt: skip
FIGURE_MOVEMENTS = (
    "kick", "leg_lift_side", "jump", "jumping_jacks", "bow", "lunge",
    "throw", "climb_ladder", "point", "beckon",
)  # fmt: skip


def load_real() -> dict[str, tuple[list[Recording], list[str]]]:
    entries = [
        e for e in list_kinder_gator(DATA / "kinder-gator") if e.participant in TUNING_PARTICIPANTS
    ]
    out: dict[str, tuple[list[Recording], list[str]]] = {}
    for mv, motions in KINDER_GATOR_COUNTERPARTS.items():
        chosen = [e for e in entries if e.motion in motions]
        out[mv] = ([read_kinder_gator(e.path) for e in chosen], [e.group for e in chosen])
    return out


def table(
    real: dict[str, tuple[list[Recording], list[str]]],
    n: int,
    show: bool,
    markdown: bool = False,
    sensor: SensorProfile | None = None,
) -> str:
    rows: list[tuple[str, float, str, float]] = []
    lines: list[str] = []
    for i, (mv, (recs, groups)) in enumerate(real.items()):
        rt = statistics_table([r.frames for r in recs], [r.rate_hz for r in recs])
        windows, _ = synthetic_dataset(
            [mv], n, rng=500 + i, duration_s=TRIAL_DURATION_S[mv], lead_in=(0.9, 0.05),
            sensor=sensor,
        )  # fmt: skip
        st = statistics_table(windows)
        cov = coverage(st, rt)
        keys = KEY_STATISTICS[mv]
        worst = min(keys, key=cov.__getitem__)
        rows.append((mv, float(np.mean([cov[k] for k in keys])), worst, cov[worst]))
        cells = [f"**{cov[k]:.0%}**" if k in keys else f"{cov[k]:.0%}" for k in STATISTICS]
        lines.append(f"| {mv} ({len(recs)}) | " + " | ".join(c.replace("%", "") for c in cells)
                     + f" | {rows[-1][1]:.0%} |".replace("%", ""))  # fmt: skip
        if show:
            g = np.array(groups)
            print(f"\n{mv} ({len(recs)} real trials: {sum(g == 'child')} children, "
                  f"{sum(g == 'adult')} adults; {n} synthetic)")  # fmt: skip
            head = f"{'inside':>7s} {'children':>9s} {'adults':>9s} {'synthetic':>10s}"
            print(f"  {'statistic':20s} {head}  synthetic 2–98 %")
            for k in STATISTICS:
                lo, hi = np.quantile(st[k], [0.02, 0.98])
                mark = "*" if k in keys else " "
                print(
                    f" {mark}{k:20s} {cov[k]:7.0%} {np.median(rt[k][g == 'child']):9.2f} "
                    f"{np.median(rt[k][g == 'adult']):9.2f} {np.median(st[k]):10.2f}  "
                    f"[{lo:.2f}, {hi:.2f}]"
                )
    if markdown:
        print("| movement (real trials) | " + " | ".join(STATISTICS) + " | key mean |")
        print("|---" * (len(STATISTICS) + 2) + "|")
        print("\n".join(lines))
    checked = rows
    mean = np.mean([r[1] for r in checked])
    low_mv = min(checked, key=lambda r: r[1])
    low_stat = min(checked, key=lambda r: r[3])
    return (
        f"background movements vs Kinder-Gator: key statistics cover {mean:.0%} of real "
        f"trials on average ({len(checked)} movements, {n} synthetic each); lowest movement "
        f"{low_mv[0]} {low_mv[1]:.0%}; lowest statistic {low_stat[0]}.{low_stat[2]} "
        f"{low_stat[3]:.0%}"
    )


def _strip(ax: object, p: FloatArray, n: int, x0: float, colour: str) -> None:
    """``n`` front views (x: the body's right → left as seen by the camera, y up) of a
    normalised window, side by side from ``x0``."""
    for k, i in enumerate(np.linspace(0, len(p) - 1, n).astype(int)):
        f = p[i]
        for a, b in BONES:
            pa, pb = f[INDEX[a]], f[INDEX[b]]
            ax.plot(  # type: ignore[attr-defined]
                [x0 + 2.6 * k - pa[0], x0 + 2.6 * k - pb[0]], [pa[1], pb[1]],
                color=colour, lw=0.6, solid_capstyle="round",
            )  # fmt: skip


def figure(real: dict[str, tuple[list[Recording], list[str]]], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    frames_per_row = 10
    fig, axes = plt.subplots(len(FIGURE_MOVEMENTS), 1, figsize=(13, 1.5 * len(FIGURE_MOVEMENTS)))
    for row, (ax, mv) in enumerate(zip(axes, FIGURE_MOVEMENTS, strict=True)):
        recs, groups = real[mv]
        pick = row % 2  # a child's trial on one row, an adult's on the next
        want = "child" if pick == 0 else "adult"
        rec = next(r for r, gr in zip(recs, groups, strict=True) if gr == want)
        p_real = normalise_window(rec.frames)
        dur = len(rec.frames) / rec.rate_hz
        body = Body.random(row, (1.1, 1.3) if want == "child" else (1.6, 1.85))
        _, syn = perform(mv, body, duration_s=max(dur - 0.4, 1.5), rng=row, lead_in="tpose",
                         lead_in_s=0.4)  # fmt: skip
        _strip(ax, p_real, frames_per_row, 0.0, "#3b6ea8")
        _strip(ax, normalise_window(syn), frames_per_row, 2.6 * frames_per_row + 1.5, "#c0504d")
        ax.set_aspect("equal")
        ax.set_xlim(-1.8, 2 * 2.6 * frames_per_row + 1.5)
        ax.set_ylim(-3.3, 2.4)
        ax.axis("off")
        ax.text(-1.8, 2.3, f"{mv.replace('_', ' ')} — real {want} (blue) | synthetic (red)",
                fontsize=7, va="top")  # fmt: skip
    fig.suptitle(
        "Kinder-Gator performances (blue, Kinect v1) and synthetic ones (red), front view, "
        "body units; time runs left to right",
        fontsize=8,
    )
    fig.tight_layout(rect=(0, 0, 1, 0.98))
    fig.savefig(path, dpi=110)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=100, help="synthetic performances per movement")
    ap.add_argument("--table", action="store_true", help="print the whole table")
    ap.add_argument(
        "--sensor", choices=("legacy", "kinect_v1"), default="legacy",
        help="sensor model of the synthetic windows (synthetic_dataset's default: legacy)",
    )  # fmt: skip
    ap.add_argument("--markdown", action="store_true", help="print the coverage as a table")
    ap.add_argument("--figure", type=Path, help="write the stick-figure comparison (PNG)")
    args = ap.parse_args()
    if not (DATA / "kinder-gator").is_dir():
        print(f"shared data not found at {DATA} (set NAOMI_SHARED_DATA)", file=sys.stderr)
        return 2
    real = load_real()
    sensor = KINECT_V1 if args.sensor == "kinect_v1" else None
    line = table(real, args.n, args.table, args.markdown, sensor)
    if args.figure:
        figure(real, args.figure)
    print(line)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
