"""A trial session: one server, one agent walking the gait under test, one monitor client,
all driven cycle by cycle from one thread.

The agent (``agent.loop.AgentSession`` with a ``WalkBehaviour``) answers every perception
with one frame (``(syn)`` included: the server must run in sync mode); after each cycle the
monitor client applies whatever monitor frames arrived. Waits are for conditions read back
from the monitor or the agent's perceptions, counted in cycles — never fixed sleeps.

Trial protocol (works against rcssserver3d and against the stub):

1. ``(playMode BeforeKickOff)``, ``(agent … (move X Y Z ROT))`` to the start, checked against
   the pose read back (retried), then ``settle_s`` of standing while the agent holds its stand.
   The settle begins with a two-cycle nudge of the head (:class:`WakeNudge`): the real server
   leaves a moved robot hanging where it was placed until a hinge gets a non-zero command, and
   the stand's hold commands are 0 once its joints are at their targets, so without the nudge
   the robot dropped 2.5 cm as the walk began instead of standing at its start.
2. ``(time 0)(playMode PlayOn)(ball …)`` — the ball is parked out of the robot's way, the game
   time reset so half time never interrupts. The walk starts at the agent's first PlayOn
   perception.
3. Every monitor frame the judge checks fall (torso up z < 0.6 or z < 0.25 m), time and
   the wall margin; then ``(playMode BeforeKickOff)``: the agent returns to its stand.

On the stub, step 1 is one tfswalk extension command instead,
``(tfswalkStandReset NAME (unum N)(team T)(pos X Y)(rot R)(settle C)(ball …)(joints …))``,
sent in the same frame as PlayOn: the stub resets the whole world to a canonical state — the
robot in the agent's stand pose at the (jittered) start, soles on the ground, zero
velocities and commands, settled for ``settle_s`` with the motors holding still — and drops
the agent's reply to the perception of the old state. A trial's result then depends on its
gait and start alone: the same on every stub, whatever ran before (independent trials, and
GA runs that reproduce across workers and resumes), for about 15 ms of overhead.
"""

from __future__ import annotations

import dataclasses
import logging
import time
from collections.abc import Callable, Iterator
from typing import Any

from agent.behaviours.base import Action
from agent.behaviours.walk import WalkBehaviour
from agent.gait.gait_file import Gait, gait_from_dict
from agent.loop import AgentConfig, AgentSession
from agent.protocol.framing import ConnectionClosed
from agent.protocol.scene_graph.snapshot import AgentPose, MonitorSnapshot
from agent.protocol.timing import CYCLE_S
from agent.protocol.trainer_commands import (
    agent_move_command,
    ball_command,
    heading_to_move_rot,
    play_mode_command,
    stand_reset_command,
    time_command,
)
from agent.robot_types import place_height_m
from trainer.engines.monitor_client import MonitorClient, pose_matches
from trainer.trials.fitness import TrialResult, is_fallen
from trainer.trials.judges import MAX_EXTRA_PERCEPTIONS, make_judge
from trainer.workers.worker_spec import ServerAddress, WorkerSpec

log = logging.getLogger(__name__)

#: Placement tolerance when the pose is read back (the league's UT check: 5 cm, 5 deg).
PLACE_TOL_M = 0.05
PLACE_TOL_DEG = 5.0
#: a placed robot is upright (the move resets its orientation): a fallen one left at the spot is not placed
PLACE_MIN_UP_Z = 0.9
#: Placements (each with its settle) a real-server trial tries until the settled robot stands; after
#: the last one the trial is walked anyway (a gait whose stand pose cannot hold the robot falls at
#: the start, which is its result)
SETTLE_ATTEMPTS = 3
#: A real-server trial judged fallen this soon after PlayOn (s) started from a robot that was already
#: down (no gait topples a standing NAO in 0.2 s; the monitor frame that showed it standing after its
#: settle can lag the robot); such a trial is walked again, up to ``START_ATTEMPTS`` times in all
START_FALL_MAX_S = 0.2
START_ATTEMPTS = 3
#: Cycles without any perception after which the server counts as hung.
STEP_TIMEOUT_S = 10.0
#: Torso height a move places a type-0 robot at (the server's AgentRadius), m; other types:
#: ``agent.robot_types.place_height_m``.
PLACE_Z_M = 0.4
#: How long a closed connection waits for the own real server's process to end before it counts as alive, s.
DEATH_WAIT_S = 2.0
#: How long the reconnect to a given server that closed the connection keeps trying (a server being
#: restarted on its ports takes a moment: until then it refuses, or accepts and closes at once), s.
RECONNECT_WINDOW_S = 10.0
#: Pause between two connection attempts within that window, s.
RECONNECT_RETRY_S = 0.25
#: Cycles one placement attempt waits for the moved pose on the monitor stream before the move is
#: sent again. The real server (sync mode, real time off) shows the move 19-29 cycles after it was
#: sent (``bench/bench_real_path.py``: its monitor frames arrive in bursts); the 40 cycles waited
#: before made a loaded machine re-send moves that were on their way.
PLACE_WAIT_CYCLES = 150
#: Name of the saved start state on a stub.
START_STATE = "tfswalk_trial_start"


class ServerSettingsError(RuntimeError):
    """A real server is not configured the way training needs (sync on, real time off)."""


class ServerLost(RuntimeError):
    """A given server (an address, not started by this session) failed a trial and did not take a
    reconnect, or an own real server failed and no new one starts: the worker gives it up."""


#: What a given server's closed connection most likely means (a session cannot see its process).
CLOSED_BY_GIVEN_SERVER = ("the server closed the connection: did it crash (see its log) or is it not in "
                          "sync mode?")


class WakeNudge:
    """A behaviour (the trial's walk) whose next two actions can carry a small head-yaw nudge.

    :meth:`nudge` adds +``NUDGE_RAD_S`` then -``NUDGE_RAD_S`` on ``he1`` (0.02 rad/s over one cycle
    each: 0.02 deg there and back): a non-zero hinge command re-enables a robot the real server's
    auto-disable froze after a trainer ``move``. Everything else is the wrapped behaviour's."""

    NUDGE_RAD_S = 0.02

    def __init__(self, inner: Any) -> None:
        self.inner = inner
        self.pending = 0

    def __getattr__(self, name: str) -> Any:
        return getattr(self.inner, name)

    def nudge(self) -> None:
        self.pending = 2

    def act(self, world: Any) -> Action:
        action = self.inner.act(world)
        if not self.pending:
            return action
        self.pending -= 1
        speeds = dict(action.joint_speeds_rad_s)
        speeds["he1"] = speeds.get("he1", 0.0) + (self.NUDGE_RAD_S if self.pending else -self.NUDGE_RAD_S)
        return Action(joint_speeds_rad_s=speeds)


class TrialSession:
    """Own one server + agent + monitor; ``evaluate(genes, jitter)`` runs one trial."""

    def __init__(self, spec: WorkerSpec) -> None:
        self.spec = spec
        self.template: Gait = gait_from_dict(spec.gait_template, where="gait template")
        self.behaviour = WalkBehaviour(self.template, robot_type=spec.robot_type)
        self._waker = WakeNudge(self.behaviour)
        #: the torso height (m) the last real-server settle ended at (None on the stub)
        self.settled_z_m: float | None = None
        #: real-server trials whose settled robot was down, so placed again (``SETTLE_ATTEMPTS``)
        self.settle_retries = 0
        #: real-server trials walked again because the robot was down at the start (``START_FALL_MAX_S``)
        self.start_retries = 0
        self._stub: Any = None
        #: the own real rcssserver3d (``trainer.engines.rcssserver3d.RealServer``) when ``spec.rcssserver3d`` names one
        self._real: Any = None
        self._agent: AgentSession | None = None
        self._monitor: MonitorClient | None = None
        self._address: ServerAddress | None = spec.server
        self._team = "Left"
        self._unum = 0
        self._start_saved_for: tuple[float, float, float] | None = None
        self._settled_xy: tuple[float, float] = spec.trial.start_xy_m
        self._settled_heading_deg = spec.trial.heading_deg
        self.trials_run = 0
        self.server_restarts = 0
        self._genes: tuple[float, ...] = tuple(self.template.genes)
        self._outbox: list[str] = []
        #: the own stub's physics variant (``--physics`` items; () = the stub args' own physics)
        self._physics: tuple[str, ...] = ()
        #: optional ``agent.recording.TrajectoryRecorder``: targets vs measured leg angles while walking
        self.recorder: Any = None

    @property
    def is_stub(self) -> bool:
        return self.spec.server is None and self.spec.rcssserver3d is None

    @property
    def owns_real_server(self) -> bool:
        """Whether this session starts (and replaces) its own real rcssserver3d."""
        return self.spec.server is None and self.spec.rcssserver3d is not None

    @property
    def real_server(self) -> Any:
        """The own real server running now (``trainer.engines.rcssserver3d.RealServer``), or None."""
        return self._real

    # -- lifecycle ---------------------------------------------------------------------
    def open(self) -> None:
        if self._agent is not None:
            return
        if self.is_stub:
            from server_stub.launcher import StubProcess

            log_path = None
            if self.spec.log_dir:
                log_path = f"{self.spec.log_dir}/stub-{id(self):x}-{self.server_restarts}.log"
            physics_args = tuple(arg for item in self._physics for arg in ("--physics", item))
            self._stub = StubProcess.start(extra_args=self.spec.stub.args() + physics_args, log_path=log_path)
            self._address = ServerAddress(self._stub.host, self._stub.agent_port, self._stub.monitor_port)
        elif self.owns_real_server and self._real is None:
            self._real = self._start_real_server()
            self._address = ServerAddress(self._real.host, self._real.agent_port, self._real.monitor_port)
        addr = self._address
        assert addr is not None
        self._monitor = MonitorClient(addr.host, addr.monitor_port, timeout_s=10.0)
        cfg = AgentConfig(host=addr.host, port=addr.agent_port, team=self.spec.team, unum=0,
                          robot_type=self.spec.robot_type, sync=True, perception_timeout_s=STEP_TIMEOUT_S)
        self._agent = AgentSession(cfg, self._waker)
        self._agent.connect()
        world = self._agent.world
        self._run_until(lambda: world.unum is not None, max_cycles=200, what="the server assigning a unum")
        self._unum = int(world.unum or 0)
        self._team = "Left" if world.team_side == "left" else "Right"
        self._run_until(lambda: self._pose() is not None, max_cycles=200, what="the robot in the monitor stream")
        if not self.is_stub and self.spec.check_server_settings:
            check_sync_and_fast(self._agent)
        self._start_saved_for = None

    def close(self) -> None:
        if self._agent is not None:
            self._agent.close()
            self._agent = None
        if self._monitor is not None:
            self._monitor.close()
            self._monitor = None
        if self._stub is not None:
            self._stub.stop()
            self._stub = None
        if self._real is not None:
            self._real.stop()
            self._real = None

    def restart(self) -> None:
        """Throw away the connections (and the own stub or real server) and start again."""
        self.close()
        self._outbox = []
        self.server_restarts += 1

    def _start_real_server(self) -> Any:
        """A new own rcssserver3d on checked-free ports, in a new run directory (under ``spec.log_dir``
        when given, where its log stays; else a temporary one)."""
        import tempfile
        from pathlib import Path

        from trainer.engines.rcssserver3d import Rcssserver3dInstall, RealServer

        run_dir = None
        if self.spec.log_dir:
            base = Path(self.spec.log_dir) / "rcssserver3d"
            base.mkdir(parents=True, exist_ok=True)
            run_dir = tempfile.mkdtemp(prefix="server-", dir=base)
        return RealServer.start(Rcssserver3dInstall.from_executable(self.spec.rcssserver3d or ""), run_dir=run_dir)

    def failure_cause(self, exc: BaseException) -> str:
        """What made a trial fail, in words: an own real server that died says so with its exit
        status and the end of its log; a given server that closed the connection gets
        :data:`CLOSED_BY_GIVEN_SERVER`; anything else is the error itself."""
        real = self._real
        if real is not None and real.ended_within(DEATH_WAIT_S if isinstance(exc, ConnectionError) else 0.0):
            return real.death_text()
        if self.spec.server is not None and isinstance(exc, (ConnectionClosed, ConnectionResetError, BrokenPipeError)):
            return CLOSED_BY_GIVEN_SERVER
        return str(exc) or type(exc).__name__

    def recover(self, exc: BaseException) -> str:
        """After a failed trial (``exc``): restart what this session owns (an own real server: a new
        one, started at once), or reconnect to a given server; returns one line (more for a dead
        server's log) saying what happened and what was done. A given server that does not take the
        reconnect, or an own real server whose replacement does not start, raises :class:`ServerLost`."""
        cause = self.failure_cause(exc)
        self.restart()
        if self.spec.server is not None:
            deadline = time.monotonic() + RECONNECT_WINDOW_S
            while True:
                try:
                    self.open()
                    break
                except (ConnectionError, OSError, TimeoutError) as again:
                    self.close()
                    if time.monotonic() + RECONNECT_RETRY_S >= deadline:
                        raise ServerLost(f"server {self.spec.server} dropped after a failed reconnect: {cause} "
                                         f"(the reconnect, for {RECONNECT_WINDOW_S:g} s: "
                                         f"{self.failure_cause(again)})") from again
                    time.sleep(RECONNECT_RETRY_S)  # the server is not back on its ports yet
                except Exception as again:
                    self.close()
                    raise ServerLost(f"server {self.spec.server} dropped after a failed reconnect: {cause} "
                                     f"(the reconnect: {self.failure_cause(again)})") from again
            return f"{cause}; reconnected to {self.spec.server}, repeating the trial"
        if self.owns_real_server:
            from trainer.engines.rcssserver3d import Rcssserver3dError

            try:
                self.open()
            except Rcssserver3dError as again:  # a server that cannot start: a setup problem, not bad luck
                self.close()
                raise ServerLost(f"{cause}\na new rcssserver3d did not start either: {again}") from again
            except Exception as again:
                self.close()
                return f"{cause}; the new rcssserver3d failed too ({self.failure_cause(again)}): trying again"
            real = self._real
            return (f"{cause}\nreplaced by a new rcssserver3d (pid {real.pid}, agents {real.agent_port}, monitor "
                    f"{real.monitor_port}, run directory {real.run_dir}); repeating the trial")
        return f"{cause}; restarting the stub"

    # -- cycle driving -------------------------------------------------------------------
    def _cycle(self) -> int:
        """One server cycle: the agent answers its perception (queued trainer commands go out
        just before its ``(syn)``), then the monitor frames that arrived are applied. Returns
        how many monitor frames were applied."""
        agent, monitor = self._agent, self._monitor
        assert agent is not None and monitor is not None
        if not agent.step(timeout_s=STEP_TIMEOUT_S, before_reply=self._flush):
            raise TimeoutError(f"no perception for {STEP_TIMEOUT_S:g} s: the server looks hung")
        if self.recorder is not None and self.behaviour.walking:
            self.recorder.record(agent.world, self.behaviour)
        return monitor.poll(0.0)

    def _flush(self) -> None:
        if self._outbox and self._monitor is not None:
            self._monitor.send_commands(self._outbox)
            self._outbox = []

    def _run_until(self, cond: Callable[[], bool], max_cycles: int, what: str) -> int:
        for n in range(max_cycles):
            if cond():
                return n
            self._cycle()
        if cond():
            return max_cycles
        raise TimeoutError(f"gave up after {max_cycles} cycles waiting for {what}")

    def _pose(self) -> AgentPose | None:
        snap: MonitorSnapshot | None = self._monitor.latest if self._monitor else None
        if snap is None:
            return None
        return snap.agents.get((self._team, self._unum))

    def _send(self, *commands: str) -> None:
        """Queue trainer commands; they go out in one frame before the agent's next ``(syn)``."""
        self._outbox.extend(commands)

    # -- placing -----------------------------------------------------------------------
    def _place(self, x_m: float, y_m: float, heading_deg: float, attempts: int = 3) -> None:
        """Move the robot to (x, y, heading) in BeforeKickOff and wait until a monitor frame shows it
        there upright. Every frame since the move counts, not only the newest: the real server's
        stream comes in bursts, and a robot whose stand pose cannot hold it (a deep crouch) may be
        down again by the newest frame of the burst that showed it placed."""
        rot = heading_to_move_rot(heading_deg)
        for attempt in range(1, attempts + 1):
            if self._monitor is not None:
                self._monitor.pop_snapshots()  # frames from before this move prove nothing
            self._send(play_mode_command("BeforeKickOff"),
                       agent_move_command(self._unum, self._team, x_m, y_m,
                                          place_height_m(self.spec.robot_type), rot))

            try:
                self._run_until(lambda: self._placed_since_move(x_m, y_m, heading_deg),
                                max_cycles=PLACE_WAIT_CYCLES, what="the placement")
                return
            except TimeoutError:  # a fallen robot on the real server often needs a second move: INFO for that one
                log.log(logging.INFO if attempt == 1 else logging.WARNING,
                        "placement at (%.3f, %.3f, %.1f deg) not confirmed (attempt %d of %d)", x_m, y_m,
                        heading_deg, attempt, attempts)
        raise TimeoutError(f"could not place the robot at ({x_m:.3f}, {y_m:.3f}) heading {heading_deg:.1f} deg")

    def _settle(self) -> None:
        world = self._agent.world if self._agent else None
        assert world is not None
        self._run_until(lambda: world.play_mode == "BeforeKickOff", max_cycles=20, what="BeforeKickOff")
        self._waker.nudge()  # wake the robot the move left hanging (see the module docstring)
        for _ in range(max(1, round(self.spec.trial.settle_s / CYCLE_S))):
            self._cycle()
        p = self._pose()
        if p is not None:
            self._settled_xy = (float(p.pos_m[0]), float(p.pos_m[1]))
            self._settled_heading_deg = float(p.yaw_deg)
            self.settled_z_m = float(p.pos_m[2])

    def _prepare_start(self, jitter: tuple[float, float, float]) -> list[str]:
        """Get the robot to the settled start; returns the commands to send with PlayOn."""
        trial = self.spec.trial
        sx, sy = trial.start_xy_m
        dx, dy, dh = jitter
        if not self.is_stub:
            for attempt in range(1, SETTLE_ATTEMPTS + 1):
                self._place(sx + dx, sy + dy, trial.heading_deg + dh)
                self._settle()
                if self._standing():
                    return []
                self.settle_retries += 1
                log.log(logging.INFO if attempt < SETTLE_ATTEMPTS else logging.WARNING,
                        "the robot was down after the settle (attempt %d of %d)%s", attempt, SETTLE_ATTEMPTS,
                        ": placing it again" if attempt < SETTLE_ATTEMPTS else ": walking the trial anyway")
            return []
        # the stub: one command puts the robot into a canonical standing state at the
        # (jittered) start, bit-identical on every stub whatever ran before
        joints = self.behaviour.stand_pose_deg(Gait.from_genes(list(self._genes), self.template))
        self._settled_xy = (sx + dx, sy + dy)
        self._settled_heading_deg = trial.heading_deg + dh
        return [stand_reset_command(START_STATE, self._unum, self._team, sx + dx, sy + dy,
                                    heading_to_move_rot(trial.heading_deg + dh), joints,
                                    round(trial.settle_s / CYCLE_S), trial.ball_park_m)]

    def _standing(self) -> bool:
        """The newest monitor frame shows the robot not fallen by the trial's rule (``is_fallen``).

        Without this check a robot that went down while it settled was judged fallen at the first
        frame after PlayOn (0.04 s), a fall the gait never made."""
        p = self._pose()
        return p is not None and not is_fallen(float(p.up_z), float(p.pos_m[2]))

    def _placed_since_move(self, x_m: float, y_m: float, heading_deg: float) -> bool:
        """A frame read since the last pop shows the torso upright at (x, y, heading) (the tolerances
        of :meth:`MonitorClient.place_agent`)."""
        if self._monitor is None:
            return False
        for snap in self._monitor.pop_snapshots():
            p = snap.agents.get((self._team, self._unum))
            if (p is not None and p.up_z >= PLACE_MIN_UP_Z
                    and pose_matches(p, x_m, y_m, PLACE_TOL_M, heading_deg, PLACE_TOL_DEG)):
                return True
        return False

    # -- one trial -------------------------------------------------------------------------
    def use_physics(self, variant: str) -> None:
        """Walk the next trials under the stub physics ``variant`` (``"K=V;K=V"``, "" = the stub args' own
        model; ``server_stub.physics.params``): the own stub is restarted with it when it differs.
        ``ValueError`` for a bad setting, or for a variant on a given server (its physics is its own)."""
        from server_stub.physics.params import physics_variant_items

        items = physics_variant_items(variant)
        if items and not self.is_stub:
            raise ValueError(f"physics variant {variant!r} needs the trainer's own stubs, not a given server")
        if items != self._physics:
            self.close()
            self._physics = items

    def evaluate(self, genes: tuple[float, ...] | list[float], jitter: tuple[float, float, float] = (0.0, 0.0, 0.0)
                 ) -> TrialResult:
        """Walk ``genes`` (ch, ck, A, B, C, ω) from the (jittered) start; returns the judged result."""
        self.open()
        t_wall = time.perf_counter()
        gait = Gait.from_genes(list(genes), self.template)
        self._genes = tuple(float(g) for g in genes)
        self.behaviour.set_gait(gait)
        trial = self.spec.trial
        agent = self._agent
        assert agent is not None
        world = agent.world
        for attempt in range(1, START_ATTEMPTS + 1):
            pre = self._prepare_start(tuple(float(j) for j in jitter))  # type: ignore[arg-type]
            self._monitor.pop_snapshots()  # type: ignore[union-attr]  # frames of earlier trials are no samples
            self._send(*pre, time_command(0.0), play_mode_command("PlayOn"),
                       ball_command(trial.ball_park_m, (0, 0, 0)))
            self._run_until(lambda: world.play_mode == "PlayOn", max_cycles=20, what="PlayOn")
            result = self._walk()
            self._send(play_mode_command("BeforeKickOff"))
            # the walk behaviour resets (and takes the next gait) when it sees the mode leave PlayOn
            self._run_until(lambda: world.play_mode != "PlayOn", max_cycles=20, what="the end of PlayOn")
            if self.is_stub or not _down_at_start(result) or attempt == START_ATTEMPTS:
                break
            self.start_retries += 1
            log.info("the robot was down %.2f s after PlayOn, before the gait could fell it (attempt %d of %d): "
                     "starting the trial again", result.fall_time_s, attempt, START_ATTEMPTS)
        self.trials_run += 1
        return dataclasses.replace(result, wall_time_s=time.perf_counter() - t_wall)

    def _walk(self) -> TrialResult:
        """Walk until the trial's judge (``trial.judge``, see ``trainer.trials.judges``) calls the end."""
        trial = self.spec.trial
        judge = make_judge(trial, self._settled_xy, self._settled_heading_deg)
        world = self._agent.world  # type: ignore[union-attr]

        def perceive() -> None:
            if world.play_mode == "PlayOn" and world.game_time_s is not None:
                judge.perceive(world.game_time_s, world.foot_forces)

        perceive()  # the first PlayOn perception (the one that ended the wait for PlayOn)
        for t_s, pose in self._walk_samples(trial.duration_s, on_cycle=perceive):
            if judge.update(t_s, pose.pos_m, pose.up_z):
                break
        for _ in range(MAX_EXTRA_PERCEPTIONS):  # the perceptions up to the last judged frame lag it
            if not judge.wants_perceptions():
                break
            self._cycle()
            perceive()
        return judge.result()

    def _walk_samples(self, duration_s: float,
                      on_cycle: Callable[[], None] | None = None) -> Iterator[tuple[float, Any]]:
        """(game time, torso pose) of every monitor frame of the walk, in stream order.

        The trial clock is the game time of the monitor frames (set to 0 with PlayOn), not
        the agent's: which perception a monitor frame arrives with depends on the operating
        system's scheduling, the frames' own content does not — so the judged trial is the
        same whatever the timing. Stops after ``duration_s`` plus a margin of cycles.
        ``on_cycle`` runs after every agent cycle (for per-perception samples).
        """
        assert self._monitor is not None
        max_cycles = int(duration_s / CYCLE_S) + 100
        for _ in range(max_cycles):
            self._cycle()
            if on_cycle is not None:
                on_cycle()
            for snap in self._monitor.pop_snapshots():
                if snap.play_mode != "PlayOn":
                    continue
                pose = snap.agents.get((self._team, self._unum))
                if pose is not None:
                    yield float(snap.game_time_s), pose


def _down_at_start(result: TrialResult) -> bool:
    """The trial ended in a fall within ``START_FALL_MAX_S`` of PlayOn."""
    return bool(result.fell and result.fall_time_s is not None and result.fall_time_s <= START_FALL_MAX_S)


def check_sync_and_fast(agent: AgentSession, probe_cycles: int = 100) -> None:
    """Refuse a real server that is not in sync mode with real time off.

    Sync mode: with the agent withholding ``(syn)`` the server must stop sending
    perceptions. Real time off: the sim time must advance much faster than wall time while
    the agent answers at once.
    """
    world = agent.world
    t_sim0, t_wall0 = world.sim_time_s or 0.0, time.perf_counter()
    for _ in range(probe_cycles):
        agent.step(timeout_s=STEP_TIMEOUT_S)
    sim_rate = ((world.sim_time_s or 0.0) - t_sim0) / max(1e-9, time.perf_counter() - t_wall0)
    if sim_rate < 2.0:
        raise ServerSettingsError(
            f"the server runs at {sim_rate:.1f}x real time: real-time mode looks ON. A tfswalk stub: start it "
            "without --realtime (tfswalk stub); an rcssserver3d: set $enableRealTimeMode = false in a copy of "
            "rcssserver3d.rb and start it with --script-path that copy (or let tfswalk start it: --real-server)")
    assert agent.conn is not None
    deadline = time.monotonic() + 0.3
    extra = 0
    while time.monotonic() < deadline:
        try:
            agent.conn.recv_frame(timeout_s=max(0.0, deadline - time.monotonic()))
            extra += 1
        except TimeoutError:
            break
    if extra > 2:
        raise ServerSettingsError(
            f"the server sent {extra} perceptions while the agent withheld (syn): sync mode looks OFF. "
            "A tfswalk stub: start it without --realtime; an rcssserver3d: set $agentSyncMode = true right before "
            "sparkSetupServer() in a copy of rcssserver3d.rb (mind a ~/.simspark/spark.rb)")
    if extra:
        agent.conn.send("(syn)")  # answer the perception we read unprocessed, so the server carries on
