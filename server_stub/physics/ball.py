"""The ball's response: SimSpark's drag, bouncy contact and kick restitution, switched on once the ball is in play.

rcssserver3d 0.7.3 (``ball.rsg``) gives the ball a DragController (force ``-0.01 v`` N, torque
``-0.00005 w`` N*m) and a bouncy soft contact (bounce 0.8, ERP 0.35, CFM 0.05): a ball rolled at
1 m/s stops after 0.68 m, dropped from 1 m it comes back up to 0.35 m. The stub sets the
drag as the ball's dof damping and the contact as ``PhysicsParams.ball_contact_solref``
(``docs/nao-model.md``, "The ball"; the ``ball_roll`` / ``ball_bounce`` probes).

A kick is ODE's bounce too: a robot part that hits the ball at more than 0.8 m/s (relative,
along the contact normal) sends it off at 0.8 times that speed relative to the part (ODE applies
the bounce as a velocity constraint in one step). MuJoCo's soft contact cannot do that at the
20 ms step (a contact stiff enough for it is unstable for a 26 g ball), so on the cycle a robot
part starts touching the ball the ball gets that separation speed along the contact normal.

Those settings change MuJoCo's solve of the whole world, even for a ball lying still far from
every robot, so they apply only while the ball is *in play*: from the first contact with a
robot or the first launch with a velocity (a trainer ``ball`` command), until the ball is put
down at rest again (a ``ball`` position without velocity from rest, a stand reset). A ball that
is only parked, as in every walking trial, keeps the resting contact of the committed runs, so
those trials stay bit for bit what they were.
"""

from __future__ import annotations

import mujoco
import numpy as np

from server_stub.physics.params import RESTING_BALL_SOLREF, PhysicsParams

__all__ = ["BallPhysics"]


#: ODE's bounce between a NAO part and the ball (``ball.rsg``: bounce 0.8 from 0.8 m/s)
KICK_RESTITUTION = 0.8
KICK_MIN_SPEED_M_S = 0.8
#: robots whose root is farther from the ball than this cannot touch it (m): no contact scan
_REACH_M = 1.0


class BallPhysics:
    """The ball of one compiled model: its resting or in-play settings, and the kick restitution."""

    def __init__(self, m: mujoco.MjModel, ball_qadr: int, ball_dadr: int, ball_geom: int,
                 robot_geoms: np.ndarray, robot_root_qadrs: np.ndarray, physics: PhysicsParams,
                 in_play: bool = False) -> None:
        self._m = m
        self._dofs = slice(ball_dadr, ball_dadr + 6)
        self._lin = slice(ball_dadr, ball_dadr + 3)
        self._ang = slice(ball_dadr + 3, ball_dadr + 6)
        self._quat = slice(ball_qadr + 3, ball_qadr + 7)
        self._geom = ball_geom
        self._is_robot_geom = np.zeros(m.ngeom, dtype=bool)
        self._is_robot_geom[robot_geoms] = True
        self._root_x = [int(a) for a in robot_root_qadrs]  # each robot's root x; y follows it
        self._ball_x = ball_qadr
        self._physics = physics
        self._touching: frozenset[int] = frozenset()
        self._v_before = np.zeros(3)
        self._vel6 = np.zeros(6)
        self.in_play = False
        self.set_in_play(in_play)

    def set_in_play(self, on: bool) -> None:
        """Apply the in-play settings (drag, bouncy contact) or the resting ones."""
        m, p = self._m, self._physics
        if on:
            m.dof_damping[self._dofs] = (p.ball_linear_drag_n_s_m,) * 3 + (p.ball_angular_drag_n_m_s,) * 3
            m.geom_solref[self._geom] = p.ball_contact_solref
            m.geom_priority[self._geom] = 1  # its own contact, not a mix with the other geom's
        else:
            m.dof_damping[self._dofs] = 0.0
            m.geom_solref[self._geom] = RESTING_BALL_SOLREF
            m.geom_priority[self._geom] = 0
            self._touching = frozenset()
        self.in_play = on

    def _within_reach(self, d: mujoco.MjData) -> bool:
        """Some robot's root is within ``_REACH_M`` of the ball in the ground plane (plain floats:
        this runs every cycle)."""
        q = d.qpos
        bx, by = float(q[self._ball_x]), float(q[self._ball_x + 1])
        for a in self._root_x:
            dx, dy = float(q[a]) - bx, float(q[a + 1]) - by
            if dx * dx + dy * dy < _REACH_M * _REACH_M:
                return True
        return False

    def before_step(self, d: mujoco.MjData) -> None:
        """Remember the ball's velocity before the cycle's physics (for the kick restitution)."""
        self._v_before[:] = d.qvel[self._lin]

    def after_step(self, d: mujoco.MjData) -> None:
        """After the cycle's physics: a robot part touching the ball puts it in play, and a part
        that newly hits it gives it ODE's bounce (see the module docstring)."""
        if d.ncon == 0 or (not self._touching and not self._within_reach(d)):
            self._touching = frozenset()
            return
        n = d.ncon
        g1, g2 = d.contact.geom1[:n], d.contact.geom2[:n]
        other = np.where(g1 == self._geom, g2, np.where(g2 == self._geom, g1, -1))
        ks = np.nonzero((other >= 0) & self._is_robot_geom[np.maximum(other, 0)])[0]
        if not ks.size:
            self._touching = frozenset()
            return
        if not self.in_play:
            self.set_in_play(True)
        touching = frozenset(int(other[k]) for k in ks)
        for k in ks:
            part = int(other[k])
            if part in self._touching:
                continue
            self._kick(d, int(k), part, 1.0 if int(g2[k]) == self._geom else -1.0)
        self._touching = touching

    def _kick(self, d: mujoco.MjData, k: int, part: int, sign: float) -> None:
        normal = sign * d.contact.frame[k][:3]  # from the robot part to the ball
        # the part's velocity at the end of the cycle's step (it hits the ball during the step)
        m = self._m
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        mujoco.mj_comVel(m, d)
        mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_GEOM, part, self._vel6, 0)
        w, v = self._vel6[:3], self._vel6[3:]
        contact_pos = d.geom_xpos[self._geom] - normal * float(m.geom_size[self._geom][0])
        v_part = v + np.cross(w, contact_pos - d.geom_xpos[part])
        approach = float((v_part - self._v_before) @ normal)
        if approach <= KICK_MIN_SPEED_M_S:
            return
        ball_v = d.qvel[self._lin]
        wanted = float(v_part @ normal) + KICK_RESTITUTION * approach
        now = float(ball_v @ normal)
        if wanted > now:
            ball_v = ball_v + (wanted - now) * normal
            d.qvel[self._lin] = ball_v
            self._roll(d, ball_v)

    def _roll(self, d: mujoco.MjData, ball_v: np.ndarray) -> None:
        """Spin the kicked ball as if it rolled along its horizontal velocity: ODE's foot contact
        (mu = inf) lets the ball leave the foot turning forward, so it does not lose the 2/7 of its
        speed that a ball without spin loses to the ground's friction (real kicks: 0.92 m of travel
        per m/s of launch speed; without spin the stub's went 0.81)."""
        spin_world = np.array([-ball_v[1], ball_v[0], 0.0]) / float(self._m.geom_size[self._geom][0])
        rot = np.empty(9)
        mujoco.mju_quat2Mat(rot, d.qpos[self._quat])
        d.qvel[self._ang] = rot.reshape(3, 3).T @ spin_world  # a free joint's spin is in the ball's frame
