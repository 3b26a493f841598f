"""Fixtures shared by every test."""

from __future__ import annotations

import os
import socket
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

#: One BLAS/OpenMP thread in the test process and in every process it starts (the
#: variables are inherited): the tests' matrices are small, and on a shared 2-core
#: machine two threads that spin while the other core is busy made fits 2-10x slower
#: (a PCA of the Kinder-Gator curve: 0.1 s on one thread, up to 1.6 s on two). Set
#: before numpy/scipy load their BLAS; a value already in the environment is kept.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

REPO = Path(__file__).resolve().parent.parent


def shared_data_dir() -> Path:
    """``../shared/data`` (or ``$NAOMI_SHARED_DATA``): the real recordings, never copied."""
    return Path(os.environ.get("NAOMI_SHARED_DATA", REPO.parent / "shared" / "data"))


@pytest.fixture(scope="session")
def shared_data() -> Path:
    path = shared_data_dir()
    if not (path / "kinder-gator").is_dir() or not (path / "msr-action3d").is_dir():
        pytest.skip(f"shared datasets not found at {path} (set NAOMI_SHARED_DATA)")
    return path


def free_port() -> int:
    """A free TCP port on loopback (never the default 7447)."""
    while True:
        with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
            s.bind(("127.0.0.1", 0))
            port = int(s.getsockname()[1])
        if port != 7447:
            return port


@pytest.fixture
def port() -> int:
    return free_port()


@pytest.fixture(scope="session")
def default_library(
    tmp_path_factory: pytest.TempPathFactory, request: pytest.FixtureRequest
) -> Path:
    """A store holding the default movement library, built once per session (its
    classifier cached across sessions in pytest's cache, when there is one); the
    scenario and soak tests start their daemons on copies of it."""
    from tests.scenario_helpers import library_template

    cache = getattr(request.config, "cache", None)  # None with -p no:cacheprovider
    persistent = cache.mkdir("naomi-default-library") if cache is not None else None
    return library_template(tmp_path_factory.getbasetemp(), persistent)


@pytest.fixture(autouse=True)
def _transitions_are_in_the_table() -> Iterator[None]:
    """Every state change a test saw (FSM rigs, scenario clients) is a transition of
    the table (tests/transitions_seen.py)."""
    from tests import transitions_seen

    transitions_seen.new_changes()  # what came before this test was checked already
    yield
    missing = transitions_seen.not_in_table(transitions_seen.new_changes())
    if missing:
        pytest.fail(f"state changes not in fsm.table.TRANSITIONS (previous, trigger, state): "
                    f"{missing}", pytrace=False)


def pytest_sessionfinish(session: pytest.Session) -> None:
    """In a pytest-xdist worker: hand the transitions it saw to the controller."""
    workeroutput = getattr(session.config, "workeroutput", None)
    if workeroutput is not None:
        from tests import transitions_seen

        workeroutput["transitions_seen"] = [list(c) for c in sorted(transitions_seen.SEEN)]


@pytest.hookimpl(optionalhook=True)  # a pytest-xdist hook: absent without the plugin
def pytest_testnodedown(node: Any, error: object) -> None:
    """In the pytest-xdist controller: what a finished worker saw counts for the summary."""
    from tests import transitions_seen

    seen = getattr(node, "workeroutput", {}).get("transitions_seen", [])
    transitions_seen.SEEN.update((str(a), str(b), str(c)) for a, b, c in seen)


def pytest_terminal_summary(terminalreporter: pytest.TerminalReporter) -> None:
    from tests import transitions_seen

    if not transitions_seen.SEEN:
        return
    from fsm.table import expanded

    table = {(t["source"], t["trigger"], t["dest"]) for t in expanded() if t["dest"]}
    taken = transitions_seen.SEEN & table
    terminalreporter.write_line(
        f"fsm: the tests took {len(taken)} of the table's {len(table)} state-changing "
        f"transitions (source, trigger, destination)"
    )
