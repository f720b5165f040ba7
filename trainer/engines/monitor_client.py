"""Monitor-port client of rcssserver3d: reads the scene stream and sends trainer commands.

Reference: ``docs/server-facts.md`` §8 (stream) and §9 (trainer commands). Frames use
the 4-byte big-endian length prefix (:mod:`agent.protocol.framing`). The client keeps a
:class:`agent.protocol.scene_graph.reader.SceneGraph` up to date, produces one
:class:`~agent.protocol.scene_graph.snapshot.MonitorSnapshot` per frame and sends ``(reqfullstate)`` by
itself when a partial update does not fit the model.

Timing facts that matter to callers (docs/server-facts.md §7.1, §15; tests/fixtures/README.txt): the server sends a
monitor frame every 2nd cycle (0.04 s) and reads trainer commands only every 2nd cycle, so
an effect shows up a few frames after the command. Wait for the effect with
:meth:`MonitorClient.wait_until` (conditions on frames), never with sleeps.

The commands are built by :mod:`agent.protocol.trainer_commands` (the wire format, with its yaw
conventions: ``move`` ROT 0 faces +y, headings 0 face +x, ``ROT = heading_deg - 90``); this
module sends them and waits for their effects.
"""

from __future__ import annotations

import logging
import math
import socket
import time
from collections import deque
from collections.abc import Callable, Iterable, Sequence

from agent.protocol.errors import ParseError, ProtocolError
from agent.protocol.framing import DEFAULT_MAX_FRAME_BYTES, ConnectionClosed, FramedConnection
from agent.protocol.scene_graph.reader import SceneGraph
from agent.protocol.scene_graph.snapshot import MONITOR_FRAME_S, AgentPose, MonitorSnapshot
from agent.protocol.sexp import parse
from agent.protocol.trainer_commands import (
    DROP_BALL,
    KILL_SIM,
    REQ_FULL_STATE,
    TrainerCommandError,
    agent_move_command,
    agent_pos_command,
    ball_command,
    heading_to_move_rot,
    kick_off_command,
    kill_command,
    normalize_team,
    play_mode_command,
    repos_command,
    score_command,
    select_command,
    time_command,
    wrap_deg,
)

__all__ = [
    "DEFAULT_MONITOR_PORT",
    "MonitorClient",
    "MonitorConnectError",
    "WaitTimeout",
    "pose_matches",
]

_log = logging.getLogger(__name__)

DEFAULT_MONITOR_PORT = 3200
#: Frames to wait for a requested full state before asking again (1 s of sim time).
FULL_STATE_RETRY_FRAMES = 25


class MonitorConnectError(ConnectionError):
    """The monitor port could not be reached."""


class WaitTimeout(TimeoutError):
    """:meth:`MonitorClient.wait_until` gave up; ``last`` is the newest snapshot seen (or None)."""

    def __init__(self, message: str, last: MonitorSnapshot | None) -> None:
        super().__init__(message)
        self.last = last


# --------------------------------------------------------------------------- the client
class MonitorClient:
    """One TCP connection to a monitor port (default 3200).

    ``MonitorClient(host, port, timeout_s)`` connects at once, retrying refused connections
    until ``timeout_s`` has passed (a server that is still starting), then raises
    :class:`MonitorConnectError`. Use as a context manager or call :meth:`close`.

    Reading: :meth:`poll` applies whatever frames arrived; :attr:`latest` is the newest
    snapshot; :meth:`pop_snapshots` returns every snapshot since the last pop (bounded
    queue, ``history`` entries); :meth:`wait_until` polls until a condition holds.
    A closed connection raises :class:`agent.protocol.framing.ConnectionClosed` from the
    reading methods (after the frames that arrived before the close were applied).
    """

    def __init__(self, host: str = "127.0.0.1", port: int = DEFAULT_MONITOR_PORT, timeout_s: float = 5.0,
                 *, max_frame_bytes: int = DEFAULT_MAX_FRAME_BYTES, history: int = 100_000) -> None:
        self.host = host
        self.port = port
        self.scene = SceneGraph()
        self.frames_received = 0
        self.bad_frames = 0
        self.commands_sent = 0
        self.full_state_requests = 0
        self._latest: MonitorSnapshot | None = None
        self._queue: deque[MonitorSnapshot] = deque(maxlen=history)
        self._full_state_requested_at: int | None = None
        self._pending_close: ConnectionClosed | None = None
        self._conn = FramedConnection(self._connect(host, port, timeout_s), max_frame_bytes)

    @staticmethod
    def _connect(host: str, port: int, timeout_s: float) -> socket.socket:
        deadline = time.monotonic() + max(0.0, timeout_s)
        delay_s = 0.02
        while True:
            remaining = deadline - time.monotonic()
            try:
                sock = socket.create_connection((host, port), timeout=max(0.05, remaining))
                sock.settimeout(None)
                return sock
            except OSError as exc:
                retryable = isinstance(exc, ConnectionRefusedError)
                if not retryable or time.monotonic() + delay_s >= deadline:
                    raise MonitorConnectError(
                        f"cannot connect to the rcssserver3d monitor port at {host}:{port} within {timeout_s} s: "
                        f"{exc}. Is the server running, with its monitor port at {port} (tfswalk stub "
                        f"--monitor-port; the third number of --server HOST:AGENT_PORT:MONITOR_PORT)?") from exc
            # waiting for the server process to open its port: a short back-off, not a fixed delay
            time.sleep(delay_s)
            delay_s = min(delay_s * 2.0, 0.25)

    # ---------------------------------------------------------------- lifecycle
    def close(self) -> None:
        self._conn.close()

    @property
    def closed(self) -> bool:
        return self._conn.closed

    def __enter__(self) -> MonitorClient:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def fileno(self) -> int:
        return self._conn.fileno()

    # ------------------------------------------------------------------ reading
    @property
    def latest(self) -> MonitorSnapshot | None:
        """Snapshot of the newest frame (None before the first)."""
        return self._latest

    @property
    def play_modes(self) -> tuple[str, ...]:
        """Play-mode names of this server (from its full state; 0.7.3 table before one arrived)."""
        return self.scene.game.play_modes

    def pop_snapshots(self) -> list[MonitorSnapshot]:
        """Every snapshot produced since the last call, oldest first."""
        items = list(self._queue)
        self._queue.clear()
        return items

    def poll(self, timeout_s: float = 0.0) -> int:
        """Read the frames available (waiting up to ``timeout_s`` for the first), apply them; return the count."""
        return len(self._poll_batch(timeout_s))

    def _poll_batch(self, timeout_s: float) -> list[MonitorSnapshot]:
        if self._pending_close is not None:
            raise self._pending_close
        raw: list[bytes] = []
        closed: ConnectionClosed | None = None
        try:
            if timeout_s > 0:
                try:
                    raw.append(self._conn.recv_frame(timeout_s))
                except TimeoutError:
                    return []
            raw.extend(self._conn.recv_available())
        except ConnectionClosed as exc:
            closed = exc
        batch = [self._apply(frame) for frame in raw]
        if closed is not None:
            if not batch:
                raise closed
            self._pending_close = closed
        return batch

    def _apply(self, frame: bytes) -> MonitorSnapshot:
        index = self.frames_received
        self.frames_received += 1
        try:
            self.scene.apply_frame(frame)
        except ProtocolError as exc:
            self.bad_frames += 1
            self.scene.needs_full_state = True
            _log.warning("bad monitor frame %d from %s:%d: %s", index, self.host, self.port, exc)
        if self.scene.needs_full_state:
            self._maybe_request_full_state(index)
        else:
            self._full_state_requested_at = None
        snap = self.scene.snapshot(index)
        self._latest = snap
        self._queue.append(snap)
        return snap

    def _maybe_request_full_state(self, index: int) -> None:
        asked = self._full_state_requested_at
        if asked is not None and index - asked < FULL_STATE_RETRY_FRAMES:
            return
        self._full_state_requested_at = index
        self.full_state_requests += 1
        try:
            self.req_full_state()
        except OSError as exc:
            _log.warning("could not send (reqfullstate): %s", exc)

    def wait_frame(self, timeout_s: float = 5.0) -> MonitorSnapshot:
        """Wait for at least one new frame; return the newest snapshot (TimeoutError if none)."""
        batch = self._poll_batch(timeout_s)
        if not batch:
            raise TimeoutError(f"no monitor frame from {self.host}:{self.port} within {timeout_s} s")
        return batch[-1]

    def wait_until(self, predicate: Callable[[MonitorSnapshot], bool], timeout_frames: int = 50,
                   timeout_s: float = 30.0, *, include_latest: bool = False) -> MonitorSnapshot:
        """Poll frames until ``predicate(snapshot)`` holds for one of them; return that snapshot.

        Every new frame is tested in order. Gives up with :class:`WaitTimeout` after
        ``timeout_frames`` new frames (sim-time bound: ``timeout_frames`` x 0.04 s) or
        ``timeout_s`` of wall time, whichever comes first. ``include_latest`` also tests the
        current :attr:`latest` first (normally not wanted right after sending a command).
        """
        if include_latest and self._latest is not None and predicate(self._latest):
            return self._latest
        deadline = time.monotonic() + timeout_s
        seen = 0
        while seen < timeout_frames:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                raise WaitTimeout(f"condition not met within {timeout_s} s ({seen} frames)", self._latest)
            for snap in self._poll_batch(remaining):
                seen += 1
                if predicate(snap):
                    return snap
                if seen >= timeout_frames:
                    break
        raise WaitTimeout(f"condition not met within {timeout_frames} frames "
                          f"({timeout_frames * MONITOR_FRAME_S:.2f} s of sim time)", self._latest)

    def wait_full_state(self, timeout_frames: int = 50, timeout_s: float = 30.0) -> MonitorSnapshot:
        """Wait for a full-state frame (e.g. after :meth:`req_full_state`)."""
        return self.wait_until(lambda s: s.full_state, timeout_frames, timeout_s)

    def wait_play_mode(self, name: str, timeout_frames: int = 50, timeout_s: float = 30.0) -> MonitorSnapshot:
        """Wait until the stream reports play mode ``name``."""
        return self.wait_until(lambda s: s.play_mode == name, timeout_frames, timeout_s, include_latest=True)

    def wait_agent(self, unum: int, team: str, timeout_frames: int = 250, timeout_s: float = 30.0) -> AgentPose:
        """Wait until the agent (team, unum) is in the scene (after its ``init``); return its pose."""
        key = (normalize_team(team), unum)
        snap = self.wait_until(lambda s: key in s.agents, timeout_frames, timeout_s, include_latest=True)
        return snap.agents[key]

    def wait_agent_pose(self, unum: int, team: str, x_m: float, y_m: float, *, tol_m: float = 0.05,
                        heading_deg: float | None = None, tol_deg: float = 5.0, timeout_frames: int = 50,
                        timeout_s: float = 30.0, include_latest: bool = False) -> AgentPose:
        """Wait until the torso is within ``tol_m`` of (x, y) (and ``tol_deg`` of ``heading_deg``)."""
        key = (normalize_team(team), unum)

        def near(s: MonitorSnapshot) -> bool:
            pose = s.agents.get(key)
            return pose is not None and pose_matches(pose, x_m, y_m, tol_m, heading_deg, tol_deg)

        return self.wait_until(near, timeout_frames, timeout_s, include_latest=include_latest).agents[key]

    def place_agent(self, unum: int, team: str, x_m: float, y_m: float, z_m: float, heading_deg: float, *,
                    tol_m: float = 0.05, tol_deg: float = 5.0, attempts: int = 3,
                    timeout_frames: int = 25) -> AgentPose:
        """``move`` the agent to (x, y, z) facing ``heading_deg`` and check the pose read back; retry.

        Raises :class:`WaitTimeout` if no attempt was confirmed.
        """
        last_error: WaitTimeout | None = None
        for attempt in range(max(1, attempts)):
            self.move_agent_facing(unum, team, x_m, y_m, z_m, heading_deg)
            try:
                return self.wait_agent_pose(unum, team, x_m, y_m, tol_m=tol_m, heading_deg=heading_deg,
                                            tol_deg=tol_deg, timeout_frames=timeout_frames)
            except WaitTimeout as exc:
                last_error = exc
                _log.info("placement of %s %d not confirmed (attempt %d)", team, unum, attempt + 1)
        assert last_error is not None
        raise last_error

    # --------------------------------------------------------------- commands
    def send_command(self, command: str) -> None:
        """Send one trainer command (an S-expression string) in its own frame."""
        self.send_commands([command])

    def send_commands(self, commands: Iterable[str]) -> None:
        """Send several trainer commands batched into ONE frame (read together by the server)."""
        items = [c.strip() for c in commands]
        if not items or any(not c for c in items):
            raise TrainerCommandError("no (or an empty) trainer command given")
        payload = "".join(items)
        try:
            exprs = parse(payload)
        except ParseError as exc:
            raise TrainerCommandError(f"malformed trainer command {payload!r}: {exc}") from exc
        if any(not isinstance(e, list) for e in exprs):
            raise TrainerCommandError(f"trainer commands must be parenthesised expressions: {payload!r}")
        self._conn.send(payload)
        self.commands_sent += len(items)
        _log.debug("trainer -> %s:%d %s", self.host, self.port, payload)

    def move_agent(self, unum: int, team: str, x_m: float, y_m: float, z_m: float,
                   yaw_deg: float | None = None) -> None:
        """Place the torso at world (x, y, z). ``yaw_deg`` is the server's ``move`` ROT (0 faces +y,
        -90 faces +x); None sends ``pos`` instead and keeps orientation and joint angles."""
        if yaw_deg is None:
            self.send_command(agent_pos_command(unum, team, x_m, y_m, z_m))
        else:
            self.send_command(agent_move_command(unum, team, x_m, y_m, z_m, yaw_deg))

    def move_agent_facing(self, unum: int, team: str, x_m: float, y_m: float, z_m: float,
                          heading_deg: float) -> None:
        """``move`` with a heading in the snapshot convention (0 = facing +x): ROT = heading - 90."""
        self.send_command(agent_move_command(unum, team, x_m, y_m, z_m, heading_to_move_rot(heading_deg)))

    def agent_pos(self, unum: int, team: str, x_m: float, y_m: float, z_m: float) -> None:
        """``(agent … (pos X Y Z))``: translate the robot, orientation and joints kept, velocities zeroed."""
        self.send_command(agent_pos_command(unum, team, x_m, y_m, z_m))

    def set_ball(self, pos: Sequence[float] | None = None, vel: Sequence[float] | None = None) -> None:
        """``(ball (pos …)(vel …))``; pos alone keeps the ball's velocity (send vel 0 0 0 to stop it)."""
        self.send_command(ball_command(pos, vel))

    def set_play_mode(self, name: str) -> None:
        """``(playMode NAME)``, NAME checked against this server's play-mode list."""
        self.send_command(play_mode_command(name, self.play_modes))

    def kick_off(self, team: str) -> None:
        self.send_command(kick_off_command(team))

    def drop_ball(self) -> None:
        """``(dropBall)``: PlayOn; robots within ~2 m of the ball are moved away."""
        self.send_command(DROP_BALL)

    def set_game_time(self, game_time_s: float) -> None:
        self.send_command(time_command(game_time_s))

    def set_score(self, left: int, right: int) -> None:
        self.send_command(score_command(left, right))

    def select(self, unum: int | None = None, team: str | None = None) -> None:
        self.send_command(select_command(unum, team))

    def kill(self, unum: int | None = None, team: str | None = None) -> None:
        """Remove a robot from the scene (its agent socket stays open and gets stale frames)."""
        self.send_command(kill_command(unum, team))

    def repos(self, unum: int | None = None, team: str | None = None) -> None:
        self.send_command(repos_command(unum, team))

    def req_full_state(self) -> None:
        """``(reqfullstate)``: the next frame to every monitor is a full state."""
        self.send_command(REQ_FULL_STATE)

    def kill_sim(self) -> None:
        """``(killsim)``: the server quits and closes every connection."""
        self.send_command(KILL_SIM)


def pose_matches(pose: AgentPose, x_m: float, y_m: float, tol_m: float = 0.05,
                 heading_deg: float | None = None, tol_deg: float = 5.0) -> bool:
    """True if the torso is within ``tol_m`` of (x, y) in the plane and (optionally) within
    ``tol_deg`` of ``heading_deg`` (0 = +x)."""
    if math.hypot(pose.pos_m[0] - x_m, pose.pos_m[1] - y_m) > tol_m:
        return False
    if heading_deg is None:
        return True
    return abs(wrap_deg(pose.yaw_deg - heading_deg)) <= tol_deg
