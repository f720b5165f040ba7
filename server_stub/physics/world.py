"""``NaoWorld``: the MuJoCo world of the stub (field, ball, 0..n NAOs) with SimSpark-like motors and sensors.

Frames: world x towards the right goal, y to the top touch line, z up (m). NAO body (torso)
frame x = robot's right, y = forward, z = up. Joint angles are reported in degrees, motor
commands are rad/s, gyro deg/s, accelerometer m/s^2.

One call of ``step_cycle`` is one 0.02 s server cycle: the pending motor commands are
resolved (clamp, 0.7.3 stop rule), the accelerometer is sampled (pre-physics, as SimSpark
does, so it lags one cycle), then ``cycle_s / substep_s`` MuJoCo steps run in one C call.
"""

from __future__ import annotations

import io
import logging
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import mujoco
import numpy as np

from agent.robot_types import MOTOR_MAX_TORQUE_NM, TYPE_GEOMETRY, joints_for_type
from server_stub.physics.model import (
    DEFAULT_TIMESTEP_S,
    MAX_ROBOT_SLOTS,
    RobotPlacement,
    build_scene,
    clock_name,
    robot_parts,
)
from server_stub.physics.motor import resolve_commands
from server_stub.physics.params import DEFAULT_PHYSICS, PhysicsParams

log = logging.getLogger(__name__)

GRAVITY_M_S2 = np.array([0.0, 0.0, -9.81])
_STATE_SPEC = mujoco.mjtState.mjSTATE_INTEGRATION
_FRICTION_TENDON = int(mujoco.mjtConstraint.mjCNSTR_FRICTION_TENDON)
_PYRAMIDAL = int(mujoco.mjtCone.mjCONE_PYRAMIDAL)
_ELLIPTIC = int(mujoco.mjtCone.mjCONE_ELLIPTIC)
_BOTTOM_ROW = np.array([0.0, 0.0, 0.0, 1.0])
_W = mujoco.mjtWarning
_BAD_WARNINGS = tuple(int(w) for w in (_W.mjWARN_BADQACC, _W.mjWARN_BADQVEL, _W.mjWARN_BADQPOS))
#: A robot dof faster than this (rad/s or m/s) is a numerical blow-up in the making (motors: <= 8.8 rad/s).
MAX_SANE_ROBOT_SPEED = 500.0


def yaw_quat_wxyz(yaw_deg: float) -> np.ndarray:
    """Quaternion (w, x, y, z) of the pure yaw rotation Rz(yaw_deg)."""
    h = math.radians(yaw_deg) * 0.5
    return np.array([math.cos(h), 0.0, 0.0, math.sin(h)])


@dataclass
class _Robot:
    """Book-keeping of one robot; index arrays are refreshed at every model compile."""

    rid: int
    robot_type: int
    slot: int
    prefix: str
    names: tuple[str, ...]
    part_names: tuple[str, ...]
    init_pos_m: tuple[float, float, float]
    init_quat: tuple[float, float, float, float]
    sl: slice = field(default_factory=lambda: slice(0, 0))
    qadr: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.intp))
    root_qadr: int = 0
    root_dadr: int = 0
    dof_adrs: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.intp))
    body_ids: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.intp))
    torso_body: int = 0
    foot_geoms: dict[int, tuple[str, int]] = field(default_factory=dict)
    name_index: dict[str, int] = field(default_factory=dict)
    foot_keys: list[tuple[str, int]] = field(default_factory=list)
    tendon_ids: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.intp))
    v_prev: np.ndarray = field(default_factory=lambda: np.zeros(3))
    acc: np.ndarray = field(default_factory=lambda: np.zeros(3))
    #: ODE auto-disable emulation: frozen until a hinge gets a non-zero command
    asleep: bool = False
    idle_cycles: int = 0
    #: the foot forces when it fell asleep (a frozen robot keeps reporting them, as it rests)
    sleep_feet: dict[str, tuple[np.ndarray, np.ndarray]] | None = None
    qpos_adrs: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.intp))


class NaoWorld:
    """MuJoCo world with the rcssserver3d field, the ball and any number of NAOs (types 0-4).

    ``substep_s``: MuJoCo time step; ``cycle_s`` must be a whole multiple of it.
    ``predict_warm_start``: warm-start the solver from the new motor commands after a change (same
    physics to the solver's tolerance, fewer iterations; off only to measure it, see ``step_cycle``).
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
        self._robots: dict[int, _Robot] = {}
        self._next_rid = 0
        self._cycle = 0
        self._cmd = np.zeros(0)
        self._pending = np.zeros(0)
        self._any_pending = False
        self._kin_dirty = True
        #: per-state results for all robots at once (see ``_drop_derived``)
        self._feet_cache: dict[int, dict[str, tuple[np.ndarray, np.ndarray]]] | None = None
        self._pose_cache: dict[int, np.ndarray] | None = None
        self._quat_buf = np.zeros(9)
        self._f6 = np.zeros(6)
        self._condim3_model: mujoco.MjModel | None = None
        self._condim3 = False
        self._bad_seen = 0
        self._recoveries = 0
        self.model: mujoco.MjModel
        self.data: mujoco.MjData
        self._compile(None)

    # ------------------------------------------------------------------ model (re)building
    def _placements(self) -> list[RobotPlacement]:
        # Canonical compile pose: the model (qpos0, invweight0) does not depend on where robots stand.
        out = []
        for r in self._robots.values():
            height = TYPE_GEOMETRY[r.robot_type].standing_torso_height_m
            out.append(RobotPlacement(r.robot_type, r.prefix, r.slot, (0.0, 0.0, height)))
        return out

    def _compile(self, old: tuple[mujoco.MjModel, mujoco.MjData] | None) -> None:
        xml = build_scene(self._placements(), self.substep_s, self.physics)
        m = mujoco.MjModel.from_xml_string(xml)
        m.opt.timestep = self.substep_s
        clocks = [_jid(m, clock_name(r.prefix)) for r in self._robots.values()]
        _fix_mean_inertia(m, [int(m.jnt_dofadr[j]) for j in clocks])
        d = mujoco.MjData(m)
        old_cmd = {}
        if old is not None:
            om, od = old
            for r in self._robots.values():
                if r.sl.stop > r.sl.start:
                    old_cmd[r.rid] = (self._cmd[r.sl].copy(), self._pending[r.sl].copy())
            d.time = od.time
            for j in range(m.njnt):
                name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j)
                oj = mujoco.mj_name2id(om, mujoco.mjtObj.mjOBJ_JOINT, name)
                if oj < 0:
                    continue
                nq, nd = _joint_sizes(int(m.jnt_type[j]))
                qa, da = m.jnt_qposadr[j], m.jnt_dofadr[j]
                oqa, oda = om.jnt_qposadr[oj], om.jnt_dofadr[oj]
                d.qpos[qa : qa + nq] = od.qpos[oqa : oqa + nq]
                d.qvel[da : da + nd] = od.qvel[oda : oda + nd]
                d.qacc_warmstart[da : da + nd] = od.qacc_warmstart[oda : oda + nd]
        m.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_AUTORESET)  # recovered per robot in step_cycle
        self.model, self.data = m, d
        self._bad_seen = 0
        self._clock_qadr = np.array([m.jnt_qposadr[j] for j in clocks], dtype=np.intp)
        self._clock_dadr = np.array([m.jnt_dofadr[j] for j in clocks], dtype=np.intp)
        ball_j = _jid(m, "ball")
        self._ball_qadr = int(m.jnt_qposadr[ball_j])
        self._ball_dadr = int(m.jnt_dofadr[ball_j])
        qadr, wrap, lo, hi, vmax, cmd, pend = [], [], [], [], [], [], []
        foot_owner: dict[int, tuple[int, int]] = {}  # foot geom -> (robot id, foot index)
        start = 0
        for r in self._robots.values():
            specs = joints_for_type(r.robot_type)
            jids = [_jid(m, r.prefix + s.perceptor) for s in specs]
            r.qadr = np.array([m.jnt_qposadr[j] for j in jids], dtype=np.intp)
            root = _jid(m, r.prefix + "root")
            r.root_qadr, r.root_dadr = int(m.jnt_qposadr[root]), int(m.jnt_dofadr[root])
            r.dof_adrs = np.concatenate(
                [np.arange(r.root_dadr, r.root_dadr + 6), np.array([m.jnt_dofadr[j] for j in jids])]
            ).astype(np.intp)
            r.qpos_adrs = np.concatenate([np.arange(r.root_qadr, r.root_qadr + 7), r.qadr]).astype(np.intp)
            r.body_ids = np.array(
                [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, r.prefix + p) for p in r.part_names], dtype=np.intp
            )
            r.torso_body = int(r.body_ids[0])
            r.foot_geoms = {}
            for part, key in (("lfoot", "lf"), ("rfoot", "rf"), ("ltoe", "lf1"), ("rtoe", "rf1")):
                g = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, r.prefix + part)
                if g >= 0:
                    r.foot_geoms[g] = (key, int(m.geom_bodyid[g]))
            r.foot_keys = list(r.foot_geoms.values())
            for k, g in enumerate(r.foot_geoms):
                foot_owner[g] = (r.rid, k)
            tids = []
            for s in specs:
                tid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_TENDON, f"{r.prefix}{s.perceptor}_motor")
                adr, num = int(m.tendon_adr[tid]), int(m.tendon_num[tid])
                w = [a for a in range(adr, adr + num) if m.wrap_objid[a] == _jid(m, clock_name(r.prefix))]
                wrap.append(w[0])
                tids.append(tid)
            r.tendon_ids = np.array(tids, dtype=np.intp)
            qadr.append(r.qadr)
            lo += [s.min_rad for s in specs]
            hi += [s.max_rad for s in specs]
            vmax += [s.max_speed_rad_s for s in specs]
            n = len(specs)
            r.sl = slice(start, start + n)
            r.name_index = {name: start + k for k, name in enumerate(r.names)}
            start += n
            if r.rid in old_cmd:
                cmd.append(old_cmd[r.rid][0])
                pend.append(old_cmd[r.rid][1])
            else:
                cmd.append(np.zeros(n))
                pend.append(np.full(n, np.nan))
        self._foot_owner = foot_owner
        self._geom_robot = {g: r.rid for r in self._robots.values() for g in range(m.ngeom)
                            if int(m.body_rootid[m.geom_bodyid[g]]) == r.torso_body}
        self._ball_geom = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "ball")
        self._hinge_qadr = np.concatenate(qadr) if qadr else np.zeros(0, dtype=np.intp)
        hinge_dofs = [r.dof_adrs[6:] for r in self._robots.values()]
        self._hinge_dadr = np.concatenate(hinge_dofs) if hinge_dofs else np.zeros(0, dtype=np.intp)
        #: index of each hinge's diagonal entry in the sparse mass matrix ``data.M`` (last of its row)
        self._hinge_mdiag = (m.M_rowadr + m.M_rownnz - 1)[self._hinge_dadr]
        self._wrap_idx = np.array(wrap, dtype=np.intp)
        self._lo, self._hi, self._vmax = np.array(lo), np.array(hi), np.array(vmax)
        #: the stop rule's limits (the joint limits widened by ``physics.stop_rule_allowance_deg``)
        slack = math.radians(self.physics.stop_rule_allowance_deg)
        self._rule_lo, self._rule_hi = self._lo - slack, self._hi + slack
        self._vmax_list: list[float] = [float(x) for x in vmax]
        self._cmd = np.concatenate(cmd) if cmd else np.zeros(0)
        self._pending = np.concatenate(pend) if pend else np.zeros(0)
        self._any_pending = bool(np.any(~np.isnan(self._pending)))
        rob = [r.dof_adrs for r in self._robots.values()]
        self._robot_dofs = np.concatenate(rob) if rob else np.zeros(0, dtype=np.intp)
        self.data.qvel[self._clock_dadr] = 1.0
        self.model.wrap_prm[self._wrap_idx] = -self._cmd
        mujoco.mj_forward(self.model, self.data)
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
        r = _Robot(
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
        saved = {r.rid: (self._cmd[r.sl].copy(), self._pending[r.sl].copy()) for r in self._robots.values()}
        del self._robots[rid]
        cmd = [saved[r.rid][0] for r in self._robots.values()]
        pend = [saved[r.rid][1] for r in self._robots.values()]
        start = 0
        for r in self._robots.values():
            n = len(r.names)
            r.sl = slice(start, start + n)
            r.name_index = {name: start + k for k, name in enumerate(r.names)}
            start += n
        self._cmd = np.concatenate(cmd) if cmd else np.zeros(0)
        self._pending = np.concatenate(pend) if pend else np.zeros(0)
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

    def _robot(self, rid: int) -> _Robot:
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
        self._set_one(self._robot(rid), perceptor_name, speed_rad_s)

    def _set_one(self, r: _Robot, perceptor_name: str, speed_rad_s: float) -> None:
        i = r.name_index.get(perceptor_name)
        if i is None:
            raise KeyError(f"robot {r.rid} (type {r.robot_type}) has no joint {perceptor_name!r}")
        v = float(speed_rad_s)
        if v != v:  # NaN: ignored
            return
        if v != 0.0:
            self._wake(r)
        vmax = self._vmax_list[i]
        self._pending[i] = vmax if v > vmax else (-vmax if v < -vmax else v)
        self._any_pending = True

    def set_joint_velocities(self, rid: int, speeds_rad_s: Mapping[str, float]) -> None:
        """``set_joint_velocity`` for every (perceptor name, speed) of ``speeds_rad_s``, in order.

        An unknown name raises ``KeyError`` after the entries before it were applied.
        """
        r = self._robot(rid)
        index = r.name_index
        vmax_list = self._vmax_list
        pending = self._pending
        for name, speed in speeds_rad_s.items():
            i = index.get(name)
            if i is None:
                raise KeyError(f"robot {r.rid} (type {r.robot_type}) has no joint {name!r}")
            v = float(speed)
            if v != v:  # NaN: ignored
                continue
            if v != 0.0 and (r.asleep or r.idle_cycles):
                self._wake(r)
            vmax = vmax_list[i]
            pending[i] = vmax if v > vmax else (-vmax if v < -vmax else v)
            self._any_pending = True

    @staticmethod
    def _wake(r: _Robot) -> None:
        """ODE's ``dBodyEnable`` (the hinge effector calls it for any non-zero command): the idle count restarts."""
        r.asleep = False
        r.idle_cycles = 0

    def is_asleep(self, rid: int) -> bool:
        """Robot ``rid`` is frozen by the auto-disable emulation (see the class docstring)."""
        return self._robot(rid).asleep

    def joint_velocity_commands(self, rid: int) -> dict[str, float]:
        """The motor target velocities (rad/s) in force for robot ``rid``."""
        r = self._robot(rid)
        return dict(zip(r.names, self._cmd[r.sl].tolist(), strict=True))

    def motor_torques_nm(self, rid: int) -> dict[str, float]:
        """Torque (N*m) each motor applied to its joint in the last substep (|value| <= 10)."""
        r = self._robot(rid)
        d = self.data
        out = dict.fromkeys(r.names, 0.0)
        n = d.nefc
        types = d.efc_type[:n]
        ids = d.efc_id[:n]
        rows = np.nonzero(types == _FRICTION_TENDON)[0]
        pos = {int(t): k for k, t in enumerate(r.tendon_ids)}
        for row in rows:
            k = pos.get(int(ids[row]))
            if k is not None:
                out[r.names[k]] = float(d.efc_force[row])
        return out

    # ------------------------------------------------------------------ stepping
    def step_cycle(self) -> None:
        """Advance one cycle: resolve commands, sample the accelerometer, run the substeps."""
        m, d = self.model, self.data
        commands_changed = False
        if self._any_pending:
            cmd = resolve_commands(self._pending, self._cmd, d.qpos[self._hinge_qadr], self._rule_lo, self._rule_hi)
            commands_changed = not np.array_equal(cmd, self._cmd)
            self._cmd = cmd
            self._pending.fill(np.nan)
            self._any_pending = False
            m.wrap_prm[self._wrap_idx] = -self._cmd
        d.qvel[self._clock_dadr] = 1.0
        d.qpos[self._clock_qadr] = 0.0
        inv_dt = 1.0 / self.cycle_s
        buf = self._quat_buf
        for r in self._robots.values():
            v = d.qvel[r.root_dadr : r.root_dadr + 3].copy()
            mujoco.mju_quat2Mat(buf, d.qpos[r.root_qadr + 3 : r.root_qadr + 7])
            a_world = (v - r.v_prev) * inv_dt - GRAVITY_M_S2
            r.acc = buf.reshape(3, 3).T @ a_world
            r.v_prev = v
        qpos0, qvel0, warm0, time0 = d.qpos.copy(), d.qvel.copy(), d.qacc_warmstart.copy(), d.time
        sleepers = [r for r in self._robots.values() if r.asleep] if self.physics.auto_disable else []
        for r in sleepers:
            d.qvel[r.dof_adrs] = 0.0
        if commands_changed and self.predict_warm_start:
            self._step_after_command_change(warm0)
        else:
            mujoco.mj_step(m, d, self._nsub)
        if self._unstable():
            self._recover(qpos0, qvel0, warm0, time0)
        if self.physics.auto_disable:
            self._auto_disable(sleepers, qpos0)
        self._cycle += 1
        self._kin_dirty = True
        self._drop_derived()

    def _step_after_command_change(self, steady_qacc: np.ndarray) -> None:
        """Run the cycle's substeps after new motor velocities, warm-starting the solver where it helps.

        MuJoCo starts Newton from the last substep's accelerations. After a command change that start
        is far off: the motor rows move each joint to its new velocity within the first substep, and
        from the second substep on the accelerations are steady again. So the first substep starts
        from the steady accelerations with each hinge's set to what its motor does, reach the commanded
        velocity, ``(v - qdot) / h``, but at most what FMax gives the joint's own inertia,
        ``10 N*m / M_jj``; the second substep starts from the steady accelerations. The solver
        converges to the same solution (to its tolerance) in fewer Newton iterations per substep: 3.8
        -> 2.9 for the paper-run gait, 2.3 -> 1.5 for the bench's stepping robot
        (``bench/bench_physics.py`` times both on the same states).
        """
        m, d = self.model, self.data
        dadr = self._hinge_dadr
        reach = (self._cmd - d.qvel[dadr]) / m.opt.timestep
        limit = MOTOR_MAX_TORQUE_NM / d.M[self._hinge_mdiag]
        d.qacc_warmstart[dadr] = np.clip(reach, -limit, limit)
        mujoco.mj_step(m, d, 1)
        if self._nsub > 1:
            d.qacc_warmstart[:] = steady_qacc
            mujoco.mj_step(m, d, self._nsub - 1)

    def _auto_disable(self, sleepers: list[_Robot], qpos0: np.ndarray) -> None:
        """ODE's auto-disable, once per cycle (one ODE step): freeze the sleepers where they were, wake
        those the ball or another robot touched, and put robots idle for long enough to sleep."""
        m, d = self.model, self.data
        touched = self._touched_robots() if sleepers else set()
        for r in sleepers:
            if r.rid in touched:
                self._wake(r)
                continue
            d.qpos[r.qpos_adrs] = qpos0[r.qpos_adrs]
            d.qvel[r.dof_adrs] = 0.0
        if sleepers:
            mujoco.mj_kinematics(m, d)
        limit = self.physics.auto_disable_speed
        limit2 = limit * limit
        qvel = d.qvel
        for r in self._robots.values():
            if r.asleep:
                continue
            # the torso is one of the bodies: its own speed decides at once while the robot moves
            # (free joint: world linear velocity of the torso centre, and its angular velocity)
            a = r.root_dadr
            vx, vy, vz, wx, wy, wz = qvel[a : a + 6]
            if vx * vx + vy * vy + vz * vz > limit2 or wx * wx + wy * wy + wz * wz > limit2:
                r.idle_cycles = 0
                continue
            ids = r.body_ids
            w = d.cvel[ids, :3]
            lin = d.cvel[ids, 3:] + np.cross(w, d.xipos[ids] - d.subtree_com[m.body_rootid[ids]])
            idle = float(np.max(np.einsum("ij,ij->i", w, w))) <= limit2 and \
                float(np.max(np.einsum("ij,ij->i", lin, lin))) <= limit2
            if not idle:
                r.idle_cycles = 0
                continue
            r.idle_cycles += 1
            if r.idle_cycles >= self.physics.auto_disable_cycles:
                r.sleep_feet = self._all_foot_forces().get(r.rid, {})
                r.asleep = True
                d.qvel[r.dof_adrs] = 0.0

    def _touched_robots(self) -> set[int]:
        """Robots in contact with the ball or with another robot."""
        d = self.data
        owner = self._geom_robot
        out: set[int] = set()
        for k in range(d.ncon):
            g1, g2 = int(d.contact.geom1[k]), int(d.contact.geom2[k])
            r1, r2 = owner.get(g1), owner.get(g2)
            if r1 is None and r2 is None:
                continue
            if r1 is not None and r2 is not None and r1 != r2:
                out.update((r1, r2))
            elif self._ball_geom in (g1, g2):
                out.add(r1 if r1 is not None else r2)  # type: ignore[arg-type]
        return out

    @property
    def recoveries(self) -> int:
        """How many cycles had to be recovered from a numerical blow-up (see ``step_cycle``)."""
        return self._recoveries

    def _unstable(self) -> bool:
        d = self.data
        bad = sum(d.warning[w].number for w in _BAD_WARNINGS)
        if bad != self._bad_seen:
            self._bad_seen = bad
            return True
        if self._robot_dofs.size == 0:
            return False
        speed = float(np.max(np.abs(d.qvel[self._robot_dofs])))
        return not speed <= MAX_SANE_ROBOT_SPEED  # also catches NaN

    def _recover(self, qpos0: np.ndarray, qvel0: np.ndarray, warm0: np.ndarray, time0: float) -> None:
        """Undo a cycle that blew up: restore its start state, zero the offending robots' velocities, rerun it.

        Offenders are the robots with a non-finite or insane state after the bad cycle (or, if the
        blow-up spread through the shared solver, all robots). If the rerun blows up too, every
        velocity is zeroed and the cycle's physics is skipped (time still advances).
        """
        m, d = self.model, self.data
        self._recoveries += 1
        bad_rids = []
        for r in self._robots.values():
            v = d.qvel[r.dof_adrs]
            q = d.qpos[r.qadr]
            if not (np.all(np.isfinite(q)) and np.all(np.abs(v) <= MAX_SANE_ROBOT_SPEED)):
                bad_rids.append(r)
        if not bad_rids:
            bad_rids = list(self._robots.values())
        log.warning(
            "physics blow-up at t=%.3f s (robots %s): restoring the cycle with their velocities zeroed",
            self.sim_time_s, [r.rid for r in bad_rids],
        )
        for attempt in range(2):
            d.qpos[:] = qpos0
            d.qvel[:] = qvel0
            d.qacc_warmstart[:] = 0.0 if attempt else warm0
            d.time = time0
            offenders = bad_rids if attempt == 0 else list(self._robots.values())
            for r in offenders:
                d.qvel[r.dof_adrs] = 0.0
                d.qacc_warmstart[r.dof_adrs] = 0.0
            if attempt == 1:
                d.qvel[self._ball_dadr : self._ball_dadr + 6] = 0.0
            d.qvel[self._clock_dadr] = 1.0
            mujoco.mj_step(m, d, self._nsub)
            if not self._unstable():
                return
        log.error("physics blow-up persists at t=%.3f s: skipping this cycle's physics", self.sim_time_s)
        d.qpos[:] = qpos0
        d.qvel[:] = 0.0
        d.qvel[self._clock_dadr] = 1.0
        d.qacc_warmstart[:] = 0.0
        d.time = time0 + self.cycle_s
        mujoco.mj_forward(m, d)
        self._unstable()  # re-baseline the warning counters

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

    def joint_angles_rad(self, rid: int) -> np.ndarray:
        """Hinge angles (rad) in ``joint_names(rid)`` order."""
        return self.data.qpos[self._robot(rid).qadr].copy()

    def gyro_deg_s(self, rid: int) -> np.ndarray:
        """Torso angular velocity in the torso frame (x right, y forward, z up), deg/s."""
        r = self._robot(rid)
        return np.degrees(self.data.qvel[r.root_dadr + 3 : r.root_dadr + 6])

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

    def foot_forces(self, rid: int) -> dict[str, tuple[np.ndarray, np.ndarray]]:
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

    def _all_foot_forces(self) -> dict[int, dict[str, tuple[np.ndarray, np.ndarray]]]:
        """``foot_forces`` of every robot with a foot in contact, keyed by robot id (at current kinematics).

        The handful of contacts per robot is summed in plain Python floats (cheaper than numpy calls
        at this size).
        """
        d = self.data
        ncon = d.ncon
        if ncon == 0:
            return {}
        self._ensure_kinematics()
        con = d.contact
        owner = self._foot_owner
        hits = []  # (contact, robot, foot, +1 if the foot is geom2 (the force acts on it) else -1)
        for c, (g1, g2) in enumerate(con.geom[:ncon].tolist()):
            o = owner.get(g2)
            if o is not None:
                hits.append((c, o[0], o[1], 1.0))
                continue
            o = owner.get(g1)
            if o is not None:
                hits.append((c, o[0], o[1], -1.0))
        if not hits:
            return {}
        fc = self._contact_forces(con, ncon)
        frames = con.frame[:ncon].tolist()
        points = con.pos[:ncon].tolist()
        # per robot, per foot: sum of position * |f| (3), sum of force (3), sum of |f|
        sums: dict[int, list[list[float]]] = {}
        for c, rid, k, sign in hits:
            acc = sums.get(rid)
            if acc is None:
                acc = sums[rid] = [[0.0] * 7 for _ in self._robots[rid].foot_keys]
            fn, t1, t2 = fc[c]
            f0, f1, f2, f3, f4, f5, f6, f7, f8 = frames[c]
            fx = sign * (fn * f0 + t1 * f3 + t2 * f6)  # contact frame rows: normal, tangent 1, tangent 2
            fy = sign * (fn * f1 + t1 * f4 + t2 * f7)
            fz = sign * (fn * f2 + t1 * f5 + t2 * f8)
            mag = math.sqrt(fx * fx + fy * fy + fz * fz)
            px, py, pz = points[c]
            a = acc[k]
            a[0] += px * mag
            a[1] += py * mag
            a[2] += pz * mag
            a[3] += fx
            a[4] += fy
            a[5] += fz
            a[6] += mag
        return {rid: self._feet_in_foot_frames(self._robots[rid], acc) for rid, acc in sums.items()}

    def _feet_in_foot_frames(self, r: _Robot, acc: list[list[float]]) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        """Per-foot world sums (see ``_all_foot_forces``) -> (centre, force) in each foot's frame."""
        d = self.data
        out = {}
        xmat, xpos = d.xmat, d.xpos
        for k, a in enumerate(acc):
            total = a[6]
            if not total > 0.0:
                continue
            key, body = r.foot_keys[k]
            r00, r01, r02, r10, r11, r12, r20, r21, r22 = xmat[body].tolist()
            bx, by, bz = xpos[body].tolist()
            cx, cy, cz = a[0] / total - bx, a[1] / total - by, a[2] / total - bz
            fx, fy, fz = a[3], a[4], a[5]
            out[key] = (np.array((r00 * cx + r10 * cy + r20 * cz, r01 * cx + r11 * cy + r21 * cz,
                                  r02 * cx + r12 * cy + r22 * cz)),
                        np.array((r00 * fx + r10 * fy + r20 * fz, r01 * fx + r11 * fy + r21 * fz,
                                  r02 * fx + r12 * fy + r22 * fz)))
        return out

    def _contact_forces(self, con: Any, ncon: int) -> list[tuple[float, float, float]]:
        """Contact-frame force (normal, tangent 1, tangent 2) on geom2 of each contact, as ``mj_contactForce``.

        When every contact is an active condim-3 contact (this model), their efc rows are
        consecutive and read here: an elliptic cone's rows are the contact-frame forces, a
        pyramidal cone's are decoded (``mju_decodePyramid``); otherwise MuJoCo is asked contact
        by contact.
        """
        m, d = self.model, self.data
        if self._condim3_model is not m:
            self._condim3_model = m
            self._condim3 = m.npair == 0 and bool(np.all(m.geom_condim == 3))
        adr = con.efc_address
        first, last = int(adr[0]), int(adr[ncon - 1])
        if self._condim3 and m.opt.cone == _ELLIPTIC and first >= 0 and last == first + 3 * (ncon - 1):
            # elliptic condim-3 rows are the contact-frame forces themselves: (normal, t1, t2)
            e = d.efc_force[first : first + 3 * ncon].tolist()
            return [(0.0 + e[3 * c], 0.0 + e[3 * c + 1], 0.0 + e[3 * c + 2]) for c in range(ncon)]
        if self._condim3 and m.opt.cone == _PYRAMIDAL and first >= 0 and last == first + 4 * (ncon - 1):
            p = d.efc_force[first : first + 4 * ncon].tolist()
            mu = con.friction[:ncon, :2].tolist()
            out = []
            for c in range(ncon):
                p0, p1, p2, p3 = p[4 * c : 4 * c + 4]
                mu0, mu1 = mu[c]
                # normal = sum of the 4 pyramid forces, tangent_i = (p_2i - p_2i+1) * mu_i
                out.append((0.0 + p0 + p1 + p2 + p3, (p0 - p1) * mu0, (p2 - p3) * mu1))
            return out
        f6 = self._f6
        out = []
        for k in range(ncon):
            mujoco.mj_contactForce(m, d, k, f6)  # contact frame, force on geom2 (zero if excluded)
            out.append((float(f6[0]), float(f6[1]), float(f6[2])))
        return out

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
            cache = self._pose_cache = self._all_body_poses()
        return cache[r.rid].copy()

    def _all_body_poses(self) -> dict[int, np.ndarray]:
        self._ensure_kinematics()
        d = self.data
        robots = list(self._robots.values())
        if not robots:
            return {}
        ids = np.concatenate([r.body_ids for r in robots])
        n = len(ids)
        t = np.empty((n, 4, 4))
        t[:, :3, :3] = d.xmat[ids].reshape(n, 3, 3)
        t[:, :3, 3] = d.xpos[ids]
        t[:, 3, :] = _BOTTOM_ROW
        out = {}
        start = 0
        for r in robots:
            out[r.rid] = t[start : start + len(r.body_ids)]
            start += len(r.body_ids)
        return out

    def body_part_names(self, rid: int) -> tuple[str, ...]:
        """SimSpark body part names of robot ``rid``, in the order of :meth:`body_pose_array`."""
        return self._robot(rid).part_names

    def torso_pos_m(self, rid: int) -> np.ndarray:
        """World position of the torso centre, m."""
        r = self._robot(rid)
        return self.data.qpos[r.root_qadr : r.root_qadr + 3].copy()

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
            self._bad_seen = 0  # mj_resetData zeroes MuJoCo's warning counters too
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
        self._cmd[r.sl] = 0.0
        self._pending[r.sl] = np.nan
        self._any_pending = bool(np.any(~np.isnan(self._pending)))
        m.wrap_prm[self._wrap_idx] = -self._cmd
        self._wake(r)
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
        """Trainer ``ball``: ``pos_m`` moves the ball (velocity kept); ``vel_m_s`` sets its velocity, zeroing spin."""
        d = self.data
        if pos_m is not None:
            d.qpos[self._ball_qadr : self._ball_qadr + 3] = [float(x) for x in pos_m]
        if vel_m_s is not None:
            d.qvel[self._ball_dadr : self._ball_dadr + 3] = [float(x) for x in vel_m_s]
            d.qvel[self._ball_dadr + 3 : self._ball_dadr + 6] = 0.0
        self._kin_dirty = True
        self._drop_derived()

    # ------------------------------------------------------------------ state
    def _layout(self) -> np.ndarray:
        return np.array([(r.rid, r.robot_type, r.slot) for r in self._robots.values()], dtype=np.int64).reshape(-1, 3)

    def save_state(self) -> bytes:
        """Exact snapshot of the simulation (MuJoCo integration state + motor and sensor state)."""
        m, d = self.model, self.data
        mj = np.empty(mujoco.mj_stateSize(m, _STATE_SPEC))
        mujoco.mj_getState(m, d, mj, _STATE_SPEC)
        robots = list(self._robots.values())
        buf = io.BytesIO()
        np.savez(
            buf,
            mj=mj,
            cmd=self._cmd,
            pending=self._pending,
            vprev=np.array([r.v_prev for r in robots]).reshape(-1, 3),
            acc=np.array([r.acc for r in robots]).reshape(-1, 3),
            cycle=np.array([self._cycle], dtype=np.int64),
            layout=self._layout(),
            sleep=np.array([(int(r.asleep), r.idle_cycles) for r in robots], dtype=np.int64).reshape(-1, 2),
            sleep_feet=np.array([_pack_feet(r) for r in robots]).reshape(-1, 4, 8),
        )
        return buf.getvalue()

    def restore_state(self, state: bytes) -> None:
        """Restore a ``save_state`` snapshot of this world (same robots). Raises ``ValueError`` otherwise."""
        try:
            with np.load(io.BytesIO(state), allow_pickle=False) as z:
                arrays = {k: z[k] for k in ("mj", "cmd", "pending", "vprev", "acc", "cycle", "layout", "sleep",
                                            "sleep_feet")}
        except (OSError, ValueError, KeyError, EOFError) as exc:
            raise ValueError(f"not a NaoWorld state: {exc}") from exc
        if not np.array_equal(arrays["layout"], self._layout()):
            raise ValueError("state belongs to a world with different robots")
        m, d = self.model, self.data
        if arrays["mj"].shape != (mujoco.mj_stateSize(m, _STATE_SPEC),) or arrays["cmd"].shape != self._cmd.shape:
            raise ValueError("state does not match this world's model")
        mujoco.mj_setState(m, d, arrays["mj"], _STATE_SPEC)
        self._cmd = arrays["cmd"].copy()
        self._pending = arrays["pending"].copy()
        self._any_pending = bool(np.any(~np.isnan(self._pending)))
        for k, r in enumerate(self._robots.values()):
            r.v_prev = arrays["vprev"][k].copy()
            r.acc = arrays["acc"][k].copy()
            r.asleep, r.idle_cycles = bool(arrays["sleep"][k][0]), int(arrays["sleep"][k][1])
            r.sleep_feet = _unpack_feet(r, arrays["sleep_feet"][k])
        self._cycle = int(arrays["cycle"][0])
        m.wrap_prm[self._wrap_idx] = -self._cmd
        mujoco.mj_forward(m, d)
        self._kin_dirty = False
        self._drop_derived()


_FOOT_KEYS = ("lf", "rf", "lf1", "rf1")


def _pack_feet(r: _Robot) -> np.ndarray:
    """``_Robot.sleep_feet`` as a (4, 8) array: per foot key (present, has-data, centre xyz, force xyz)."""
    out = np.zeros((4, 8))
    if r.sleep_feet is not None:
        out[:, 1] = 1.0
        for k, key in enumerate(_FOOT_KEYS):
            if key in r.sleep_feet:
                centre, force = r.sleep_feet[key]
                out[k, 0] = 1.0
                out[k, 2:5] = centre
                out[k, 5:8] = force
    return out


def _unpack_feet(r: _Robot, packed: np.ndarray) -> dict[str, tuple[np.ndarray, np.ndarray]] | None:
    if not packed[:, 1].any():
        return None
    return {key: (packed[k, 2:5].copy(), packed[k, 5:8].copy()) for k, key in enumerate(_FOOT_KEYS) if packed[k, 0]}


def _fix_mean_inertia(m: mujoco.MjModel, clock_dofs: list[int]) -> None:
    """Set ``stat.meaninertia`` from the dofs other than the motor clocks.

    The solver scales its tolerance by the mean inertia; the clocks' huge armature would make
    it ~1e4 times too loose (Newton stopping after 0 iterations). Only the mass matrix is computed:
    at the compile pose every robot stands at the origin, and a full forward pass would collide them
    all with each other (19k contacts and an arena overflow at 22 robots).
    """
    d = mujoco.MjData(m)
    mujoco.mj_kinematics(m, d)
    mujoco.mj_comPos(m, d)
    mujoco.mj_makeM(m, d)
    diag = np.delete(d.M[m.M_rowadr + m.M_rownnz - 1], clock_dofs)  # the diagonal ends each sparse row
    m.stat.meaninertia = float(diag.mean()) if diag.size else 1.0


def _jid(m: mujoco.MjModel, name: str) -> int:
    j = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)
    if j < 0:
        raise KeyError(f"joint {name!r} not in model")
    return j


def _joint_sizes(jtype: int) -> tuple[int, int]:
    if jtype == mujoco.mjtJoint.mjJNT_FREE:
        return 7, 6
    if jtype == mujoco.mjtJoint.mjJNT_BALL:
        return 4, 3
    return 1, 1


__all__ = ["NaoWorld", "yaw_quat_wxyz"]
