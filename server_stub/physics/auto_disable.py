"""ODE's auto-disable as rcssserver3d runs it, emulated once per cycle (one ODE step).

A robot all of whose bodies moved slower than ``physics.auto_disable_speed`` (m/s and rad/s)
for ``physics.auto_disable_cycles`` cycles in a row falls asleep: its velocities are zeroed
and it stays frozen where it is (also in the air after a trainer ``move``) until one of its
hinges is commanded a non-zero speed (:meth:`RobotRecord.wake`) or the ball or another robot
touches it. A sleeper keeps reporting the foot forces it had when it fell asleep.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence

import mujoco
import numpy as np

from server_stub.physics.contacts import FootForces
from server_stub.physics.params import PhysicsParams
from server_stub.physics.robot import RobotRecord

__all__ = ["apply_auto_disable"]


def apply_auto_disable(m: mujoco.MjModel, d: mujoco.MjData, robots: Iterable[RobotRecord],
                       sleepers: Sequence[RobotRecord], qpos0: np.ndarray, physics: PhysicsParams,
                       touched: Callable[[], set[int]],
                       all_foot_forces: Callable[[], dict[int, FootForces]]) -> None:
    """After a cycle's physics: freeze the ``sleepers`` (asleep at its start) where they were
    (``qpos0``), wake those the ball or another robot touched, and put robots idle for long
    enough to sleep. ``touched``/``all_foot_forces``: the world's contact readings, asked only
    when needed."""
    touched_ids = touched() if sleepers else set()
    for r in sleepers:
        if r.rid in touched_ids:
            r.wake()
            continue
        d.qpos[r.qpos_adrs] = qpos0[r.qpos_adrs]
        d.qvel[r.dof_adrs] = 0.0
    if sleepers:
        mujoco.mj_kinematics(m, d)
    limit = physics.auto_disable_speed
    limit2 = limit * limit
    qvel = d.qvel
    for r in robots:
        if r.asleep:
            continue
        # the torso is one of the bodies: its own speed decides at once while the robot moves
        # (free joint: world linear velocity of the torso centre, and its angular velocity)
        a = r.root_dadr
        vx, vy, vz, wx, wy, wz = qvel[a : a + 6].tolist()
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
        if r.idle_cycles >= physics.auto_disable_cycles:
            r.sleep_feet = all_foot_forces().get(r.rid, {})
            r.asleep = True
            d.qvel[r.dof_adrs] = 0.0
