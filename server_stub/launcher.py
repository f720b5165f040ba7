"""Start and stop stub servers: as a subprocess (:class:`StubProcess`) or in a thread (:class:`InProcessStub`).

Ports are checked free by binding them (``find_free_port`` binds port 0 on loopback). A port
can still be taken between the check and the stub's own bind; :meth:`StubProcess.start` then
retries with new ports (only for ports it picked itself). Each ``StubProcess`` owns exactly
one child process, started in its own process group, and stops only that process.
"""

from __future__ import annotations

import ctypes
import logging
import os
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from types import TracebackType
from typing import IO, Any

from server_stub.config import StubConfig

__all__ = ["InProcessStub", "StubProcess", "StubStartError", "die_with_parent_hook", "find_free_port",
           "log_tail", "pick_free_ports", "ports_free", "stop_process"]

log = logging.getLogger(__name__)

#: Text the stub's CLI prints when a port is taken (the launcher retries on it).
PORT_IN_USE_MARKER = "port in use"
_START_RETRIES = 4
_PR_SET_PDEATHSIG = 1  # linux/prctl.h
_POLL_S = 0.05


class StubStartError(RuntimeError):
    """The stub did not come up: it died, or its ports did not accept connections in time."""


def find_free_port(host: str = "127.0.0.1") -> int:
    """A TCP port on ``host`` that was free a moment ago (bind port 0, read it, release it)."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind((host, 0))
        return int(s.getsockname()[1])


def ports_free(host: str, *ports: int) -> bool:
    """True if every port can be bound on ``host`` now (with SO_REUSEADDR, as the stub binds)."""
    for port in ports:
        with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
            s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            try:
                s.bind((host, port))
            except OSError:
                return False
    return True


def _accepts(host: str, port: int) -> bool:
    try:
        with socket.create_connection((host, port), timeout=0.5):
            return True
    except OSError:
        return False


def pick_free_ports(host: str, count: int) -> list[int]:
    """``count`` distinct ports that were free a moment ago."""
    ports: list[int] = []
    while len(ports) < count:
        p = find_free_port(host)
        if p not in ports:
            ports.append(p)
    return ports


def log_tail(path: Path, max_bytes: int = 4000) -> str:
    try:
        data = path.read_bytes()
    except OSError:
        return ""
    return data[-max_bytes:].decode("utf-8", "replace")


def die_with_parent_hook(sig: int = signal.SIGTERM) -> Callable[[], None] | None:
    """On Linux: a pre-exec hook that makes the child receive ``sig`` when the process that
    started it dies (even by SIGKILL), so a killed trainer worker leaves no orphan server."""
    if not sys.platform.startswith("linux"):
        return None
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        prctl = libc.prctl
    except (OSError, AttributeError):
        return None
    parent = os.getpid()

    def hook() -> None:
        prctl(_PR_SET_PDEATHSIG, sig)
        if os.getppid() != parent:  # the parent died before the hook ran
            os.kill(os.getpid(), sig)

    return hook


def stop_process(proc: subprocess.Popen[bytes], sig: int, timeout_s: float, what: str) -> int | None:
    """Send ``sig`` to ``proc`` (this one process only), wait up to ``timeout_s``, then SIGKILL; the exit code."""
    if proc.poll() is None:
        try:
            proc.send_signal(sig)
            proc.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            log.warning("%s pid %d did not stop on %s within %.1f s: SIGKILL", what, proc.pid,
                        signal.Signals(sig).name, timeout_s)
            proc.kill()
            proc.wait()
        except ProcessLookupError:
            pass
    return proc.returncode


class StubProcess:
    """A stub server running as ``python -m server_stub`` in a child process.

    Use :meth:`start` (not the constructor). ``log_path`` receives the child's stdout and
    stderr (a temporary file when None; removed by :meth:`stop`).
    """

    def __init__(self, proc: subprocess.Popen[bytes], host: str, agent_port: int, monitor_port: int,
                 log_path: Path, log_file: IO[bytes], owns_log: bool) -> None:
        self._proc = proc
        self.host = host
        self.agent_port = agent_port
        self.monitor_port = monitor_port
        self.log_path = log_path
        self._log_file = log_file
        self._owns_log = owns_log

    @property
    def pid(self) -> int:
        return self._proc.pid

    @classmethod
    def start(cls, agent_port: int | None = None, monitor_port: int | None = None, host: str = "127.0.0.1",
              extra_args: Sequence[str] = (), log_path: str | os.PathLike[str] | None = None,
              startup_timeout_s: float = 20.0) -> StubProcess:
        """Start a stub and wait until both its ports accept connections.

        Ports left None are picked free; if one got taken before the stub bound it, the start is
        retried with new ports (up to 4 times). Raises :class:`StubStartError` (with the end of
        the stub's log) if the process dies or the ports do not come up within
        ``startup_timeout_s``; given ports that are taken fail at once.
        """
        last_error = "no attempt"
        for attempt in range(_START_RETRIES):
            picked = pick_free_ports(host, 2)
            ap = agent_port if agent_port is not None else picked[0]
            mp = monitor_port if monitor_port is not None else picked[1]
            if ap == mp:
                raise StubStartError(f"agent and monitor port must differ (both {ap})")
            if not ports_free(host, ap, mp):
                last_error = f"port {ap} or {mp} on {host} is in use"
                if agent_port is not None and monitor_port is not None:
                    raise StubStartError(last_error)
                continue
            try:
                return cls._start_once(host, ap, mp, extra_args, log_path, startup_timeout_s)
            except _PortTaken as exc:
                last_error = str(exc)
                if agent_port is not None and monitor_port is not None:
                    raise StubStartError(last_error) from None
                log.info("stub start attempt %d: %s; retrying with new ports", attempt + 1, exc)
        raise StubStartError(f"stub did not start after {_START_RETRIES} attempts: {last_error}")

    @classmethod
    def _start_once(cls, host: str, agent_port: int, monitor_port: int, extra_args: Sequence[str],
                    log_path: str | os.PathLike[str] | None, startup_timeout_s: float) -> StubProcess:
        owns_log = log_path is None
        if log_path is None:
            fd, name = tempfile.mkstemp(prefix="tfswalk-stub-", suffix=".log")
            os.close(fd)
            path = Path(name)
        else:
            path = Path(log_path)
            path.parent.mkdir(parents=True, exist_ok=True)
        log_file = open(path, "wb")  # noqa: SIM115 - owned by the StubProcess, closed in stop()
        cmd = [sys.executable, "-m", "server_stub", "--host", host, "--agent-port", str(agent_port),
               "--monitor-port", str(monitor_port), *extra_args]
        try:
            proc = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=log_file, stderr=subprocess.STDOUT,
                                    start_new_session=True, preexec_fn=die_with_parent_hook())
        except OSError as exc:
            log_file.close()
            raise StubStartError(f"cannot run {cmd[0]}: {exc}") from exc
        stub = cls(proc, host, agent_port, monitor_port, path, log_file, owns_log)
        deadline = time.monotonic() + startup_timeout_s
        up = {agent_port: False, monitor_port: False}
        while True:
            if proc.poll() is not None:
                tail = log_tail(path)
                stub._cleanup()
                if PORT_IN_USE_MARKER in tail:
                    raise _PortTaken(tail.strip().splitlines()[-1] if tail.strip() else "port in use")
                raise StubStartError(f"stub exited with code {proc.returncode} during start-up; log:\n{tail}")
            for port in up:
                if not up[port]:
                    up[port] = _accepts(host, port)
            if all(up.values()):
                log.info("stub pid %d up: agents %s:%d, monitor %s:%d", proc.pid, host, agent_port, host,
                         monitor_port)
                return stub
            if time.monotonic() >= deadline:
                tail = log_tail(path)
                stub.stop()
                raise StubStartError(f"stub ports {agent_port}/{monitor_port} not up after {startup_timeout_s} s;"
                                     f" log:\n{tail}")
            try:
                proc.wait(timeout=_POLL_S)
            except subprocess.TimeoutExpired:
                pass

    def alive(self) -> bool:
        """The child process is still running."""
        return self._proc.poll() is None

    def returncode(self) -> int | None:
        return self._proc.poll()

    def log_tail(self, max_bytes: int = 4000) -> str:
        """The end of the stub's log."""
        self._log_file.flush()
        return log_tail(self.log_path, max_bytes)

    def stop(self, timeout_s: float = 5.0) -> int | None:
        """SIGTERM, wait up to ``timeout_s``, then SIGKILL; only this stub's own process. Returns the exit code."""
        code = stop_process(self._proc, signal.SIGTERM, timeout_s, "stub")
        self._cleanup()
        return code

    def _cleanup(self) -> None:
        if not self._log_file.closed:
            self._log_file.close()
        if self._owns_log:
            try:
                self.log_path.unlink()
            except OSError:
                pass
            self._owns_log = False

    def __enter__(self) -> StubProcess:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.stop()


class _PortTaken(StubStartError):
    """The child reported a port in use (raced with another process)."""


class InProcessStub:
    """A :class:`~server_stub.server.StubServer` running in a background thread (tests, benchmarks).

    Binds in the constructor, so :attr:`agent_port`/:attr:`monitor_port` are known at once; pass
    ports 0 in ``config`` for any free ports. ``world`` may be a fake with the NaoWorld API;
    ``server_kwargs`` go to :class:`StubServer` (e.g. ``vision=``).
    """

    def __init__(self, config: StubConfig, world: object | None = None, **server_kwargs: Any) -> None:
        from server_stub.server import StubServer

        self.server = StubServer(config, world=world, **server_kwargs)  # type: ignore[arg-type]
        self.server.bind()
        self._error: BaseException | None = None
        self._thread = threading.Thread(target=self._run, name="stub-server", daemon=True)
        self._thread.start()

    def _run(self) -> None:
        try:
            self.server.run()
        except BaseException as exc:  # surfaced by stop()
            self._error = exc
            log.exception("in-process stub crashed")

    @property
    def agent_port(self) -> int:
        return self.server.agent_port

    @property
    def monitor_port(self) -> int:
        return self.server.monitor_port

    def alive(self) -> bool:
        return self._thread.is_alive()

    def stop(self, timeout_s: float = 10.0) -> None:
        """Stop the loop and wait for the thread; re-raises an exception the loop died of."""
        self.server.request_stop()
        self._thread.join(timeout_s)
        if self._thread.is_alive():
            raise RuntimeError(f"stub thread did not stop within {timeout_s} s")
        if self._error is not None:
            err, self._error = self._error, None
            raise err

    def __enter__(self) -> InProcessStub:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.stop()
