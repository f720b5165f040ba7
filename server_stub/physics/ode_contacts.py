"""ODE's contact law for the robots' contacts with the field, imposed on MuJoCo's constraint rows.

rcssserver3d 0.7.3 steps ODE with ``dWorldStep`` (an exact LCP) and gives every NAO <-> field
contact point mu = infinity, soft ERP 0.4, soft CFM 1e-4 and force-dependent slip (FDS) 5e-3 in
both friction directions (``../shared/reference/rcssserver3d-protocol.md`` §6.3; the field's
surface layer is 1 mm). With those settings ODE solves, per contact point and step ``h``,

* normal:   ``v_n' = ERP * max(depth - layer, 0) / h - CFM * f_n``, ``f_n >= 0``;
* friction: ``v_t' = -slip * f_t`` in each of the two tangent directions, unbounded (mu = inf),

where ``v'`` is the contact-frame velocity at the end of the step and ``f`` the force (N). So a
touching corner of a foot is a viscous damper of ``1 / slip`` = 200 N*s/m against sliding whatever
its load, and the normal direction is a spring of ``ERP / (h * CFM)`` = 2e5 N/m with a damper of
``1 / CFM`` = 1e4 N*s/m (both per contact point, not per foot).

MuJoCo's soft constraint of a row solves ``f = -D * (a - a_ref)`` with the row's acceleration
``a = (v' - v) / h``. Choosing ``a_ref = s - v / h`` gives ``f = -(D / h) * (v' - h * s)``, which
is ODE's law with ``D = h / CFM`` and ``s = ERP * depth / h**2`` for the normal row and ``D = h /
slip``, ``s = 0`` for the friction rows. MuJoCo derives ``D`` from ``solref`` / ``solimp`` and the
effective mass at the contact, so no model attribute can express this; :class:`OdeContactLaw` writes
``efc_D``, ``efc_R`` and ``efc_aref`` of those rows between ``mj_step1`` and ``mj_step2`` instead.
The contacts stay on MuJoCo's elliptic cone with mu = 100 (mu = inf as nearly as the cone allows);
the contact's regularised cone coefficient (``mjContact.mu``) is set to match these ``D`` so that
MuJoCo's cone cost stays continuous between its zones (else Newton fails to converge and the
world blows up).

``contact_law="fds"`` writes only the friction rows (force-dependent slip) and leaves the normal
rows and the cone as compiled. Robot <-> robot contacts get the NAO <-> NAO surface (ERP 0.6);
the ball's contacts (its own law, ``ball.py``) and the walls' are left as compiled.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING

import mujoco
import numpy as np

if TYPE_CHECKING:
    from server_stub.physics.params import PhysicsParams

__all__ = ["OdeContactLaw", "OdeSurface", "Stepper", "stepper_for"]

#: ``step(model, data, nstep)``: advances the world ``nstep`` MuJoCo steps (``mujoco.mj_step``'s signature).
Stepper = Callable[[mujoco.MjModel, mujoco.MjData, int], None]

_ELLIPTIC = int(mujoco.mjtConstraint.mjCNSTR_CONTACT_ELLIPTIC)


@dataclass(frozen=True, slots=True)
class OdeSurface:
    """One ODE contact surface: soft ERP (1), soft CFM (m/(s*N)), FDS slip (m/(s*N)), surface layer (m)."""

    erp: float = 0.4
    cfm: float = 1e-4
    slip: float = 5e-3
    surface_layer_m: float = 0.001

    def __post_init__(self) -> None:
        if not (0.0 <= self.erp <= 1.0) or self.cfm <= 0 or self.slip <= 0 or self.surface_layer_m < 0:
            raise ValueError(f"ODE surface needs 0 <= erp <= 1, cfm > 0, slip > 0, layer >= 0: {self}")


class OdeContactLaw:
    """Steps a MuJoCo world with ODE's law on the robots' contacts with the field and each other.

    ``geom_robot``: per model geom, the id of the robot it belongs to (-1: not a robot part);
    ``field_geom``: the field plane. ``field``: the NAO <-> field surface; ``robots``: NAO <-> NAO
    (ERP 0.6, CFM 1e-4, slip 5e-3; ``None`` leaves those contacts as compiled). Call :meth:`step`
    where ``mujoco.mj_step(m, d, n)`` would be called.
    """

    def __init__(self, geom_robot: np.ndarray, field_geom: int, field: OdeSurface,
                 robots: OdeSurface | None = None, normal: bool = True) -> None:
        self.geom_robot = np.asarray(geom_robot, dtype=np.intp)
        self.field_geom = int(field_geom)
        self.field = field
        self.robots = robots
        #: False: only the friction rows follow ODE (force-dependent slip); the normal rows, and the
        #: cone, stay as compiled (``contact_law="fds"``)
        self.normal = normal

    def step(self, m: mujoco.MjModel, d: mujoco.MjData, nstep: int = 1) -> None:
        for _ in range(nstep):
            mujoco.mj_step1(m, d)
            self.impose(m, d)
            mujoco.mj_step2(m, d)

    def impose(self, m: mujoco.MjModel, d: mujoco.MjData) -> None:
        """Rewrite those contacts' rows of ``d`` (after ``mj_step1``, before ``mj_step2``)."""
        ncon = d.ncon
        if ncon == 0:
            return
        con = d.contact
        g1, g2 = con.geom1[:ncon], con.geom2[:ncon]
        r1, r2 = self.geom_robot[g1], self.geom_robot[g2]
        usable = (con.efc_address[:ncon] >= 0) & (con.dim[:ncon] == 3)
        field = usable & (((g1 == self.field_geom) & (r2 >= 0)) | ((g2 == self.field_geom) & (r1 >= 0)))
        self._write(m, d, np.flatnonzero(field), self.field, self.normal)
        if self.robots is not None:
            pair = usable & (r1 >= 0) & (r2 >= 0) & (r1 != r2)
            self._write(m, d, np.flatnonzero(pair), self.robots, self.normal)

    @staticmethod
    def _write(m: mujoco.MjModel, d: mujoco.MjData, cids: np.ndarray, s: OdeSurface, normal: bool) -> None:
        if cids.size == 0:
            return
        adr = d.contact.efc_address[cids]
        if d.efc_type[adr[0]] != _ELLIPTIC:
            raise RuntimeError("ODE's contact law needs MuJoCo's elliptic cone (contact_cone=elliptic)")
        h = m.opt.timestep
        fr = np.concatenate((adr + 1, adr + 2))
        _set_impedance(d, fr, h / s.slip)
        d.efc_aref[fr] = -d.efc_vel[fr] / h
        if not normal:
            return
        depth = np.maximum(-d.efc_pos[adr] - s.surface_layer_m, 0.0)
        _set_impedance(d, adr, h / s.cfm)
        d.efc_aref[adr] = s.erp * depth / (h * h) - d.efc_vel[adr] / h
        # the cone's regularised mu that keeps MuJoCo's elliptic cost continuous between its zones
        # for these D (D_t = D_n * friction**2 / mu**2); the cone itself stays |f_t| <= friction * f_n
        d.contact.mu[cids] = d.contact.friction[cids, 0] * np.sqrt(s.slip / s.cfm)


def _set_impedance(d: mujoco.MjData, rows: np.ndarray, impedance: float) -> None:
    """Sets rows' ``D`` (and ``R = 1 / D``) where the solver reads them.

    ``mj_step1`` copies ``efc_D`` and ``efc_R`` into the constraint islands' arrays (``iefc_D``,
    ``iefc_R``) when it finds them; the island solver then reads only those, so a value written
    to ``efc_D`` alone is silently ignored whenever the world has islands (a NAO and the ball are
    two). ``efc_aref`` and the contacts' ``mu`` are read at solve time and need no copy.
    """
    d.efc_D[rows] = impedance
    d.efc_R[rows] = 1.0 / impedance
    if d.nisland > 0:
        irows = d.map_efc2iefc[rows]
        d.iefc_D[irows] = impedance
        d.iefc_R[irows] = 1.0 / impedance


def stepper_for(m: mujoco.MjModel, physics: PhysicsParams, geom_robot: Mapping[int, int]) -> Stepper:
    """How the world with ``physics`` steps: ``mujoco.mj_step`` itself, or ODE's contact law around it
    (``physics.contact_law == "ode"``). ``geom_robot``: robot part geom -> robot id."""
    if physics.contact_law not in ("ode", "fds"):
        return mujoco.mj_step
    owner = np.full(m.ngeom, -1, dtype=np.intp)
    for g, rid in geom_robot.items():
        owner[g] = rid
    field = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "field")
    law = OdeContactLaw(
        owner, field,
        OdeSurface(physics.ode_field_erp, physics.ode_field_cfm, physics.ode_slip, physics.ode_surface_layer_m),
        OdeSurface(physics.ode_robot_erp, physics.ode_field_cfm, physics.ode_slip, physics.ode_surface_layer_m),
        normal=physics.contact_law == "ode",
    )
    return law.step
