"""The command line as a new user meets it (issue 17): closed pipes, failed recordings,
``say --wait-state``, configuration errors that name their origin, readable errors,
the package metadata. Each test failed before its fix."""

from __future__ import annotations

import os
import subprocess
import time
import tomllib
import zipfile
from collections.abc import Iterator
from pathlib import Path

import pytest

from app.cli import main
from tests.conftest import REPO, free_port
from tests.procs import NAOMI, Proc, daemon, env, write_config


def naomi(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    """``naomi ARGS`` in this process: (exit status, stdout, stderr)."""
    code = main(list(args))
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture(scope="module")
def running(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[Path, Proc]]:
    """A daemon without robot, skeleton or library (its machine rests in idle)."""
    tmp = tmp_path_factory.mktemp("cli")
    cfg = write_config(tmp, free_port())
    with daemon(cfg) as proc:
        yield cfg, proc


def closed_pipe(args: list[str]) -> subprocess.CompletedProcess[str]:
    """``naomi ARGS`` whose standard output is a pipe closed by its reader before the
    first byte (what ``| head -1`` does to the rest of the output)."""
    read, write = os.pipe()
    os.close(read)
    try:
        proc = subprocess.run(
            [*NAOMI, *args], cwd=str(REPO), env=env(), stdout=write,
            stderr=subprocess.PIPE, text=True, timeout=60, check=False,
        )
    finally:
        os.close(write)
    return proc


@pytest.mark.parametrize("args", [["fsm"], ["fsm", "--mermaid"], ["status"]])
def test_a_closed_pipe_ends_the_output_quietly(
    args: list[str], running: tuple[Path, Proc]
) -> None:
    cfg, _ = running
    res = closed_pipe([*args, "--config", str(cfg)])
    assert res.returncode == 0, res.stderr
    assert "Traceback" not in res.stderr and "BrokenPipe" not in res.stderr, res.stderr


def test_a_recording_that_cannot_start_leaves_no_file(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    cfg = write_config(tmp_path, free_port())  # nobody listens there
    out = tmp_path / "s.jsonl"
    for _ in range(2):  # the second try is not refused by a file the first one left
        code, _, err = naomi(capsys, "record", "-o", str(out), "--duration", "2",
                             "--config", str(cfg))
        assert code == 1
        assert "cannot record" in err and "exists" not in err, err
        assert not out.exists()


def test_say_wait_state_shows_what_was_understood_and_said(
    running: tuple[Path, Proc], capsys: pytest.CaptureFixture[str]
) -> None:
    cfg, _ = running
    code, out, err = naomi(capsys, "say", "learn by touch", "--wait-state", "--config", str(cfg))
    assert code == 0, err
    assert out.split() == ["kinesthetic"]
    assert "heard 'learn by touch': teach_by_touch" in err
    assert "robot says: My arms are soft now" in err
    code, out, err = naomi(capsys, "say", "chama-lhe avião", "--wait-state", "--config",
                           str(cfg))
    assert code == 0, err  # taken, without a state change
    assert out == ""
    assert "heard 'chama-lhe avião': name 'avião'" in err
    assert "robot says: Okay! This movement is called avião." in err
    code, out, err = naomi(capsys, "say", "cancel", "--wait-state", "--config", str(cfg))
    assert out.split() == ["idle"], err


def test_say_wait_state_fails_fast_on_a_non_command_or_a_command_that_does_nothing(
    running: tuple[Path, Proc], capsys: pytest.CaptureFixture[str]
) -> None:
    cfg, _ = running
    t0 = time.monotonic()
    code, _, err = naomi(capsys, "say", "what a lovely day", "--wait-state", "--config",
                         str(cfg))
    assert code == 1
    assert "not a command" in err
    code, _, err2 = naomi(capsys, "say", "stop", "--wait-state", "--config", str(cfg))
    assert code == 1
    assert "'stop' does nothing in state idle" in err2
    assert "robot says: To teach me a movement, say: learn this movement." in err2
    # both well before the 20 s timeout
    assert time.monotonic() - t0 < 15.0, (err, err2)


def test_a_bad_set_key_is_reported_as_the_set_option(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    cfg = write_config(tmp_path, free_port())
    code, _, err = naomi(capsys, "status", "--config", str(cfg), "--set", "robot.adaptr=none",
                         "--set", "fsm.time_scale=fast")
    assert code == 2
    lines = err.strip().splitlines()[1:]
    assert lines[0].startswith("--set robot.adaptr=none: robot.adaptr: unknown key"), lines
    assert lines[1].startswith("--set fsm.time_scale=fast: fsm.time_scale:"), lines
    assert str(cfg) not in err


def test_an_empty_zip_is_said_to_be_empty(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    cfg = write_config(tmp_path, free_port())
    empty = tmp_path / "empty.zip"
    zipfile.ZipFile(empty, "w").close()
    code, _, err = naomi(capsys, "movements", "import", str(empty), "--config", str(cfg))
    assert code == 1
    assert "the archive is empty" in err and "not JSON" not in err, err


def test_zenoh_errors_carry_no_rust_source_paths(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    cfg = write_config(tmp_path, free_port())
    for extra in ([], ["--set", "zenoh.scouting.multicast.enabled=maybe"]):
        code, _, err = naomi(capsys, "status", "--config", str(cfg), "--timeout", "1", *extra)
        assert code in (1, 2)
        assert ".rs:" not in err and "Json5Err" not in err, err
    assert 'invalid type: string "maybe", expected a boolean' in err


def test_the_package_metadata_uses_an_spdx_license() -> None:
    data = tomllib.loads((REPO / "pyproject.toml").read_text(encoding="utf-8"))
    assert data["project"]["license"] == "MIT"  # a table is deprecated (PEP 639)
    assert any(r.startswith("setuptools>=77") for r in data["build-system"]["requires"])


