"""Compile (and recompile) the MuJoCo model of a :class:`~server_stub.physics.world.NaoWorld`.

:func:`compile_world` builds the scene for the current robots (each at the canonical compile
pose: the model's ``qpos0`` and ``invweight0`` do not depend on where robots stand), copies the
state of a previous model by joint name (robots added or removed keep the others' state),
fixes the solver's mean inertia, and collects every index array the world's parts use
(:class:`CompiledWorld`). Frames: world x towards the right goal, y to the top touch line, z up.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import mujoco
import numpy as np

from agent.robot_types import TYPE_GEOMETRY, joints_for_type
from server_stub.physics.model import RobotPlacement, build_scene, clock_name
from server_stub.physics.params import PhysicsParams
from server_stub.physics.robot import RobotRecord

__all__ = ["CompiledWorld", "compile_world", "joint_id"]


@dataclass
class CompiledWorld:
    """A compiled model, its data and the index arrays into them.

    ``clock_qadr``/``clock_dadr``: the robots' motor clock hinges; ``ball_*``: the ball's free
    joint and geom; ``foot_owner``: foot geom -> (robot id, foot index); ``geom_robot``: every
    robot geom -> robot id; ``hinge_qadr``/``hinge_dadr``: every robot hinge, in motor order;
    ``hinge_mdiag``: each hinge's diagonal entry in the sparse mass matrix ``data.M``;
    ``wrap_idx``: each motor tendon's clock coefficient in ``model.wrap_prm``; ``lo``/``hi``
    (rad) and ``vmax`` (rad/s): each hinge's range and speed clamp; ``cmd``/``pending``: the
    motor commands in force and pending (NaN = none), carried over from the old model by robot;
    ``robot_dofs``: every robot dof.
    """

    model: mujoco.MjModel
    data: mujoco.MjData
    clock_qadr: np.ndarray
    clock_dadr: np.ndarray
    ball_qadr: int
    ball_dadr: int
    ball_geom: int
    foot_owner: dict[int, tuple[int, int]]
    geom_robot: dict[int, int]
    hinge_qadr: np.ndarray
    hinge_dadr: np.ndarray
    hinge_mdiag: np.ndarray
    wrap_idx: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    vmax: np.ndarray
    cmd: np.ndarray
    pending: np.ndarray
    robot_dofs: np.ndarray


def _placements(robots: Mapping[int, RobotRecord]) -> list[RobotPlacement]:
    # Canonical compile pose: the model (qpos0, invweight0) does not depend on where robots stand.
    out = []
    for r in robots.values():
        height = TYPE_GEOMETRY[r.robot_type].standing_torso_height_m
        out.append(RobotPlacement(r.robot_type, r.prefix, r.slot, (0.0, 0.0, height)))
    return out


def compile_world(robots: Mapping[int, RobotRecord], substep_s: float, physics: PhysicsParams,
                  old: tuple[mujoco.MjModel, mujoco.MjData] | None,
                  cmd: np.ndarray, pending: np.ndarray) -> CompiledWorld:
    """Compile the world for ``robots`` and refresh each record's index arrays.

    ``old``: the previous model and data, whose state is copied joint by joint (None: a fresh
    world). ``cmd``/``pending``: the motor arrays of the old model, read through each robot's
    old ``sl``. Ends with the clocks turning at 1 rad/s, the tendons set to ``cmd`` and a
    ``mj_forward``.
    """
    xml = build_scene(_placements(robots), substep_s, physics)
    m = mujoco.MjModel.from_xml_string(xml)
    m.opt.timestep = substep_s
    clocks = [joint_id(m, clock_name(r.prefix)) for r in robots.values()]
    _fix_mean_inertia(m, [int(m.jnt_dofadr[j]) for j in clocks])
    d = mujoco.MjData(m)
    old_cmd = {}
    if old is not None:
        om, od = old
        for r in robots.values():
            if r.sl.stop > r.sl.start:
                old_cmd[r.rid] = (cmd[r.sl].copy(), pending[r.sl].copy())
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
    clock_qadr = np.array([m.jnt_qposadr[j] for j in clocks], dtype=np.intp)
    clock_dadr = np.array([m.jnt_dofadr[j] for j in clocks], dtype=np.intp)
    ball_j = joint_id(m, "ball")
    qadr, wrap, lo, hi, vmax, new_cmd, new_pend = [], [], [], [], [], [], []
    foot_owner: dict[int, tuple[int, int]] = {}  # foot geom -> (robot id, foot index)
    start = 0
    for r in robots.values():
        specs = joints_for_type(r.robot_type)
        jids = [joint_id(m, r.prefix + s.perceptor) for s in specs]
        r.qadr = np.array([m.jnt_qposadr[j] for j in jids], dtype=np.intp)
        root = joint_id(m, r.prefix + "root")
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
            w = [a for a in range(adr, adr + num) if m.wrap_objid[a] == joint_id(m, clock_name(r.prefix))]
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
            new_cmd.append(old_cmd[r.rid][0])
            new_pend.append(old_cmd[r.rid][1])
        else:
            new_cmd.append(np.zeros(n))
            new_pend.append(np.full(n, np.nan))
    geom_robot = {g: r.rid for r in robots.values() for g in range(m.ngeom)
                  if int(m.body_rootid[m.geom_bodyid[g]]) == r.torso_body}
    hinge_qadr = np.concatenate(qadr) if qadr else np.zeros(0, dtype=np.intp)
    hinge_dofs = [r.dof_adrs[6:] for r in robots.values()]
    hinge_dadr = np.concatenate(hinge_dofs) if hinge_dofs else np.zeros(0, dtype=np.intp)
    rob = [r.dof_adrs for r in robots.values()]
    out = CompiledWorld(
        model=m, data=d, clock_qadr=clock_qadr, clock_dadr=clock_dadr,
        ball_qadr=int(m.jnt_qposadr[ball_j]), ball_dadr=int(m.jnt_dofadr[ball_j]),
        ball_geom=mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "ball"),
        foot_owner=foot_owner, geom_robot=geom_robot, hinge_qadr=hinge_qadr, hinge_dadr=hinge_dadr,
        # the diagonal entry of each hinge's row is the last of the row in the sparse data.M
        hinge_mdiag=(m.M_rowadr + m.M_rownnz - 1)[hinge_dadr],
        wrap_idx=np.array(wrap, dtype=np.intp), lo=np.array(lo), hi=np.array(hi), vmax=np.array(vmax),
        cmd=np.concatenate(new_cmd) if new_cmd else np.zeros(0),
        pending=np.concatenate(new_pend) if new_pend else np.zeros(0),
        robot_dofs=np.concatenate(rob) if rob else np.zeros(0, dtype=np.intp),
    )
    d.qvel[clock_dadr] = 1.0
    m.wrap_prm[out.wrap_idx] = -out.cmd
    mujoco.mj_forward(m, d)
    return out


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


def joint_id(m: mujoco.MjModel, name: str) -> int:
    """Id of joint ``name`` (``KeyError`` if the model has none)."""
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
