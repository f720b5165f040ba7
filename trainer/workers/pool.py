"""A pool of worker processes, each owning one server and one agent.

The parent hands one task at a time to each worker over its own pipe, so it always knows
which evaluation a worker holds. A worker that dies (its process sentinel fires) or stops
answering has its task re-queued and is replaced; no evaluation is lost and the run never
stalls. Servers are owned by the workers: a stub the worker started on ports it checked
free (through ``server_stub.launcher``), a real rcssserver3d it started
(``trainer.engines.rcssserver3d``), or a real rcssserver3d given by address. A worker whose given server
is gone (``("lost", reason)``) is retired: its task goes to the others, the loss is logged once
at WARNING, and :class:`NoServerLeft` ends the evaluation when no worker is left.

Workers are spawned with SIGINT ignored (a Ctrl-C in the terminal reaches the whole process
group; the main process alone turns it into ``KeyboardInterrupt``); leaving the pool's ``with``
on an exception stops them at once (SIGTERM: each closes its server), not after their trials.
"""

from __future__ import annotations

import logging
import multiprocessing as mp
import signal
import threading
import time
from collections import deque
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field
from multiprocessing.connection import Connection, wait
from typing import Any

from trainer.workers.answer import TaskAnswer
from trainer.workers.worker import EvalTask, WorkerSpec, worker_main

log = logging.getLogger(__name__)

#: The longest a single trial may take in wall time before its worker counts as hung, s.
DEFAULT_TASK_TIMEOUT_S = 300.0


@dataclass
class _Worker:
    index: int
    spec: WorkerSpec
    process: mp.process.BaseProcess
    conn: Connection
    task: EvalTask | None = None
    started_at: float = 0.0
    restarts: int = 0
    ready: bool = False


@dataclass
class PoolStats:
    """Counters a report wants."""

    evaluations: int = 0
    worker_restarts: int = 0
    requeued: int = 0
    per_worker: dict[int, int] = field(default_factory=dict)


def _pending(conn: Any) -> list[tuple[str, Any]]:
    """The messages a (dead) worker left in its pipe, without waiting."""
    out = []
    try:
        while conn.poll():
            out.append(conn.recv())
    except (EOFError, OSError):
        pass
    return out


class NoServerLeft(RuntimeError):
    """Every worker's given server is gone: the run cannot go on."""


class WorkerPool:
    """Evaluate tasks on ``len(specs)`` worker processes.

    Use as a context manager; ``evaluate(tasks)`` yields ``(task, result_dict)`` in
    completion order. Each worker process is stopped by its own handle on ``close()``.
    """

    def __init__(self, specs: Iterable[WorkerSpec], task_timeout_s: float = DEFAULT_TASK_TIMEOUT_S) -> None:
        self._ctx = mp.get_context("spawn")
        self._specs = list(specs)
        if not self._specs:
            raise ValueError("a worker pool needs at least one worker")
        self._task_timeout_s = task_timeout_s
        self._workers: list[_Worker] = []
        #: why each retired worker's server was given up
        self.lost: list[str] = []
        self.stats = PoolStats()

    # -- lifecycle -------------------------------------------------------------------
    def __enter__(self) -> WorkerPool:
        self.start()
        return self

    def __exit__(self, exc_type: type[BaseException] | None, *exc: object) -> None:
        self.close(at_once=exc_type is not None)

    def start(self) -> None:
        for i, spec in enumerate(self._specs):
            self._workers.append(self._spawn(i, spec))

    def _spawn(self, index: int, spec: WorkerSpec, restarts: int = 0) -> _Worker:
        parent, child = self._ctx.Pipe(duplex=True)
        proc = self._ctx.Process(target=worker_main, args=(child, spec), name=f"tfswalk-worker-{index}", daemon=True)
        main_thread = threading.current_thread() is threading.main_thread()
        previous = signal.signal(signal.SIGINT, signal.SIG_IGN) if main_thread else None
        try:
            proc.start()  # the spawned interpreter inherits SIG_IGN: no KeyboardInterrupt while it boots
        finally:
            if previous is not None:
                signal.signal(signal.SIGINT, previous)
        child.close()
        return _Worker(index=index, spec=spec, process=proc, conn=parent, restarts=restarts)

    def close(self, at_once: bool = False) -> None:
        """Stop every worker: ask each to finish (up to 10 s), else SIGTERM, then SIGKILL.
        ``at_once`` (an interrupt): SIGTERM straight away, without waiting for the trials in progress."""
        for w in self._workers:
            try:
                w.conn.send(None)
            except (OSError, ValueError):
                pass
            if at_once and w.process.is_alive():
                w.process.terminate()
        deadline = time.monotonic() + 10.0
        for w in self._workers:
            w.process.join(timeout=max(0.0, deadline - time.monotonic()))
            if w.process.is_alive():
                w.process.terminate()
                w.process.join(timeout=5.0)
            if w.process.is_alive():
                w.process.kill()
                w.process.join(timeout=5.0)
            w.conn.close()
        self._workers.clear()

    def kill_worker(self, index: int) -> None:
        """Kill one worker process (for tests of the recovery path)."""
        self._workers[index].process.kill()

    @property
    def size(self) -> int:
        return len(self._specs)

    # -- evaluation ------------------------------------------------------------------
    def evaluate(
        self, tasks: Iterable[EvalTask], on_result: Callable[[EvalTask, TaskAnswer], None] | None = None
    ) -> Iterator[tuple[EvalTask, TaskAnswer]]:
        """Run every task once to a result; yields in completion order."""
        queue: deque[EvalTask] = deque(tasks)
        outstanding = len(queue)
        while outstanding:
            for w in self._workers:
                if w.task is None and queue:
                    w.task = queue.popleft()
                    w.started_at = time.monotonic()
                    try:
                        w.conn.send(w.task)
                    except (OSError, ValueError):
                        pass  # a dead pipe shows up as a dead process below
            by_handle: dict[Any, _Worker] = {}
            for w in self._workers:
                by_handle[w.conn] = w
                by_handle[w.process.sentinel] = w
            ready = wait(list(by_handle), timeout=1.0)
            for handle in ready:
                w = by_handle[handle]
                if w not in self._workers:
                    continue  # retired by an earlier handle of this round
                if handle is w.conn:
                    try:
                        msg = w.conn.recv()
                    except (EOFError, OSError):
                        continue  # the sentinel reports the death
                    done = self._handle(w, msg, queue)
                    if done is not None:
                        outstanding -= 1
                        if on_result is not None:
                            on_result(*done)
                        yield done
            for w in list(self._workers):
                dead = not w.process.is_alive()
                if dead:  # what it said before it ended comes first: a result, or that its server is lost
                    for msg in _pending(w.conn):
                        done = self._handle(w, msg, queue)
                        if done is not None:
                            outstanding -= 1
                            if on_result is not None:
                                on_result(*done)
                            yield done
                    if w not in self._workers:
                        continue  # retired: its server is lost, not its process
                hung = w.task is not None and time.monotonic() - w.started_at > self._task_timeout_s
                if dead or hung:
                    self._replace(w, queue, reason="hung" if hung else f"exit code {w.process.exitcode}")

    def _handle(self, w: _Worker, msg: tuple[str, Any], queue: deque[EvalTask]
                ) -> tuple[EvalTask, TaskAnswer] | None:
        """One message of worker ``w``: a finished task (returned), its server lost (retired), a log line."""
        kind, payload = msg
        if kind == "result" and w.task is not None:
            task, w.task = w.task, None
            self.stats.evaluations += 1
            self.stats.per_worker[w.index] = self.stats.per_worker.get(w.index, 0) + 1
            return task, payload
        if kind == "lost":
            self._retire(w, queue, str(payload))
        elif kind == "log":
            log.info("worker %d: %s", w.index, payload)
        return None

    def _retire(self, w: _Worker, queue: deque[EvalTask], reason: str) -> None:
        """Give up a worker whose given server is gone; its task goes back to the queue."""
        if w.task is not None:
            queue.appendleft(w.task)
            self.stats.requeued += 1
            w.task = None
        w.process.join(timeout=5.0)
        if w.process.is_alive():
            w.process.kill()
            w.process.join(timeout=5.0)
        w.conn.close()
        self._workers.remove(w)
        self.lost.append(reason)
        if not self._workers:
            raise NoServerLeft("no server left:\n" + "".join(f"  {reason}\n" for reason in self.lost))
        left = len(self._workers)
        log.warning("%s; going on with the other %d server%s", reason, left, "s" if left != 1 else "")

    def _replace(self, w: _Worker, queue: deque[EvalTask], reason: str) -> None:
        log.warning("worker %d lost (%s); restarting it and re-queueing its task", w.index, reason)
        if w.process.is_alive():
            w.process.kill()
        w.process.join(timeout=5.0)
        w.conn.close()
        if w.task is not None:
            queue.appendleft(w.task)
            self.stats.requeued += 1
        self.stats.worker_restarts += 1
        self._workers[self._workers.index(w)] = self._spawn(w.index, w.spec, w.restarts + 1)
