"""Numerical blow-up detection and recovery, per cycle.

MuJoCo's own auto-reset is off (``compile.py``): a cycle after which MuJoCo warned of a bad
``qacc``/``qvel``/``qpos``, or a robot dof moves faster than :data:`MAX_SANE_ROBOT_SPEED`
(or is NaN), is undone and rerun with the offending robots' velocities zeroed
(:meth:`BlowUpGuard.recover`).
"""

from __future__ import annotations

import logging
from collections.abc import Sequence

import mujoco
import numpy as np

from server_stub.physics.ode_contacts import Stepper
from server_stub.physics.robot import RobotRecord

__all__ = ["MAX_SANE_ROBOT_SPEED", "BlowUpGuard"]

log = logging.getLogger(__name__)

_W = mujoco.mjtWarning
_BAD_WARNINGS = tuple(int(w) for w in (_W.mjWARN_BADQACC, _W.mjWARN_BADQVEL, _W.mjWARN_BADQPOS))
_BAD_QACC, _BAD_QVEL, _BAD_QPOS = _BAD_WARNINGS
#: A robot dof faster than this (rad/s or m/s) is a numerical blow-up in the making (motors: <= 8.8 rad/s).
MAX_SANE_ROBOT_SPEED = 500.0


class BlowUpGuard:
    """Counts MuJoCo's bad-state warnings and recovered cycles."""

    def __init__(self) -> None:
        #: MuJoCo's bad-state warning count last seen (zeroed with the data: compile, ``mj_resetData``)
        self.bad_seen = 0
        #: cycles recovered so far
        self.recoveries = 0

    def unstable(self, d: mujoco.MjData, robot_dofs: np.ndarray | slice) -> bool:
        """The last cycle blew up (a new bad-state warning, or a robot dof too fast or NaN)."""
        counts = d.warning.number.tolist()
        bad = counts[_BAD_QACC] + counts[_BAD_QVEL] + counts[_BAD_QPOS]
        if bad != self.bad_seen:
            self.bad_seen = bad
            return True
        # not (|v| <= limit) for every dof, with plain floats (this runs every cycle; numpy's
        # max and min of a few dozen numbers cost more): a NaN makes the sum NaN, which fails
        # s == s, so a NaN anywhere is caught as numpy's NaN maximum was
        v = d.qvel[robot_dofs].tolist()
        if not v:
            return False
        s = sum(v)
        return not (max(v) <= MAX_SANE_ROBOT_SPEED and -MAX_SANE_ROBOT_SPEED <= min(v) and s == s)

    def recover(self, m: mujoco.MjModel, d: mujoco.MjData, robots: Sequence[RobotRecord], nsub: int,
                cycle_s: float, start: tuple[np.ndarray, np.ndarray, np.ndarray, float],
                ball_dadr: int, clock_dadr: np.ndarray, robot_dofs: np.ndarray | slice, sim_time_s: float,
                step: Stepper = mujoco.mj_step) -> None:
        """Undo a cycle that blew up: restore its ``start`` state (qpos, qvel, qacc_warmstart, time),
        zero the offending robots' velocities, rerun its ``nsub`` substeps.

        Offenders are the robots with a non-finite or insane state after the bad cycle (or, if the
        blow-up spread through the shared solver, all robots). If the rerun blows up too, every
        velocity is zeroed and the cycle's physics is skipped (time still advances).
        """
        qpos0, qvel0, warm0, time0 = start
        self.recoveries += 1
        bad_rids = []
        for r in robots:
            v = d.qvel[r.dof_adrs]
            q = d.qpos[r.qadr]
            if not (np.all(np.isfinite(q)) and np.all(np.abs(v) <= MAX_SANE_ROBOT_SPEED)):
                bad_rids.append(r)
        if not bad_rids:
            bad_rids = list(robots)
        log.warning(
            "physics blow-up at t=%.3f s (robots %s): restoring the cycle with their velocities zeroed",
            sim_time_s, [r.rid for r in bad_rids],
        )
        for attempt in range(2):
            d.qpos[:] = qpos0
            d.qvel[:] = qvel0
            d.qacc_warmstart[:] = 0.0 if attempt else warm0
            d.time = time0
            offenders = bad_rids if attempt == 0 else list(robots)
            for r in offenders:
                d.qvel[r.dof_adrs] = 0.0
                d.qacc_warmstart[r.dof_adrs] = 0.0
            if attempt == 1:
                d.qvel[ball_dadr : ball_dadr + 6] = 0.0
            d.qvel[clock_dadr] = 1.0
            step(m, d, nsub)
            if not self.unstable(d, robot_dofs):
                return
        log.error("physics blow-up persists at t=%.3f s: skipping this cycle's physics", sim_time_s)
        d.qpos[:] = qpos0
        d.qvel[:] = 0.0
        d.qvel[clock_dadr] = 1.0
        d.qacc_warmstart[:] = 0.0
        d.time = time0 + cycle_s
        mujoco.mj_forward(m, d)
        self.unstable(d, robot_dofs)  # re-baseline the warning counters
