"""The ball's response: SimSpark's drag and bouncy contact, switched on once the ball is in play.

rcssserver3d 0.7.3 (``ball.rsg``) gives the ball a DragController (force ``-0.01 v`` N, torque
``-0.00005 w`` N*m) and a bouncy soft contact (bounce 0.8, ERP 0.35, CFM 0.05): a ball rolled at
1 m/s stops after 0.68 m, dropped from 1 m it comes back up to 0.35 m. The stub sets the
drag as the ball's dof damping and the contact as ``PhysicsParams.ball_contact_solref``
(``server_stub/models/nao/README.md``, "The ball"; the ``ball_roll`` / ``ball_bounce`` probes).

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


class BallPhysics:
    """Switches the ball of one compiled model between its resting and its in-play settings."""

    def __init__(self, m: mujoco.MjModel, ball_dadr: int, ball_geom: int, robot_geoms: np.ndarray,
                 physics: PhysicsParams, in_play: bool = False) -> None:
        self._m = m
        self._dofs = slice(ball_dadr, ball_dadr + 6)
        self._geom = ball_geom
        self._is_robot_geom = np.zeros(m.ngeom, dtype=bool)
        self._is_robot_geom[robot_geoms] = True
        self._physics = physics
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
        self.in_play = on

    def after_step(self, d: mujoco.MjData) -> None:
        """Put the ball in play when a robot touches it (called after each cycle's physics)."""
        if self.in_play or d.ncon == 0:
            return
        n = d.ncon
        g1, g2 = d.contact.geom1[:n], d.contact.geom2[:n]
        other = np.where(g1 == self._geom, g2, np.where(g2 == self._geom, g1, -1))
        hit = other[other >= 0]
        if hit.size and self._is_robot_geom[hit].any():
            self.set_in_play(True)
