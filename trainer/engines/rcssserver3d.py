"""Start and stop a locally installed real rcssserver3d (SimSpark) for trials.

The real server is configured by two Ruby scripts of its install, ``share/simspark/spark.rb``
and ``share/rcssserver3d/rcssserver3d.rb``. Installed files are never edited: every server gets
its own run directory (also its ``HOME``, so a ``~/.simspark/spark.rb`` of the user cannot
shadow anything) holding generated copies of both, and is started with
``--init-script-prefix RUN/.simspark --script-path RUN/rcssserver3d_tfswalk.rb``.

What the copies change (pure functions below, tested on their own):

* ``spark.rb``: ``$threadedAgentControl = false`` and ``$serverMultiThreadedMode = false``.
  0.7.3 built on current Debian deadlocks when an agent disconnects with the first and
  segfaults when a monitor connects with the second; neither changes the simulation.
* ``rcssserver3d.rb``: sync mode (``$agentSyncMode = true``, set just before
  ``sparkSetupServer()`` because ``spark.rb`` assigns it itself) and real time off
  (``$enableRealTimeMode = false``), or the real-time settings; with ``rules="trial"`` the
  referee rules that would disturb a lone walking robot are neutralised after the soccer
  setup, as the league's benchmark tools do (no kick-off timer, no beam noise, no half
  time, no not-standing / lying-on-the-ground limits, no charging or self-collision fouls).

Quirks of the real server that this launcher handles:

* A port in use makes rcssserver3d silently listen on another one: both ports are checked
  free before the start, and the start only succeeds once *this* process listens on both
  (read from ``/proc``, without connecting: a connection to the agent port would add a robot).
* It ignores SIGTERM: :meth:`RealServer.stop` sends SIGINT to its own process, then SIGKILL.
* In sync mode it free-runs until the first agent joins (its clock is then already far on,
  and a monitor that connected early has a backlog of old frames); ``trainer.engines.session``
  discards frames older than a trial and resets the game time at PlayOn.

The executable is found from an explicit path, else ``$RCSSSERVER3D``, else ``PATH``.
"""

from __future__ import annotations

import logging
import os
import re
import shutil
import signal
import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType
from typing import IO, Literal

from server_stub.launcher import (
    ServerProcess,
    die_with_parent_hook,
    log_tail,
    start_on_free_ports,
    wait_until_up,
)

__all__ = [
    "Rcssserver3dError",
    "Rcssserver3dInstall",
    "RealServer",
    "find_rcssserver3d",
    "server_script_text",
    "spark_script_text",
]

log = logging.getLogger(__name__)

Mode = Literal["sync", "realtime"]
Rules = Literal["trial", "standard"]

#: Environment variable naming the rcssserver3d executable.
ENV_VAR = "RCSSSERVER3D"
#: Name of the generated server script inside a run directory.
SERVER_SCRIPT_NAME = "rcssserver3d_tfswalk.rb"

#: Soccer variables set after ``naosoccersim.rb`` for lone-robot trials (name, Ruby literal).
TRIAL_RULES: tuple[tuple[str, str], ...] = (
    ("AutomaticKickOff", "false"),
    ("WaitBeforeKickOff", "1.0e9"),
    ("StartAnyFieldPosition", "true"),
    ("BeamNoiseXY", "0.0"),
    ("BeamNoiseAngle", "0.0"),
    ("RuleHalfTime", "1.0e7"),
    ("NotStandingMaxTime", "1.0e6"),
    ("GoalieNotStandingMaxTime", "1.0e6"),
    ("GroundMaxTime", "1.0e6"),
    ("GoalieGroundMaxTime", "1.0e6"),
    ("MaxPlayersInsideOwnArea", "11"),
    ("MaxTouchGroupSize", "22"),
    ("UseCharging", "false"),
    ("FoulOnSelfCollisions", "false"),
    ("PrintSelfCollisions", "false"),
)


class Rcssserver3dError(RuntimeError):
    """No usable rcssserver3d install, or the server did not come up."""


# ----------------------------------------------------------------------------- the scripts (pure)
def _set_global(text: str, name: str, value: str) -> tuple[str, int]:
    return re.subn(rf"^\${name}\s*=.*$", f"${name} = {value}", text, flags=re.MULTILINE)


def spark_script_text(stock: str) -> str:
    """The run's ``spark.rb``: the stock text with the two threading switches off."""
    out = stock
    for name in ("threadedAgentControl", "serverMultiThreadedMode"):
        out, n = _set_global(out, name, "false")
        if n == 0:
            out = f"${name} = false\n" + out
    return out


def server_script_text(stock: str, mode: Mode = "sync", rules: Rules = "trial") -> str:
    """The run's ``rcssserver3d.rb`` from the stock one.

    ``mode="sync"``: ``$agentSyncMode = true`` right before ``sparkSetupServer()`` and
    ``$enableRealTimeMode = false``; ``"realtime"``: false and true (a normal match).
    ``rules="trial"`` appends :data:`TRIAL_RULES`. ``ValueError`` if the stock text lacks the
    ``sparkSetupServer()`` call the sync switch must precede.
    """
    if mode not in ("sync", "realtime"):
        raise ValueError(f"mode must be 'sync' or 'realtime', got {mode!r}")
    if rules not in ("trial", "standard"):
        raise ValueError(f"rules must be 'trial' or 'standard', got {rules!r}")
    sync = "true" if mode == "sync" else "false"
    realtime = "false" if mode == "sync" else "true"
    out = re.sub(r"^\$agentSyncMode\s*=.*\n?", "", stock, flags=re.MULTILINE)
    out, n = _set_global(out, "enableRealTimeMode", realtime)
    if n == 0:
        out = f"$enableRealTimeMode = {realtime}\n" + out
    out, n = re.subn(r"^(\s*)sparkSetupServer\(\)", rf"\1$agentSyncMode = {sync}\n\1sparkSetupServer()", out,
                     count=1, flags=re.MULTILINE)
    if n == 0:
        raise ValueError("the server script has no sparkSetupServer() call: not an rcssserver3d.rb")
    header = f"# generated by tfswalk from the installed rcssserver3d.rb: mode={mode} rules={rules}\n"
    body = header + out
    if rules == "trial":
        body += "\n# tfswalk trial rules: nothing disturbs a lone walking robot\n"
        body += "".join(f"addSoccerVar('{k}', {v})\n" for k, v in TRIAL_RULES)
    return body


# ----------------------------------------------------------------------------- the install
@dataclass(frozen=True, slots=True)
class Rcssserver3dInstall:
    """Where an rcssserver3d install keeps what a run needs (all absolute paths)."""

    executable: Path
    spark_rb: Path
    server_rb: Path
    library_dirs: tuple[Path, ...]

    @classmethod
    def from_executable(cls, executable: str | os.PathLike[str]) -> Rcssserver3dInstall:
        """The install around ``PREFIX/bin/rcssserver3d``; ``Rcssserver3dError`` naming what is missing."""
        exe = Path(executable).resolve()
        if not exe.is_file() or not os.access(exe, os.X_OK):
            raise Rcssserver3dError(f"{exe} is not an executable file")
        prefix = exe.parent.parent
        share = prefix / "share"
        spark = share / "simspark" / "spark.rb.orig"  # a stock copy some builds keep beside an edited one
        if not spark.is_file():
            spark = share / "simspark" / "spark.rb"
        server = share / "rcssserver3d" / "rcssserver3d.rb"
        for path in (spark, server):
            if not path.is_file():
                raise Rcssserver3dError(f"rcssserver3d at {exe}: {path} is missing (expected PREFIX/bin and "
                                        "PREFIX/share of one install)")
        libs = tuple(p for p in (prefix / "lib" / "simspark", prefix / "lib" / "rcssserver3d") if p.is_dir())
        return cls(exe, spark, server, libs)


def find_rcssserver3d(path: str | os.PathLike[str] | None = None) -> Rcssserver3dInstall:
    """The install to use: ``path``, else ``$RCSSSERVER3D``, else ``rcssserver3d`` on ``PATH``."""
    if path is not None:
        return Rcssserver3dInstall.from_executable(path)
    env = os.environ.get(ENV_VAR)
    if env:
        return Rcssserver3dInstall.from_executable(env)
    found = shutil.which("rcssserver3d")
    if found is None:
        raise Rcssserver3dError(
            f"no rcssserver3d found: give its path (--rcssserver3d PATH), set ${ENV_VAR}, or put it on PATH")
    return Rcssserver3dInstall.from_executable(found)


# ----------------------------------------------------------------------------- /proc
def _listening_inodes(port: int) -> set[int]:
    """Socket inodes listening on TCP ``port`` (any address), from /proc/net/tcp{,6}."""
    inodes: set[int] = set()
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        try:
            lines = Path(table).read_text().splitlines()[1:]
        except OSError:
            continue
        for line in lines:
            fields = line.split()
            if len(fields) < 10 or fields[3] != "0A":  # 0A = LISTEN
                continue
            if int(fields[1].rsplit(":", 1)[1], 16) == port:
                inodes.add(int(fields[9]))
    return inodes


def _socket_inodes(pid: int) -> set[int]:
    out: set[int] = set()
    try:
        entries = os.listdir(f"/proc/{pid}/fd")
    except OSError:
        return out
    for fd in entries:
        try:
            target = os.readlink(f"/proc/{pid}/fd/{fd}")
        except OSError:
            continue
        if target.startswith("socket:["):
            out.add(int(target[8:-1]))
    return out


def process_listens_on(pid: int, *ports: int) -> bool:
    """True if process ``pid`` holds a listening socket on every port (Linux /proc)."""
    mine = _socket_inodes(pid)
    return all(_listening_inodes(p) & mine for p in ports)


# ----------------------------------------------------------------------------- the process
class RealServer(ServerProcess):
    """One rcssserver3d process in its own run directory. Use :meth:`start`; stop by :meth:`stop`
    (SIGINT: rcssserver3d ignores SIGTERM)."""

    STOP_SIGNAL = signal.SIGINT
    STOP_TIMEOUT_S = 3.0
    WHAT = "rcssserver3d"

    def __init__(self, proc: subprocess.Popen[bytes], host: str, agent_port: int, monitor_port: int,
                 run_dir: Path, owns_run_dir: bool, log_file: IO[bytes]) -> None:
        super().__init__(proc, host, agent_port, monitor_port, run_dir / "server.log", log_file)
        self.run_dir = run_dir
        self._owns_run_dir = owns_run_dir

    @classmethod
    def start(cls, install: Rcssserver3dInstall | None = None, agent_port: int | None = None,
              monitor_port: int | None = None, mode: Mode = "sync", rules: Rules = "trial",
              run_dir: str | os.PathLike[str] | None = None, startup_timeout_s: float = 30.0) -> RealServer:
        """Start a server and wait until it listens on both ports.

        ``install`` None: :func:`find_rcssserver3d`. Ports left None are picked free (and the
        start retried with new ones if they got taken meanwhile); given ports that are in use
        fail at once (rcssserver3d would silently pick others). ``run_dir`` None: a temporary
        directory, removed by :meth:`stop`. The server binds 127.0.0.1 or every interface as its
        build does (the stock release binds every interface; the league's loopback build only
        127.0.0.1), so the ports are checked free on both.
        """
        inst = install or find_rcssserver3d()
        host = "127.0.0.1"
        return start_on_free_ports(
            host, agent_port, monitor_port,
            lambda ap, mp: cls._start_once(inst, host, ap, mp, mode, rules, run_dir, startup_timeout_s),
            Rcssserver3dError, "rcssserver3d", also_free_on=("0.0.0.0",))

    @classmethod
    def _start_once(cls, inst: Rcssserver3dInstall, host: str, ap: int, mp: int, mode: Mode, rules: Rules,
                    run_dir: str | os.PathLike[str] | None, timeout_s: float) -> RealServer:
        owns = run_dir is None
        # absolute: the server runs in it and reads the paths below from there
        rdir = Path(tempfile.mkdtemp(prefix="tfswalk-rcssserver3d-")) if run_dir is None else Path(run_dir).resolve()
        init_dir = rdir / ".simspark"
        init_dir.mkdir(parents=True, exist_ok=True)
        (init_dir / "spark.rb").write_text(spark_script_text(inst.spark_rb.read_text()))
        script = rdir / SERVER_SCRIPT_NAME
        script.write_text(server_script_text(inst.server_rb.read_text(), mode, rules))
        env = {k: v for k, v in os.environ.items() if k not in ("SPARK_BIND_ANY", "SPARK_FAST_TIME")}
        env["HOME"] = str(rdir)
        libs = [str(p) for p in inst.library_dirs]
        if env.get("LD_LIBRARY_PATH"):
            libs.append(env["LD_LIBRARY_PATH"])
        env["LD_LIBRARY_PATH"] = os.pathsep.join(libs)
        cmd = [str(inst.executable), "--init-script-prefix", str(init_dir), "--script-path", str(script),
               "--agent-port", str(ap), "--server-port", str(mp)]
        log_file = open(rdir / "server.log", "wb")  # noqa: SIM115 - owned by the RealServer, closed in stop()
        try:
            proc = subprocess.Popen(cmd, cwd=rdir, env=env, stdin=subprocess.DEVNULL, stdout=log_file,
                                    stderr=subprocess.STDOUT, start_new_session=True,
                                    preexec_fn=die_with_parent_hook(signal.SIGKILL))
        except OSError as exc:
            log_file.close()
            raise Rcssserver3dError(f"cannot run {inst.executable}: {exc}") from exc
        server = cls(proc, host, ap, mp, rdir, owns, log_file)
        try:
            state = wait_until_up(proc, lambda: process_listens_on(proc.pid, ap, mp), timeout_s)
        except BaseException:  # an interrupt while it starts: stopped here, by its own handle
            server.stop()
            raise
        if state == "up":
            log.info("rcssserver3d pid %d up: agents %s:%d, monitor %s:%d, %s, %s rules", proc.pid, host, ap,
                     host, mp, mode, rules)
            return server
        tail = log_tail(server.log_path)
        server.stop()
        if state == "exited":
            raise Rcssserver3dError(f"rcssserver3d exited with code {proc.returncode} during start-up; "
                                    f"log {server.log_path}:\n{tail}")
        raise Rcssserver3dError(f"rcssserver3d did not listen on {ap}/{mp} within {timeout_s:g} s; log:\n{tail}")

    def ended_within(self, timeout_s: float) -> bool:
        """Whether the process has ended, waiting up to ``timeout_s`` for it (a server whose connections
        just closed may take a moment to be reaped); reaps it."""
        try:
            self._proc.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            return False
        return True

    def death_text(self, lines: int = 5) -> str:
        """How the process ended and the end of its log (a server that died under a trial), e.g.
        ``rcssserver3d pid 12 (agents 3100, monitor 3200) was killed by SIGKILL; its log RUN/server.log ends: ...``."""
        code = self._proc.poll()
        if code is None:
            status = "is still running"
        elif code < 0:
            try:
                status = f"was killed by {signal.Signals(-code).name}"
            except ValueError:
                status = f"was killed by signal {-code}"
        else:
            status = f"exited with status {code}"
        tail = [line for line in self.log_tail().splitlines() if line.strip()][-lines:]
        where = f"rcssserver3d pid {self.pid} (agents {self.agent_port}, monitor {self.monitor_port}) {status}"
        if not tail:
            return f"{where}; its log {self.log_path} is empty"
        return f"{where}; its log {self.log_path} ends:\n" + "\n".join(f"  | {line}" for line in tail)

    def _cleanup(self) -> None:
        if self._owns_run_dir:
            shutil.rmtree(self.run_dir, ignore_errors=True)
            self._owns_run_dir = False


class RealServerGroup:
    """N real servers started together and stopped together (``tfswalk train --real-servers N``)."""

    def __init__(self, count: int, install: Rcssserver3dInstall | None = None, mode: Mode = "sync",
                 rules: Rules = "trial") -> None:
        self.servers: list[RealServer] = []
        inst = install or find_rcssserver3d()
        try:
            for _ in range(count):
                self.servers.append(RealServer.start(inst, mode=mode, rules=rules))
        except BaseException:
            self.stop()
            raise

    @property
    def addresses(self) -> list[str]:
        return [s.address for s in self.servers]

    def stop(self) -> None:
        for s in self.servers:
            s.stop()
        self.servers = []

    def __enter__(self) -> RealServerGroup:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.stop()
