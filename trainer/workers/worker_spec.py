"""What a worker is given: the server to walk on (``ServerAddress``), the worker's settings
(``WorkerSpec``) and one trial to walk (``EvalTask``). Plain values, in their own module so that
the trial sessions and the worker that makes them both import them without importing each other.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from server_stub.config import StubSettings
from trainer.trials.trial_spec import TrialSpec

__all__ = ["DEFAULT_ENGINE", "ENGINES", "EvalTask", "ServerAddress", "WorkerSpec"]

#: how the trainer walks trials on its own stubs: ``inprocess`` (``trainer.engines.inprocess_session``:
#: in the worker's own process) or ``socket`` (a stub process, an agent and a monitor over TCP);
#: the same trials bit for bit
ENGINES = ("inprocess", "socket")
DEFAULT_ENGINE = "inprocess"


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
    """What a worker needs. ``server`` None: walk on an own stub with the settings ``stub``."""

    trial: TrialSpec
    gait_template: dict[str, Any]
    server: ServerAddress | None = None
    stub: StubSettings = StubSettings()
    robot_type: int = 0
    team: str = "tfswalk"
    max_attempts: int = 3
    log_dir: str | None = None
    check_server_settings: bool = True
    #: ``server`` None and this set: the worker starts its own real rcssserver3d from this executable
    #: (``trainer.engines.rcssserver3d.RealServer``) and replaces it when it dies
    rcssserver3d: str | None = None
    #: own stubs only: one of :data:`ENGINES`
    engine: str = DEFAULT_ENGINE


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
