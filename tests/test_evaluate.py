"""The evaluation harness (app/evaluate.py) and ``naomi eval``.

Smoke runs on small subsets of the real datasets (skipped when they are absent); no
test asserts the evaluation's numbers."""

from __future__ import annotations

import io
import json
from pathlib import Path

import numpy as np
import pytest

from app import evaluate
from app.cli import main
from models.datasets import list_kinder_gator


def test_score_counts_and_per_class_table() -> None:
    r = evaluate.score("svm", ["a", "a", "b", "c"], ["a", "b", "b", "c"], ["a", "b", "c"])
    assert r.accuracy == pytest.approx(0.75)
    assert r.confusion.tolist() == [[1, 1, 0], [0, 1, 0], [0, 0, 1]]
    a, b, _ = r.per_class
    assert (a.precision, a.recall, a.support) == (1.0, 0.5, 2)
    assert b.precision == pytest.approx(0.5) and b.recall == 1.0


def test_progress_off_a_terminal_writes_plain_lines_with_an_eta() -> None:
    out = io.StringIO()  # not a terminal: no carriage returns, a line per tenth done
    bar = evaluate.Progress(20, stream=out)
    for i in range(20):
        bar.step(f"fold {i}")
    lines = out.getvalue().splitlines()
    assert "\r" not in out.getvalue()
    assert len(lines) == 10
    assert lines[0].startswith("2/20  10 % [") and "<" in lines[0] and lines[0].endswith("fold 1")
    assert lines[-1].startswith("20/20 100 % [")


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_progress_on_a_terminal_is_a_tqdm_bar_redrawn_in_place() -> None:
    out = _Terminal()
    bar = evaluate.Progress(4, stream=out)
    for _ in range(4):
        bar.step("working", 2)  # past the total: clamped
    text = out.getvalue()
    assert "\r" in text and "4/4" in text and "working" in text
    assert bar.done == 4


def test_class_lists_are_disjoint_and_name_dataset_motions() -> None:
    upper = {m for ms in evaluate.KG_UPPER_BODY.values() for m in ms}
    drawing = {m for ms in evaluate.KG_AIR_DRAWING.values() for m in ms}
    unknown = set(evaluate.KG_UNKNOWN_MOTIONS)
    assert not (upper & drawing) and not (upper & unknown) and not (drawing & unknown)
    assert len(evaluate.KG_UPPER_BODY) == 20


def test_report_formatting_and_plot(tmp_path: Path) -> None:
    res = evaluate.score("dbmm", ["a", "b"], ["a", "a"], ["a", "b"])
    report = evaluate.Report("demo", sections=[evaluate.Section("protocol", [res], ["note"])])
    text = evaluate.format_report(report)
    assert "DBMM 50.0%" in text and "prec" in text and "note" in text
    out = tmp_path / "conf.png"
    evaluate.plot_confusion(res, out)
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_msr_smoke_run(shared_data: Path) -> None:
    report = evaluate.evaluate_msr(
        shared_data / "msr-action3d", rejection=False, progress=False, max_per_class=1
    )
    section, adapted = report.sections
    assert adapted.title.startswith("user-adapted") and adapted.results == []  # one each
    # the DBMM's third member (Moving Pose NN) reports its own accuracy too
    assert [r.method for r in section.results] == ["svm", "nb", "pose-nn", "dbmm"]
    for r in section.results:
        assert r.n == 20 and 0.0 <= r.accuracy <= 1.0
        assert r.confusion.sum() == 20 and len(r.classes) == 20


def _eval_args(shared_data: Path, dataset: str) -> list[str]:
    return ["eval", "--dataset", dataset, "--data", str(shared_data / dataset)]


def test_cli_eval_quick_with_plot_and_json(
    shared_data: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    png, js = tmp_path / "m.png", tmp_path / "m.json"
    code = main(
        [
            *_eval_args(shared_data, "msr-action3d"),
            "--quick",
            "--no-rejection",
            "--quiet",
            "--plot",
            str(png),
            "--json",
            str(js),
            "--method",
            "svm",
        ]
    )
    assert code == 0
    out = capsys.readouterr().out
    assert "SVM" in out and "NB" in out and "POSE-NN" in out and "DBMM" in out and "F1" in out
    assert png.read_bytes()[:4] == b"\x89PNG"
    data = json.loads(js.read_text())
    assert data["dataset"] == "msr-action3d"
    assert {r["method"] for r in data["sections"][0]["results"]} == {"svm", "nb", "pose-nn", "dbmm"}
    # the user-adapted protocol: the subset's other repetitions, classified after adapt
    adapted = data["sections"][1]
    assert adapted["title"].startswith("user-adapted")
    assert [r["method"] for r in adapted["results"]] == ["dbmm"]
    assert adapted["results"][0]["n"] > 0


def test_cli_eval_bad_path_is_an_error(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["eval", "--dataset", "kinder-gator", "--data", str(tmp_path / "nowhere")])
    assert code == 2
    assert "no such folder" in capsys.readouterr().err
    empty = tmp_path / "empty"
    empty.mkdir()
    assert main(["eval", "--dataset", "kinder-gator", "--data", str(empty), "--quiet"]) == 2


def test_rejection_merge_reads_the_roc() -> None:
    """Two runs: knowns score low, unknowns high, one unknown among the knowns."""
    run = evaluate._Run(
        "dbmm",
        novelty=np.array([0.1, 0.2, 0.3, 0.4, 2.0, 3.0, 0.25]),
        accepted=np.array([True, True, True, True, False, False, True]),
        correct=np.array([True, True, False, True, False, False, False]),
        kinds=["known"] * 4 + ["other"] * 3,
    )
    runs = [
        [
            evaluate._Run(m, run.novelty, run.accepted, run.correct, run.kinds)
            for m in evaluate.METHODS
        ]
    ]
    (first, *_) = evaluate._merge_rejection(runs)
    assert first.n_known == 4 and first.n_unknown == 3
    assert first.false_accept == pytest.approx(1 / 3)
    assert first.false_reject == 0.0
    assert first.auc == pytest.approx(10 / 12)
    assert first.known_accuracy_accepted == pytest.approx(0.75)


def test_rejection_reports_the_auc_of_each_kind_of_unknown() -> None:
    """Far unknowns are separated from the knowns, near ones only partly: each kind
    gets its own ROC AUC against the knowns, and the report prints it."""
    kinds = ["known"] * 4 + ["far", "far", "near", "near"]
    novelty = np.array([0.1, 0.2, 0.3, 0.4, 2.0, 3.0, 0.25, 0.35])
    accepted = novelty < 1.0
    runs = [
        [
            evaluate._Run(m, novelty, accepted, np.ones(8, dtype=bool), kinds)
            for m in evaluate.METHODS
        ]
    ]
    first = evaluate._merge_rejection(runs)[0]
    assert first.auc_by_kind["far"] == pytest.approx(1.0)
    assert first.auc_by_kind["near"] == pytest.approx(5 / 8)
    assert first.by_kind["near"] == (1.0, 2)
    text = evaluate.format_report(evaluate.Report("demo", rejection=[first]))
    assert "far 0.0% of 2 (AUC 1.000)" in text and "near 100.0% of 2 (AUC 0.625)" in text


def test_kinder_gator_learning_curve_smoke(shared_data: Path) -> None:
    """Two children and two adults: each child trained on 2 of the 3 others (one draw),
    then on all 3; every child trial is tested at every size, and two worker processes
    compute the same curve."""
    root = shared_data / "kinder-gator"
    entries = list_kinder_gator(root)
    kids = sorted({e.participant for e in entries if e.group == "child"})[:2]
    grown = sorted({e.participant for e in entries if e.group == "adult"})[:2]
    points, notes = evaluate.learning_curve_kinder_gator(
        root, sizes=(2, 5), repeats=1, progress=False, participants=kids + grown
    )
    in_workers, _ = evaluate.learning_curve_kinder_gator(
        root, sizes=(2, 5), repeats=1, progress=False, participants=kids + grown, n_jobs=2
    )
    assert in_workers == points  # the worker processes give the same results
    with pytest.raises(ValueError, match="needs children"):
        evaluate.learning_curve_kinder_gator(root, progress=False, participants=grown)
    items, _ = evaluate.load_kinder_gator(root, dict(evaluate.KG_UPPER_BODY))
    n_child_trials = sum(it.subject in kids for it in items)
    assert [p.n_participants for p in points] == [2, 3]  # 5 is more than there are
    for p in points:
        assert p.n == n_child_trials
        assert set(p.accuracy) == set(evaluate.METHODS)
        assert all(0.0 <= a <= 1.0 for a in p.accuracy.values())
    assert "2 children" in notes[0]
    text = evaluate.format_report(evaluate.Report("kinder-gator", curve=points, curve_notes=notes))
    assert "learning curve" in text and "  3 participants: SVM" in text


def test_cli_curve_is_for_kinder_gator_only(
    shared_data: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code = main([*_eval_args(shared_data, "msr-action3d"), "--curve"])
    assert code == 2
    assert "--curve is for --dataset kinder-gator" in capsys.readouterr().err
    assert main([*_eval_args(shared_data, "kinder-gator"), "--jobs", "0"]) == 2
    assert "--jobs must be at least 1, got 0" in capsys.readouterr().err
