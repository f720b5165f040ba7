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
from dataclasses import dataclass, field
from multiprocessing.connection import Connection
from typing import Any

from trainer.trial_spec import TrialSpec

log = logging.getLogger(__name__)


@dataclass(frozen=True, slots=True)
class ServerAddress:
    """A running rcssserver3d-compatible server: ``host:agent_port:monitor_port``."""

    host: str
    agent_port: int
    monitor_port: int

    @classmethod
    def parse(cls, text: str) -> ServerAddress:
        """``'127.0.0.1:3100:3200'`` -> ServerAddress; ``ValueError`` with the expected form otherwise.

        The last two ``:``-separated fields are the ports. An IPv6 host goes in brackets
        (``[::1]:3100:3200``) or bare (``::1:3100:3200``, the form ``str()`` gives); any other host
        holding a ``:`` (``127.0.0.1:3100:3200:1``) is refused.
        """
        import ipaddress

        def is_ipv6(host: str) -> bool:
            try:
                ipaddress.IPv6Address(host)
            except ValueError:
                return False
            return True

        form = "HOST:AGENT_PORT:MONITOR_PORT, e.g. 127.0.0.1:3100:3200 or [::1]:3100:3200"
        parts = text.strip().rsplit(":", 2)
        if len(parts) != 3:
            raise ValueError(f"server address {text!r} is not {form}")
        host, a, m = parts
        if host.startswith("[") or host.endswith("]"):
            if not (host.startswith("[") and host.endswith("]")):
                raise ValueError(f"server address {text!r}: unbalanced brackets around the host ({form})")
            host = host[1:-1]
            if not is_ipv6(host):
                raise ValueError(f"server address {text!r}: [{host}] is not an IPv6 address ({form})")
        elif ":" in host and not is_ipv6(host):
            raise ValueError(f"server address {text!r} has {text.count(':') + 1} ':'-separated fields, "
                             f"not 3: {form}")
        try:
            agent_port, monitor_port = int(a), int(m)
        except ValueError:
            raise ValueError(f"server address {text!r}: ports must be integers ({form})") from None
        if not host or not (0 < agent_port < 65536 and 0 < monitor_port < 65536):
            raise ValueError(f"server address {text!r}: need a host and ports in 1..65535 ({form})")
        return cls(host, agent_port, monitor_port)

    def __str__(self) -> str:
        return f"{self.host}:{self.agent_port}:{self.monitor_port}"


@dataclass(frozen=True, slots=True)
class WorkerSpec:
    """What a worker needs. ``server`` None: start an own stub (``stub_args`` passed on)."""

    trial: TrialSpec
    gait_template: dict[str, Any]
    server: ServerAddress | None = None
    stub_args: tuple[str, ...] = ()
    robot_type: int = 0
    team: str = "tfswalk"
    max_attempts: int = 3
    log_dir: str | None = None
    check_server_settings: bool = True
    #: ``server`` None and this set: the worker starts its own real rcssserver3d from this executable
    #: (``trainer.rcssserver3d.RealServer``) and replaces it when it dies
    rcssserver3d: str | None = None
    #: own stubs only: ``socket`` (a stub process, an agent and a monitor over TCP) or ``inprocess``
    #: (``trainer.inprocess_session``: the same trials, bit for bit, in the worker's own process)
    engine: str = "socket"


@dataclass(frozen=True, slots=True)
class EvalTask:
    """One trial of one individual. ``jitter`` = (dx_m, dy_m, dheading_deg) of the start. ``extra``:
    ``physics`` = the stub physics variant to walk it under (``"K=V;K=V"``; absent = the calibrated model)."""

    task_id: int
    generation: int
    individual: int
    repeat: int
    genes: tuple[float, ...]
    jitter: tuple[float, float, float] = (0.0, 0.0, 0.0)
    extra: dict[str, Any] = field(default_factory=dict)


def make_session(spec: WorkerSpec) -> Any:
    """The trial session of a worker: :class:`trainer.inprocess_session.InProcessSession` for own stubs
    with ``engine`` ``inprocess``, else a :class:`trainer.session.TrialSession` (imported here: the
    parent process needs no MuJoCo)."""
    if spec.engine == "inprocess" and spec.server is None and spec.rcssserver3d is None:
        from trainer.inprocess_session import InProcessSession

        return InProcessSession(spec)
    from trainer.session import TrialSession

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

    Answers each task with ``("result", dict)``, or ``("lost", reason)`` when its given server is
    gone (:class:`trainer.session.ServerLost`) and then ends."""
    signal.signal(signal.SIGINT, _ignore_sigint)
    signal.signal(signal.SIGTERM, _end_on_sigterm)
    logging.basicConfig(level=os.environ.get("TFSWALK_WORKER_LOG", "WARNING"), format=LOG_FORMAT)
    from trainer.session import ServerLost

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
                message: tuple[str, Any] = ("result", _evaluate_with_retries(session, task, spec.max_attempts))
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


def _evaluate_with_retries(session: Any, task: EvalTask, max_attempts: int) -> dict[str, Any]:
    """One task to a result dict (``error`` after ``max_attempts`` failed trials). A failed trial is
    logged once at WARNING with its cause and what ``session.recover`` did about it (a given server
    that is gone raises ``trainer.session.ServerLost`` from there)."""
    errors: list[str] = []
    try:
        session.use_physics(str(task.extra.get("physics", "")))
    except ValueError as exc:
        return {"error": f"physics variant: {exc}", "fitness": float("nan"), "attempts": 0, "worker_pid": os.getpid()}
    for attempt in range(1, max_attempts + 1):
        t0 = time.perf_counter()
        try:
            result = session.evaluate(task.genes, task.jitter)
        except Exception as exc:  # a dead or hung server: restart it (or reconnect) and re-run the trial
            errors.append(f"attempt {attempt}: {type(exc).__name__}: {exc}")
            what = session.recover(exc)
            log.warning("trial %s failed: %s", task.task_id, what)
            continue
        out = result.as_dict()
        out["wall_time_s"] = time.perf_counter() - t0
        out["attempts"] = attempt
        out["worker_pid"] = os.getpid()
        return out
    return {"error": "; ".join(errors), "fitness": float("nan"), "attempts": max_attempts, "worker_pid": os.getpid()}


def evaluate_task(session: Any, task: EvalTask, max_attempts: int) -> dict[str, Any]:
    """One task on ``session`` as a worker walks it (retries, restarts, the error result); the payload."""
    return _evaluate_with_retries(session, task, max_attempts)
