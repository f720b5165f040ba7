"""The stub server: rcssserver3d 0.7.3's cycle loop around a MuJoCo :class:`NaoWorld`.

One cycle (docs/server-facts.md §7.2), 0.02 s of sim time:

1. **StartCycle** - accept connections; read every pending agent frame; hinge velocities are
   realised at once, scene/init/beam/say stored. In sync mode keep reading (``selectors``
   with a timeout, no spinning) until every agent that has a robot and is past its first 4
   perception cycles sent ``(syn)`` since its last perception. On monitor cycles (every 2nd)
   the trainer commands are read here, after the agents, before physics.
2. **SenseAgent** - send each agent the perception computed at the *end of the previous cycle*
   (a killed agent gets its last frame again).
3. **Step** - pre-physics pass (scene -> robot at the build position, init, beam, say),
   ``world.step_cycle()``, ball pinned in BeforeKickOff, game time, optional referee.
4. **EndCycle** - compute the perceptions of the new state (stamped with the new sim time),
   clear the synced flags; on monitor cycles the monitor update is sent.

So a reply to the perception stamped T first shows in the perception stamped T + 0.04, as on
the real server. Differences from the real server, on purpose: in sync mode with no robot in
the world the stub does not step (``free_run`` restores the real behaviour); an oversize
length prefix disconnects that client (the real server stalls); team names are released when
the last agent of a team left.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from agent.field import BALL_RADIUS_M
from agent.protocol.errors import FrameError
from agent.protocol.play_modes import BEAM_PLAY_MODES
from server_stub.config import CYCLE_S, MONITOR_EVERY_CYCLES, StubConfig
from server_stub.network.agent_port import AgentConnection, AgentListener, BeamRequest, InitRequest
from server_stub.network.agent_record import AgentRecord
from server_stub.network.monitor_port import MonitorPort
from server_stub.network.sockets import AGENT_LISTENER, ServerSockets
from server_stub.perception.hearing import hears_for
from server_stub.perception.perception_assembly import SeeSensor, assemble_perceptions
from server_stub.perception.vision import VisionSensor
from server_stub.rules.clock import ServerClock
from server_stub.rules.game_state import Referee, RobotView, StubGameState
from server_stub.rules.placement import BUILD_POS_M, FAILED_INIT_POS_M, beam_pose, init_yaw_deg
from server_stub.rules.teams import claim_unum, init_position, release_team
from server_stub.world_protocol import World

__all__ = ["BUILD_POS_M", "AgentRecord", "StubServer", "init_position"]

log = logging.getLogger(__name__)

#: Wait per ``select`` in the sync loop (only bounds how often the stop flag is looked at).
_SYNC_POLL_S = 0.1
#: Idle tick (sync mode, no robot, no free run): how often monitors are served while waiting, s.
_IDLE_TICK_S = 0.04
_DEFAULT: Any = object()


def _has_agent_data(ready: set[Any]) -> bool:
    """Some agent socket (keys that are agent ids) is among the readable keys of a poll."""
    return any(isinstance(key, int) for key in ready)


class StubServer:
    """rcssserver3d 0.7.3 stand-in: agent port, monitor port, game state, the cycle loop.

    ``world``: a :class:`server_stub.world_protocol.World` (a :class:`NaoWorld` built from the
    config when None; tests pass the kinematic fake). ``vision``: an object with ``see(server, rec) -> str`` (default: a
    :class:`server_stub.perception.vision.VisionSensor`; None = no ``See``). Sockets are bound by
    :meth:`bind` (called by :meth:`run` if needed) and closed when :meth:`run` returns or by
    :meth:`close`.
    """

    def __init__(self, config: StubConfig, world: World | None = None, vision: Any = _DEFAULT) -> None:
        self.config = config
        if world is None:
            from server_stub.physics.world import NaoWorld

            world = NaoWorld(substep_s=config.substep_s, cycle_s=CYCLE_S, physics=config.physics)
        self.world: World = world
        self.game = StubGameState(referee_enabled=config.referee)
        self.referee: Referee | None = Referee(half_time_s=config.half_time_s) if config.referee else None
        self.rng = np.random.default_rng(config.seed)
        self.agents: list[AgentRecord] = []
        self.cycle = 0
        #: the time the agents read in ``(time (now T))``: the real server's 32-bit clock (``clock.py``)
        self.clock = ServerClock()
        self.structure_version = 0
        self._conns: dict[int, AgentConnection] = {}
        self._next_agent_id = 0
        #: an agent waits on the listener (seen by an idle tick; the next cycle accepts it)
        self._join_pending = False
        self._stop = threading.Event()
        self._sockets: ServerSockets | None = None
        self.monitor: MonitorPort | None = None
        self._init_slots = {"left": 0, "right": 0}
        self._bound = threading.Event()
        if vision is _DEFAULT:
            vision = VisionSensor(world, self.rng, noise=config.vision_noise) if config.vision else None
        #: the ``See`` perceptor (None: none)
        self.vision: SeeSensor | None = vision
        #: wall-clock seconds spent in world.step_cycle (for the benchmark)
        self.physics_wall_s = 0.0
        self._soon: list[Callable[[], None]] = []
        self._soon_lock = threading.Lock()
        #: PNG frame dumper (``config.render_dir``); the renderer is imported only when asked for
        self.frame_dumper: Any = None
        if config.render_dir is not None:
            from server_stub.render import FrameDumper

            self.frame_dumper = FrameDumper(world, config.render_dir, config.render_every_cycles,
                                            team_of=self._team_of_robot)

    @property
    def sim_time_s(self) -> float:
        """The time the agents read in ``(time (now T))``, s (the 32-bit clock's)."""
        return self.clock.now_s

    # --- sockets -----------------------------------------------------------------------------
    @property
    def agent_port(self) -> int:
        """The bound agent port (after :meth:`bind`)."""
        if self._sockets is None:
            raise RuntimeError("server not bound yet")
        return self._sockets.port

    @property
    def monitor_port(self) -> int:
        """The bound monitor port (after :meth:`bind`)."""
        return self.monitor.port if self.monitor is not None else self.config.monitor_port

    def bind(self) -> None:
        """Bind both ports (``OSError`` with errno EADDRINUSE if one is taken; nothing stays bound then)."""
        if self._sockets is not None:
            return
        cfg = self.config
        listener = AgentListener(cfg.host, cfg.agent_port)
        try:
            self.monitor = MonitorPort(self, cfg.host, cfg.monitor_port, cfg.max_frame_bytes, seed=cfg.seed)
        except BaseException:
            listener.close()
            raise
        self._sockets = ServerSockets(listener, self.monitor.listening_socket)
        self._bound.set()
        log.info("agent port %s:%d, monitor port %s:%d bound", cfg.host, self.agent_port, cfg.host,
                 self.monitor_port)

    def wait_bound(self, timeout_s: float | None = None) -> bool:
        """Block until :meth:`bind` has run (for threads that start :meth:`run`)."""
        return self._bound.wait(timeout_s)

    def close(self) -> None:
        """Close every connection and both listening sockets (idempotent)."""
        for conn in list(self._conns.values()):
            conn.close()
        self._conns.clear()
        if self._sockets is not None:
            self._sockets.close()
        if self.monitor is not None:
            self.monitor.close()
            self.monitor = None
        if self.frame_dumper is not None:
            self.frame_dumper.close()

    def _team_of_robot(self, rid: int) -> str | None:
        """Team side ('left'/'right') of the agent owning NaoWorld robot ``rid`` (None: no team)."""
        for rec in self.agents:
            if rec.robot_id == rid:
                return rec.team_side
        return None

    # --- public control ----------------------------------------------------------------------
    def request_stop(self) -> None:
        """Stop the loop at the next check (trainer ``killsim``, SIGTERM); connections get closed."""
        self._stop.set()

    def call_soon(self, fn: Callable[[], None]) -> None:
        """Run ``fn()`` in the server's thread at the next cycle, where trainer commands run (thread-safe).

        For in-process users (tests, benchmarks) that must change the game or the world between
        cycles without racing the loop.
        """
        with self._soon_lock:
            self._soon.append(fn)

    def _run_soon(self) -> None:
        if not self._soon:
            return
        with self._soon_lock:
            todo, self._soon = self._soon, []
        for fn in todo:
            fn()

    @property
    def stopping(self) -> bool:
        return self._stop.is_set()

    def find_agent(self, unum: int, team: str) -> AgentRecord | None:
        """The agent with ``unum`` on ``team`` ('Left'/'Right'/'None' as the trainer writes them)."""
        side = {"left": "left", "right": "right", "none": None}.get(team.lower(), "?")
        for rec in self.agents:
            if rec.unum == unum and rec.team_side == side and not rec.killed:
                return rec
        return None

    def kill_agent(self, rec: AgentRecord) -> None:
        """Trainer ``kill``: remove the robot, keep the socket, keep re-sending the last frame."""
        conn = self._conns.get(rec.agent_id)
        if rec.robot_id is not None:
            self.world.remove_robot(rec.robot_id)
            self.structure_version += 1
        rec.robot_id = None
        rec.killed = True
        self._release_team(rec)
        if conn is not None:
            if conn.next_frame is not None:
                conn.last_frame = conn.next_frame  # the last perception computed becomes the stale frame
            conn.next_frame = None
            conn.pending_beam = conn.pending_init = conn.pending_say = None
        log.info("agent %d (unum %s, %s) killed", rec.agent_id, rec.unum, rec.team_side)

    def reposition_agent(self, rec: AgentRecord) -> None:
        """Trainer ``repos``: x = -/+0.6*(7-unum), y = +/-10.5 on the side opposite the ball, z 1.0."""
        if rec.robot_id is None:
            return
        unum = rec.unum or 0
        x = -0.6 * (7 - unum) if rec.team_side != "right" else 0.6 * (7 - unum)
        ball_y = float(self.world.ball_pos_m[1])
        y = -10.5 if ball_y >= 0 else 10.5
        self.world.place_robot(rec.robot_id, (x, y, 1.0), yaw_deg=None)

    # --- the loop ----------------------------------------------------------------------------
    def run(self) -> None:
        """Run cycles until :meth:`request_stop`; then close everything."""
        self.bind()
        self._deadline = time.monotonic()
        try:
            while not self._stop.is_set():
                if self._idle():
                    self._idle_tick()
                    continue
                self.run_cycle()
        finally:
            self.close()
            log.info("stub stopped after %d cycles (sim time %.2f s)", self.cycle, self.sim_time_s)

    def discard_pre_restore_replies(self) -> None:
        """After a state restore: drop each agent's reply to the perception of the old state.

        Trainer commands run after the sync wait, so every perception sent so far has been
        answered; the one sent in this cycle's SenseAgent still shows the pre-restore state,
        and the agent's reply to it (everything up to its ``(syn)``) is dropped.
        """
        for conn in self._conns.values():
            if conn.record.robot_id is not None:
                conn.discard_until_syn = True

    def _idle(self) -> bool:
        """Sync mode without free run: nothing to simulate while no agent is connected or joining.

        (The real server free-runs then; with an agent connected, robot or not, it runs cycles,
        each waiting for the agents' data as :meth:`_sync_start_cycle` does.)
        """
        if not self.config.sync or self.config.free_run:
            return False
        return not self._conns and not self._join_pending

    def _idle_tick(self) -> None:
        """Wait for traffic (no cycle runs); keep serving monitors at the monitor rate of wall time.

        A joining agent ends the tick unaccepted: the next cycle's read pass accepts it, so its
        first frames are read a cycle later, as on the real server.
        """
        end = time.monotonic() + _IDLE_TICK_S
        while not self._stop.is_set():
            left = end - time.monotonic()
            if left <= 0:
                break
            ready = self._poll(left)
            if AGENT_LISTENER in ready:
                self._join_pending = True
                return
            if ready:
                break  # a monitor: served below
        if self.monitor is not None:
            self.monitor.poll_accept()
            self.monitor.read_trainer_commands()
            if not self._stop.is_set():
                self.monitor.send_updates()
        self._run_soon()

    def run_cycle(self) -> None:
        """One full cycle (StartCycle, SenseAgent, Step, EndCycle)."""
        monitor_cycle = self.cycle % MONITOR_EVERY_CYCLES == 0
        # StartCycle
        ready = self._poll(0.0)
        if self.monitor is not None and self._monitor_has_news(ready):
            self.monitor.poll_accept()
        if self.config.sync:
            self._sync_start_cycle(ready)
        else:
            self._accept_and_read(ready)
        self._join_pending = False
        if monitor_cycle and self.monitor is not None:
            self.monitor.read_trainer_commands()
        self._run_soon()
        if self._stop.is_set():
            return
        # SenseAgent
        for conn in list(self._conns.values()):
            frame = conn.next_frame if conn.next_frame is not None else (
                conn.last_frame if conn.record.killed else None)
            if frame is not None:
                conn.send_frame(frame)
                conn.last_frame = frame
                conn.next_frame = None
        # Step
        says = self._pre_physics()
        t0 = time.perf_counter()
        self.world.step_cycle()
        self.physics_wall_s += time.perf_counter() - t0
        self.cycle += 1
        self.clock.advance()
        if self.frame_dumper is not None:
            self.frame_dumper.after_cycle(self.cycle)
        self._game_update()
        # EndCycle
        self._compute_perceptions(says)
        if monitor_cycle and self.monitor is not None and not self._stop.is_set():
            self.monitor.send_updates()
        for conn in list(self._conns.values()):
            if conn.eof:
                self._disconnect(conn)
        if self.config.realtime:
            self._wait_realtime()

    # --- StartCycle helpers ------------------------------------------------------------------
    def _sync_start_cycle(self, ready: set[Any]) -> None:
        """Sync mode's StartCycle, as rcssserver3d's ``AgentControl::StartCycle`` loop.

        Each pass waits up to ``StubConfig.sync_read_timeout_s`` (the real server's 1 s
        ``mReadTimeout``) for data from any connected agent, reads what is there, then accepts new
        agents; the loop ends when every agent is synced (:meth:`_all_synced`). So a cycle in which
        no agent sends anything takes that long even while every agent is still in its first
        perceptor cycles (an agent that waits for a perception before it speaks gets one cycle per
        second), and it goes on until each agent past those cycles sent ``(syn)``.
        """
        while not self._stop.is_set():
            if self._conns and not _has_agent_data(ready) and self._sockets is not None:
                for conn in self._conns.values():
                    conn.flush()
                self._sockets.wait_for_agents(self.config.sync_read_timeout_s, self._stop)
                ready = self._poll(0.0)
            self._accept_and_read(ready)
            if self.monitor is not None and self._monitor_has_news(ready):
                self.monitor.poll_accept()
            if self._all_synced():
                return
            ready = self._poll(0.0)

    def _wait_readable(self, timeout_s: float) -> None:
        if self._sockets is not None:
            self._sockets.wait_readable(timeout_s)

    def _poll(self, timeout_s: float) -> set[Any]:
        """Readable keys (agent id, ``AGENT_LISTENER``, ``MONITOR_LISTENER``) within ``timeout_s``."""
        return self._sockets.poll(timeout_s) if self._sockets is not None else set()

    def _monitor_has_news(self, ready: set[Any]) -> bool:
        return self._sockets is None or self._sockets.monitor_may_have_news(ready)

    def _accept_and_read(self, ready: set[Any] | None = None) -> None:
        """Read every agent's pending frames, then accept pending agents (rcssserver3d's order:
        ``NetControl::StartCycle`` reads, then accepts, so a new agent's first frames are read on
        the next pass).

        ``ready`` (from :meth:`_poll`): only the sockets in it are read (and the listener accepted
        from only if it is in it). None: try them all.
        """
        assert self._sockets is not None
        for conn in list(self._conns.values()):
            if conn.closed or conn.eof:
                continue
            conn.flush()
            if ready is not None and conn.record.agent_id not in ready:
                continue
            try:
                frames = conn.read_frames()
            except FrameError as exc:
                log.warning("agent %d (%s): %s: disconnecting it", conn.record.agent_id, conn.peer, exc)
                self._disconnect(conn)
                continue
            if frames:
                conn.handle_frames(frames, self._set_joint_velocity, self.world.set_joint_velocities)
            if conn.eof:
                self._disconnect(conn)
        if ready is None or AGENT_LISTENER in ready:
            for sock, peer in self._sockets.accept_all():
                self._add_connection(sock, peer)

    def _set_joint_velocity(self, rid: int, perceptor: str, speed_rad_s: float) -> None:
        self.world.set_joint_velocity(rid, perceptor, speed_rad_s)

    def _add_connection(self, sock: Any, peer: str) -> int:
        assert self._sockets is not None
        aid = self._next_agent_id
        self._next_agent_id += 1
        rec = AgentRecord(agent_id=aid, robot_id=None, robot_type=0, unum=None, team_side=None, team_name=None,
                          killed=False, connected_order=aid)
        conn = AgentConnection(sock=sock, peer=peer, record=rec, max_frame_bytes=self.config.max_frame_bytes,
                               max_backlog_bytes=self.config.max_send_backlog_bytes)
        self._conns[aid] = conn
        self.agents.append(rec)
        self._sockets.watch_agent(sock, aid)
        log.info("agent %d connected from %s", aid, peer)
        return aid

    def _disconnect(self, conn: AgentConnection) -> None:
        rec = conn.record
        if conn.closed and rec.agent_id not in self._conns:
            return
        how = "in the middle of a frame" if conn.mid_frame() else "cleanly"
        if self._sockets is not None:
            self._sockets.forget_agent(conn.sock)
        conn.close()
        self._conns.pop(rec.agent_id, None)
        if rec.robot_id is not None:
            self.world.remove_robot(rec.robot_id)
            rec.robot_id = None
            self.structure_version += 1
        self._release_team(rec)
        try:
            self.agents.remove(rec)
        except ValueError:
            pass
        log.info("agent %d (%s) disconnected %s", rec.agent_id, conn.peer, how)

    def _all_synced(self) -> bool:
        """rcssserver3d's ``AgentsAreSynced``: every connection, with a robot or not, has sent
        ``(syn)`` since its last perception or is in its first 4 perceptor cycles. A connection that
        never builds a robot (it cannot send a valid ``(syn)``) stalls the loop after those 4
        cycles, as on the real server, until it disconnects. Not waited for: connections being
        closed, and agents removed by the trainer's ``kill`` (their socket stays open)."""
        for conn in self._conns.values():
            if conn.record.killed or conn.eof or conn.closed:
                continue
            if conn.perceptor_cycles < 5 or conn.synced:
                continue
            return False
        return True

    # --- Step helpers ------------------------------------------------------------------------
    def _pre_physics(self) -> list[tuple[AgentConnection, str]]:
        """Realise scene, init and beam requests in connection order; collect says."""
        says: list[tuple[AgentConnection, str]] = []
        for conn in list(self._conns.values()):
            rec = conn.record
            if conn.pending_scene is not None:
                rtype = conn.pending_scene
                conn.pending_scene = None
                rec.robot_id = self.world.add_robot(rtype, pos_m=BUILD_POS_M, yaw_deg=0.0)
                rec.robot_type = rtype
                conn.robot_just_built = True
                self.structure_version += 1
                log.info("agent %d: robot type %d created (robot %d)", rec.agent_id, rtype, rec.robot_id)
            if rec.robot_id is None:
                continue
            if conn.pending_init is not None:
                self._realise_init(conn, conn.pending_init)
                conn.pending_init = None
            if conn.pending_beam is not None:
                self._realise_beam(conn, conn.pending_beam)
                conn.pending_beam = None
            if conn.pending_say is not None:
                if rec.team_name is not None:
                    says.append((conn, conn.pending_say))
                else:
                    conn.warn_once("say-noteam", "say before a successful init is ignored")
                conn.pending_say = None
        return says

    def _realise_init(self, conn: AgentConnection, req: InitRequest) -> None:
        rec = conn.record
        assert rec.robot_id is not None
        conn.initialised = True
        self.structure_version += 1  # init recolours the meshes: the monitor resends the full scene
        side = self.game.team_side_for(req.team_name) if req.team_name else None
        unum = claim_unum(self.agents, side, req.unum) if side is not None else None
        if side is None or unum is None:
            if side is not None and not any(r.team_side == side for r in self.agents if r is not rec):
                self.game.release_team(side)
            log.warning("agent %d: init %s failed (team %r, unum %d): robot put at %s with team none",
                        rec.agent_id, req, req.team_name, req.unum, FAILED_INIT_POS_M)
            self.world.place_robot(rec.robot_id, FAILED_INIT_POS_M, yaw_deg=init_yaw_deg("left"))
            return
        rec.unum = unum
        rec.team_side = side
        rec.team_name = req.team_name
        conn.report_team = True
        pos = init_position(side, self._init_slots[side])
        self._init_slots[side] += 1
        self.world.place_robot(rec.robot_id, pos, yaw_deg=init_yaw_deg(side))
        log.info("agent %d: init unum %d team %s (%s) at (%.2f, %.2f, %.2f)", rec.agent_id, unum, req.team_name,
                 side, *pos)

    def _release_team(self, rec: AgentRecord) -> None:
        release_team(rec, self.agents, self.game)

    def _realise_beam(self, conn: AgentConnection, req: BeamRequest) -> None:
        rec = conn.record
        assert rec.robot_id is not None
        if self.game.play_mode not in BEAM_PLAY_MODES:
            return  # silently ignored in every other mode (docs/server-facts.md §4.3)
        pos, yaw = beam_pose(req, rec.team_side, self.config, self.rng)
        self.world.place_robot(rec.robot_id, pos, yaw_deg=yaw)

    def _game_update(self) -> None:
        game = self.game
        game.advance(CYCLE_S)
        if game.play_mode == "BeforeKickOff":
            bp = self.world.ball_pos_m
            if abs(bp[0]) > 1e-9 or abs(bp[1]) > 1e-9 or abs(bp[2] - BALL_RADIUS_M) > 1e-6:
                self.world.set_ball(pos_m=(0.0, 0.0, BALL_RADIUS_M), vel_m_s=(0.0, 0.0, 0.0))
        if self.referee is not None:
            robots = [RobotView(r.team_side, self._torso_pos(r.robot_id)) for r in self.agents
                      if r.robot_id is not None]
            new_ball = self.referee.update(game, self.world.ball_pos_m, robots)
            if new_ball is not None:
                self.world.set_ball(pos_m=new_ball, vel_m_s=(0.0, 0.0, 0.0))

    def _torso_pos(self, rid: int) -> tuple[float, float, float]:
        p = self.world.torso_pos_m(rid)
        return (float(p[0]), float(p[1]), float(p[2]))

    def _wait_realtime(self) -> None:
        self._deadline += CYCLE_S
        now = time.monotonic()
        if self._deadline < now - CYCLE_S:
            self._deadline = now  # fell behind: drop the backlog, like SimSpark's adjust-speed
            return
        left = self._deadline - now
        if left > 0:
            self._stop.wait(left)

    # --- EndCycle ----------------------------------------------------------------------------
    def _compute_perceptions(self, says: list[tuple[AgentConnection, str]]) -> None:
        conns = list(self._conns.values())
        hears = hears_for(conns, says, self.game.game_time_s, self._torso_pos)
        assemble_perceptions(conns, self.game, self.world, self.vision, self, self.sim_time_s, hears)
