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
from typing import IO, Any, Self, TypeVar

from server_stub.config import StubConfig

__all__ = ["InProcessStub", "PortTaken", "ServerProcess", "StubProcess", "StubStartError", "die_with_parent_hook",
           "find_free_port", "log_tail", "pick_free_ports", "ports_free", "start_on_free_ports", "stop_process",
           "wait_until_up"]

log = logging.getLogger(__name__)

_S = TypeVar("_S")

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


class PortTaken(RuntimeError):
    """A server reported that a port it was given is in use (it raced with another process)."""


def start_on_free_ports(host: str, agent_port: int | None, monitor_port: int | None,
                        start_once: Callable[[int, int], _S], error: type[Exception], what: str,
                        also_free_on: Sequence[str] = (), attempts: int = _START_RETRIES) -> _S:
    """``start_once(agent_port, monitor_port)`` on ports checked free on ``host`` (and on each host of
    ``also_free_on``); ports left None are picked free, and picked again when the server reports
    :class:`PortTaken`. Given ports that are in use fail at once. Raises ``error`` with the cause."""
    last = "no attempt"
    both_given = agent_port is not None and monitor_port is not None
    for attempt in range(attempts):
        picked = pick_free_ports(host, 2)
        ap = agent_port if agent_port is not None else picked[0]
        mp = monitor_port if monitor_port is not None else picked[1]
        if ap == mp:
            raise error(f"agent and monitor port must differ (both {ap})")
        if not all(ports_free(h, ap, mp) for h in (host, *also_free_on)):
            last = f"port {ap} or {mp} on {host} is in use"
            if both_given:
                raise error(last)
            continue
        try:
            return start_once(ap, mp)
        except PortTaken as exc:
            last = str(exc)
            if both_given:
                raise error(last) from None
            log.info("%s start attempt %d: %s; retrying with new ports", what, attempt + 1, exc)
    raise error(f"{what} did not start after {attempts} attempts: {last}")


def wait_until_up(proc: subprocess.Popen[bytes], up: Callable[[], bool], timeout_s: float) -> str:
    """Poll until ``up()`` (``"up"``), the process ends (``"exited"``) or ``timeout_s`` pass (``"timeout"``)."""
    deadline = time.monotonic() + timeout_s
    while True:
        if proc.poll() is not None:
            return "exited"
        if up():
            return "up"
        if time.monotonic() >= deadline:
            return "timeout"
        try:
            proc.wait(timeout=_POLL_S)
        except subprocess.TimeoutExpired:
            pass


class ServerProcess:
    """A server (the stub, or a real rcssserver3d) in a child process of its own, in its own process
    group, with its two ports and its log file; stopped by its own handle (:meth:`stop`: ``STOP_SIGNAL``,
    then SIGKILL after the timeout; this one process only). Subclasses start it and say how it stops."""

    #: the signal that asks this kind of server to end
    STOP_SIGNAL: int = signal.SIGTERM
    #: how long :meth:`stop` waits for it before SIGKILL, s
    STOP_TIMEOUT_S: float = 5.0
    #: what it is called in log messages
    WHAT: str = "server"

    def __init__(self, proc: subprocess.Popen[bytes], host: str, agent_port: int, monitor_port: int,
                 log_path: Path, log_file: IO[bytes]) -> None:
        self._proc = proc
        self.host = host
        self.agent_port = agent_port
        self.monitor_port = monitor_port
        self.log_path = log_path
        self._log_file = log_file

    @property
    def pid(self) -> int:
        return self._proc.pid

    @property
    def address(self) -> str:
        """``host:agent_port:monitor_port``, as ``--server`` takes it."""
        return f"{self.host}:{self.agent_port}:{self.monitor_port}"

    def alive(self) -> bool:
        """Whether the process runs (a dead one is reaped here: no zombie stays behind)."""
        return self._proc.poll() is None

    def returncode(self) -> int | None:
        return self._proc.poll()

    def log_tail(self, max_bytes: int = 4000) -> str:
        """The end of the server's log."""
        if not self._log_file.closed:
            self._log_file.flush()
        return log_tail(self.log_path, max_bytes)

    def stop(self, timeout_s: float | None = None) -> int | None:
        """Ask the process to end, SIGKILL it after ``timeout_s`` (default ``STOP_TIMEOUT_S``); the exit code."""
        code = stop_process(self._proc, self.STOP_SIGNAL, self.STOP_TIMEOUT_S if timeout_s is None else timeout_s,
                            self.WHAT)
        if not self._log_file.closed:
            self._log_file.close()
        self._cleanup()
        return code

    def _cleanup(self) -> None:
        """What a stopped server leaves to remove (a temporary log or run folder); nothing here."""

    def __enter__(self) -> Self:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.stop()


class StubProcess(ServerProcess):
    """A stub server running as ``python -m server_stub`` in a child process.

    Use :meth:`start` (not the constructor). ``log_path`` receives the child's stdout and
    stderr (a temporary file when None; removed by :meth:`stop`).
    """

    WHAT = "stub"  # stopped by SIGTERM, SIGKILL after 5 s (ServerProcess's defaults)

    def __init__(self, proc: subprocess.Popen[bytes], host: str, agent_port: int, monitor_port: int,
                 log_path: Path, log_file: IO[bytes], owns_log: bool) -> None:
        super().__init__(proc, host, agent_port, monitor_port, log_path, log_file)
        self._owns_log = owns_log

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
        return start_on_free_ports(
            host, agent_port, monitor_port,
            lambda ap, mp: cls._start_once(host, ap, mp, extra_args, log_path, startup_timeout_s),
            StubStartError, "stub")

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
        up = {agent_port: False, monitor_port: False}

        def both_accept() -> bool:
            for port in up:
                up[port] = up[port] or _accepts(host, port)
            return all(up.values())

        state = wait_until_up(proc, both_accept, startup_timeout_s)
        if state == "up":
            log.info("stub pid %d up: agents %s:%d, monitor %s:%d", proc.pid, host, agent_port, host, monitor_port)
            return stub
        tail = log_tail(path)
        stub.stop()
        if state == "exited":
            if PORT_IN_USE_MARKER in tail:
                raise PortTaken(tail.strip().splitlines()[-1] if tail.strip() else "port in use")
            raise StubStartError(f"stub exited with code {proc.returncode} during start-up; log:\n{tail}")
        raise StubStartError(f"stub ports {agent_port}/{monitor_port} not up after {startup_timeout_s} s; log:\n{tail}")

    def _cleanup(self) -> None:
        if self._owns_log:
            try:
                self.log_path.unlink()
            except OSError:
                pass
            self._owns_log = False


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
