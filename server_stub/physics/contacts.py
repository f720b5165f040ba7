"""Contacts decoded: the NAO's foot force-resistance (FRP) and who touches whom.

Frames: contact positions and forces in the world frame; the FRP is reported in each foot's
frame (centre of pressure relative to the foot centre, m; summed force on the foot, N).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from typing import Any

import mujoco
import numpy as np

from server_stub.physics.robot import RobotRecord

__all__ = ["ContactDecoder", "FootForces", "touched_robots"]

#: Per foot key ('lf', 'rf'; type 4 toes 'lf1', 'rf1'): (centre_m, force_n), foot frame.
FootForces = dict[str, tuple[np.ndarray, np.ndarray]]

_PYRAMIDAL = int(mujoco.mjtCone.mjCONE_PYRAMIDAL)
_ELLIPTIC = int(mujoco.mjtCone.mjCONE_ELLIPTIC)


class ContactDecoder:
    """Reads MuJoCo's contact list; remembers per model whether its fast paths apply."""

    def __init__(self) -> None:
        self._condim3_model: mujoco.MjModel | None = None
        self._condim3 = False
        self._f6 = np.zeros(6)

    def all_foot_forces(self, m: mujoco.MjModel, d: mujoco.MjData, robots: Mapping[int, RobotRecord],
                        foot_owner: Mapping[int, tuple[int, int]],
                        ensure_kinematics: Callable[[], None]) -> dict[int, FootForces]:
        """The FRP of every robot with a foot in contact, keyed by robot id (at current kinematics).

        ``foot_owner``: foot geom -> (robot id, foot index); ``ensure_kinematics`` is called
        before the foot frames are read (only when there are contacts). The handful of contacts
        per robot is summed in plain Python floats (cheaper than numpy calls at this size).
        """
        ncon = d.ncon
        if ncon == 0:
            return {}
        ensure_kinematics()
        con = d.contact
        hits = []  # (contact, robot, foot, +1 if the foot is geom2 (the force acts on it) else -1)
        for c, (g1, g2) in enumerate(con.geom[:ncon].tolist()):
            o = foot_owner.get(g2)
            if o is not None:
                hits.append((c, o[0], o[1], 1.0))
                continue
            o = foot_owner.get(g1)
            if o is not None:
                hits.append((c, o[0], o[1], -1.0))
        if not hits:
            return {}
        fc = self.contact_forces(m, d, con, ncon)
        frames = con.frame[:ncon].tolist()
        points = con.pos[:ncon].tolist()
        # per robot, per foot: sum of position * |f| (3), sum of force (3), sum of |f|
        sums: dict[int, list[list[float]]] = {}
        for c, rid, k, sign in hits:
            acc = sums.get(rid)
            if acc is None:
                acc = sums[rid] = [[0.0] * 7 for _ in robots[rid].foot_keys]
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
        return {rid: _feet_in_foot_frames(d, robots[rid], acc) for rid, acc in sums.items()}

    def contact_forces(self, m: mujoco.MjModel, d: mujoco.MjData, con: Any,
                       ncon: int) -> list[tuple[float, float, float]]:
        """Contact-frame force (normal, tangent 1, tangent 2) on geom2 of each contact, as ``mj_contactForce``.

        When every contact is an active condim-3 contact (this model), their efc rows are
        consecutive and read here: an elliptic cone's rows are the contact-frame forces, a
        pyramidal cone's are decoded (``mju_decodePyramid``); otherwise MuJoCo is asked contact
        by contact.
        """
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


def _feet_in_foot_frames(d: mujoco.MjData, r: RobotRecord, acc: list[list[float]]) -> FootForces:
    """Per-foot world sums (see ``all_foot_forces``) -> (centre, force) in each foot's frame."""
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


def touched_robots(d: mujoco.MjData, geom_robot: Mapping[int, int], ball_geom: int) -> set[int]:
    """Robots in contact with the ball or with another robot (``geom_robot``: robot geom -> robot id)."""
    out: set[int] = set()
    for k in range(d.ncon):
        g1, g2 = int(d.contact.geom1[k]), int(d.contact.geom2[k])
        r1, r2 = geom_robot.get(g1), geom_robot.get(g2)
        if r1 is None and r2 is None:
            continue
        if r1 is not None and r2 is not None and r1 != r2:
            out.update((r1, r2))
        elif ball_geom in (g1, g2):
            out.add(r1 if r1 is not None else r2)  # type: ignore[arg-type]
    return out
