"""The cluster back end: the trainer's evaluations on a Dask distributed cluster.

:class:`DaskPool` has the interface of :class:`trainer.workers.pool.WorkerPool` (context manager,
``start``/``close``, ``size``, ``evaluate(tasks)`` yielding ``(task, result_dict)`` in
completion order, ``stats``), so ``trainer.runs.training`` treats both alike; the result dicts
are made by the same function (``TrialResult.as_dict()`` + ``wall_time_s``, ``attempts``,
``worker_pid``). Without an address it starts a ``LocalCluster`` on 127.0.0.1 (one
single-threaded worker process per evaluation slot, no dashboard); with one it connects to
a running scheduler. Each worker thread owns one trial session (its own stub, or the
server a spec names) through the :class:`trainer.workers.cluster_worker.TrialSessions` plugin,
which is removed again on ``close()`` so the stubs stop with the run.

At most ``size`` tasks are in flight (one per worker thread) so a new worker picks up work
at once and tasks do not queue behind one worker. A worker that dies mid-task has its task
re-run by the scheduler; a future that ends in an error (``KilledWorker`` after repeated
worker deaths, an exception on the worker) is resubmitted, and after ``max_resubmits``
resubmissions answered with an error result like the local workers' so the run never
stalls. A task running longer than ``task_timeout_s`` gets its worker restarted.

Dask is an optional extra (``pip install 'tfswalk[cluster]'``); :func:`make_pool` picks
the back end and imports Dask only for ``'dask'``.
"""

from __future__ import annotations

import logging
import time
import uuid
from collections import deque
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any

from trainer.workers.answer import TaskAnswer
from trainer.workers.pool import DEFAULT_TASK_TIMEOUT_S, WorkerPool
from trainer.workers.worker import EvalTask, WorkerSpec

log = logging.getLogger(__name__)

#: The back ends ``make_pool`` knows.
BACKENDS = ("local", "dask")
#: What a user without Dask must run.
INSTALL_HINT = "pip install 'tfswalk[cluster]'"
#: Resubmissions of one task after its future failed, before it is answered with an error result.
DEFAULT_MAX_RESUBMITS = 3
#: Longest wait for one completion before the in-flight tasks are checked for timeouts, s.
_POLL_S = 1.0
#: The scheduler's HTTP server (health and metrics routes; it has one even without a dashboard)
#: on a free loopback port, not on 8787.
LOCAL_SCHEDULER_KWARGS: dict[str, Any] = {"dashboard": False, "dashboard_address": "127.0.0.1:0"}
#: How often the number of worker threads of a remote cluster is read again, s.
_SIZE_REFRESH_S = 2.0


class ClusterError(RuntimeError):
    """The cluster back end cannot run: Dask is missing, or the scheduler cannot be reached."""


def import_distributed() -> Any:
    """The ``distributed`` module, or :class:`ClusterError` saying how to install it."""
    try:
        import distributed
    except ImportError as exc:
        raise ClusterError(f"the dask back end needs Dask distributed ({exc}); install it with: "
                           f"{INSTALL_HINT}") from None
    return distributed


@dataclass
class DaskPoolStats:
    """Counters a report wants. ``per_worker`` counts results by worker process id."""

    evaluations: int = 0
    resubmitted: int = 0
    timeouts: int = 0
    failed: int = 0
    per_worker: dict[int, int] = field(default_factory=dict)

    @property
    def requeued(self) -> int:
        """The local pool's name for ``resubmitted``."""
        return self.resubmitted

    @property
    def worker_restarts(self) -> int:
        """Restarts this pool asked for (worker deaths are handled by the scheduler and nannies)."""
        return self.timeouts


@dataclass
class _Flight:
    task: EvalTask
    resubmits: int
    submitted_at: float


class DaskPool:
    """Evaluate tasks on a Dask cluster: a new ``LocalCluster`` (``address`` None) or a running one.

    ``spec_for_worker``: the :class:`WorkerSpec` of every worker session, or a picklable
    callable returning one, called on the worker for each new session (e.g. to pick the
    machine's own rcssserver3d). ``n_workers``: worker processes of the local cluster
    (default 1; ignored with an address, where ``size`` is the cluster's thread count).
    """

    def __init__(self, address: str | None, n_workers: int | None,
                 spec_for_worker: WorkerSpec | Callable[[], WorkerSpec],
                 task_timeout_s: float = DEFAULT_TASK_TIMEOUT_S, max_resubmits: int = DEFAULT_MAX_RESUBMITS,
                 connect_timeout_s: float = 30.0) -> None:
        if n_workers is not None and n_workers < 1:
            raise ValueError(f"a Dask pool needs at least one worker, not {n_workers}")
        if task_timeout_s <= 0:
            raise ValueError(f"task_timeout_s must be positive, not {task_timeout_s}")
        self._address = address
        self._n_workers = n_workers or 1
        self._spec = spec_for_worker
        self._task_timeout_s = task_timeout_s
        self._max_resubmits = max_resubmits
        self._connect_timeout_s = connect_timeout_s
        self._plugin_name = f"tfswalk-sessions-{uuid.uuid4().hex[:12]}"
        self._cluster: Any = None
        self._client: Any = None
        self._size = self._n_workers if address is None else 0
        self._size_read_at = -float("inf")
        self.stats = DaskPoolStats()

    # -- lifecycle -------------------------------------------------------------------
    def __enter__(self) -> DaskPool:
        self.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    @property
    def client(self) -> Any:
        """The ``distributed.Client`` (after ``start()``)."""
        if self._client is None:
            raise RuntimeError("the Dask pool is not started")
        return self._client

    @property
    def plugin_name(self) -> str:
        """Name of this pool's worker plugin (argument of ``trainer.workers.cluster_worker`` functions)."""
        return self._plugin_name

    def start(self) -> None:
        if self._client is not None:
            return
        distributed = import_distributed()
        from trainer.workers.cluster_worker import TrialSessions

        try:
            if self._address is None:
                self._cluster = distributed.LocalCluster(
                    n_workers=self._n_workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                    scheduler_port=0, dashboard_address=None, worker_dashboard_address=None,
                    scheduler_kwargs=LOCAL_SCHEDULER_KWARGS, silence_logs=logging.WARNING)
                self._client = distributed.Client(self._cluster, timeout=self._connect_timeout_s)
            else:
                self._client = distributed.Client(self._address, timeout=self._connect_timeout_s)
        except (OSError, TimeoutError) as exc:
            self.close()
            where = self._address or "a new local cluster"
            raise ClusterError(f"cannot reach the Dask scheduler at {where}: {exc}") from exc
        self._client.register_plugin(TrialSessions(self._plugin_name, self._spec), name=self._plugin_name)
        log.info("Dask pool on %s with %d worker thread(s)", self._client.scheduler.address, self.size)

    def close(self) -> None:
        """Remove the plugin (its sessions stop their stubs), then close the client and an own cluster."""
        client, self._client = self._client, None
        cluster, self._cluster = self._cluster, None
        if client is not None:
            try:
                client.unregister_worker_plugin(self._plugin_name)
            except Exception as exc:  # a cluster that went away cannot be cleaned up any more
                log.warning("could not remove the worker plugin %s: %s", self._plugin_name, exc)
            client.close()
        if cluster is not None:
            cluster.close()

    @property
    def size(self) -> int:
        """Evaluation slots: the local cluster's workers, or a remote cluster's worker threads now."""
        if self._client is None or self._cluster is not None:
            return self._size
        now = time.monotonic()
        if now - self._size_read_at >= _SIZE_REFRESH_S:
            self._size = int(sum(self._client.nthreads().values()))
            self._size_read_at = now
        return self._size

    # -- evaluation ------------------------------------------------------------------
    def evaluate(
        self, tasks: Iterable[EvalTask], on_result: Callable[[EvalTask, TaskAnswer], None] | None = None
    ) -> Iterator[tuple[EvalTask, TaskAnswer]]:
        """Run every task once to a result; yields in completion order."""
        distributed = import_distributed()
        from trainer.workers.cluster_worker import run_task

        client = self.client
        queue: deque[tuple[EvalTask, int]] = deque((t, 0) for t in tasks)
        running: dict[Any, _Flight] = {}
        warned_empty = False
        try:
            while queue or running:
                slots = self.size
                if slots == 0 and not warned_empty:
                    log.warning("the Dask cluster has no workers; waiting for one to join")
                    warned_empty = True
                while queue and len(running) < max(1, slots):
                    task, resubmits = queue.popleft()
                    fut = client.submit(run_task, self._plugin_name, task, pure=False)
                    running[fut] = _Flight(task, resubmits, time.monotonic())
                try:
                    done, _ = distributed.wait(list(running), timeout=_POLL_S, return_when="FIRST_COMPLETED")
                except TimeoutError:
                    done = set()
                for fut in done:
                    flight = running.pop(fut)
                    payload = self._payload(fut, flight, queue)
                    fut.release()  # else a worker lost later makes the scheduler re-run a fetched trial
                    if payload is None:
                        continue
                    self.stats.evaluations += 1
                    pid = payload.worker_pid
                    if pid is not None:
                        self.stats.per_worker[pid] = self.stats.per_worker.get(pid, 0) + 1
                    if on_result is not None:
                        on_result(flight.task, payload)
                    yield flight.task, payload
                self._restart_hung(running)
        finally:
            if running:
                client.cancel(list(running))

    def _payload(self, fut: Any, flight: _Flight, queue: deque[tuple[EvalTask, int]]) -> TaskAnswer | None:
        """The answer of a finished future; None when the task went back on the queue."""
        if fut.status == "finished":
            try:
                answer = fut.result()
                if isinstance(answer, TaskAnswer):
                    return answer
                error = f"a worker answered {type(answer).__name__}, not a TaskAnswer"
            except Exception as exc:  # the result was lost between completion and fetch (worker died)
                error = f"{type(exc).__name__}: {exc}"
        else:
            exc = fut.exception() if fut.status == "error" else None
            error = f"{type(exc).__name__}: {exc}" if exc is not None else f"future {fut.status}"
        if flight.resubmits < self._max_resubmits:
            log.warning("task %s failed on the cluster (%s); resubmitting it", flight.task.task_id, error)
            self.stats.resubmitted += 1
            queue.appendleft((flight.task, flight.resubmits + 1))
            return None
        log.error("task %s failed %d times on the cluster; giving up: %s", flight.task.task_id,
                  flight.resubmits + 1, error)
        self.stats.failed += 1
        return TaskAnswer.failed(f"cluster: {error}", flight.resubmits + 1)

    def _restart_hung(self, running: dict[Any, _Flight]) -> None:
        """Restart the worker of every task older than the timeout (the scheduler then re-runs the task)."""
        now = time.monotonic()
        hung = {fut.key: fl for fut, fl in running.items() if now - fl.submitted_at > self._task_timeout_s}
        if not hung:
            return
        workers = [addr for addr, keys in self.client.processing().items() if any(k in hung for k in keys)]
        for fl in hung.values():
            fl.submitted_at = now  # give the re-run its own full timeout
        if not workers:
            return
        ids = sorted(f.task.task_id for f in hung.values())
        log.warning("task(s) %s ran over %.0f s; restarting worker(s) %s", ids, self._task_timeout_s, workers)
        self.stats.timeouts += len(workers)
        try:
            self.client.restart_workers(workers, raise_for_error=False)
        except Exception as exc:  # a worker without a nanny cannot be restarted; its task keeps running
            log.warning("could not restart %s: %s", workers, exc)


def make_pool(backend: str, specs: Sequence[WorkerSpec], cluster_address: str | None = None,
              task_timeout_s: float = DEFAULT_TASK_TIMEOUT_S) -> WorkerPool | DaskPool:
    """The pool of ``backend``: ``'local'`` -> :class:`WorkerPool` (no Dask import), ``'dask'`` -> :class:`DaskPool`.

    For ``'dask'`` every worker session uses ``specs[0]`` (they differ only in a given
    server, which the dask back end does not take); without ``cluster_address`` a local
    cluster of ``len(specs)`` workers is started.
    """
    if backend not in BACKENDS:
        raise ValueError(f"unknown back end {backend!r}; choose one of {', '.join(BACKENDS)}")
    specs = list(specs)
    if not specs:
        raise ValueError("a pool needs at least one worker spec")
    if backend == "local":
        if cluster_address is not None:
            raise ValueError("a cluster address needs the 'dask' back end")
        return WorkerPool(specs, task_timeout_s=task_timeout_s)
    if any(s.server is not None for s in specs):
        raise ValueError("the dask back end starts a stub per worker; given servers (--server) need the local "
                         "back end")
    return DaskPool(cluster_address, len(specs), specs[0], task_timeout_s=task_timeout_s)
