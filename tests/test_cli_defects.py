"""The command line as a new user meets it (issue 17): closed pipes, failed recordings,
``say --wait-state``, configuration errors that name their origin, readable errors,
the package metadata. Each test failed before its fix."""

from __future__ import annotations

import os
import subprocess
import sys
import time
import tomllib
import zipfile
from collections.abc import Iterator
from pathlib import Path

import pytest

from tests.conftest import REPO, free_port
from tests.procs import NAOMI, Proc, daemon, env, run_cli, write_config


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


def test_a_recording_that_cannot_start_leaves_no_file(tmp_path: Path) -> None:
    cfg = write_config(tmp_path, free_port())  # nobody listens there
    out = tmp_path / "s.jsonl"
    for _ in range(2):  # the second try is not refused by a file the first one left
        res = run_cli(["record", "-o", str(out), "--duration", "2", "--config", str(cfg)])
        assert res.returncode == 1
        assert "cannot record" in res.stderr and "exists" not in res.stderr, res.stderr
        assert not out.exists()


def test_say_wait_state_shows_what_was_understood_and_said(running: tuple[Path, Proc]) -> None:
    cfg, _ = running
    res = run_cli(["say", "learn by touch", "--wait-state", "--config", str(cfg)])
    assert res.returncode == 0, res.stderr
    assert res.stdout.split() == ["kinesthetic"]
    assert "heard 'learn by touch': teach_by_touch" in res.stderr
    assert "robot says: My arms are soft now" in res.stderr
    res = run_cli(["say", "chama-lhe avião", "--wait-state", "--config", str(cfg)])
    assert res.returncode == 0, res.stderr  # taken, without a state change
    assert res.stdout == ""
    assert "heard 'chama-lhe avião': name 'avião'" in res.stderr
    assert "robot says: Okay! This movement is called avião." in res.stderr
    res = run_cli(["say", "cancel", "--wait-state", "--config", str(cfg)])
    assert res.stdout.split() == ["idle"], res.stderr


def test_say_wait_state_fails_fast_on_a_non_command_or_a_command_that_does_nothing(
    running: tuple[Path, Proc],
) -> None:
    cfg, _ = running
    t0 = time.monotonic()
    res = run_cli(["say", "what a lovely day", "--wait-state", "--config", str(cfg)])
    assert res.returncode == 1
    assert "not a command" in res.stderr
    res2 = run_cli(["say", "stop", "--wait-state", "--config", str(cfg)])
    assert res2.returncode == 1
    assert "'stop' does nothing in state idle" in res2.stderr
    assert "robot says: To teach me a movement, say: learn this movement." in res2.stderr
    # both well before the 20 s timeout (two CLI start-ups on a loaded machine)
    assert time.monotonic() - t0 < 15.0, (res.stderr, res2.stderr)


def test_a_bad_set_key_is_reported_as_the_set_option(tmp_path: Path) -> None:
    cfg = write_config(tmp_path, free_port())
    res = run_cli(["status", "--config", str(cfg), "--set", "robot.adaptr=none",
                   "--set", "fsm.time_scale=fast"])
    assert res.returncode == 2
    lines = res.stderr.strip().splitlines()[1:]
    assert lines[0].startswith("--set robot.adaptr=none: robot.adaptr: unknown key"), lines
    assert lines[1].startswith("--set fsm.time_scale=fast: fsm.time_scale:"), lines
    assert str(cfg) not in res.stderr


def test_an_empty_zip_is_said_to_be_empty(tmp_path: Path) -> None:
    cfg = write_config(tmp_path, free_port())
    empty = tmp_path / "empty.zip"
    zipfile.ZipFile(empty, "w").close()
    res = run_cli(["movements", "import", str(empty), "--config", str(cfg)])
    assert res.returncode == 1
    assert "the archive is empty" in res.stderr and "not JSON" not in res.stderr, res.stderr


def test_zenoh_errors_carry_no_rust_source_paths(tmp_path: Path) -> None:
    cfg = write_config(tmp_path, free_port())
    for extra in ([], ["--set", "zenoh.scouting.multicast.enabled=maybe"]):
        res = run_cli(["status", "--config", str(cfg), "--timeout", "1", *extra])
        assert res.returncode in (1, 2)
        assert ".rs:" not in res.stderr and "Json5Err" not in res.stderr, res.stderr
    assert 'invalid type: string "maybe", expected a boolean' in res.stderr


def test_the_package_metadata_uses_an_spdx_license() -> None:
    data = tomllib.loads((REPO / "pyproject.toml").read_text(encoding="utf-8"))
    assert data["project"]["license"] == "MIT"  # a table is deprecated (PEP 639)
    assert any(r.startswith("setuptools>=77") for r in data["build-system"]["requires"])


def test_the_cli_module_runs(tmp_path: Path) -> None:
    res = subprocess.run([sys.executable, "-m", "app.cli", "fsm"], cwd=str(REPO), env=env(),
                         capture_output=True, text=True, timeout=60, check=False)
    assert res.returncode == 0 and "confirm" in res.stdout
