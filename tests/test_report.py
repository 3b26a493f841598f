"""The therapist's report and CLI on scripted sessions (tests/therapy_sessions.py): a
child with no session, one and many sessions; `naomi children` (add, list, show, rename,
delete with and without --yes, export), `naomi sessions list/show`, `naomi report`."""

from __future__ import annotations

import base64
import json
import re
from pathlib import Path

import pytest

from app.cli import main
from app.report import build_report, render_html
from app.store import Store
from tests.therapy_sessions import scripted_child

PNG = b"\x89PNG\r\n\x1a\n"


def _images(page: str) -> list[bytes]:
    found = re.findall(r'src="data:image/png;base64,([^"]+)"', page)
    return [base64.b64decode(x) for x in found]


@pytest.fixture(scope="module")
def store_path(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("report") / "naomi.db"
    with Store(path) as store:
        store.add_child("empty", display_name="Nobody Yet")
        scripted_child(store, "one", sessions=1, seed=3)
        scripted_child(store, "many", sessions=5, seed=10)
    return path


def test_a_child_without_sessions_gets_a_clear_page(store_path: Path) -> None:
    with Store(store_path, readonly=True) as store:
        page = render_html(build_report(store, "empty"))
    assert "Progress report — Nobody Yet" in page
    assert "No session recorded yet" in page and "naomi run --child empty" in page
    assert "not clinical goniometry" in page
    assert _images(page) == []


def test_one_session_shows_its_measures_scores_and_what_they_mean(store_path: Path) -> None:
    with Store(store_path, readonly=True) as store:
        data = build_report(store, "one")
        page = render_html(data)
    assert len(data.sessions) == 1
    row = data.sessions[0]
    assert len(row.scores) == 3 and all(0 <= g["score"] <= 100 for g in row.scores)
    rom = row.measures["rom"]
    assert rom["left"]["shoulder_flexion"]["seconds"] > 5
    images = _images(page)
    assert len(images) >= 3 and all(i.startswith(PNG) for i in images)
    for heading in ("Sessions", "Range of motion per arm", "Copy-me game", "Movements",
                    "What the measures mean"):
        assert f"<h2>{heading}" in page, heading


def test_many_sessions_show_progress_and_the_asymmetry(store_path: Path) -> None:
    with Store(store_path, readonly=True) as store:
        data = build_report(store, "many")
        page = render_html(data)
        later = build_report(store, "many", since=data.sessions[2].summary.started)
    assert len(data.sessions) == 5 and len(later.sessions) == 3
    first, last = data.sessions[0].measures, data.sessions[-1].measures
    # the scripted child's left arm reaches higher week by week; the right one is free
    assert (last["rom"]["left"]["shoulder_abduction"]["deg"]
            > first["rom"]["left"]["shoulder_abduction"]["deg"] + 20)
    assert first["asymmetry"]["shoulder_flexion"] < -30  # left far below right
    assert "ana_wave" not in page and "many wave" in page  # the movement the child taught
    assert len(_images(page)) >= 4


def _naomi(capsys: pytest.CaptureFixture[str], db: Path, *args: str) -> tuple[int, str, str]:
    capsys.readouterr()
    code = main([*args, "--set", f"store.path={db}"])
    out, err = capsys.readouterr()
    return code, out, err


def test_children_sessions_and_report_commands(
    tmp_path: Path, store_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    db = tmp_path / "naomi.db"
    db.write_bytes(store_path.read_bytes())  # a copy: this test deletes a child
    code, out, err = _naomi(capsys, db, "children", "add", "zoe", "--birth-year", "2019",
                            "--arm", "left")
    assert code == 0, err
    code, _, err = _naomi(capsys, db, "children", "add", "zoe")
    assert code == 1 and "already exists" in err
    code, _, err = _naomi(capsys, db, "children", "add", "Not An Id")
    assert code != 0 and "child id" in err
    code, out, _ = _naomi(capsys, db, "children", "list", "--json")
    kids = {k["id"]: k for k in json.loads(out)}
    assert set(kids) == {"empty", "one", "many", "zoe"} and kids["many"]["sessions"] == 5
    code, out, _ = _naomi(capsys, db, "sessions", "list", "--child", "many", "--json")
    listed = json.loads(out)
    assert len(listed) == 5 and all(s["child"] == "many" for s in listed)
    code, out, _ = _naomi(capsys, db, "sessions", "show", str(listed[0]["id"]))
    assert code == 0 and "left arm: shoulder flexion" in out and "copy-me:" in out
    code, _, err = _naomi(capsys, db, "sessions", "show", "99999")
    assert code == 1 and "no session 99999" in err
    code, _, _ = _naomi(capsys, db, "children", "rename", "one", "uno")
    assert code == 0
    report = tmp_path / "uno.html"
    code, out, err = _naomi(capsys, db, "report", "--child", "uno", "-o", str(report))
    assert code == 0, err
    assert "Progress report" in report.read_text(encoding="utf-8")
    code, _, err = _naomi(capsys, db, "report", "--child", "nobody", "-o", str(report))
    assert code == 1 and "nobody" in err
    code, out, _ = _naomi(capsys, db, "children", "export", "many", "-o",
                          str(tmp_path / "export"))
    assert code == 0 and (tmp_path / "export").is_dir()
    # delete asks for --yes, says what it would delete, and deletes nothing without it
    code, _, err = _naomi(capsys, db, "children", "delete", "many")
    assert code == 1 and "--yes" in err and "5 session(s)" in err
    with Store(db, readonly=True) as store:
        assert len(store.sessions(child="many")) == 5
    code, out, err = _naomi(capsys, db, "children", "delete", "many", "--yes")
    assert code == 0, err
    with Store(db, readonly=True) as store:
        assert store.child("many") is None and store.sessions(child="many") == []
        assert store.child_movements("many") == [] and store.adaptations("many") == []
        assert len(store.sessions(child="uno")) == 1  # another child's sessions stay
