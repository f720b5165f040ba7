"""Agent port of the stub: listening socket, one :class:`AgentConnection` per client, effectors applied
(the frames are read by :func:`agent.protocol.effectors.parse_effector_frame`).

Wire behaviour follows rcssserver3d 0.7.3 (docs/server-facts.md §1, §2, §4, §15):

* 4-byte big-endian length framing (:mod:`agent.protocol.framing`); nothing is sent to a
  client before its robot exists.
* A frame is a sequence of S-expressions realised in order. A frame with an unbalanced ``(``
  is ignored whole; with an extra ``)`` the part before it is applied (both logged). Binary
  junk and text outside parentheses: the frame is ignored (logged).
* Hinge velocities are realised as soon as the frame is read (start of the cycle, before
  physics); ``scene``/``init``/``beam``/``say`` are stored for the pre-physics pass.
* **Deliberate difference**: a length prefix over ``max_frame_bytes`` disconnects that client
  with a log line (the real server waits for the bytes and stalls the whole simulation).

Sockets are non-blocking; writes that the kernel does not take at once are kept in a per-client
backlog (bounded: beyond it whole frames are dropped, never parts of frames).
"""

from __future__ import annotations

import errno
import logging
import math
import socket
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from agent.protocol.effectors import (
    FAST_EFFECTOR_FRAME,
    FAST_EFFECTOR_ITEM,
    SAY_MAX_CHARS,
    atom_float,
    hinge_effector_table,
    is_valid_say_message,
    parse_effector_frame,
    sub_values,
)
from agent.protocol.framing import FrameDecoder
from agent.robot_types import ROBOT_TYPES, joint_by_effector
from server_stub.network.listen import listen_socket

if TYPE_CHECKING:
    from server_stub.network.agent_record import AgentRecord

__all__ = [
    "AgentConnection",
    "AgentListener",
    "BeamRequest",
    "InitRequest",
]

log = logging.getLogger(__name__)

#: ``scene`` file names accepted (docs/server-facts.md §2.1).
SCENE_HETERO = "rsg/agent/nao/nao_hetero.rsg"
SCENE_PLAIN = "rsg/agent/nao/nao.rsg"
#: Bytes taken from one socket per cycle before the others get their turn.
_MAX_READ_PER_POLL_BYTES = 16 * 1024 * 1024
_RECV_CHUNK_BYTES = 256 * 1024

#: Every effector name that exists on some robot type (``he1``..``rle7``).
_ALL_EFFECTORS = frozenset(name for t in ROBOT_TYPES for name in joint_by_effector(t))

@dataclass(frozen=True, slots=True)
class InitRequest:
    """``(init (unum N)(teamname NAME))``; unum 0 = any free number; team None = missing."""

    unum: int
    team_name: str | None


@dataclass(frozen=True, slots=True)
class BeamRequest:
    """``(beam X Y ROT)`` in the agent's team frame (m, m, deg)."""

    x_m: float
    y_m: float
    rot_deg: float


@dataclass
class AgentConnection:
    """One client on the agent port and everything the server keeps for it between cycles.

    ``record`` is the public :class:`~server_stub.network.agent_record.AgentRecord`. Pending requests are
    filled by :meth:`handle_frames` and consumed by the server's pre-physics pass.
    """

    sock: socket.socket
    peer: str
    record: AgentRecord
    max_frame_bytes: int
    max_backlog_bytes: int
    decoder: FrameDecoder = field(init=False)
    out: bytearray = field(default_factory=bytearray)
    closed: bool = False
    eof: bool = False
    #: scene type requested, realised in the next pre-physics pass
    pending_scene: int | None = None
    pending_init: InitRequest | None = None
    pending_beam: BeamRequest | None = None
    pending_say: str | None = None
    #: ``(syn)`` read since the last perception was computed
    synced: bool = False
    #: EndCycles this connection has been through since it was accepted (the real server's
    #: ``AgentAspect`` perceptor cycle counter: it counts from the connection, not from the robot;
    #: an agent counts as synced while it is below 5, and ``See`` goes out when it is a multiple of 3)
    perceptor_cycles: int = 0
    #: the robot was built in this cycle's pre-physics pass: its first EndCycle computes no
    #: perception (rcssserver3d's perceptors join the agent one cycle after the scene import)
    robot_just_built: bool = False
    #: the frame computed at the end of the last cycle, sent at the start of the next (framed bytes)
    next_frame: bytes | None = None
    #: the last frame sent (re-sent every cycle after a trainer ``kill``)
    last_frame: bytes | None = None
    #: the next GS carries ``(unum N) (team X)``
    report_team: bool = False
    initialised: bool = False
    dropped_frames: int = 0
    #: tfswalk extension: after ``(tfswalkRestoreState)`` the reply to the perception of the
    #: pre-restore state (everything up to its ``(syn)``) is dropped, so that a restored trial
    #: depends on the saved state alone (exact in sync mode)
    discard_until_syn: bool = False
    _warned: set[str] = field(default_factory=set)
    #: per-listener hear capacity (docs/server-facts.md §3.2 mHearMax 2, inc 1, decay 2) for 'team'/'opp'
    hear_credit: dict[str, int] = field(default_factory=lambda: {"team": 2, "opp": 2})

    def __post_init__(self) -> None:
        self.decoder = FrameDecoder(self.max_frame_bytes)
        self.sock.setblocking(False)
        try:
            self.sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        except OSError:
            pass

    # --- I/O ---------------------------------------------------------------------------------
    def fileno(self) -> int:
        return self.sock.fileno()

    def read_frames(self) -> list[bytes]:
        """Every complete frame that can be read now without blocking.

        Sets :attr:`eof` when the peer closed (or reset) the connection. Raises
        :class:`FrameError` on an oversize length prefix (the caller disconnects the client).
        """
        frames: list[bytes] = []
        taken = 0
        while taken < _MAX_READ_PER_POLL_BYTES and not self.eof:
            try:
                data = self.sock.recv(_RECV_CHUNK_BYTES)
            except (BlockingIOError, InterruptedError):
                break
            except OSError as exc:  # reset by peer etc.
                log.info("agent %s (%s): connection error %s", self.record.agent_id, self.peer, exc)
                self.eof = True
                break
            if not data:
                self.eof = True
                break
            taken += len(data)
            frames.extend(self.decoder.feed(data))
            if len(data) < _RECV_CHUNK_BYTES:
                break  # the kernel buffer is drained: no need for a recv that fails
        return frames

    def mid_frame(self) -> bool:
        """Bytes of an incomplete frame are waiting (useful for the disconnect log line)."""
        return self.decoder.pending_bytes > 0

    def send_frame(self, payload: bytes) -> None:
        """Queue one framed payload (``payload`` already carries its prefix) and push what the kernel takes."""
        if len(self.out) > self.max_backlog_bytes:
            self.dropped_frames += 1
            if self.dropped_frames == 1:
                log.warning("agent %s (%s) does not read its perceptions: dropping frames (backlog %d bytes)",
                            self.record.agent_id, self.peer, len(self.out))
            return
        self.out += payload
        self.flush()

    def flush(self) -> None:
        """Write as much of the backlog as the socket takes now."""
        if not self.out or self.closed:
            return
        try:
            n = self.sock.send(self.out)
        except (BlockingIOError, InterruptedError):
            return
        except OSError as exc:
            if exc.errno not in (errno.EPIPE, errno.ECONNRESET):
                log.info("agent %s (%s): send failed: %s", self.record.agent_id, self.peer, exc)
            self.eof = True
            return
        del self.out[:n]

    def close(self) -> None:
        if not self.closed:
            self.closed = True
            try:
                self.sock.close()
            except OSError:
                pass

    def warn_once(self, key: str, message: str, *args: object) -> None:
        """Log ``message`` at WARNING the first time ``key`` occurs for this client."""
        if key not in self._warned:
            self._warned.add(key)
            log.warning("agent %s: " + message, self.record.agent_id, *args)

    # --- effectors ---------------------------------------------------------------------------
    def handle_frames(self, frames: list[bytes], set_joint_velocity: Callable[[int, str, float], None],
                      set_joint_velocities: Callable[[int, dict[str, float]], None] | None = None) -> None:
        """Realise every command of ``frames`` in order (hinges now, the rest stored for pre-physics).

        ``set_joint_velocities(rid, {perceptor: speed})``, if given, takes a frame's hinge commands
        in one call (last value per joint wins, as with one call per command).
        """
        for data in frames:
            if set_joint_velocities is not None and FAST_EFFECTOR_FRAME.fullmatch(data):
                self._fast_frame(data, set_joint_velocity, set_joint_velocities)
                continue
            commands, problem = parse_effector_frame(data)
            if problem is not None:
                log.warning("agent %s: %s (frame %r)", self.record.agent_id, problem, data[:80])
            for name, args in commands:
                self._apply(name, args, set_joint_velocity)

    def _fast_frame(self, data: bytes, set_joint_velocity: Callable[[int, str, float], None],
                    set_joint_velocities: Callable[[int, dict[str, float]], None]) -> None:
        """A flat frame of ``(name value)``/``(syn)``/``(pass)`` items (as :func:`parse_agent_frame`'s fast path).

        Hinge commands are collected into one dict; anything else goes through :meth:`_apply`,
        in order, so the result is the same as applying the commands one by one.
        """
        rec = self.record
        rid = rec.robot_id
        table = hinge_effector_table(rec.robot_type) if rid is not None else None
        speeds: dict[str, float] = {}
        isfinite = math.isfinite
        for name_b, value_b in FAST_EFFECTOR_ITEM.findall(data):
            perceptor = table.get(name_b) if table is not None else None
            if perceptor is not None and value_b and not self.discard_until_syn:
                try:
                    value = float(value_b)
                except ValueError:
                    value = math.nan
                if isfinite(value):
                    speeds[perceptor] = value
                    continue
            name = name_b.decode("ascii")
            self._apply(name, [value_b.decode("ascii")] if value_b else [], set_joint_velocity)
        if speeds:
            set_joint_velocities(rid, speeds)  # type: ignore[arg-type]

    def _apply(self, name: str, args: list[Any], set_joint_velocity: Callable[[int, str, float], None]) -> None:
        rec = self.record
        if name == "syn":
            if rec.robot_id is None:
                return  # the sync effector comes with the robot: before it exists (syn) does nothing
            self.synced = True
            self.discard_until_syn = False
            return
        if self.discard_until_syn and name != "scene":
            return
        rid = rec.robot_id
        if name == "scene":
            self._scene(args)
            return
        if rid is None:
            self.warn_once(f"norobot:{name}", "no effector registered for predicate %s (no robot yet)", name)
            return
        if name in _ALL_EFFECTORS:
            joint = joint_by_effector(rec.robot_type).get(name)
            if joint is None:
                self.warn_once(f"type:{name}", "effector %s does not exist on robot type %d: ignored",
                               name, rec.robot_type)
                return
            speed = atom_float(args[0]) if len(args) == 1 else None
            if speed is None:
                self.warn_once(f"arg:{name}", "hinge effector %s needs one finite number, got %r", name, args)
                return
            set_joint_velocity(rid, joint.perceptor, speed)
        elif name == "init":
            if self.initialised or self.pending_init is not None:
                self.warn_once("init2", "a second init is ignored")
                return
            unum_v = sub_values(args, "unum")
            team_v = sub_values(args, "teamname")
            unum = 0
            if unum_v:
                u = atom_float(unum_v[0])
                unum = int(u) if u is not None and u == int(u) else -1
            team = team_v[0] if team_v and isinstance(team_v[0], str) else None
            self.pending_init = InitRequest(unum, team)
        elif name == "beam":
            vals = [atom_float(a) for a in args]
            if len(vals) != 3 or any(v is None for v in vals):
                self.warn_once("beam", "beam needs three finite numbers, got %r", args)
                return
            self.pending_beam = BeamRequest(vals[0], vals[1], vals[2])  # type: ignore[arg-type]
        elif name == "say":
            msg = args[0] if len(args) == 1 and isinstance(args[0], str) else None
            if msg is None or not is_valid_say_message(msg):
                log.warning("agent %s: say message %r rejected (<= %d printable chars, no space/parens)",
                            rec.agent_id, args, SAY_MAX_CHARS)
                return
            self.pending_say = msg
        elif name == "pass":
            return  # accepted; the stub has no pass mode logic
        else:
            self.warn_once(f"unknown:{name}", "unknown effector %r ignored", name)

    def _scene(self, args: list[Any]) -> None:
        rec = self.record
        if rec.robot_id is not None or self.pending_scene is not None or rec.killed:
            self.warn_once("scene2", "a second scene command is ignored")
            return
        path = args[0] if args and isinstance(args[0], str) else None
        robot_type: int | None = None
        if path == SCENE_PLAIN and len(args) == 1:
            robot_type = 0
        elif path == SCENE_HETERO and len(args) == 2 and isinstance(args[1], str) and args[1].isdigit():
            robot_type = int(args[1])
        if robot_type is None or robot_type not in ROBOT_TYPES:
            self.warn_once("scenebad", "scene %r not supported (use %s T with T in 0-4, or %s)",
                           args, SCENE_HETERO, SCENE_PLAIN)
            return
        rec.robot_type = robot_type
        self.pending_scene = robot_type


class AgentListener:
    """The listening TCP socket of the agent port (non-blocking, SO_REUSEADDR like the real server)."""

    def __init__(self, host: str, port: int) -> None:
        sock = listen_socket(host, port)
        self.sock = sock
        self.host = host
        self.port: int = sock.getsockname()[1]

    def fileno(self) -> int:
        return self.sock.fileno()

    def accept_all(self) -> list[tuple[socket.socket, str]]:
        """Every pending connection (possibly none)."""
        out: list[tuple[socket.socket, str]] = []
        while True:
            try:
                conn, addr = self.sock.accept()
            except (BlockingIOError, InterruptedError):
                break
            except OSError as exc:
                log.warning("agent port: accept failed: %s", exc)
                break
            out.append((conn, f"{addr[0]}:{addr[1]}"))
        return out

    def close(self) -> None:
        try:
            self.sock.close()
        except OSError:
            pass
