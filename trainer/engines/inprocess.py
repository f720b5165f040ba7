"""One trial in one process: a NaoWorld, the agent's WalkBehaviour and a judge, with the server's timing.

The in-process twin of :class:`trainer.engines.session.TrialSession` (no sockets, no server process),
used by the renderer (``trainer/extras/render.py``), the Gymnasium environment (``trainer/extras/gym_env.py``)
and any in-process training path. What it reproduces of a trial on the trainer's own stub:

* **the start** — the stub's ``tfswalkStandReset``: :meth:`NaoWorld.stand_reset` with the walk
  behaviour's stand pose at the (jittered) trial start, the ball parked at the trial's
  ``ball_park_m``, ``settle_s`` of motors holding still; then PlayOn with the game time at 0.
  The cycle of the reset runs without a command (the stub drops the agent's reply to the
  perception of the old state).
* **the one-cycle pipeline delay** — the command answering the perception of state ``s(j)`` acts
  in the physics step that makes ``s(j + 2)``; motor commands stay in force until replaced,
  and they reach the physics as the server reads them from the agent's ``he`` effectors
  (:func:`wire_speeds`: clamped, 4 decimals).
* **the perceptions** — structured, not text: a :class:`agent.protocol.perceptors.Perception`
  with every number rounded to 2 decimals (Python's ``round(x, 2)`` gives the same float as
  parsing the server's ``%.2f``), the sim time and game time of the server's clocks, ``HJ`` in
  the server's joint order, ``FRP`` only for feet in contact; fed to the agent's own
  :class:`agent.world_model.WorldModel`. No ``See`` (the walk never looks; the trainer's own
  stubs run ``--no-vision``).
* **the judge** — the trial's (:func:`trainer.trials.judges.make_judge`), fed every perception's feet
  and, every second cycle starting with the state after the reset's cycle, the torso pose as
  the stub's monitor stream shows it (:class:`MonitorTorsoView`: re-sent only when it moved
  more than 5 mm, 6 significant digits; the game time written the same way).

So a trial here is the trial ``TrialSession`` walks on the trainer's own stub, bit for bit
(``tests/trainer/test_inprocess.py``; the committed paper run's trials included). One thing differs
and does not show: the stub's sim clock counts every cycle the server ran before the trial,
this one counts from the first :meth:`InProcessTrial.start`; the joint rates (finite
differences over the 2-decimal times) then differ in the last bits, which the commands'
4 decimals absorb (in every trial measured).

Frames: world x towards the right goal, y to the top touch line, z up (m); headings deg,
0 = world +x, counter-clockwise; the stand reset's yaw is the trainer's move ROT
(:func:`agent.protocol.trainer_commands.heading_to_move_rot`: heading - 90, wrapped to (-180, 180]).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass

import numpy as np

from agent.behaviours.walk import WalkBehaviour
from agent.field import heading_to_yaw_deg
from agent.gait.gait_file import Gait
from agent.protocol.decimals import clamp_round_decimals, round_decimals
from agent.protocol.effectors import HINGE_DECIMALS, clamp_hinge_speed, written_speed_limits
from agent.protocol.perceptors import Acceleration, ForceResistance, GyroRate, PerceivedGameState, Perception
from agent.protocol.scene_graph.writer import SLT_CHANGE_THRESHOLD
from agent.protocol.sexp import format_g
from agent.protocol.timing import CYCLE_S, MONITOR_EVERY_CYCLES
from agent.protocol.trainer_commands import heading_to_move_rot
from agent.robot_types import AGENT_RADIUS_M, joints_for_type
from agent.world_model import WorldModel
from server_stub.physics.model import DEFAULT_TIMESTEP_S
from server_stub.physics.params import DEFAULT_PHYSICS, PhysicsParams
from server_stub.physics.world import NaoWorld
from server_stub.rules.clock import ServerClock
from trainer.trials.fitness import TrialResult, is_fallen, to_trial_frame
from trainer.trials.judges import MAX_EXTRA_PERCEPTIONS, Judge, make_judge
from trainer.trials.trial_spec import TrialSpec

__all__ = ["PLAY_ON", "CycleState", "InProcessTrial", "perception_of", "wire_speeds"]

PLAY_ON = "PlayOn"


def _r2(v: np.ndarray | tuple[float, ...]) -> tuple[float, float, float]:
    a, b, c = round_decimals(v.tolist() if isinstance(v, np.ndarray) else [float(x) for x in v], 2)
    return (a, b, c)


def perception_of(world: NaoWorld, rid: int, joint_names: tuple[str, ...], sim_time_s: float,
                  game_time_s: float, play_mode: str, feet: bool = True) -> Perception:
    """The perception robot ``rid`` gets of the world's current state, as the stub writes it
    (2 decimals; ``joint_names`` in the server's ``HJ`` order; no ``See``, no ``hear``; no
    ``FRP`` at all when ``feet`` is False)."""
    angles = world.joint_angles_deg_list(rid)
    order = world.joint_names(rid)
    if order == joint_names:  # the world's order is the server's: no look-ups
        hj = dict(zip(joint_names, round_decimals(angles, 2), strict=True))
    else:
        by_name = dict(zip(order, angles, strict=True))
        hj = dict(zip(joint_names, round_decimals([float(by_name[n]) for n in joint_names], 2), strict=True))
    frp = {k: ForceResistance(k, _r2(c), _r2(f)) for k, (c, f) in world.foot_forces(rid).items()} if feet else {}
    # the gyro, the accelerometer and the two clocks rounded in one pass (the same round per number)
    gx, gy, gz, ax, ay, az, sim_r, game_r = round_decimals(
        [*world.gyro_deg_s(rid).tolist(), *world.accel_m_s2(rid).tolist(), sim_time_s, game_time_s], 2)
    return Perception(
        sim_time_s=sim_r,
        game_state=PerceivedGameState(game_time_s=game_r, play_mode=play_mode),
        gyro=GyroRate("torso", (gx, gy, gz)),
        accel=Acceleration("torso", (ax, ay, az)),
        joint_angles_deg=hj,
        foot_forces=frp,
    )


def wire_speeds(limit_rad_s: Mapping[str, float], speeds_rad_s: Mapping[str, float]) -> dict[str, float]:
    """Hinge speeds as the server reads them from the agent's ``he`` effectors: clamped by
    :func:`agent.protocol.effectors.clamp_hinge_speed` to each joint's written limit (``limit_rad_s``:
    :func:`~agent.protocol.effectors.written_speed_limits`) and rounded to the effector's
    :data:`~agent.protocol.effectors.HINGE_DECIMALS` (:func:`agent.protocol.decimals.round_decimals`:
    ``round`` bit for bit, the float the server parses from ``%.4f``; -0 is written 0)."""
    # clamp_hinge_speed's comparisons and the rounding in one pass (this runs for every joint every cycle)
    wired = clamp_round_decimals(map(float, speeds_rad_s.values()), map(limit_rad_s.__getitem__, speeds_rad_s),
                                 HINGE_DECIMALS)
    total = sum(wired)
    if total != total:  # a NaN among them (or +inf and -inf under infinite limits): clamp_hinge_speed's check
        for v in wired:
            clamp_hinge_speed(v, math.inf)
    return dict(zip(speeds_rad_s, wired, strict=True))


class MonitorTorsoView:
    """The torso pose a trainer reads from the stub's monitor stream: the torso transform of the
    scene graph (the world pose of the SimSpark ``torso`` part), sent in full after a reset and
    then only when one of its 16 entries moved more than the writer's ``SLT_CHANGE_THRESHOLD``
    since it was last sent, every number written with 6 significant digits (``%g``)."""

    def __init__(self) -> None:
        #: the 16 entries last sent (row by row), None: the next frame is a full state
        self._sent: list[float] | None = None
        self._seen: tuple[tuple[float, float, float], float] = ((0.0, 0.0, 0.0), 1.0)

    def full_state(self) -> None:
        """The next frame is a full state (the stub requests one after a stand reset)."""
        self._sent = None

    def frame(self, torso_world_4x4: np.ndarray) -> tuple[tuple[float, float, float], float]:
        """One monitor frame: the torso position (world, m) and up-vector z as the trainer reads them."""
        return self.frame_entries(torso_world_4x4.ravel().tolist())

    def frame_entries(self, now: list[float]) -> tuple[tuple[float, float, float], float]:
        """:meth:`frame` of the transform's 16 entries, row by row (``NaoWorld.body_part_pose_list``)."""
        sent = self._sent
        # |now - sent| > threshold for any entry, per entry as numpy compared them (plain floats: 16 numbers)
        if sent is None or [1 for a, b in zip(now, sent, strict=True) if abs(a - b) > SLT_CHANGE_THRESHOLD]:
            self._sent = now
            x, y, up_z, z = now[3], now[7], now[10], now[11]
            self._seen = ((float(format_g(x)), float(format_g(y)), float(format_g(z))), float(format_g(up_z)))
        return self._seen


@dataclass(frozen=True, slots=True)
class CycleState:
    """The trial after one cycle (world frame, m; ``game_time_s`` since PlayOn, s; ``distance_m`` /
    ``deviation_m`` in the trial frame from the start; ``fallen`` latched by the league's rule)."""

    game_time_s: float
    torso_pos_m: tuple[float, float, float]
    up_z: float
    distance_m: float
    deviation_m: float
    fallen: bool


class InProcessTrial:
    """One NAO on a :class:`NaoWorld` walking trials of ``trial`` (see the module docstring).

    Use :meth:`evaluate` for a judged trial (like ``TrialSession.evaluate``), or drive it:
    :meth:`start`, then :meth:`step` with any command (the behaviour's, or a policy's) per
    cycle, reading :attr:`world_model` (what the agent knows) and :meth:`torso` (the truth).
    ``world`` and ``robot_id`` are public for renderers and benchmarks.

    ``perceive_feet`` False: the perceptions carry ``FRP`` only while the trial's judge reads the
    feet (:attr:`trainer.trials.judges.Judge.reads_foot_forces`); the walk behaviour never reads them,
    so the judged results are the same, without the contact decoding per cycle (training's
    workers). True (the default): every perception has the stub's ``FRP``.
    """

    def __init__(self, template: Gait, trial: TrialSpec, robot_type: int = 0,
                 substep_s: float = DEFAULT_TIMESTEP_S, physics: PhysicsParams = DEFAULT_PHYSICS,
                 perceive_feet: bool = True) -> None:
        self.template = template
        self.trial = trial
        self.robot_type = robot_type
        self.joint_names: tuple[str, ...] = tuple(j.perceptor for j in joints_for_type(robot_type))
        self.world = NaoWorld(substep_s=substep_s, cycle_s=CYCLE_S, physics=physics)
        sx, sy = trial.start_xy_m
        self.robot_id = self.world.add_robot(robot_type, (sx, sy, AGENT_RADIUS_M),
                                             yaw_deg=heading_to_yaw_deg(trial.heading_deg))
        self._vmax = written_speed_limits(robot_type)
        self.behaviour = WalkBehaviour(template, robot_type)
        self.world_model = WorldModel(robot_type)
        #: server cycles run (the sim clock of the perceptions; the reset's settle is not counted)
        self.cycle = 0
        #: the perceptions' ``time now``: the server's 32-bit clock (``server_stub.rules.clock``)
        self.clock = ServerClock()
        self.game_time_s = 0.0
        #: cycles since PlayOn (the reset's cycle included)
        self.walk_cycles = 0
        self.start_xy: tuple[float, float] = (sx, sy)
        self.start_heading_deg = float(trial.heading_deg)
        self.judge: Judge | None = None
        self.monitor = MonitorTorsoView()
        self._torso_part = self.world.body_part_names(self.robot_id).index("torso")
        #: the judge has called the end of the trial
        self.judged = False
        self._queued: dict[str, float] = {}
        self._fell = False
        self.perceive_feet = perceive_feet
        self._feet = perceive_feet

    # ------------------------------------------------------------------ the start
    def start(self, gait: Gait | None = None, jitter: tuple[float, float, float] = (0.0, 0.0, 0.0),
              on_settle_cycle: Callable[[], None] | None = None) -> None:
        """The stub's stand reset at the trial start shifted by ``jitter`` (dx m, dy m, dheading deg),
        then PlayOn: afterwards :attr:`world_model` holds the first PlayOn perception.

        ``gait`` (default the template): the walk's gait; its stand pose is the start pose.
        ``on_settle_cycle`` runs after each settle cycle (a renderer films the stand).
        """
        gait = gait or self.template
        trial = self.trial
        dx, dy, dh = (float(j) for j in jitter)
        self.behaviour = WalkBehaviour(gait, self.robot_type)
        self.start_xy = (trial.start_xy_m[0] + dx, trial.start_xy_m[1] + dy)
        self.start_heading_deg = trial.heading_deg + dh
        w, rid = self.world, self.robot_id
        # the yaw the trainer's stand-reset command carries: its move ROT, wrapped to (-180, 180]
        # (the float of the wrapped angle can differ from heading - 90 in the last bit, and a walk is chaotic)
        w.stand_reset(rid, self.behaviour.stand_pose_deg(gait), self.start_xy,
                      heading_to_move_rot(self.start_heading_deg), settle_cycles=0, ball_pos_m=trial.ball_park_m)
        for _ in range(max(0, round(trial.settle_s / CYCLE_S))):
            w.step_cycle()  # what stand_reset's own settle does: motors holding still
            if on_settle_cycle is not None:
                on_settle_cycle()
        self.judge = make_judge(trial, self.start_xy, self.start_heading_deg)
        self._feet = self.perceive_feet or self.judge.reads_foot_forces
        self.monitor.full_state()
        self.world_model = WorldModel(self.robot_type)
        self._queued = {}
        self._fell = False
        self.judged = False
        self.game_time_s = 0.0
        self.walk_cycles = 0
        self._advance()  # the reset's cycle: no command (the reply to the old state is dropped)

    # ------------------------------------------------------------------ one cycle
    def step(self, command_rad_s: Mapping[str, float]) -> None:
        """One cycle: the command queued last cycle acts in this physics step, ``command_rad_s``
        (hinge speeds, perceptor names) is queued for the next; then the new perception."""
        applied, self._queued = self._queued, wire_speeds(self._vmax, command_rad_s)
        if applied:
            self.world.set_joint_velocities(self.robot_id, applied)
        self._advance()

    def _advance(self) -> None:
        self.world.step_cycle()
        self.cycle += 1
        now_s = self.clock.advance()
        self.game_time_s += CYCLE_S  # the stub's game clock: + one cycle per step in PlayOn
        self.walk_cycles += 1
        p = perception_of(self.world, self.robot_id, self.joint_names, now_s, self.game_time_s,
                          PLAY_ON, self._feet)
        self.world_model.update(p)
        # self.torso() with plain floats (the same products and sums)
        _, _, torso_z, _, qx, qy, _ = self.world.torso_pose_list(self.robot_id)
        if not self._fell and is_fallen(1.0 - 2.0 * (qx * qx + qy * qy), torso_z):
            self._fell = True
        judge = self.judge
        if judge is not None:
            judge.perceive(float(self.world_model.game_time_s or 0.0), self.world_model.foot_forces)
            if (self.walk_cycles - 1) % MONITOR_EVERY_CYCLES == 0 and not self.judged:
                seen_pos, seen_up_z = self.monitor.frame_entries(
                    self.world.body_part_pose_list(self.robot_id, self._torso_part))
                self.judged = judge.update(float(format_g(self.game_time_s)), seen_pos, seen_up_z)

    def torso(self) -> tuple[np.ndarray, float]:
        """Torso position (world, m) and the z of its up vector."""
        q = self.world.torso_quat_wxyz(self.robot_id)
        return self.world.torso_pos_m(self.robot_id), float(1.0 - 2.0 * (q[1] * q[1] + q[2] * q[2]))

    def state(self) -> CycleState:
        """The trial now: time since PlayOn, torso, progress in the trial frame, fall (latched)."""
        pos, up_z = self.torso()
        dist, dev = to_trial_frame(pos[:2], self.start_xy, self.start_heading_deg)
        return CycleState(game_time_s=round(self.walk_cycles * CYCLE_S, 6),
                          torso_pos_m=(float(pos[0]), float(pos[1]), float(pos[2])), up_z=up_z,
                          distance_m=dist, deviation_m=dev, fallen=self._fell)

    def act(self) -> dict[str, float]:
        """The walk behaviour's answer to the last perception (hinge speeds, rad/s)."""
        return self.behaviour.act(self.world_model).joint_speeds_rad_s

    # ------------------------------------------------------------------ whole trials
    def cycles(self, walk_s: float) -> Iterator[CycleState]:
        """After :meth:`start`: walk the behaviour ``walk_s`` (whole cycles, the reset's included),
        yielding the state after every cycle, unjudged (the renderer's loop)."""
        yield self.state()
        for _ in range(max(0, round(walk_s / CYCLE_S) - 1)):
            self.step(self.act())
            yield self.state()

    def evaluate(self, genes: tuple[float, ...] | list[float],
                 jitter: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> TrialResult:
        """Walk ``genes`` (ch, ck, A, B, C, ω) from the (jittered) start until the trial's judge
        calls the end; the judged result (``wall_time_s`` 0)."""
        self.start(Gait.from_genes(list(genes), self.template), jitter)
        judge = self.judge
        assert judge is not None
        max_cycles = int(self.trial.duration_s / CYCLE_S) + 100
        for _ in range(max_cycles):
            if self.judged:
                break
            self.step(self.act())
        for _ in range(MAX_EXTRA_PERCEPTIONS):
            if not judge.wants_perceptions():
                break
            self.step(self.act())
        return judge.result()
