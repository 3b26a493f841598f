"""The machine's background worker: slow work off the machine's thread.

:class:`Worker` is the :class:`fsm.interfaces.Background` the daemon uses. It
guarantees:

* **One job at a time, in submission order**, on one thread of its own
  (``naomi-work``): classification, learning and adaptation never compete for the
  machine's two or so CPU cores, and a classification submitted after a lesson sees the
  lesson's result.
* **Cancellable until started**: :meth:`WorkerJob.cancel` makes sure a job that has not
  started never runs (the machine cancels its job when it leaves the state that asked
  for it). Python cannot interrupt a running function: a job that has started runs to
  its end, and the machine drops a result that comes too late.
* **Every job that ran is answered**: ``done(result, None)`` or ``done(None, error)``
  exactly once, on the worker's thread; a cancelled job is never answered.
* **Bounded shutdown**: :meth:`close` refuses new jobs, cancels the waiting ones and
  waits (up to ``timeout``) for the running one.
"""

from __future__ import annotations

import logging
import queue
import threading
from collections.abc import Callable
from typing import Any

log = logging.getLogger(__name__)

Done = Callable[[Any, BaseException | None], None]


class WorkerJob:
    """A submitted job; :meth:`cancel` before it starts means it never runs."""

    def __init__(self, work: Callable[[], Any], done: Done) -> None:
        self.work = work
        self.done = done
        self._lock = threading.Lock()
        self._state = "waiting"  # waiting → running → finished, or waiting → cancelled

    def cancel(self) -> bool:
        """Make sure the job never starts; False if it has already started."""
        with self._lock:
            if self._state == "waiting":
                self._state = "cancelled"
            return self._state == "cancelled"

    @property
    def state(self) -> str:
        """``waiting``, ``running``, ``finished`` or ``cancelled``."""
        with self._lock:
            return self._state

    def _start(self) -> bool:
        with self._lock:
            if self._state != "waiting":
                return False
            self._state = "running"
            return True

    def _finish(self) -> None:
        with self._lock:
            self._state = "finished"


class Worker:
    """Runs jobs one at a time, in order, on its own thread (see the module docstring).

    Lifecycle: the thread starts with the first :meth:`submit`; :meth:`close` ends it.
    """

    def __init__(self, name: str = "naomi-work") -> None:
        self.name = name
        self._jobs: queue.SimpleQueue[WorkerJob | None] = queue.SimpleQueue()
        self._lock = threading.Lock()
        self._thread: threading.Thread | None = None
        self._closed = False

    def submit(self, work: Callable[[], Any], done: Done) -> WorkerJob:
        """Queue ``work``; ``done`` gets its result or exception once it has run.

        Raises ``RuntimeError`` after :meth:`close`."""
        job = WorkerJob(work, done)
        with self._lock:
            if self._closed:
                raise RuntimeError("the worker is closed")
            if self._thread is None:
                self._thread = threading.Thread(target=self._run, name=self.name, daemon=True)
                self._thread.start()
            self._jobs.put(job)
        return job

    def close(self, timeout: float = 10.0) -> bool:
        """Refuse new jobs, cancel the waiting ones, wait up to ``timeout`` s for the
        running one; True if the worker's thread has ended. Idempotent."""
        with self._lock:
            self._closed = True
            thread = self._thread
            self._jobs.put(None)
        if thread is None:
            return True
        thread.join(timeout)
        return not thread.is_alive()

    def _run(self) -> None:
        while True:
            job = self._jobs.get()
            if job is None:
                break
            if self._closed:
                job.cancel()
            if not job._start():
                continue
            try:
                result = job.work()
            except Exception as err:
                job._finish()
                self._answer(job, None, err)
            else:
                job._finish()
                self._answer(job, result, None)
        # jobs still queued behind the sentinel (submitted while closing) never run
        while True:
            try:
                rest = self._jobs.get_nowait()
            except queue.Empty:
                return
            if rest is not None:
                rest.cancel()

    @staticmethod
    def _answer(job: WorkerJob, result: Any, error: BaseException | None) -> None:
        try:
            job.done(result, error)
        except Exception:  # the answer's own failure must not stop the worker
            log.exception("background job: its completion callback failed")
