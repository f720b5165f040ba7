"""One evaluation worker: owns one server (a stub it starts, or a given rcssserver3d) and
one agent, and evaluates gaits sent to it by the pool.

Runs in its own process (``worker_main``). A trial whose server dies or stops sending
frames makes the worker restart its server (when it owns one: a stub, or a real rcssserver3d
that is reaped and replaced by a new one on checked-free ports in a new run directory) or
reconnect, and re-run the trial; after ``max_attempts`` failures the task is answered with an
error result so the run never stalls. A given server that does not take one reconnect is given
up: the worker answers ``("lost", reason)`` and ends (the pool re-queues the task elsewhere).

Workers ignore SIGINT (a Ctrl-C reaches the whole process group: the main process alone handles
it and stops the workers) and end cleanly on SIGTERM (their servers stopped by their own handles).
"""

from __future__ import annotations

import logging
import os
import signal
import time
from multiprocessing.connection import Connection
from typing import TYPE_CHECKING, Any

from trainer.workers.answer import TaskAnswer
from trainer.workers.worker_spec import EvalTask, ServerAddress, WorkerSpec

if TYPE_CHECKING:
    from trainer.engines.engine import TrialEngine

__all__ = ["LOG_FORMAT", "EvalTask", "ServerAddress", "WorkerSpec", "evaluate_task", "make_session", "worker_main"]

log = logging.getLogger(__name__)


def make_session(spec: WorkerSpec) -> TrialEngine:
    """The trial session of a worker: :class:`trainer.engines.inprocess_session.InProcessSession` for own stubs
    with ``engine`` ``inprocess``, else a :class:`trainer.engines.session.TrialSession` (imported here: the
    parent process needs no MuJoCo)."""
    if spec.engine == "inprocess" and spec.server is None and spec.rcssserver3d is None:
        from trainer.engines.inprocess_session import InProcessSession

        return InProcessSession(spec)
    from trainer.engines.session import TrialSession

    return TrialSession(spec)


#: The one log format of every tfswalk command and its workers (stderr).
LOG_FORMAT = "%(levelname)s %(name)s: %(message)s"


def _ignore_sigint(signum: int, frame: object) -> None:
    """SIGINT in a worker: nothing (the main process stops the workers). A Python handler, not
    SIG_IGN, so that the servers a worker starts get the default SIGINT back (their stop)."""


def _end_on_sigterm(signum: int, frame: object) -> None:
    raise SystemExit(128 + signum)  # unwinds through worker_main's finally: the session closes its server


def worker_main(conn: Connection, spec: WorkerSpec) -> None:
    """Process entry point: serve tasks from ``conn`` until it sends ``None`` or closes.

    Answers each task with ``("result", TaskAnswer)``, or ``("lost", reason)`` when its given server is
    gone (:class:`trainer.engines.session.ServerLost`) and then ends."""
    signal.signal(signal.SIGINT, _ignore_sigint)
    signal.signal(signal.SIGTERM, _end_on_sigterm)
    logging.basicConfig(level=os.environ.get("TFSWALK_WORKER_LOG", "WARNING"), format=LOG_FORMAT)
    from trainer.engines.session import ServerLost

    session = make_session(spec)
    try:
        while True:
            try:
                task = conn.recv()
            except (EOFError, OSError):
                break
            if task is None:
                break
            try:
                message: tuple[str, Any] = ("result", evaluate_task(session, task, spec.max_attempts))
            except ServerLost as exc:
                message = ("lost", str(exc))
            try:
                conn.send(message)
            except (OSError, ValueError):
                break
            if message[0] == "lost":
                break
    finally:
        session.close()


def evaluate_task(session: TrialEngine, task: EvalTask, max_attempts: int) -> TaskAnswer:
    """One task to its answer (an error after ``max_attempts`` failed trials). A failed trial is
    logged once at WARNING with its cause and what ``session.recover`` did about it (a given server
    that is gone raises ``trainer.engines.session.ServerLost`` from there)."""
    errors: list[str] = []
    try:
        session.use_physics(str(task.extra.get("physics", "")))
    except ValueError as exc:
        return TaskAnswer.failed(f"physics variant: {exc}", 0, os.getpid())
    for attempt in range(1, max_attempts + 1):
        t0 = time.perf_counter()
        try:
            result = session.evaluate(task.genes, task.jitter)
        except Exception as exc:  # a dead or hung server: restart it (or reconnect) and re-run the trial
            errors.append(f"attempt {attempt}: {type(exc).__name__}: {exc}")
            what = session.recover(exc)
            log.warning("trial %s failed: %s", task.task_id, what)
            continue
        return TaskAnswer(result, attempt, os.getpid()).with_wall_time(time.perf_counter() - t0)
    return TaskAnswer.failed("; ".join(errors), max_attempts, os.getpid())

