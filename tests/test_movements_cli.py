"""``naomi movements``: list/show/export/import/delete/plot/render/reset on a temporary store."""

from __future__ import annotations

import importlib.util
import json
import os
import subprocess
import sys
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from numpy.typing import NDArray

from adapters.base import NaomiError
from app.cli import main
from app.commands.movements import motion_for
from app.store import Store, encode_array

REPO = Path(__file__).resolve().parent.parent
JOINT_COLS = ["LShoulderPitch", "LShoulderRoll", "LElbowYaw", "LElbowRoll"]
BODY_COLS = [f"c{i}" for i in range(6)]


def _has(module: str) -> bool:
    try:
        return importlib.util.find_spec(module) is not None
    except ModuleNotFoundError:
        return False


def sig(t_len: int, d: int, seed: int = 0) -> dict[str, NDArray[Any]]:
    rng = np.random.default_rng(seed)
    return {
        "trajectory": rng.normal(size=(t_len, d)),
        "variance": rng.random((t_len, d)),
        "times": np.arange(t_len) / 10.0,
    }


def joint_demos() -> list[NDArray[np.float64]]:
    """Three kinesthetic demonstrations (T, 4) of a slow arm raise, in radians."""
    rng = np.random.default_rng(0)
    t = np.linspace(0.0, 1.0, 30)[:, None]
    base = np.array([1.4, 0.3, -1.2, -0.8]) + np.array([-1.0, 0.5, 0.2, 0.4]) * np.sin(np.pi * t)
    return [base + 0.01 * rng.normal(size=base.shape) for _ in range(3)]


def body_demos() -> list[NDArray[np.float64]]:
    """Three demonstrations (T, 45) of a skeleton raising its right hand (torso-relative)."""
    from models.body import INDEX

    rest = np.zeros((15, 3))
    for name, xyz in {
        "head": (0, 0.45, 0), "neck": (0, 0.3, 0), "torso": (0, 0, 0),
        "left_shoulder": (0.18, 0.28, 0), "left_elbow": (0.2, 0.02, 0),
        "left_hand": (0.2, -0.22, 0), "right_shoulder": (-0.18, 0.28, 0),
        "right_elbow": (-0.2, 0.02, 0), "right_hand": (-0.2, -0.22, 0),
        "left_hip": (0.1, -0.25, 0), "left_knee": (0.1, -0.65, 0), "left_foot": (0.1, -1.0, 0),
        "right_hip": (-0.1, -0.25, 0), "right_knee": (-0.1, -0.65, 0),
        "right_foot": (-0.1, -1.0, 0),
    }.items():
        rest[INDEX[name]] = xyz
    rng = np.random.default_rng(1)
    out = []
    for _ in range(3):
        frames = np.repeat(rest[None], 40, axis=0)
        a = np.sin(np.linspace(0, np.pi, 40))  # 0 → 1 → 0: the hand goes up and down
        frames[:, INDEX["right_hand"], 1] = -0.22 + 0.9 * a
        frames[:, INDEX["right_elbow"], 1] = 0.02 + 0.35 * a
        frames += 0.002 * rng.normal(size=frames.shape)
        out.append(frames.reshape(40, 45))
    return out


@pytest.fixture
def db(tmp_path: Path) -> Path:
    from models.generalize import generalize

    path = tmp_path / "naomi.db"
    s = Store(path)
    s.setup()
    s.save_movement(
        "wave_hello", source="kinect", space="body", columns=BODY_COLS, rate_hz=30.0,
        signature=sig(20, 6), demos=[np.ones((25, 6)), np.zeros((30, 6))],
        provenance={"user": "child_01"},
    )
    demos = joint_demos()
    s.save_movement(
        "touch_arm", source="kinesthetic", space="joint", columns=JOINT_COLS, rate_hz=10.0,
        signature=generalize(demos, rate_hz=10.0).to_arrays(), demos=demos,
    )
    s.close()
    return path


def naomi(db: Path, *argv: str) -> int:
    return main(["movements", *argv, "--set", f"store.path={db}"])


def out_of(capsys: pytest.CaptureFixture[str]) -> tuple[str, str]:
    captured = capsys.readouterr()
    return captured.out, captured.err


def test_list(db: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert naomi(db, "list") == 0
    assert out_of(capsys)[0].splitlines() == ["touch_arm", "wave_hello"]
    assert naomi(db, "list", "--json") == 0
    assert json.loads(out_of(capsys)[0]) == ["touch_arm", "wave_hello"]
    assert naomi(db, "list", "--long") == 0
    rows = [ln.split("\t") for ln in out_of(capsys)[0].splitlines()]
    assert [r[:3] for r in rows] == [
        ["touch_arm", "kinesthetic", "joint"],
        ["wave_hello", "kinect", "body"],
    ]
    assert rows[1][5] == "2 demos"


def test_options_before_or_after_the_action(db: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["movements", "--set", f"store.path={db}", "list"]) == 0
    assert out_of(capsys)[0].splitlines() == ["touch_arm", "wave_hello"]


def test_list_without_a_store(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    missing = tmp_path / "none.db"
    assert naomi(missing, "list", "--json") == 0
    out, err = out_of(capsys)
    assert json.loads(out) == []
    assert "no movement store" in err
    assert not missing.exists()  # listing never creates the store


def test_show(db: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert naomi(db, "show", "Wave Hello") == 0  # names are normalised like the robot's
    info = json.loads(out_of(capsys)[0])
    assert info["name"] == "wave_hello"
    assert info["source"] == "kinect"
    assert info["space"] == "body"
    assert info["columns"] == BODY_COLS
    assert info["rate_hz"] == 30.0
    assert info["frames"] == 20
    assert info["provenance"] == {"user": "child_01"}
    assert info["signature"]["trajectory"]["shape"] == [20, 6]
    assert info["signature"]["trajectory"]["dtype"] == "float64"
    assert [d["shape"] for d in info["demos"]] == [[25, 6], [30, 6]]
    assert info["demos"][1]["max"] == 0.0


def test_unknown_name_is_a_clear_error(db: Path, capsys: pytest.CaptureFixture[str]) -> None:
    actions = (
        ["show", "wave_helo"], ["export", "wave_helo", "-o", "x.zip"], ["delete", "wave_helo"]
    )
    for action in actions:
        assert naomi(db, *action) == 1
        err = out_of(capsys)[1]
        assert "no movement named 'wave_helo'" in err
        assert "did you mean wave_hello" in err
    assert naomi(db, "show", "../etc/passwd") == 1  # punctuation separates words
    assert "no movement named 'etc_passwd'" in out_of(capsys)[1]
    assert naomi(db, "show", "../..") == 1
    err = out_of(capsys)[1]
    assert "has no letters or digits" in err and "_name(" not in err


def test_export_import_round_trip(
    db: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "wave.zip"
    assert naomi(db, "export", "wave_hello", "-o", str(out)) == 0
    with zipfile.ZipFile(out) as zf:
        manifest = json.loads(zf.read("manifest.json"))
        assert manifest["format"] == "naomi-movement"
        assert manifest["version"] == 1
        assert sorted(zf.namelist()) == sorted(
            ["manifest.json", "demos/000.npy", "demos/001.npy", "signature/trajectory.npy",
             "signature/variance.npy", "signature/times.npy"]
        )
    # Same name again: refused without --replace.
    assert naomi(db, "import", str(out)) == 1
    assert "--replace" in out_of(capsys)[1]
    assert naomi(db, "import", str(out), "--name", "Wave Copy") == 0
    assert naomi(db, "import", str(out), "--replace") == 0
    out_of(capsys)
    with Store(db, readonly=True) as s:
        assert s.names() == ["touch_arm", "wave_copy", "wave_hello"]
        a, b = s.get("wave_hello"), s.get("wave_copy")
        assert a is not None
        assert b is not None
        for key in a.signature:
            assert a.signature[key].tobytes() == b.signature[key].tobytes()
        assert [d.tobytes() for d in a.demos] == [d.tobytes() for d in b.demos]
        assert b.provenance["user"] == "child_01"
        assert b.provenance["imported"]["name"] == "wave_hello"


def _bad_files(tmp_path: Path, good: Path) -> list[tuple[Path, str]]:
    cases: list[tuple[Path, str]] = []

    def variant(name: str, edit: Any, why: str) -> None:
        p = tmp_path / name
        with zipfile.ZipFile(good) as src, zipfile.ZipFile(p, "w") as dst:
            members = {n: src.read(n) for n in src.namelist()}
            edit(members)
            for n, data in members.items():
                dst.writestr(n, data)
        cases.append((p, why))

    def manifest(members: dict[str, bytes], **changes: Any) -> None:
        m = json.loads(members["manifest.json"])
        m.update(changes)
        members["manifest.json"] = json.dumps(m).encode()

    text = tmp_path / "text.zip"
    text.write_text("not a zip")
    cases.append((text, "not a ZIP"))
    variant("nomanifest.zip", lambda m: m.pop("manifest.json"), "manifest.json' is missing")
    variant("badjson.zip", lambda m: m.update({"manifest.json": b"{"}), "not JSON")
    variant("format.zip", lambda m: manifest(m, format="other"), "format must be")
    variant("version.zip", lambda m: manifest(m, version=2), "version 2 is not supported")
    variant("name.zip", lambda m: manifest(m, name="../../etc"), "movement name")
    variant("space.zip", lambda m: manifest(m, space="joint"), "NAO joint names")
    other = encode_array(np.zeros((25, 6)))
    variant("tamper.zip", lambda m: m.update({"demos/000.npy": other}), "checksum")
    variant("extra.zip", lambda m: m.update({"../evil.sh": b"rm -rf /"}), "unexpected members")
    variant("nodemo.zip", lambda m: m.pop("demos/001.npy"), "is missing")

    def pickled(members: dict[str, bytes]) -> None:
        import io

        buf = io.BytesIO()
        np.save(buf, np.array([{"a": 1}], dtype=object), allow_pickle=True)
        members["demos/000.npy"] = buf.getvalue()
        m = json.loads(members["manifest.json"])
        import hashlib

        m["sha256"]["demos/000.npy"] = hashlib.sha256(buf.getvalue()).hexdigest()
        members["manifest.json"] = json.dumps(m).encode()

    variant("pickle.zip", pickled, "demos[0]")
    return cases


def test_bad_import_files_are_clear_errors(
    db: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    good = tmp_path / "good.zip"
    assert naomi(db, "export", "wave_hello", "-o", str(good)) == 0
    out_of(capsys)
    for path, why in _bad_files(tmp_path, good):
        assert naomi(db, "import", str(path), "--name", "imported") == 1, path
        err = out_of(capsys)[1]
        assert why in err, (path.name, err)
        assert str(path) in err
    assert naomi(db, "import", str(tmp_path / "absent.zip")) == 1
    assert "no such file" in out_of(capsys)[1]
    with Store(db, readonly=True) as s:
        assert s.names() == ["touch_arm", "wave_hello"]


def test_delete(db: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert naomi(db, "delete", "touch_arm") == 0
    assert "deleted 'touch_arm'" in out_of(capsys)[0]
    assert naomi(db, "list") == 0
    assert out_of(capsys)[0].splitlines() == ["wave_hello"]


def test_motion_for_joint_space_plays_the_signature(db: Path) -> None:
    with Store(db, readonly=True) as s:
        joint = s.get("touch_arm")
    assert joint is not None
    names, times, angles = motion_for(joint)
    assert names == JOINT_COLS
    lead_in = times[0] - joint.signature["times"][0]
    assert lead_in >= 0.0
    assert np.allclose(times, joint.signature["times"] + lead_in)
    assert np.array_equal(angles, joint.signature["trajectory"])


def test_motion_for_body_space_is_retargeted(tmp_path: Path) -> None:
    from app.library import BODY_COLUMNS
    from models.generalize import generalize
    from models.nao import IMITATION_JOINTS

    demos = body_demos()
    with Store(tmp_path / "s.db") as s:
        stored = s.save_movement(
            "raise_hand", source="kinect", space="body", columns=BODY_COLUMNS, rate_hz=30.0,
            signature=generalize(demos, rate_hz=30.0).to_arrays(), demos=demos,
        )
    names, _times, angles = motion_for(stored, mirror=False)
    assert set(names) <= set(IMITATION_JOINTS)
    assert "RShoulderPitch" in names
    assert angles.shape == (40, len(names))
    assert np.all(np.isfinite(angles))
    pitch = angles[:, names.index("RShoulderPitch")]
    # The right arm goes up (pitch decreases from hanging, about +1.5 rad) and back down.
    assert pitch.min() < pitch[0] - 0.5
    assert pitch[-1] > pitch.min() + 0.5
    # A minimal (not generalize-made) signature cannot be played: a clear error.
    with Store(tmp_path / "s.db") as s:
        s.save_movement(
            "bare", source="kinect", space="body", columns=BODY_COLUMNS, rate_hz=30.0,
            signature=sig(10, 45), demos=[],
        )
        bare = s.get("bare")
    assert bare is not None
    with pytest.raises(NaomiError, match="cannot turn it into a robot motion"):
        motion_for(bare)


def test_render_and_plot_wiring(db: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The commands hand the right arrays to the renderer and the plotter (recorded)."""
    import types

    calls: dict[str, Any] = {}

    def render_motion(names: list[str], times: Any, angles: Any, out: str) -> None:
        calls["render"] = (names, times, angles, out)

    def plot_signature(s: Any, out: str, columns: list[str]) -> None:
        calls["plot"] = (s, out, columns)

    class FakeSignature:
        @classmethod
        def from_arrays(cls, d: Any) -> Any:
            return ("sig", sorted(d))

    monkeypatch.setitem(
        sys.modules, "adapters.robot.render", types.SimpleNamespace(render_motion=render_motion)
    )
    assert naomi(db, "render", "touch_arm", "-o", str(tmp_path / "t.gif")) == 0
    names, times, angles, out = calls["render"]
    assert names == JOINT_COLS
    assert times.shape == (30,)
    assert angles.shape == (30, 4)
    assert out == tmp_path / "t.gif"

    monkeypatch.setitem(
        sys.modules, "app.plots", types.SimpleNamespace(plot_signature=plot_signature)
    )
    monkeypatch.setitem(
        sys.modules, "models.generalize", types.SimpleNamespace(Signature=FakeSignature)
    )
    assert naomi(db, "plot", "wave_hello", "-o", str(tmp_path / "w.png")) == 0
    assert calls["plot"] == (
        ("sig", ["times", "trajectory", "variance"]), tmp_path / "w.png", BODY_COLS
    )


@pytest.mark.xfail(
    not (_has("app.plots") and _has("models.generalize")),
    reason="app.plots.plot_signature (another engineer's) is not in the tree yet",
    strict=True,
)
def test_plot_real_signature(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from models.generalize import generalize

    t = np.linspace(0, 2 * np.pi, 60)
    base = np.stack([np.sin(t), np.cos(t), np.sin(2 * t), np.cos(2 * t)], axis=1)
    rng = np.random.default_rng(0)
    demos = [base + 0.01 * rng.normal(size=base.shape) for _ in range(3)]
    db = tmp_path / "s.db"
    with Store(db) as s:
        s.save_movement(
            "circle", source="kinesthetic", space="joint", columns=JOINT_COLS, rate_hz=10.0,
            signature=generalize(demos, rate_hz=10.0).to_arrays(), demos=demos,
        )
    out = tmp_path / "circle.png"
    assert naomi(db, "plot", "circle", "-o", str(out)) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.xfail(
    not _has("adapters.robot.render"),
    reason="adapters.robot.render.render_motion (another engineer's) is not in the tree yet",
    strict=True,
)
def test_render_real_gif(db: Path, tmp_path: Path) -> None:
    out = tmp_path / "touch.gif"
    assert naomi(db, "render", "touch_arm", "-o", str(out)) == 0
    assert out.read_bytes()[:6] in (b"GIF87a", b"GIF89a")


def test_reset_calls_the_library(
    db: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    import types

    seen: list[Any] = []

    def rebuild(cfg: Any) -> list[str]:
        seen.append(cfg.resolve(cfg.store.path))
        return ["wave", "clap"]

    monkeypatch.setitem(sys.modules, "app.library", types.SimpleNamespace(rebuild=rebuild))
    assert naomi(db, "reset") == 0
    assert seen == [db]
    assert out_of(capsys)[0].splitlines() == ["wave", "clap"]


def test_console_entry_point(db: Path) -> None:
    """The real command line, in its own process."""
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    proc = subprocess.run(
        [sys.executable, "-m", "app.cli", "movements", "list", "--set", f"store.path={db}"],
        capture_output=True, text=True, env=env, cwd=REPO, timeout=60, check=False,
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.splitlines() == ["touch_arm", "wave_hello"]
    proc = subprocess.run(
        [sys.executable, "-m", "app.cli", "movements", "show", "nope", "--set", f"store.path={db}"],
        capture_output=True, text=True, env=env, cwd=REPO, timeout=60, check=False,
    )
    assert proc.returncode == 1
    assert "no movement named 'nope'" in proc.stderr
    assert "Traceback" not in proc.stderr
