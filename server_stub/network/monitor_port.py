"""Monitor port of the stub (rcssserver3d default 3200): scene-graph stream out, trainer commands in.

docs/server-facts.md §8/§9. Several monitors may connect. Each new monitor gets a full state at once;
then on every monitor cycle (every 2nd cycle, driven by the server loop) every monitor gets the
same frame: a full state (``RSG``) when the scene structure changed (``server.structure_version``)
or a ``(reqfullstate)`` arrived, otherwise a partial state (``RDS``). One "last sent" cache
for all monitors, as in the real server. Frames are ``(predicates)(RSG 0 1)(nodes)``.

Trainer commands are read by :meth:`MonitorPort.read_trainer_commands` (the server calls it at
the start of monitor cycles, before physics). A malformed frame is ignored; an oversize length
prefix or a broken connection closes that monitor only (with a log line).

Sending blocks until the kernel accepted the frame: a monitor that reads slowly slows the
server down instead of losing frames (trainers count frames). One that accepts nothing for
``MONITOR_SEND_TIMEOUT_S`` of wall time (it stopped reading, or hangs) is dropped with a log
line, so that it cannot stall the simulation for everyone else.
"""

from __future__ import annotations

import logging
import socket
from dataclasses import dataclass
from typing import Any

import numpy as np

from agent.protocol.errors import FrameError
from agent.protocol.framing import DEFAULT_MAX_FRAME_BYTES, ConnectionClosed, FramedConnection, encode_frame
from agent.protocol.scene_graph.writer import AgentSceneInfo, PredicateWriter, SceneGraphWriter
from server_stub.network.listen import listen_socket
from server_stub.rules.trainer_commands import TrainerCommands
from server_stub.world_protocol import World

__all__ = ["MonitorPort", "scene_agents"]

log = logging.getLogger(__name__)

#: Wall seconds a monitor may leave a frame unaccepted (its socket buffer full) before it is dropped.
MONITOR_SEND_TIMEOUT_S = 10.0

_RSG_HEADER = "(RSG 0 1)"
_RDS_HEADER = "(RDS 0 1)"


@dataclass
class _Monitor:
    conn: FramedConnection
    peer: str


def scene_agents(server: Any) -> list[AgentSceneInfo]:
    """The agents shown in the scene: those with a robot (not killed), in connection order."""
    recs = [r for r in server.agents if r.robot_id is not None and not r.killed]
    recs.sort(key=lambda r: r.connected_order)
    return [AgentSceneInfo(int(r.robot_id), int(r.robot_type), r.team_side, r.unum) for r in recs]


class MonitorPort:
    """Listening socket plus the connected monitors of one :class:`server_stub.server.StubServer`.

    ``seed``: seeds the trainer commands' random draws (where the real server draws at random);
    the server passes its ``config.seed``.
    """

    def __init__(self, server: Any, host: str = "127.0.0.1", port: int = 3200,
                 max_frame_bytes: int = DEFAULT_MAX_FRAME_BYTES,
                 send_timeout_s: float = MONITOR_SEND_TIMEOUT_S, seed: int | None = None) -> None:
        self._server = server
        self._send_timeout_s = send_timeout_s
        self._max_frame_bytes = max_frame_bytes
        self._monitors: list[_Monitor] = []
        self._writer = SceneGraphWriter()
        self._predicates = PredicateWriter()
        self._structure_version: int | None = None
        self._full_state_requested = False
        self._orders: dict[tuple[tuple[str, ...], tuple[str, ...]], np.ndarray | None] = {}
        self.trainer = TrainerCommands(server, self.request_full_state, np.random.default_rng(seed))
        sock = listen_socket(host, port)
        self._listener: socket.socket | None = sock
        self.port: int = sock.getsockname()[1]
        log.info("monitor port listening on %s:%d", host, self.port)

    # --- properties --------------------------------------------------------------------------
    @property
    def monitor_count(self) -> int:
        return len(self._monitors)

    @property
    def listening_socket(self) -> socket.socket | None:
        """The listening socket (for a selector: :meth:`poll_accept` has work when it is readable)."""
        return self._listener

    def request_full_state(self) -> None:
        """Make the next :meth:`send_updates` send a full state to every monitor."""
        self._full_state_requested = True

    # --- connections -------------------------------------------------------------------------
    def poll_accept(self) -> int:
        """Accept every pending monitor (non-blocking) and send each a full state. Returns how many."""
        if self._listener is None:
            return 0
        accepted = 0
        while True:
            try:
                sock, addr = self._listener.accept()
            except (BlockingIOError, InterruptedError):
                break
            except OSError as exc:
                log.warning("monitor accept failed: %s", exc)
                break
            conn = FramedConnection(sock, self._max_frame_bytes)
            sock.settimeout(self._send_timeout_s)  # bounds sendall only: reads select first
            mon = _Monitor(conn, f"{addr[0]}:{addr[1]}")
            first = not self._monitors
            if self._sync_structure() and not first:
                self._full_state_requested = True  # the others still hold the old structure
            # The first monitor's full state refreshes the shared cache; a later one must not,
            # since the others only get deltas against it.
            frame = self._full_frame(update_cache=first)
            if self._send(mon, encode_frame(frame)):
                self._monitors.append(mon)
                accepted += 1
                log.info("monitor connected from %s (%d connected)", mon.peer, len(self._monitors))
        return accepted

    def read_trainer_commands(self) -> int:
        """Read and apply every complete trainer frame from every monitor. Returns frames applied."""
        frames_done = 0
        for mon in list(self._monitors):
            try:
                frames = mon.conn.recv_available()
            except ConnectionClosed:
                self._drop(mon, "disconnected")
                continue
            except FrameError as exc:
                self._drop(mon, f"closed: {exc}")
                continue
            except OSError as exc:
                self._drop(mon, f"read error: {exc}")
                continue
            for frame in frames:
                self.trainer.apply_frame(frame)
                frames_done += 1
        return frames_done

    def send_updates(self) -> None:
        """Send this monitor cycle's frame (full or partial state) to every monitor."""
        if not self._monitors:
            # Nothing to send; the next monitor's full state refreshes the cache.
            self._structure_version = None
            return
        changed = self._sync_structure()
        if changed or self._full_state_requested:
            self._full_state_requested = False
            frame = self._full_frame(update_cache=True)
        else:
            frame = self._delta_frame()
        data = encode_frame(frame)
        for mon in list(self._monitors):
            self._send(mon, data)

    def close(self) -> None:
        """Close every monitor connection and the listening socket (idempotent)."""
        for mon in self._monitors:
            mon.conn.close()
        self._monitors.clear()
        if self._listener is not None:
            self._listener.close()
            self._listener = None

    def __enter__(self) -> MonitorPort:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # --- frames ------------------------------------------------------------------------------
    def _sync_structure(self) -> bool:
        """Rebuild the writer if the structure changed; True if it did."""
        version = self._server.structure_version
        agents = scene_agents(self._server)
        if version == self._structure_version and tuple(agents) == self._writer.agents:
            return False
        self._structure_version = version
        self._writer.set_structure(agents)
        return True

    def _matrices(self) -> np.ndarray:
        """The dynamic transforms: the ball's pose (rotation included, as the real server sends
        it) and every shown agent's body parts, in the writer's order."""
        world: World = self._server.world
        writer = self._writer
        arrays = []
        for k, a in enumerate(writer.agents):
            order = self._part_order(world, a.robot_id, writer.part_names(k))
            arr = world.body_pose_array(a.robot_id)
            arrays.append(arr if order is None else arr[order])
        return writer.collect_arrays(world.ball_pose(), arrays)

    def _part_order(self, world: World, rid: int, names: tuple[str, ...]) -> np.ndarray | None:
        """Index of each scene part in the world's ``body_pose_array`` order (None: same order)."""
        world_names = tuple(world.body_part_names(rid))
        key = (world_names, names)
        order = self._orders.get(key, False)
        if order is False:
            index = {n: i for i, n in enumerate(world_names)}
            missing = [n for n in names if n not in index]
            if missing:
                raise KeyError(f"robot {rid} has no body part(s) {missing}")
            perm = [index[n] for n in names]
            order = None if perm == list(range(len(world_names))) else np.array(perm, dtype=np.intp)
            self._orders[key] = order
        return order  # type: ignore[return-value]

    def _full_frame(self, update_cache: bool) -> str:
        game = self._server.game
        return (self._predicates.full(game, update_sent=update_cache) + _RSG_HEADER
                + self._writer.full_state(self._matrices(), update_cache=update_cache))

    def _delta_frame(self) -> str:
        return self._predicates.delta(self._server.game) + _RDS_HEADER + self._writer.delta(self._matrices())

    def _send(self, mon: _Monitor, data: bytes) -> bool:
        try:
            mon.conn.socket.sendall(data)
        except TimeoutError:
            self._drop(mon, f"accepted no data for {self._send_timeout_s:g} s (not reading?): dropped")
            return False
        except OSError as exc:
            self._drop(mon, f"send failed: {exc}")
            return False
        return True

    def _drop(self, mon: _Monitor, why: str) -> None:
        log.info("monitor %s %s", mon.peer, why)
        mon.conn.close()
        if mon in self._monitors:
            self._monitors.remove(mon)
