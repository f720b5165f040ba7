"""``NaoWorld``: the MuJoCo world of the stub (field, ball, 0..n NAOs) with SimSpark-like motors and sensors.

Frames: world x towards the right goal, y to the top touch line, z up (m). NAO body (torso)
frame x = robot's right, y = forward, z = up. Joint angles are reported in degrees, motor
commands are rad/s, gyro deg/s, accelerometer m/s^2.

One call of ``step_cycle`` is one 0.02 s server cycle: the pending motor commands are
resolved (clamp, 0.7.3 stop rule), the accelerometer is sampled (pre-physics, as SimSpark
does, so it lags one cycle), then ``cycle_s / substep_s`` MuJoCo steps run in one C call.

``NaoWorld`` is the facade (the :class:`server_stub.world_protocol.World` the server uses);
each job is in its own module: compiling and recompiling the model (``compile.py``), the
motors (``motor_bank.py``, rules in ``motor.py``), the IMU and body poses (``sensors.py``),
contacts and foot forces (``contacts.py``), ODE's auto-disable (``auto_disable.py``),
blow-up recovery (``blowup.py``) and snapshots (``snapshots.py``). The cycle itself
(:meth:`NaoWorld.step_cycle`) and the canonical start (:meth:`NaoWorld.stand_reset`) are here.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import mujoco
import numpy as np

from agent.field import BALL_RADIUS_M
from agent.robot_types import TYPE_GEOMETRY, joints_for_type
from server_stub.physics.auto_disable import apply_auto_disable
from server_stub.physics.ball import BallPhysics
from server_stub.physics.blowup import BlowUpGuard
from server_stub.physics.compile import compile_world
from server_stub.physics.contacts import ContactDecoder, FootForces, touched_robots
from server_stub.physics.model import DEFAULT_TIMESTEP_S, MAX_ROBOT_SLOTS, robot_parts
from server_stub.physics.motor_bank import MotorBank
from server_stub.physics.ode_contacts import Stepper, stepper_for
from server_stub.physics.params import DEFAULT_PHYSICS, PhysicsParams
from server_stub.physics.robot import RobotRecord, index_view, yaw_quat_wxyz
from server_stub.physics.sensors import all_body_poses, gyro_deg_s, sample_accelerometers
from server_stub.physics.snapshots import decode_snapshot, encode_snapshot

__all__ = ["NaoWorld", "yaw_quat_wxyz"]


class NaoWorld:
    """MuJoCo world with the rcssserver3d field, the ball and any number of NAOs (types 0-4).

    ``substep_s``: MuJoCo time step; ``cycle_s`` must be a whole multiple of it.
    ``predict_warm_start``: warm-start the solver from the new motor commands after a change (same
    physics to the solver's tolerance, fewer iterations; off only to measure it, see
    :meth:`MotorBank.step_after_command_change`).
    ``physics``: contact, motor, stop, solver and auto-disable settings (default: the calibrated model).

    Auto-disable (ODE's, which rcssserver3d turns on): a robot all of whose bodies moved slower than
    ``physics.auto_disable_speed`` (m/s and rad/s) for ``physics.auto_disable_cycles`` cycles in a row
    falls asleep: its velocities are zeroed and it stays frozen, wherever it is (also in the air after
    a trainer ``move``), until one of its hinges is commanded a non-zero speed or the ball or another
    robot touches it.
    """

    def __init__(
        self, substep_s: float = DEFAULT_TIMESTEP_S, cycle_s: float = 0.02, predict_warm_start: bool = True,
        physics: PhysicsParams = DEFAULT_PHYSICS,
    ) -> None:
        n = cycle_s / substep_s
        if substep_s <= 0 or abs(n - round(n)) > 1e-9 or round(n) < 1:
            raise ValueError(f"cycle_s ({cycle_s}) must be a positive whole multiple of substep_s ({substep_s})")
        self.substep_s = float(substep_s)
        self.cycle_s = float(cycle_s)
        self.physics = physics
        self._nsub = int(round(n))
        self.predict_warm_start = predict_warm_start
        self._robots: dict[int, RobotRecord] = {}
        self._next_rid = 0
        self._cycle = 0
        self._motors = MotorBank(physics)
        self._contacts = ContactDecoder()
        self._guard = BlowUpGuard()
        self._kin_dirty = True
        #: per-state results for all robots at once (see ``_drop_derived``)
        self._feet_cache: dict[int, FootForces] | None = None
        self._pose_cache: dict[int, np.ndarray] | None = None
        self._quat_buf = np.zeros(9)
        self.model: mujoco.MjModel
        self.data: mujoco.MjData
        self._compile(None)

    # ------------------------------------------------------------------ model (re)building
    def _compile(self, old: tuple[mujoco.MjModel, mujoco.MjData] | None) -> None:
        """(Re)compile for the current robots (``compile.py``), keeping the state of ``old``."""
        c = compile_world(self._robots, self.substep_s, self.physics, old, self._motors.cmd, self._motors.pending)
        self.model, self.data = c.model, c.data
        self._guard.bad_seen = 0
        self._clock_qadr, self._clock_dadr = c.clock_qadr, c.clock_dadr
        self._clock_qix, self._clock_dix = index_view(c.clock_qadr), index_view(c.clock_dadr)  # set every cycle
        self._ball_qadr, self._ball_dadr, self._ball_geom = c.ball_qadr, c.ball_dadr, c.ball_geom
        self._foot_owner, self._geom_robot = c.foot_owner, c.geom_robot
        self._robot_dofs = index_view(c.robot_dofs)  # a slice for one robot (read every cycle)
        in_play = self._ball.in_play if old is not None else False
        self._ball = BallPhysics(c.model, c.ball_qadr, c.ball_dadr, c.ball_geom,
                                 np.array(sorted(c.geom_robot), dtype=np.intp),
                                 np.array([r.root_qadr for r in self._robots.values()], dtype=np.intp),
                                 self.physics, in_play)
        self._motors.configure(c)
        self._step: Stepper = stepper_for(c.model, self.physics, c.geom_robot)
        self._kin_dirty = False
        self._drop_derived()

    # ------------------------------------------------------------------ robots
    def add_robot(self, robot_type: int, pos_m: Sequence[float] = (0.0, 0.0, 0.4), yaw_deg: float = 0.0) -> int:
        """Add a NAO of ``robot_type`` with its torso centre at ``pos_m`` and rotation Rz(``yaw_deg``).

        Yaw 0 faces world +y, -90 faces +x (trainer ``move`` convention). Returns the robot id.
        The model is recompiled; the other robots, the ball and time keep their state.
        """
        if robot_type not in TYPE_GEOMETRY:
            raise ValueError(f"robot type must be one of 0-4, got {robot_type!r}")
        used = {r.slot for r in self._robots.values()}
        free = [s for s in range(MAX_ROBOT_SLOTS) if s not in used]
        if not free:
            raise ValueError(f"at most {MAX_ROBOT_SLOTS} robots per world")
        rid = self._next_rid
        self._next_rid += 1
        pos = tuple(float(x) for x in pos_m)
        quat = tuple(float(x) for x in yaw_quat_wxyz(yaw_deg))
        r = RobotRecord(
            rid=rid,
            robot_type=robot_type,
            slot=free[0],
            prefix=f"r{rid}_",
            names=tuple(s.perceptor for s in joints_for_type(robot_type)),
            part_names=tuple(p.name for p in robot_parts(robot_type)),
            init_pos_m=pos,  # type: ignore[arg-type]
            init_quat=quat,  # type: ignore[arg-type]
        )
        self._robots[rid] = r
        self._compile((self.model, self.data))
        d = self.data
        d.qpos[r.root_qadr : r.root_qadr + 3] = pos
        d.qpos[r.root_qadr + 3 : r.root_qadr + 7] = quat
        mujoco.mj_forward(self.model, d)
        self._drop_derived()
        return rid

    def remove_robot(self, rid: int) -> None:
        """Remove robot ``rid``; the others keep their state (model recompiled, state copied by name)."""
        self._robot(rid)
        old = (self.model, self.data)
        # Keep the surviving robots' command arrays before the slices change.
        motors = self._motors
        saved = {r.rid: (motors.cmd[r.sl].copy(), motors.pending[r.sl].copy()) for r in self._robots.values()}
        del self._robots[rid]
        motors.repack(self._robots, saved)
        self._compile(old)

    @property
    def robot_ids(self) -> tuple[int, ...]:
        """Ids of the robots in the world, in insertion order."""
        return tuple(self._robots)

    def joint_names(self, rid: int) -> tuple[str, ...]:
        """Perceptor names of robot ``rid``'s hinges in the server's order (hj1, hj2, raj1, ...)."""
        return self._robot(rid).names

    def robot_type(self, rid: int) -> int:
        """Hetero type (0-4) of robot ``rid``."""
        return self._robot(rid).robot_type

    def _robot(self, rid: int) -> RobotRecord:
        try:
            return self._robots[rid]
        except KeyError:
            raise KeyError(f"no robot with id {rid!r}") from None

    # ------------------------------------------------------------------ motors
    def set_joint_velocity(self, rid: int, perceptor_name: str, speed_rad_s: float) -> None:
        """Command joint ``perceptor_name`` of robot ``rid`` to ``speed_rad_s`` (clamped to its max speed).

        Applied at the next ``step_cycle`` if the joint is then strictly inside its limits
        (rcssserver3d 0.7.3); otherwise ignored and the previous velocity stays. The last
        command per joint and cycle wins. Raises ``KeyError`` for an unknown joint.
        """
        self._motors.set_one(self._robot(rid), perceptor_name, speed_rad_s)

    def set_joint_velocities(self, rid: int, speeds_rad_s: Mapping[str, float]) -> None:
        """``set_joint_velocity`` for every (perceptor name, speed) of ``speeds_rad_s``, in order.

        An unknown name raises ``KeyError`` after the entries before it were applied.
        """
        self._motors.set_many(self._robot(rid), speeds_rad_s)

    def is_asleep(self, rid: int) -> bool:
        """Robot ``rid`` is frozen by the auto-disable emulation (see the class docstring)."""
        return self._robot(rid).asleep

    def joint_velocity_commands(self, rid: int) -> dict[str, float]:
        """The motor target velocities (rad/s) in force for robot ``rid``."""
        return self._motors.commands(self._robot(rid))

    def motor_torques_nm(self, rid: int) -> dict[str, float]:
        """Torque (N*m) each motor applied to its joint in the last substep (|value| <= 10)."""
        return self._motors.torques_nm(self.data, self._robot(rid))

    # ------------------------------------------------------------------ stepping
    def step_cycle(self) -> None:
        """Advance one cycle: resolve commands, sample the accelerometer, run the substeps."""
        m, d = self.model, self.data
        robots = self._robots.values()
        auto_disable = self.physics.auto_disable
        ball = self._ball
        commands_changed = self._motors.resolve(m, d)
        d.qvel[self._clock_dix] = 1.0
        d.qpos[self._clock_qix] = 0.0
        sample_accelerometers(d, robots, self.cycle_s, self._quat_buf)
        qpos0, qvel0, warm0, time0 = d.qpos.copy(), d.qvel.copy(), d.qacc_warmstart.copy(), d.time
        sleepers = [r for r in robots if r.asleep] if auto_disable else []
        for r in sleepers:
            d.qvel[r.dof_adrs] = 0.0
        ball.before_step(d)
        if commands_changed and self.predict_warm_start:
            self._motors.step_after_command_change(m, d, self._nsub, warm0, self._step)
        else:
            self._step(m, d, self._nsub)
        if self._guard.unstable(d, self._robot_dofs):
            self._guard.recover(m, d, list(robots), self._nsub, self.cycle_s,
                                (qpos0, qvel0, warm0, time0), self._ball_dadr, self._clock_dadr,
                                self._robot_dofs, self.sim_time_s, self._step)
        if auto_disable:
            apply_auto_disable(m, d, robots, sleepers, qpos0, self.physics,
                               lambda: touched_robots(d, self._geom_robot, self._ball_geom),
                               self._all_foot_forces)
        ball.after_step(d)
        self._cycle += 1
        self._kin_dirty = True
        self._drop_derived()

    @property
    def ball_in_play(self) -> bool:
        """The ball has its in-play drag and contact (``server_stub/physics/ball.py``)."""
        return self._ball.in_play

    @property
    def recoveries(self) -> int:
        """How many cycles had to be recovered from a numerical blow-up (see ``blowup.py``)."""
        return self._guard.recoveries

    @property
    def sim_time_s(self) -> float:
        """Simulated time, s (cycles stepped x cycle_s)."""
        return round(self._cycle * self.cycle_s, 9)

    @property
    def cycle(self) -> int:
        """Number of cycles stepped."""
        return self._cycle

    # ------------------------------------------------------------------ sensors
    def joint_angles_deg(self, rid: int) -> dict[str, float]:
        """Hinge angles (deg, 0 = build pose) keyed by perceptor name."""
        r = self._robot(rid)
        return dict(zip(r.names, np.degrees(self.data.qpos[r.qadr]).tolist(), strict=True))

    def joint_angles_deg_list(self, rid: int) -> list[float]:
        """Hinge angles (deg) in ``joint_names(rid)`` order: the values of :meth:`joint_angles_deg`."""
        return np.degrees(self.data.qpos[self._robot(rid).qadr]).tolist()

    def joint_angles_rad(self, rid: int) -> np.ndarray:
        """Hinge angles (rad) in ``joint_names(rid)`` order."""
        return self.data.qpos[self._robot(rid).qadr].copy()

    def gyro_deg_s(self, rid: int) -> np.ndarray:
        """Torso angular velocity in the torso frame (x right, y forward, z up), deg/s."""
        return gyro_deg_s(self.data, self._robot(rid))

    def accel_m_s2(self, rid: int) -> np.ndarray:
        """Proper acceleration of the torso in the torso frame, m/s^2 (≈ (0, 0, 9.81) at rest).

        SimSpark's accelerometer: finite difference of the torso velocity over the previous
        cycle minus gravity, sampled before the physics step, so it lags one cycle.
        """
        return self._robot(rid).acc.copy()

    def _drop_derived(self) -> None:
        """The state changed: forget the foot forces and body poses computed for the old one."""
        self._feet_cache = None
        self._pose_cache = None

    def _ensure_kinematics(self) -> None:
        if self._kin_dirty:
            mujoco.mj_kinematics(self.model, self.data)
            self._kin_dirty = False

    def foot_forces(self, rid: int) -> FootForces:
        """Force-resistance per foot ('lf', 'rf'; type 4 toes 'lf1', 'rf1'): (centre_m, force_n).

        Both in the foot's local frame: the centre of pressure (contact points weighted by force
        magnitude, relative to the foot centre) and the summed contact force on the foot. A
        foot without contact is absent. Contact forces as ``mj_contactForce`` gives them. All
        robots' feet are summed in one pass over the contacts the first time any is asked for
        after a state change (cost linear in robots, not quadratic, for a full game).
        """
        r = self._robot(rid)
        cache = self._feet_cache
        if cache is None:
            cache = self._feet_cache = self._all_foot_forces()
            for sleeper in self._robots.values():
                if sleeper.asleep and sleeper.sleep_feet is not None:
                    cache[sleeper.rid] = sleeper.sleep_feet
        return {key: (centre.copy(), force.copy()) for key, (centre, force) in cache.get(r.rid, {}).items()}

    def _all_foot_forces(self) -> dict[int, FootForces]:
        """``foot_forces`` of every robot with a foot in contact, keyed by robot id (``contacts.py``)."""
        return self._contacts.all_foot_forces(self.model, self.data, self._robots, self._foot_owner,
                                              self._ensure_kinematics)

    def body_poses(self, rid: int) -> dict[str, np.ndarray]:
        """World 4x4 pose of every SimSpark body part (torso, neck, head, rshoulder, ...)."""
        r = self._robot(rid)
        return dict(zip(r.part_names, self.body_pose_array(rid), strict=True))

    def body_pose_array(self, rid: int) -> np.ndarray:
        """(n, 4, 4) world poses of robot ``rid``'s body parts in ``body_part_names(rid)`` order (a new array).

        Computed for all robots at once on the first call after a state change (vision asks for
        every robot from every viewer: linear in robots, not quadratic).
        """
        r = self._robot(rid)
        cache = self._pose_cache
        if cache is None:
            self._ensure_kinematics()
            cache = self._pose_cache = all_body_poses(self.data, list(self._robots.values()))
        return cache[r.rid].copy()

    def body_part_pose(self, rid: int, index: int) -> np.ndarray:
        """World 4x4 pose of robot ``rid``'s body part ``body_part_names(rid)[index]`` (a new array;
        the same numbers as that row of :meth:`body_pose_array`, without computing the others)."""
        body = int(self._robot(rid).body_ids[index])
        self._ensure_kinematics()
        t = np.empty((4, 4))
        t[:3, :3] = self.data.xmat[body].reshape(3, 3)
        t[:3, 3] = self.data.xpos[body]
        t[3, :] = (0.0, 0.0, 0.0, 1.0)
        return t

    def body_part_pose_list(self, rid: int, index: int) -> list[float]:
        """:meth:`body_part_pose` as its 16 entries, row by row (plain floats, for a per-cycle reader)."""
        body = int(self._robot(rid).body_ids[index])
        self._ensure_kinematics()
        r0, r1, r2, r3, r4, r5, r6, r7, r8 = self.data.xmat[body].tolist()
        x, y, z = self.data.xpos[body].tolist()
        return [r0, r1, r2, x, r3, r4, r5, y, r6, r7, r8, z, 0.0, 0.0, 0.0, 1.0]

    def body_part_names(self, rid: int) -> tuple[str, ...]:
        """SimSpark body part names of robot ``rid``, in the order of :meth:`body_pose_array`."""
        return self._robot(rid).part_names

    def torso_pos_m(self, rid: int) -> np.ndarray:
        """World position of the torso centre, m."""
        r = self._robot(rid)
        return self.data.qpos[r.root_qadr : r.root_qadr + 3].copy()

    def torso_pose_list(self, rid: int) -> list[float]:
        """The torso's position (m) and quaternion (w, x, y, z) as 7 floats: :meth:`torso_pos_m`
        followed by :meth:`torso_quat_wxyz` (plain floats, for a per-cycle reader)."""
        a = self._robot(rid).root_qadr
        return self.data.qpos[a : a + 7].tolist()

    def torso_quat_wxyz(self, rid: int) -> np.ndarray:
        """World orientation of the torso as a quaternion (w, x, y, z)."""
        r = self._robot(rid)
        return self.data.qpos[r.root_qadr + 3 : r.root_qadr + 7].copy()

    # ------------------------------------------------------------------ moving things
    def place_robot(self, rid: int, pos_m: Sequence[float], yaw_deg: float | None = None) -> None:
        """Rigidly move robot ``rid`` so its torso centre is at ``pos_m``; zero its velocities.

        ``yaw_deg`` None keeps the orientation (trainer ``agent pos``); otherwise the torso
        rotation becomes Rz(yaw_deg) (``agent move``/beam). Joint angles are kept.
        """
        r = self._robot(rid)
        d = self.data
        d.qpos[r.root_qadr : r.root_qadr + 3] = [float(x) for x in pos_m]
        if yaw_deg is not None:
            d.qpos[r.root_qadr + 3 : r.root_qadr + 7] = yaw_quat_wxyz(float(yaw_deg))
        d.qvel[r.dof_adrs] = 0.0
        self._kin_dirty = True
        self._drop_derived()

    def stand_reset(self, rid: int, joint_angles_deg: Mapping[str, float], pos_xy_m: Sequence[float],
                    yaw_deg: float, settle_cycles: int = 50,
                    ball_pos_m: Sequence[float] | None = None) -> None:
        """Put robot ``rid`` into a canonical standing state (a tfswalk trainer extension).

        The joints get ``joint_angles_deg`` (unlisted joints 0), all velocities and motor
        commands 0, the torso yaw ``yaw_deg`` (torso rotation Rz(yaw), 0 faces world +y) at
        ``pos_xy_m`` with the soles touching the ground; the ball goes to ``ball_pos_m`` at
        rest; then the world runs ``settle_cycles`` cycles with the motors holding still.
        With a single robot the whole MuJoCo state is reset first (``mj_resetData``), so the
        result is bit-identical on every server built from the same model, whatever ran
        before — the basis of reproducible GA runs across workers. With several robots only
        this robot and the solver's warm start are reset (the others keep their state).
        """
        r = self._robot(rid)
        m, d = self.model, self.data
        if len(self._robots) == 1:
            mujoco.mj_resetData(m, d)
            self._ball.set_in_play(False)  # the reset put it back at rest on the centre spot
            self._guard.bad_seen = 0  # mj_resetData zeroes MuJoCo's warning counters too
            d.qvel[self._clock_dadr] = 1.0
        else:
            d.qacc_warmstart[:] = 0.0
        d.qvel[r.dof_adrs] = 0.0
        for name, adr in zip(r.names, r.qadr, strict=True):
            d.qpos[adr] = math.radians(float(joint_angles_deg.get(name, 0.0)))
        d.qpos[r.root_qadr : r.root_qadr + 3] = (float(pos_xy_m[0]), float(pos_xy_m[1]), 1.0)
        d.qpos[r.root_qadr + 3 : r.root_qadr + 7] = yaw_quat_wxyz(float(yaw_deg))
        mujoco.mj_kinematics(m, d)
        lowest = math.inf
        for g in r.foot_geoms:
            half = m.geom_size[g]
            rot = d.geom_xmat[g].reshape(3, 3)
            corner_z = float(d.geom_xpos[g][2]) - float(np.abs(rot[2, :]) @ half)
            lowest = min(lowest, corner_z)
        d.qpos[r.root_qadr + 2] = 1.0 - lowest
        if ball_pos_m is not None:
            d.qpos[self._ball_qadr : self._ball_qadr + 3] = [float(x) for x in ball_pos_m]
            d.qpos[self._ball_qadr + 3 : self._ball_qadr + 7] = (1.0, 0.0, 0.0, 0.0)
            d.qvel[self._ball_dadr : self._ball_dadr + 6] = 0.0
            self._ball.set_in_play(False)
        self._motors.hold_still(r, m)
        r.wake()
        r.v_prev = np.zeros(3)
        r.acc = np.array([0.0, 0.0, 9.81])
        mujoco.mj_forward(m, d)
        self._kin_dirty = False
        self._drop_derived()
        for _ in range(max(0, int(settle_cycles))):
            self.step_cycle()

    @property
    def ball_pos_m(self) -> np.ndarray:
        """World position of the ball centre, m."""
        return self.data.qpos[self._ball_qadr : self._ball_qadr + 3].copy()

    @property
    def ball_vel_m_s(self) -> np.ndarray:
        """World linear velocity of the ball, m/s."""
        return self.data.qvel[self._ball_dadr : self._ball_dadr + 3].copy()

    def ball_pose(self) -> np.ndarray:
        """World 4x4 pose of the ball: rotation from its free joint's quaternion, translation its centre (m)."""
        q = self.data.qpos[self._ball_qadr : self._ball_qadr + 7]
        pose = np.eye(4)
        rot = np.empty(9)
        mujoco.mju_quat2Mat(rot, q[3:7])
        pose[:3, :3] = rot.reshape(3, 3)
        pose[:3, 3] = q[:3]
        return pose

    def set_ball(self, pos_m: Sequence[float] | None = None, vel_m_s: Sequence[float] | None = None) -> None:
        """Trainer ``ball``: ``pos_m`` moves the ball (velocity kept); ``vel_m_s`` sets its velocity, zeroing spin.

        Afterwards the ball is in play (``ball_in_play``) if it moves or is off the ground
        (centre more than 1 cm above its resting height), else it rests.
        """
        d = self.data
        if pos_m is not None:
            d.qpos[self._ball_qadr : self._ball_qadr + 3] = [float(x) for x in pos_m]
        if vel_m_s is not None:
            d.qvel[self._ball_dadr : self._ball_dadr + 3] = [float(x) for x in vel_m_s]
            d.qvel[self._ball_dadr + 3 : self._ball_dadr + 6] = 0.0
        moving = bool(np.any(d.qvel[self._ball_dadr : self._ball_dadr + 6] != 0.0))
        lifted = float(d.qpos[self._ball_qadr + 2]) > BALL_RADIUS_M + 0.01
        self._ball.set_in_play(moving or lifted)
        self._kin_dirty = True
        self._drop_derived()

    # ------------------------------------------------------------------ state
    def save_state(self) -> bytes:
        """Exact snapshot of the simulation (MuJoCo integration state + motor and sensor state)."""
        return encode_snapshot(self.model, self.data, list(self._robots.values()), self._motors.cmd,
                               self._motors.pending, self._cycle, self._ball.in_play)

    def restore_state(self, state: bytes) -> None:
        """Restore a ``save_state`` snapshot of this world (same robots). Raises ``ValueError`` otherwise."""
        robots = list(self._robots.values())
        m, d = self.model, self.data
        snap = decode_snapshot(state, m, robots, self._motors.cmd.shape)
        mujoco.mj_setState(m, d, snap.arrays["mj"], mujoco.mjtState.mjSTATE_INTEGRATION)
        self._motors.restore(snap.arrays["cmd"], snap.arrays["pending"])
        snap.apply_to_robots(robots)
        self._cycle = int(snap.arrays["cycle"][0])
        self._ball.set_in_play(snap.ball_in_play)
        self._motors.apply(m)
        mujoco.mj_forward(m, d)
        self._kin_dirty = False
        self._drop_derived()
