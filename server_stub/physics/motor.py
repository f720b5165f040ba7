"""ODE-like hinge motor emulation: command resolution (pure, vectorised).

SimSpark's ``(heN v)`` sets an ODE angular-motor target velocity (rad/s) with ``FMax = 10``
N*m. The stub realises the motor in MuJoCo as a friction-loss tendon (see ``model.py``):
the tendon velocity ``qdot - v`` is held at zero by a friction force of at most 10 N*m, which
is ODE's constraint-row motor. This module holds the rules that decide which ``v`` each joint
runs at:

* the command is clamped to the joint's ``MaxAbsSpeed``;
* it persists until a new command arrives (last one in a cycle wins);
* rcssserver3d 0.7.3 rule: a new command is applied only while the joint angle is strictly
  inside its limits; at or over a stop it is ignored and the previous velocity stays.
"""

from __future__ import annotations

import numpy as np


def clamp_speeds(speeds_rad_s: np.ndarray, max_speed_rad_s: np.ndarray) -> np.ndarray:
    """Clamp each requested speed to ±its joint's maximum (NaN stays NaN)."""
    return np.clip(speeds_rad_s, -max_speed_rad_s, max_speed_rad_s)


def resolve_commands(
    pending_rad_s: np.ndarray,
    current_rad_s: np.ndarray,
    angles_rad: np.ndarray,
    min_rad: np.ndarray,
    max_rad: np.ndarray,
) -> np.ndarray:
    """The motor velocities for the next physics step.

    ``pending_rad_s``: the (already clamped) new command per joint, NaN where none arrived.
    ``current_rad_s``: the velocities in force. A pending command replaces the current one only
    where ``min_rad < angle < max_rad`` (0.7.3 stop rule). Returns a new array.
    """
    # pending == pending: not NaN (one ufunc for isnan and its negation)
    accept = (angles_rad > min_rad) & (angles_rad < max_rad) & (pending_rad_s == pending_rad_s)
    return np.where(accept, pending_rad_s, current_rad_s)
