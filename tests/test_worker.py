"""The machine's background worker (fsm/worker.py) keeps what its docstring promises."""

from __future__ import annotations

import threading
import time
from typing import Any

import pytest

from fsm.worker import Worker


class Results:
    def __init__(self) -> None:
        self.items: list[tuple[Any, BaseException | None]] = []
        self.cond = threading.Condition()

    def done(self, result: Any, error: BaseException | None) -> None:
        with self.cond:
            self.items.append((result, error))
            self.cond.notify_all()

    def wait(self, n: int, timeout: float = 10.0) -> None:
        with self.cond:
            assert self.cond.wait_for(lambda: len(self.items) >= n, timeout), self.items


def test_jobs_run_one_at_a_time_in_submission_order() -> None:
    worker = Worker()
    results = Results()
    running = 0
    most = 0
    lock = threading.Lock()

    def job(i: int) -> int:
        nonlocal running, most
        with lock:
            running += 1
            most = max(most, running)
        time.sleep(0.02)
        with lock:
            running -= 1
        return i

    for i in range(6):
        worker.submit(lambda i=i: job(i), results.done)  # type: ignore[misc]
    results.wait(6)
    assert most == 1
    assert [r for r, _ in results.items] == list(range(6))
    assert worker.close()


def test_a_job_cancelled_before_it_starts_never_runs_nor_answers() -> None:
    worker = Worker()
    results = Results()
    gate, started = threading.Event(), threading.Event()
    ran: list[str] = []

    def first() -> bool:
        started.set()
        return gate.wait(10)

    worker.submit(first, results.done)
    second = worker.submit(lambda: ran.append("second"), results.done)
    assert started.wait(10)
    assert second.cancel() is True
    gate.set()
    third = worker.submit(lambda: "third", results.done)
    results.wait(2)  # first and third (the second never answers)
    assert worker.close()
    assert ran == []
    assert third.state == "finished" and results.items[-1] == ("third", None)
    assert second.state == "cancelled" and second.cancel() is True


def test_a_running_job_cannot_be_cancelled_and_its_answer_comes() -> None:
    worker = Worker()
    results = Results()
    started, gate = threading.Event(), threading.Event()

    def slow() -> str:
        started.set()
        gate.wait(10)
        return "done"

    job = worker.submit(slow, results.done)
    assert started.wait(10)
    assert job.cancel() is False and job.state == "running"
    gate.set()
    results.wait(1)
    assert results.items == [("done", None)]
    worker.close()


def test_errors_are_answered_and_a_failing_answer_does_not_stop_the_worker() -> None:
    worker = Worker()
    results = Results()

    def boom() -> None:
        raise ValueError("bad window")

    def bad_done(result: Any, error: BaseException | None) -> None:
        raise RuntimeError("the answer itself fails")

    worker.submit(boom, results.done)
    worker.submit(lambda: 1, bad_done)
    worker.submit(lambda: 2, results.done)
    results.wait(2)
    assert isinstance(results.items[0][1], ValueError) and results.items[1] == (2, None)
    worker.close()


def test_close_cancels_waiting_jobs_waits_for_the_running_one_and_refuses_new_ones() -> None:
    worker = Worker(name="test-worker-close")
    results = Results()
    started = threading.Event()

    def slow() -> str:
        started.set()
        time.sleep(0.3)
        return "slow"

    worker.submit(slow, results.done)
    waiting = worker.submit(lambda: "never", results.done)
    assert started.wait(10)
    assert worker.close(timeout=10)
    assert results.items == [("slow", None)]
    assert waiting.state == "cancelled"
    with pytest.raises(RuntimeError, match="closed"):
        worker.submit(lambda: 1, results.done)
    assert worker.close()  # idempotent
    assert not [t for t in threading.enumerate() if t.name == "test-worker-close"]


def test_the_daemon_uses_the_worker_not_a_fake() -> None:
    import ast
    from pathlib import Path

    root = Path(__file__).resolve().parent.parent
    for path in (root / "app").rglob("*.py"):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and node.module == "fsm.fakes":
                pytest.fail(f"{path.relative_to(root)} imports fsm.fakes (tests only)")
