"""``naomi eval --dataset msr-action3d|kinder-gator --data PATH``: measure recognition.

Runs the protocols of :mod:`app.evaluate` on a real dataset (read from ``PATH``, never
copied) and prints accuracy per method (SVM, NB, DBMM), the per-class
precision/recall/F1 table and the unknown-movement rejection rates. Progress goes to
stderr. ``--plot FILE.png`` writes the confusion matrix of ``--method`` (default DBMM)
for the first protocol; ``--json FILE`` writes every number as JSON. ``--curve``
(Kinder-Gator) adds the learning curve of
:func:`app.evaluate.learning_curve_kinder_gator`.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path
from typing import Any

NAME = "eval"
HELP = "evaluate movement recognition on MSR Action3D or Kinder-Gator (accuracy, P/R/F1, rejection)"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--dataset", required=True, choices=["msr-action3d", "kinder-gator"], help="which dataset"
    )
    p.add_argument(
        "--data",
        required=True,
        metavar="PATH",
        help="the dataset folder (e.g. ../shared/data/msr-action3d)",
    )
    p.add_argument(
        "--method",
        default="dbmm",
        choices=["dbmm", "svm", "nb"],
        help="method whose confusion matrix --plot draws (all three are always reported)",
    )
    p.add_argument("--plot", metavar="FILE.png", default=None, help="write the confusion matrix")
    p.add_argument("--json", metavar="FILE", default=None, help="write the results as JSON")
    p.add_argument(
        "--no-rejection", action="store_true", help="skip the unknown-movement evaluation"
    )
    p.add_argument(
        "--no-lopo",
        action="store_true",
        help="kinder-gator: skip leave-one-participant-out (only adults → children)",
    )
    p.add_argument(
        "--drawing",
        action="store_true",
        help="kinder-gator: add the eight 'draw ... in the air' motions",
    )
    p.add_argument(
        "--curve",
        action="store_true",
        help="kinder-gator: also the learning curve (children's accuracy against the number "
        "of training participants; about 20 min)",
    )
    p.add_argument(
        "--no-facing",
        action="store_true",
        help="msr-action3d: keep the sensor's axes (no facing normalisation)",
    )
    p.add_argument(
        "--standard-proportions",
        action="store_true",
        help="msr-action3d: rebuild skeletons with standard bone lengths (proportions=True)",
    )
    p.add_argument(
        "--quick",
        action="store_true",
        help="a small subset (smoke run): MSR 3 sequences per action, Kinder-Gator 4 participants",
    )
    p.add_argument(
        "--jobs",
        type=int,
        default=1,
        metavar="N",
        help="kinder-gator: worker processes for the leave-one-participant-out folds and "
        "the learning curve (default 1; the same results)",
    )
    p.add_argument(
        "--library",
        action="store_true",
        help="kinder-gator: the shipped default library, built and asked as the daemon does "
        "(recognised / asked / unknown / wrong names, 95 %% intervals; --plot draws its "
        "reliability diagram)",
    )
    p.add_argument(
        "--fit-decision",
        metavar="FILE",
        default=None,
        help="--library: fit the library's decision rule (known / ask / unknown) on every "
        "participant and write it to FILE (app/data/decision-rule.json is the one "
        "shipped), then report with it",
    )
    p.add_argument("--seed", type=int, default=0, help="random_state (default 0)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def _jsonable(obj: Any) -> Any:
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: _jsonable(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_jsonable(v) for v in obj]
    if hasattr(obj, "tolist"):
        return obj.tolist()
    return obj


def _library(args: argparse.Namespace, data: Path) -> int:
    from app import eval_library
    from app.evaluate import Progress

    bars: list[Progress] = []

    def progress(i: int, n: int) -> None:  # trial i of n; each run counts from 1 again
        if args.quiet:
            return
        if not bars or bars[-1].total != n or i <= bars[-1].done:
            bars.append(Progress(n, desc="trials "))
        bars[-1].step(n=i - bars[-1].done)

    config = getattr(args, "config", None)
    try:
        described, key = eval_library.describe_trials(data, config, progress=progress)
        if args.fit_decision:
            content = eval_library.fit_decision_rule(
                data, args.fit_decision, config, described=(described, key)
            )
            rule = content["rule"]
            assert isinstance(rule, dict)
            print(
                f"decision rule written to {args.fit_decision} (fitted on every participant; "
                f"ask from P(right) {rule['ask_at']:.2f}, name from {rule['known_at']:.2f})",
                file=sys.stderr,
            )
        reports = eval_library.cross_fitted_reports(described)
        crossed, recorded = reports["trial"], reports["recording"]
        overrides = (
            [f"library.decision_rule={Path(args.fit_decision).resolve()}"]
            if (args.fit_decision)
            else []
        )
        shipped = eval_library.evaluate_library(data, config, overrides, progress=progress)
    except ValueError as err:
        print(f"naomi eval: {err}", file=sys.stderr)
        return 2
    for report in (crossed, recorded):
        report.setup_s, report.classify_ms = shipped.setup_s, shipped.classify_ms
    print(eval_library.format_library_report(crossed, cross_fitted=True))
    print()
    print(eval_library.format_library_report(recorded, cross_fitted=True, window="recording"))
    print()
    print(eval_library.format_library_report(shipped))
    if args.plot:
        eval_library.plot_reliability(crossed.trials, args.plot)
        print(f"reliability diagram (cross-fitted answers) written to {args.plot}", file=sys.stderr)
    if args.json:
        payload = {
            "cross_fitted": _jsonable(crossed),
            "cross_fitted_recording": _jsonable(recorded),
            "shipped": _jsonable(shipped),
        }
        Path(args.json).write_text(json.dumps(payload, indent=1))
    return 0


def run(args: argparse.Namespace) -> int:
    from app import evaluate
    from models.datasets import list_kinder_gator

    data = Path(args.data)
    if args.jobs < 1:
        print(f"naomi eval: --jobs must be at least 1, got {args.jobs}", file=sys.stderr)
        return 2
    if args.curve and args.dataset != "kinder-gator":
        print("naomi eval: --curve is for --dataset kinder-gator", file=sys.stderr)
        return 2
    if not data.is_dir():
        print(f"naomi eval: --data {data}: no such folder", file=sys.stderr)
        return 2
    if args.library:
        if args.dataset != "kinder-gator":
            print("naomi eval: --library is for --dataset kinder-gator", file=sys.stderr)
            return 2
        return _library(args, data)
    try:
        if args.dataset == "msr-action3d":
            report = evaluate.evaluate_msr(
                data,
                random_state=args.seed,
                facing=not args.no_facing,
                proportions=args.standard_proportions,
                rejection=not args.no_rejection,
                progress=not args.quiet,
                max_per_class=3 if args.quick else None,
            )
        else:
            participants = None
            if args.quick:
                entries = list_kinder_gator(data)
                kids = sorted({e.participant for e in entries if e.group == "child"})[:2]
                grown = sorted({e.participant for e in entries if e.group == "adult"})[:2]
                participants = kids + grown
            report = evaluate.evaluate_kinder_gator(
                data,
                random_state=args.seed,
                drawing=args.drawing,
                lopo=not args.no_lopo,
                rejection=not args.no_rejection,
                progress=not args.quiet,
                participants=participants,
                n_jobs=args.jobs,
            )
            if args.curve:
                report.curve, report.curve_notes = evaluate.learning_curve_kinder_gator(
                    data,
                    sizes=(2,) if args.quick else evaluate.KG_CURVE_SIZES,
                    repeats=1 if args.quick else evaluate.KG_CURVE_REPEATS,
                    random_state=args.seed,
                    progress=not args.quiet,
                    participants=participants,
                    n_jobs=args.jobs,
                )
    except ValueError as err:  # a DatasetError, or e.g. --curve on a folder without children
        print(f"naomi eval: {err}", file=sys.stderr)
        return 2
    print(evaluate.format_report(report))
    if args.plot:
        section = report.sections[0]
        result = next(r for r in section.results if r.method == args.method)
        evaluate.plot_confusion(
            result,
            args.plot,
            title=f"{args.dataset}, {result.method.upper()}: "
            f"{result.accuracy:.1%} ({result.n} windows)",
        )
        print(f"confusion matrix written to {args.plot}", file=sys.stderr)
    if args.json:
        Path(args.json).write_text(json.dumps(_jsonable(report), indent=1))
    return 0
