"""The motors of every robot in a world: commands held and pending, and how they drive MuJoCo.

The command rules themselves (clamp, the 0.7.3 stop rule) are in :mod:`server_stub.physics.motor`.
Each hinge's motor is a tendon coupling the hinge with its robot's clock (``model.py``); a command
``v`` (rad/s) sets the tendon's clock coefficient to ``-v`` (``model.wrap_prm``), and the tendon's
friction row holds ``qdot - v`` at zero with at most :data:`MOTOR_MAX_TORQUE_NM`.

Arrays are in motor order: robot by robot (insertion order), each robot's hinges in
``joint_names`` order (``RobotRecord.sl`` is a robot's slice).
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import mujoco
import numpy as np

from agent.robot_types import MOTOR_MAX_TORQUE_NM
from server_stub.physics.compile import CompiledWorld
from server_stub.physics.motor import resolve_commands
from server_stub.physics.ode_contacts import Stepper
from server_stub.physics.params import PhysicsParams
from server_stub.physics.robot import RobotRecord, index_view

__all__ = ["MotorBank"]

_FRICTION_TENDON = int(mujoco.mjtConstraint.mjCNSTR_FRICTION_TENDON)


class MotorBank:
    """Motor commands of all robots: ``cmd`` in force (rad/s), ``pending`` for the next cycle (NaN = none)."""

    def __init__(self, physics: PhysicsParams) -> None:
        self.physics = physics
        self.cmd = np.zeros(0)
        self.pending = np.zeros(0)
        self.any_pending = False
        self.wrap_idx = np.zeros(0, dtype=np.intp)
        self.hinge_qadr = np.zeros(0, dtype=np.intp)
        self.hinge_dadr = np.zeros(0, dtype=np.intp)
        self.hinge_mdiag = np.zeros(0, dtype=np.intp)
        self.vmax_list: list[float] = []
        self.rule_lo = np.zeros(0)
        self.rule_hi = np.zeros(0)
        self._qadr_ix: slice | np.ndarray = self.hinge_qadr
        self._dadr_ix: slice | np.ndarray = self.hinge_dadr
        self._wrap_ix: slice | np.ndarray = self.wrap_idx

    def configure(self, compiled: CompiledWorld) -> None:
        """Take the arrays of a newly compiled model (the commands carried over included)."""
        self.hinge_qadr, self.hinge_dadr = compiled.hinge_qadr, compiled.hinge_dadr
        self.hinge_mdiag, self.wrap_idx = compiled.hinge_mdiag, compiled.wrap_idx
        # the same indices as slices where they are runs (one robot's are): the per-cycle reads and writes
        self._qadr_ix, self._dadr_ix = index_view(self.hinge_qadr), index_view(self.hinge_dadr)
        self._wrap_ix = index_view(self.wrap_idx)
        #: the stop rule's limits (the joint limits widened by ``physics.stop_rule_allowance_deg``)
        slack = math.radians(self.physics.stop_rule_allowance_deg)
        self.rule_lo, self.rule_hi = compiled.lo - slack, compiled.hi + slack
        self.vmax_list = [float(x) for x in compiled.vmax.tolist()]
        self.cmd = compiled.cmd
        self.pending = compiled.pending
        self.any_pending = bool(np.any(~np.isnan(self.pending)))

    def repack(self, robots: Mapping[int, RobotRecord], saved: Mapping[int, tuple[np.ndarray, np.ndarray]]) -> None:
        """New slices for ``robots`` (one was removed) with their ``saved`` (cmd, pending) rows."""
        cmd = [saved[r.rid][0] for r in robots.values()]
        pend = [saved[r.rid][1] for r in robots.values()]
        start = 0
        for r in robots.values():
            n = len(r.names)
            r.sl = slice(start, start + n)
            r.name_index = {name: start + k for k, name in enumerate(r.names)}
            start += n
        self.cmd = np.concatenate(cmd) if cmd else np.zeros(0)
        self.pending = np.concatenate(pend) if pend else np.zeros(0)

    # --- commands ----------------------------------------------------------------------------
    def set_one(self, r: RobotRecord, perceptor_name: str, speed_rad_s: float) -> None:
        """Pend one command (clamped; NaN ignored; a non-zero one wakes the robot)."""
        i = r.name_index.get(perceptor_name)
        if i is None:
            raise KeyError(f"robot {r.rid} (type {r.robot_type}) has no joint {perceptor_name!r}")
        v = float(speed_rad_s)
        if v != v:  # NaN: ignored
            return
        if v != 0.0:
            r.wake()
        vmax = self.vmax_list[i]
        self.pending[i] = vmax if v > vmax else (-vmax if v < -vmax else v)
        self.any_pending = True

    def set_many(self, r: RobotRecord, speeds_rad_s: Mapping[str, float]) -> None:
        """:meth:`set_one` for every (name, speed), in order; an unknown name raises after the ones before it."""
        index = r.name_index
        vmax_list = self.vmax_list
        pending = self.pending
        # a non-zero command wakes the robot (once is enough: awake and idle 0 stay so in this loop)
        wake = r.asleep or r.idle_cycles
        set_any = False
        try:
            for name, speed in speeds_rad_s.items():
                i = index[name]
                v = float(speed)
                if v != v:  # NaN: ignored
                    continue
                if wake and v != 0.0:
                    r.wake()
                    wake = False
                vmax = vmax_list[i]
                pending[i] = vmax if v > vmax else (-vmax if v < -vmax else v)
                set_any = True
        except KeyError:
            raise KeyError(f"robot {r.rid} (type {r.robot_type}) has no joint {name!r}") from None
        finally:
            if set_any:
                self.any_pending = True

    def resolve(self, m: mujoco.MjModel, d: mujoco.MjData) -> bool:
        """Start of a cycle: the pending commands replace those in force by the 0.7.3 rules. True if any changed."""
        if not self.any_pending:
            return False
        cmd = resolve_commands(self.pending, self.cmd, d.qpos[self._qadr_ix], self.rule_lo, self.rule_hi)
        changed = bool((cmd != self.cmd).any())  # np.array_equal's answer (no NaN in force), cheaper
        self.cmd = cmd
        self.pending.fill(np.nan)
        self.any_pending = False
        m.wrap_prm[self._wrap_ix] = -self.cmd
        return changed

    def hold_still(self, r: RobotRecord, m: mujoco.MjModel) -> None:
        """Robot ``r``'s commands 0 and nothing pending for it (the stand reset)."""
        self.cmd[r.sl] = 0.0
        self.pending[r.sl] = np.nan
        self.any_pending = bool(np.any(~np.isnan(self.pending)))
        m.wrap_prm[self.wrap_idx] = -self.cmd

    def restore(self, cmd: np.ndarray, pending: np.ndarray) -> None:
        """Commands of a snapshot (the caller sets the model's tendons with :meth:`apply`)."""
        self.cmd = cmd.copy()
        self.pending = pending.copy()
        self.any_pending = bool(np.any(~np.isnan(self.pending)))

    def apply(self, m: mujoco.MjModel) -> None:
        """Write the commands in force into the motor tendons."""
        m.wrap_prm[self.wrap_idx] = -self.cmd

    # --- stepping ----------------------------------------------------------------------------
    def step_after_command_change(self, m: mujoco.MjModel, d: mujoco.MjData, nsub: int,
                                  steady_qacc: np.ndarray, step: Stepper = mujoco.mj_step) -> None:
        """Run the cycle's ``nsub`` substeps after new motor velocities, warm-starting the solver where it helps.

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
        dadr = self._dadr_ix
        reach = (self.cmd - d.qvel[dadr]) / m.opt.timestep
        limit = MOTOR_MAX_TORQUE_NM / d.M[self.hinge_mdiag]
        d.qacc_warmstart[dadr] = np.minimum(np.maximum(reach, -limit), limit)  # np.clip, cheaper
        step(m, d, 1)
        if nsub > 1:
            d.qacc_warmstart[:] = steady_qacc
            step(m, d, nsub - 1)

    # --- readings ----------------------------------------------------------------------------
    def commands(self, r: RobotRecord) -> dict[str, float]:
        """The motor target velocities (rad/s) in force for robot ``r``."""
        return dict(zip(r.names, self.cmd[r.sl].tolist(), strict=True))

    @staticmethod
    def torques_nm(d: mujoco.MjData, r: RobotRecord) -> dict[str, float]:
        """Torque (N*m) each of robot ``r``'s motors applied in the last substep (|value| <= FMax)."""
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
