"""The agent loop: handshake, then per perception parse -> world model -> behaviour -> one frame.

Handshake (docs/server-facts.md §2.1, §15): connect; send ``(scene ...)`` (+ ``(syn)`` in sync mode);
while waiting for the first perception in sync mode resend ``(syn)`` every ~5 ms (cuts
0.7.3's ~2 s join stall to ~15 ms); answer the first perception with ``(init ...)`` (never in
the scene's frame); send the configured beam in the frame after init.

Every cycle all effector commands go out in ONE frame, ending with ``(syn)`` in sync mode.
In sync mode, if several perceptions are already queued (an extra ``(syn)`` let the server
run ahead), the stale ones are dropped and the newest is acted on. A frame that fails to
parse is logged and counted; in sync mode it is still answered with ``(syn)`` so the server
does not stall. :class:`AgentSession` exposes the cycle for callers with their own loop
(the trainer); :func:`run_agent` is the plain loop. Signals are the caller's business: pass
a ``stop_event``.
"""

from __future__ import annotations

import logging
import statistics
import threading
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field

from agent.behaviours.base import Action, Behaviour
from agent.connection import connect_framed
from agent.protocol.effectors import SYN, beam_command, hinge_commands, init_command, say_command, scene_command
from agent.protocol.errors import ProtocolError
from agent.protocol.framing import DEFAULT_MAX_FRAME_BYTES, ConnectionClosed, FramedConnection
from agent.protocol.perceptors import parse_perception
from agent.protocol.play_modes import BEAM_PLAY_MODES
from agent.world_model import WorldModel

__all__ = [
    "AgentConfig",
    "AgentRunResult",
    "AgentSession",
    "ThinkStats",
    "run_agent",
]

_log = logging.getLogger(__name__)

EXIT_SERVER_CLOSED = "server closed connection"
EXIT_STOPPED = "stopped"
EXIT_MAX_CYCLES = "max cycles reached"
EXIT_TIMEOUT = "timeout waiting for perception"


@dataclass(slots=True)
class AgentConfig:
    """Settings of one agent. ``beam`` = (x_m, y_m, rot_deg) in the team frame, sent after init.

    ``unum`` 0 lets the server choose. ``log_every_cycles`` 0 = no periodic log line.
    ``perception_timeout_s``: give up (exit reason 'timeout waiting for perception') when no
    perception arrived for that long (None = wait forever).
    """

    host: str = "127.0.0.1"
    port: int = 3100
    team: str = "tfswalk"
    unum: int = 0
    robot_type: int = 0
    sync: bool = True
    beam: tuple[float, float, float] | None = None
    connect_timeout_s: float = 10.0
    max_frame_bytes: int = DEFAULT_MAX_FRAME_BYTES
    log_every_cycles: int = 0
    first_perception_timeout_s: float = 10.0
    perception_timeout_s: float | None = 60.0
    syn_resend_interval_s: float = 0.005
    #: Without sync: warn when no perception came for this long after a reply (a server in sync mode
    #: waits for the ``(syn)`` this agent never sends); None = never.
    no_sync_stall_warn_s: float | None = 1.0


@dataclass(slots=True)
class ThinkStats:
    """Think time per cycle (parse + world update + behaviour + encode), microseconds."""

    samples: int = 0
    median_us: float = 0.0
    p99_us: float = 0.0
    max_us: float = 0.0


@dataclass(slots=True)
class AgentRunResult:
    """How a run ended. ``clean`` is False only for errors (not for a server disconnect)."""

    cycles: int
    exit_reason: str
    clean: bool
    think: ThinkStats
    parse_errors: int = 0
    stale_dropped: int = 0
    last_sim_time_s: float | None = None
    detail: str = ""
    extra: dict[str, object] = field(default_factory=dict)


class AgentSession:
    """One agent connection driven cycle by cycle: ``connect()``, then ``step()`` repeatedly, ``close()``."""

    _MAX_SAMPLES = 100_000

    def __init__(self, config: AgentConfig, behaviour: Behaviour) -> None:
        self.config = config
        self.behaviour = behaviour
        self.world = WorldModel(config.robot_type)
        #: behaviours that never look at See (``uses_vision = False``) get it parsed only on demand
        self._parse_vision = bool(getattr(behaviour, "uses_vision", True))
        self.conn: FramedConnection | None = None
        self.parse_errors = 0
        self.stale_dropped = 0
        self.frames_sent = 0
        self._pending_beam: tuple[float, float, float] | None = config.beam
        self._beam_warned = False
        self._think_ns: deque[int] = deque(maxlen=self._MAX_SAMPLES)
        self._think_max_ns = 0
        self._last_perception_at = time.monotonic()
        self._joined_logged = False

    # -- connection --------------------------------------------------------------------------

    def fileno(self) -> int:
        if self.conn is None:
            raise RuntimeError("session is not connected")
        return self.conn.fileno()

    def connect(self) -> None:
        """Connect and do the handshake up to and including ``init`` (see the module docstring).

        Raises ConnectionError (cannot connect), TimeoutError (no first perception),
        ConnectionClosed (server hung up during the handshake).
        """
        cfg = self.config
        init = init_command(cfg.unum, cfg.team)  # validate before touching the network
        conn = connect_framed(cfg.host, cfg.port, cfg.connect_timeout_s, max_frame_bytes=cfg.max_frame_bytes)
        self.conn = conn
        try:
            self._send(scene_command(cfg.robot_type) + (SYN if cfg.sync else ""))
            _log.info("connected to %s:%d (%s); waiting for the first perception", cfg.host, cfg.port,
                      "sync mode" if cfg.sync else "no sync")
            frame = self._wait_first_perception()
            self._handle(frame, first=True)
            self._send(init + (SYN if cfg.sync else ""))
        except BaseException:
            self.close()
            raise

    def _wait_first_perception(self) -> bytes:
        cfg = self.config
        assert self.conn is not None
        deadline = time.monotonic() + cfg.first_perception_timeout_s
        while True:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                hint = "" if cfg.sync else (" (a server in sync mode waits for (syn) from every agent: "
                                            "run the agent with --sync)")
                raise TimeoutError(
                    f"no perception from {cfg.host}:{cfg.port} within {cfg.first_perception_timeout_s:g} s "
                    f"after the scene command{hint}"
                )
            wait = min(remaining, cfg.syn_resend_interval_s) if cfg.sync else remaining
            try:
                frame = self.conn.recv_frame(timeout_s=wait)
            except TimeoutError:
                if cfg.sync:
                    self._send(SYN)
                continue
            newer = self.conn.recv_available()
            if newer:
                self._absorb_stale([frame, *newer[:-1]])
                frame = newer[-1]
            return frame

    def _send(self, payload: str) -> None:
        assert self.conn is not None
        self.conn.send(payload)
        self.frames_sent += 1

    def close(self) -> None:
        if self.conn is not None:
            self.conn.close()

    # -- the cycle ---------------------------------------------------------------------------

    def step(self, timeout_s: float | None = None, before_reply: Callable[[], None] | None = None) -> bool:
        """Receive one perception (waiting at most ``timeout_s``), update, act, send one frame.

        ``before_reply`` runs after the reply is computed and before it is sent: a trainer in
        the same thread sends its monitor-port commands there, so that in sync mode they are
        in the server's socket before the ``(syn)`` that releases the next cycle (the server
        then reads them at a deterministic cycle). Returns False if no perception came in
        time (nothing sent). Raises ConnectionClosed when the server closed the connection.
        """
        if self.conn is None:
            raise RuntimeError("call connect() first")
        try:
            frame = self.conn.recv_frame(timeout_s=timeout_s)
        except TimeoutError:
            return False
        if self.config.sync:
            try:
                newer = self.conn.recv_available()
            except ConnectionClosed:
                newer = []
            if newer:
                self._absorb_stale([frame, *newer[:-1]])
                frame = newer[-1]
        payload = self._handle(frame, first=False)
        if before_reply is not None:
            before_reply()
        if payload:
            self._send(payload)
        return True

    def _absorb_stale(self, frames: list[bytes]) -> None:
        """Perceptions that a newer one overtook: not acted on, but still taken into the world
        model (the one GS that carries unum and team may be among them)."""
        for stale in frames:
            self.stale_dropped += 1
            try:
                self.world.update(parse_perception(stale, vision=self._parse_vision))
            except ProtocolError as exc:
                self.parse_errors += 1
                _log.warning("skipping a stale frame that does not parse: %s", exc)

    def _handle(self, frame: bytes, *, first: bool) -> str:
        """Parse + update + act + encode; returns the reply frame text ('' = nothing to send)."""
        t0 = time.perf_counter_ns()
        self._last_perception_at = time.monotonic()
        sync = self.config.sync
        try:
            perception = parse_perception(frame, vision=self._parse_vision)
        except ProtocolError as exc:
            self.parse_errors += 1
            _log.warning("skipping a frame that does not parse (%d so far): %s", self.parse_errors, exc)
            return SYN if sync and not first else ""
        world = self.world
        world.update(perception)
        if not self._joined_logged and world.unum is not None:
            self._joined_logged = True
            _log.info("joined as unum %d on the %s side (team %s), play mode %s", world.unum,
                      world.team_side or "?", self.config.team, world.play_mode)
        if first:
            return ""
        action = self.behaviour.act(world)
        payload = self._encode(action)
        dt = time.perf_counter_ns() - t0
        self._think_ns.append(dt)
        if dt > self._think_max_ns:
            self._think_max_ns = dt
        n = self.config.log_every_cycles
        if n and world.cycle % n == 0:
            stats = self.think_stats()
            _log.info(
                "cycle %d sim %.2f s pm %s think median %.0f us p99 %.0f us", world.cycle,
                world.sim_time_s or 0.0, world.play_mode, stats.median_us, stats.p99_us,
            )
        return payload

    def _encode(self, action: Action) -> str:
        parts: list[str] = []
        beam = self._pending_beam
        if beam is not None:
            self._pending_beam = None
            parts.append(self._beam(beam))
        if action.joint_speeds_rad_s:
            parts.append(hinge_commands(self.config.robot_type, action.joint_speeds_rad_s))
        if action.beam is not None:
            parts.append(self._beam(action.beam))
        if action.say is not None:
            parts.append(say_command(action.say))
        if self.config.sync:
            parts.append(SYN)
        return "".join(parts)

    def _beam(self, beam: tuple[float, float, float]) -> str:
        mode = self.world.play_mode
        if mode not in BEAM_PLAY_MODES and not self._beam_warned:
            self._beam_warned = True
            _log.warning("beam sent in play mode %s: the server ignores beams outside %s (logged once)",
                         mode, ", ".join(sorted(BEAM_PLAY_MODES)))
        return beam_command(*beam)

    # -- stats -------------------------------------------------------------------------------

    def seconds_since_perception(self) -> float:
        return time.monotonic() - self._last_perception_at

    def think_stats(self) -> ThinkStats:
        samples = self._think_ns
        if not samples:
            return ThinkStats()
        ordered = sorted(samples)
        p99 = ordered[min(len(ordered) - 1, int(0.99 * len(ordered)))]
        return ThinkStats(len(ordered), statistics.median(ordered) / 1000.0, p99 / 1000.0, self._think_max_ns / 1000.0)


def run_agent(
    config: AgentConfig,
    behaviour: Behaviour,
    *,
    stop_event: threading.Event | None = None,
    max_cycles: int | None = None,
    on_cycle: Callable[[WorldModel], None] | None = None,
    poll_s: float = 0.2,
) -> AgentRunResult:
    """Connect, handshake, and run cycles until the server closes, ``stop_event`` is set, or ``max_cycles``.

    ``max_cycles`` counts perceptions acted on (the handshake's first perception included).
    Raises ConnectionError when the server cannot be reached; TimeoutError if it never sends
    a first perception.
    """
    session = AgentSession(config, behaviour)
    session.connect()
    reason = EXIT_STOPPED
    detail = ""
    stall_warned = False
    try:
        while True:
            if stop_event is not None and stop_event.is_set():
                reason = EXIT_STOPPED
                break
            if max_cycles is not None and session.world.cycle >= max_cycles:
                reason = EXIT_MAX_CYCLES
                break
            try:
                stepped = session.step(timeout_s=poll_s)
            except ConnectionClosed as exc:
                reason, detail = EXIT_SERVER_CLOSED, str(exc)
                break
            if stepped:
                stall_warned = False
                if on_cycle is not None:
                    on_cycle(session.world)
                continue
            silent_s = session.seconds_since_perception()
            if (not config.sync and not stall_warned and config.no_sync_stall_warn_s is not None
                    and silent_s > config.no_sync_stall_warn_s):
                stall_warned = True
                _log.warning("no perception for %.1f s after %d cycles answered without (syn): a server in sync "
                             "mode (the stub's default, and the trainer's rcssserver3d setting) waits for (syn) "
                             "from every agent; run the agent with --sync, or the server in real time",
                             silent_s, session.world.cycle)
            if config.perception_timeout_s is not None and silent_s > config.perception_timeout_s:
                reason = EXIT_TIMEOUT
                detail = f"no perception for {config.perception_timeout_s:g} s"
                break
    finally:
        session.close()
    _log.info("agent finished: %s after %d cycles %s", reason, session.world.cycle, detail)
    return AgentRunResult(
        cycles=session.world.cycle,
        exit_reason=reason,
        clean=reason != EXIT_TIMEOUT,
        think=session.think_stats(),
        parse_errors=session.parse_errors,
        stale_dropped=session.stale_dropped,
        last_sim_time_s=session.world.sim_time_s,
        detail=detail,
    )
