"""The worker side of the Dask back end: one trial session per worker thread, kept by a plugin.

Runs inside Dask worker processes (imports ``distributed``; the parent process of a local
run never imports this module). A :class:`TrialSessions` plugin is registered under a name
unique to one :class:`trainer.workers.cluster.DaskPool`; on every worker (also one that joins or is
restarted later) it holds a :class:`trainer.engines.session.TrialSession` per executor thread,
created on the thread's first task — its own stub started on ports checked free by
``server_stub.launcher``, or the rcssserver3d the spec names — and closed when the plugin is
removed or the worker shuts down. :func:`run_task` is the function the pool submits.
"""

from __future__ import annotations

import logging
import os
import threading
from collections.abc import Callable, Sequence
from typing import Any

from distributed import Worker, WorkerPlugin, get_worker

from trainer.engines.engine import TrialEngine
from trainer.trials.fitness import TrialResult
from trainer.workers.answer import TaskAnswer
from trainer.workers.worker import EvalTask, WorkerSpec, evaluate_task

log = logging.getLogger(__name__)

#: A spec for every session, or a picklable callable called on the worker for each new session.
SpecSource = WorkerSpec | Callable[[], WorkerSpec]


class TrialSessions(WorkerPlugin):
    """Per-thread trial sessions of one Dask worker (one stub each when the spec names no server)."""

    def __init__(self, name: str, spec: SpecSource) -> None:
        self.name = name
        self._spec = spec
        self._sessions: dict[int, TrialEngine] = {}
        self._lock: threading.Lock | None = None
        self.closed = False

    def __getstate__(self) -> dict[str, Any]:
        return {"name": self.name, "_spec": self._spec, "_sessions": {}, "_lock": None, "closed": False}

    def setup(self, worker: Worker) -> None:
        self._lock = threading.Lock()
        self._sessions = {}
        self.closed = False

    def teardown(self, worker: Worker) -> None:
        lock = self._lock or threading.Lock()
        with lock:
            self.closed = True
            sessions, self._sessions = list(self._sessions.values()), {}
        for session in sessions:
            try:
                session.close()
            except Exception as exc:  # a session that cannot close must not stop the others closing
                log.warning("closing a trial session failed: %s", exc)

    def session_for_this_thread(self) -> TrialEngine:
        """The calling thread's session; the first call on a thread creates it (no server started yet)."""
        from trainer.engines.session import TrialSession  # imported here: MuJoCo loads only where trials run

        if self._lock is None:
            self._lock = threading.Lock()
        key = threading.get_ident()
        with self._lock:
            if self.closed:
                raise RuntimeError(f"the tfswalk plugin {self.name!r} was removed from this worker")
            session = self._sessions.get(key)
            if session is None:
                spec = self._spec if isinstance(self._spec, WorkerSpec) else self._spec()
                if not isinstance(spec, WorkerSpec):
                    raise TypeError(f"spec_for_worker returned {type(spec).__name__}, not a WorkerSpec")
                session = TrialSession(spec)
                self._sessions[key] = session
        return session

    def stub_pids(self) -> list[int]:
        """Process ids of the stubs this worker's sessions own now (for diagnostics and tests)."""
        pids = []
        for session in list(self._sessions.values()):
            stub = getattr(session, "_stub", None)
            if stub is not None:
                pids.append(int(stub.pid))
        return pids


def _plugin(name: str, worker: Worker | None = None) -> TrialSessions:
    plugin = (worker or get_worker()).plugins.get(name)
    if not isinstance(plugin, TrialSessions):
        raise RuntimeError(f"worker has no tfswalk plugin {name!r} (was the pool closed?)")
    return plugin


class _GuardedSession:
    """A session that refuses trials once its plugin is removed, and closes what a trial opened meanwhile."""

    def __init__(self, plugin: TrialSessions, session: TrialEngine) -> None:
        self._plugin = plugin
        self._session = session
        self.spec: WorkerSpec = session.spec

    def evaluate(self, genes: Sequence[float], jitter: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> TrialResult:
        if self._plugin.closed:
            raise RuntimeError("the pool was closed")
        try:
            return self._session.evaluate(genes, jitter)
        finally:
            if self._plugin.closed:  # removed mid-trial: the retry may have started a new stub
                self._session.close()

    def restart(self) -> None:
        self._session.restart()

    def recover(self, exc: BaseException) -> str:
        return str(self._session.recover(exc))

    def use_physics(self, variant: str) -> None:
        self._session.use_physics(variant)

    def close(self) -> None:
        """Nothing: the plugin keeps its sessions (one per worker thread) and closes them when it is removed."""


def run_task(plugin_name: str, task: EvalTask) -> TaskAnswer:
    """Evaluate one task on this worker thread's session; the answer the local pool's workers give."""
    plugin = _plugin(plugin_name)
    session = _GuardedSession(plugin, plugin.session_for_this_thread())
    return evaluate_task(session, task, session.spec.max_attempts)


def stub_pids(plugin_name: str, dask_worker: Worker | None = None) -> list[int]:
    """``client.run`` target (it passes ``dask_worker``): the stub pids of this worker's sessions."""
    return _plugin(plugin_name, dask_worker).stub_pids()


def worker_pid() -> int:
    """``client.run`` target: the worker process id."""
    return os.getpid()
