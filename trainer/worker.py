"""One evaluation worker: owns one server (a stub it starts, or a given rcssserver3d) and
one agent, and evaluates gaits sent to it by the pool.

Runs in its own process (``worker_main``). A trial whose server dies or stops sending
frames makes the worker restart its server (when it owns one) or reconnect, and re-run
the trial; after ``max_attempts`` failures the task is answered with an error result so the
run never stalls.
"""

from __future__ import annotations

import logging
import os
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
    if spec.engine == "inprocess" and spec.server is None:
        from trainer.inprocess_session import InProcessSession

        return InProcessSession(spec)
    from trainer.session import TrialSession

    return TrialSession(spec)


def worker_main(conn: Connection, spec: WorkerSpec) -> None:
    """Process entry point: serve tasks from ``conn`` until it sends ``None`` or closes."""
    logging.basicConfig(level=os.environ.get("TFSWALK_WORKER_LOG", "WARNING"))
    session = make_session(spec)
    try:
        while True:
            try:
                task = conn.recv()
            except (EOFError, OSError):
                break
            if task is None:
                break
            result = _evaluate_with_retries(session, task, spec.max_attempts)
            try:
                conn.send(("result", result))
            except (OSError, ValueError):
                break
    finally:
        session.close()


def _evaluate_with_retries(session: Any, task: EvalTask, max_attempts: int) -> dict[str, Any]:
    errors: list[str] = []
    try:
        session.use_physics(str(task.extra.get("physics", "")))
    except ValueError as exc:
        return {"error": f"physics variant: {exc}", "fitness": float("nan"), "attempts": 0, "worker_pid": os.getpid()}
    for attempt in range(1, max_attempts + 1):
        t0 = time.perf_counter()
        try:
            result = session.evaluate(task.genes, task.jitter)
        except Exception as exc:  # a dead or hung server: restart it and re-run the trial
            errors.append(f"attempt {attempt}: {type(exc).__name__}: {exc}")
            log.warning("trial %s failed (%s); restarting the server", task.task_id, exc)
            session.restart()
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
