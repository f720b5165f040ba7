"""Sync-mode handshake probes: the orders and timings of ``scene``, ``init`` and ``(syn)`` that
agents use, run against any server (stub or real rcssserver3d) with the very same bytes.

A *pattern* is one or more scripted clients (:class:`ClientScript`); each script is a list of
steps (:class:`Step`) run in order on its own thread:

* ``send TEXT`` — one frame;
* ``recv`` — block until a perception arrives, then take every frame already queued
  (``drain``, as agents that read the socket in one receive do) or exactly one;
* ``syn_until_recv`` — send ``(syn)`` every ``interval_s`` until a perception arrives
  (tfswalk's own agent: rcssserver3d 0.7.3 otherwise waits up to a second per cycle);
* ``send_recv N`` — N times: send ``(syn)`` (optionally only when no perception is already
  waiting), then ``recv``;
* ``lockstep N`` — N times: ``recv``, then reply with one frame (``(syn)`` by default; optionally
  only when no further perception is already waiting).

What a run records per client (:class:`ClientLog`): every receive with its wall time and the
``(time (now T))`` of each frame in it, and whether the script finished within its deadline.
:func:`summarise` reduces a log to the figures a server must reproduce (perceptions per receive
through the handshake, whether a reply was answered by exactly one perception, the server-time
step between lockstep perceptions, the wall time to the first perception). Recorded summaries of
the real server live in ``tests/fixtures/handshake/`` (``python bench/handshake_patterns.py
--record``); the tests replay every pattern against the stub and compare.
"""

from __future__ import annotations

import hashlib
import re
import select
import socket
import threading
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from typing import Any, Literal

from agent.protocol.framing import FramedConnection
from agent.protocol.timing import CYCLE_S, cycles_between

__all__ = [
    "PATTERNS",
    "ClientLog",
    "pattern_digest",
    "ClientScript",
    "PatternResult",
    "Receive",
    "Step",
    "run_pattern",
    "summarise",
]

SCENE = "(scene rsg/agent/nao/nao_hetero.rsg 0)"
_TIME_RE = re.compile(rb"\(time \(now ([-0-9.]+)\)\)")

StepKind = Literal["send", "recv", "send_recv", "syn_until_recv", "lockstep", "sleep"]


@dataclass(frozen=True)
class Step:
    """One step of a client script (see the module docstring)."""

    kind: StepKind
    text: str = ""
    #: recv / lockstep: take every queued frame (True) or exactly one (False)
    drain: bool = True
    #: syn_until_recv: seconds between two ``(syn)``; sleep: seconds
    interval_s: float = 0.005
    #: lockstep: number of perceptions answered
    count: int = 0
    #: lockstep: the reply sent after each receive; send_recv: the frame sent before each receive
    reply: str = "(syn)"
    #: lockstep: send no reply when another perception is already waiting (FC Portugal's agent
    #: drops its reply then and reads on)
    reply_only_if_idle: bool = False


@dataclass(frozen=True)
class ClientScript:
    """One client of a pattern: when it connects (s after the pattern starts) and its steps."""

    name: str
    steps: tuple[Step, ...]
    start_delay_s: float = 0.0
    #: start only once this other client has received this many perceptions (late joins)
    after_client: str | None = None
    after_perceptions: int = 0


@dataclass
class Receive:
    """One receive: wall time (s since the pattern started), the step it belongs to and the
    server times (s) of the frames it took."""

    wall_s: float
    step: int
    times_s: list[float]
    #: a frame of it carried ``(unum N)`` in its GS (the init took effect)
    team_reported: bool = False


@dataclass
class ClientLog:
    name: str
    receives: list[Receive] = field(default_factory=list)
    #: wall time (s) each step started
    step_starts_s: list[float] = field(default_factory=list)
    completed: bool = False
    error: str | None = None

    def perceptions(self) -> int:
        return sum(len(r.times_s) for r in self.receives)


@dataclass
class PatternResult:
    pattern: str
    clients: list[ClientLog]

    @property
    def completed(self) -> bool:
        return all(c.completed for c in self.clients)


def _lockstep(n: int, drain: bool = True, reply: str = "(syn)", only_if_idle: bool = False) -> Step:
    return Step("lockstep", count=n, drain=drain, reply=reply, reply_only_if_idle=only_if_idle)


_INIT = "(init (unum {unum})(teamname Probe))"


def _fcp(unum: int) -> tuple[Step, ...]:
    """FC Portugal's order: scene, block; init, block; three times (syn) then receive; then each
    receive answered by one frame ending in (syn), unless another perception already waits."""
    return (Step("send", SCENE), Step("recv"), Step("send", _INIT.format(unum=unum)), Step("recv"),
            Step("send_recv", count=3), Step("send_recv", count=30, reply_only_if_idle=True))


#: The handshake patterns, by name. Each client's last step is its play phase (one reply, one
#: perception), so a pattern "completes" only if the server keeps answering after the handshake.
PATTERNS: dict[str, tuple[ClientScript, ...]] = {
    # tfswalk's agent: (syn) every 5 ms until the first perception, init in a later frame
    "syn_first": (ClientScript("a", (Step("send", SCENE), Step("syn_until_recv"),
                                     Step("send", _INIT.format(unum=1) + "(syn)"), _lockstep(30))),),
    # FCPCodebase: blocks for a perception after scene and after init, reads all queued frames
    "block_drain": (ClientScript("a", _fcp(1)),),
    # the same order, reading one frame per receive (agents that take exactly one message per loop)
    "block_one": (ClientScript("a", (Step("send", SCENE), Step("recv", drain=False),
                                     Step("send", _INIT.format(unum=1)), Step("recv", drain=False),
                                     Step("send_recv", count=3, drain=False),
                                     Step("send_recv", count=30, drain=False))),),
    # an agent that never sends (syn): two perceptions come (1 s apart), then the server waits
    # for it for ever (this pattern does not complete on the real server either)
    "never_syn": (ClientScript("a", (Step("send", SCENE), Step("recv", drain=False),
                                     Step("send", _INIT.format(unum=1)), _lockstep(3, drain=False,
                                                                                reply="(say hello)"))),),
    # UT Austin Villa's base code: scene with (syn), block; its first reply carries init, every
    # reply ends in (syn), one frame per receive
    "ut_base": (ClientScript("a", (Step("send", SCENE + "(syn)"), Step("recv", drain=False),
                                   Step("send", _INIT.format(unum=1) + "(syn)"),
                                   _lockstep(30, drain=False))),),
    # scene and init at once, then block (agents that do not wait between the two)
    "scene_init": (ClientScript("a", (Step("send", SCENE), Step("send", _INIT.format(unum=1)),
                                      Step("recv"), _lockstep(30))),),
    # three FCP-style agents connecting at the same moment
    "join_together": tuple(ClientScript(f"a{u}", _fcp(u)) for u in (1, 2, 3)),
    # an agent in lockstep, then a second (FCP-style) joining while it plays, then a third (ours)
    "join_late": (
        ClientScript("a1", (Step("send", SCENE), Step("syn_until_recv"),
                            Step("send", _INIT.format(unum=1) + "(syn)"), _lockstep(120))),
        ClientScript("a2", _fcp(2), after_client="a1", after_perceptions=20),
        ClientScript("a3", (Step("send", SCENE), Step("syn_until_recv"),
                            Step("send", _INIT.format(unum=3) + "(syn)"), _lockstep(30)),
                     after_client="a1", after_perceptions=60),
    ),
}


def pattern_digest(name: str) -> str:
    """A short digest of the pattern's definition: a recording is valid only for the same one."""
    return hashlib.sha256(repr(PATTERNS[name]).encode()).hexdigest()[:16]


def _pending(conn: FramedConnection) -> bool:
    """A frame (or part of one) is waiting to be read."""
    return conn.queued_frames() > 0 or bool(select.select([conn.socket], [], [], 0.0)[0])


def _times(frames: Sequence[bytes]) -> list[float]:
    out = []
    for frame in frames:
        m = _TIME_RE.search(frame)
        out.append(float(m.group(1)) if m else float("nan"))
    return out


class _Client:
    def __init__(self, script: ClientScript, host: str, port: int, t0: float, deadline_s: float,
                 progress: dict[str, int], cond: threading.Condition) -> None:
        self.script = script
        self.host, self.port = host, port
        self.t0 = t0
        self.deadline = t0 + deadline_s
        self.log = ClientLog(script.name)
        self.progress = progress
        self.cond = cond

    def _now(self) -> float:
        return time.monotonic() - self.t0

    def _left(self) -> float:
        left = self.deadline - time.monotonic()
        if left <= 0:
            raise TimeoutError("pattern deadline passed")
        return left

    def _recv(self, conn: FramedConnection, step: int, drain: bool) -> None:
        frames = [conn.recv_frame(timeout_s=self._left())]
        if drain:
            frames += conn.recv_available()
        self.log.receives.append(Receive(self._now(), step, _times(frames), any(b"(unum" in f for f in frames)))
        with self.cond:
            self.progress[self.script.name] = self.log.perceptions()
            self.cond.notify_all()

    def _wait_start(self) -> None:
        s = self.script
        if s.start_delay_s > 0:
            time.sleep(s.start_delay_s)  # a scripted join time, not a wait for a condition
        if s.after_client is not None:
            with self.cond:
                ok = self.cond.wait_for(lambda: self.progress.get(s.after_client, 0) >= s.after_perceptions,
                                        timeout=self._left())
            if not ok:
                raise TimeoutError(f"{s.after_client} did not reach {s.after_perceptions} perceptions")

    def run(self) -> None:
        try:
            self._wait_start()
            sock = socket.create_connection((self.host, self.port), timeout=self._left())
            with FramedConnection(sock) as conn:
                for i, step in enumerate(self.script.steps):
                    self.log.step_starts_s.append(self._now())
                    if step.kind == "send":
                        conn.send(step.text)
                    elif step.kind == "sleep":
                        time.sleep(step.interval_s)  # a scripted pause of the client under test
                    elif step.kind == "recv":
                        self._recv(conn, i, step.drain)
                    elif step.kind == "syn_until_recv":
                        while True:
                            conn.send("(syn)")
                            try:
                                frame = conn.recv_frame(timeout_s=min(step.interval_s, self._left()))
                            except TimeoutError:
                                continue
                            self.log.receives.append(Receive(self._now(), i, _times([frame]), b"(unum" in frame))
                            break
                    elif step.kind == "send_recv":
                        for _ in range(step.count):
                            if not (step.reply_only_if_idle and _pending(conn)):
                                conn.send(step.reply)
                            self._recv(conn, i, step.drain)
                    elif step.kind == "lockstep":
                        for _ in range(step.count):
                            self._recv(conn, i, step.drain)
                            if step.reply_only_if_idle and _pending(conn):
                                continue
                            conn.send(step.reply)
            self.log.completed = True
        except (OSError, TimeoutError, ValueError) as exc:
            self.log.error = f"{type(exc).__name__}: {exc}"
        finally:
            with self.cond:
                self.progress[self.script.name] = 10**9  # finished: never blocks a late joiner
                self.cond.notify_all()


def run_pattern(name: str, host: str, agent_port: int, deadline_s: float = 20.0) -> PatternResult:
    """Run the pattern ``name`` against the agent port; every client stops by ``deadline_s``."""
    scripts = PATTERNS[name]
    t0 = time.monotonic()
    progress: dict[str, int] = {}
    cond = threading.Condition()
    clients = [_Client(s, host, agent_port, t0, deadline_s, progress, cond) for s in scripts]
    threads = [threading.Thread(target=c.run, name=f"handshake-{c.script.name}", daemon=True) for c in clients]
    for t in threads:
        t.start()
    for t in threads:
        t.join(deadline_s + 5.0)
    return PatternResult(name, [c.log for c in clients])


def summarise(result: PatternResult) -> dict[str, Any]:
    """The figures a server must reproduce, per client.

    ``handshake``: for each receive before the play phase (the script's last step), the number of
    frames it took; ``lockstep_frames``: frames per receive of the play phase (1 when every reply is answered by one
    perception; the first lockstep receives may take what queued up before); ``lockstep_cycles``:
    the distinct numbers of server cycles between successive lockstep perceptions ([1]: one cycle
    per reply);
    ``team_reported``: some perception named the agent's unum and side (its init took effect);
    ``first_perception_wall_s``: wall time from the start to the first perception.
    """
    out: dict[str, Any] = {"pattern": result.pattern, "completed": result.completed, "clients": {}}
    for log, script in zip(result.clients, PATTERNS[result.pattern], strict=True):
        lock_steps = {len(script.steps) - 1}  # the last step is the play phase
        hand = [len(r.times_s) for r in log.receives if r.step not in lock_steps]
        lock = [r for r in log.receives if r.step in lock_steps]
        times = [t for r in lock for t in r.times_s]
        steps = sorted({cycles_between(a, b) for a, b in zip(times, times[1:], strict=False)})
        first = log.receives[0].wall_s - (log.step_starts_s[0] if log.step_starts_s else 0.0) if log.receives else None
        out["clients"][log.name] = {
            "completed": log.completed,
            "error": log.error,
            "handshake": hand,
            "lockstep_frames": [len(r.times_s) for r in lock],
            "lockstep_cycles": steps,
            "team_reported": any(r.team_reported for r in log.receives),
            "first_perception_wall_s": None if first is None else round(first, 3),
        }
    return out


def result_json(result: PatternResult) -> dict[str, Any]:
    """The whole log (every receive) as JSON-ready data."""
    return {"pattern": result.pattern, "clients": [asdict(c) for c in result.clients],
            "cycle_s": CYCLE_S}
