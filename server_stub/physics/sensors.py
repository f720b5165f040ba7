"""The NAO's inertial sensors and body poses, read from MuJoCo's state.

Frames: world x towards the right goal, y to the top touch line, z up (m). Torso frame x = the
robot's right, y = forward, z = up.

* Accelerometer (SimSpark's): the finite difference of the torso's world velocity over the
  previous cycle minus gravity, turned into the torso frame, sampled *before* the cycle's
  physics (so it lags one cycle): :func:`sample_accelerometers`.
* Gyro: the free joint's angular velocity, which MuJoCo keeps in the body (torso) frame:
  :func:`gyro_deg_s`.
* Body poses: world 4x4 of every SimSpark body part, for all robots in one pass
  (:func:`all_body_poses`).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import mujoco
import numpy as np

from server_stub.physics.robot import RobotRecord

__all__ = ["GRAVITY_M_S2", "all_body_poses", "gyro_deg_s", "sample_accelerometers"]

#: Gravity in the world frame, m/s^2.
GRAVITY_M_S2 = np.array([0.0, 0.0, -9.81])
_GRAVITY = tuple(GRAVITY_M_S2.tolist())
_BOTTOM_ROW = np.array([0.0, 0.0, 0.0, 1.0])


def sample_accelerometers(d: mujoco.MjData, robots: Iterable[RobotRecord], cycle_s: float, buf: np.ndarray) -> None:
    """Set each robot's ``acc`` (torso frame, m/s^2) from its torso velocity now and a cycle ago.

    ``buf``: a (9,) scratch array for the torso's rotation matrix.
    """
    inv_dt = 1.0 / cycle_s
    rot_t = buf.reshape(3, 3).T
    gx, gy, gz = _GRAVITY
    qvel, qpos = d.qvel, d.qpos
    for r in robots:
        a = r.root_dadr
        v = qvel[a : a + 3].copy()
        mujoco.mju_quat2Mat(buf, qpos[r.root_qadr + 3 : r.root_qadr + 7])
        # (v - v_prev) / cycle - g per component with plain floats (numpy's ufuncs on 3 numbers cost more)
        vx, vy, vz = v.tolist()
        px, py, pz = r.v_prev.tolist()
        a_world = np.array([(vx - px) * inv_dt - gx, (vy - py) * inv_dt - gy, (vz - pz) * inv_dt - gz])
        r.acc = rot_t @ a_world
        r.v_prev = v


def gyro_deg_s(d: mujoco.MjData, r: RobotRecord) -> np.ndarray:
    """Torso angular velocity in the torso frame, deg/s."""
    return np.degrees(d.qvel[r.root_dadr + 3 : r.root_dadr + 6])


def all_body_poses(d: mujoco.MjData, robots: Sequence[RobotRecord]) -> dict[int, np.ndarray]:
    """(n, 4, 4) world poses of each robot's body parts in ``part_names`` order, by robot id.

    Needs current kinematics (``xpos``/``xmat``).
    """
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
