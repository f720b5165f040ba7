"""``World``: what the stub's server, monitor port, vision and trainer commands need from the world.

Two implementations: :class:`server_stub.physics.world.NaoWorld` (MuJoCo) and the kinematic
test fake ``tests/stub_fake_world.py``; ``tests/server_stub/test_world_protocol.py`` checks that both have
every member with the same parameters. Code that takes a world takes a ``World`` and calls it
directly (no ``hasattr`` probing).

Frames and units: world x towards the right goal, y to the top touch line, z up, metres. NAO
body (torso) frame x = robot's right, y = forward, z = up. Robot ids are the ints
:meth:`World.add_robot` returned; joints are named by their perceptor names (``hj1``,
``rlj3``, ...). Yaw: torso rotation Rz(yaw_deg), 0 faces world +y, -90 faces +x.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Protocol, runtime_checkable

import numpy as np

__all__ = ["FootForces", "World"]

#: Per foot key ('lf', 'rf'; type 4 toes 'lf1', 'rf1'): (centre of pressure m, force N), foot frame.
FootForces = dict[str, tuple[np.ndarray, np.ndarray]]


@runtime_checkable
class World(Protocol):
    """The field with the ball and 0..n NAOs, advanced one 0.02 s server cycle at a time."""

    @property
    def sim_time_s(self) -> float:
        """Simulated time, s."""
        ...

    @property
    def robot_ids(self) -> tuple[int, ...]:
        """Ids of the robots in the world, in insertion order."""
        ...

    # --- robots ---------------------------------------------------------------------------
    def add_robot(self, robot_type: int, pos_m: Sequence[float] = (0.0, 0.0, 0.4), yaw_deg: float = 0.0) -> int:
        """Add a NAO of hetero type ``robot_type`` with its torso at ``pos_m``, rotation Rz(yaw_deg)."""
        ...

    def remove_robot(self, rid: int) -> None:
        """Remove robot ``rid``; the others keep their state."""
        ...

    def joint_names(self, rid: int) -> tuple[str, ...]:
        """Perceptor names of the robot's hinges in the server's order (hj1, hj2, raj1, ...)."""
        ...

    def body_part_names(self, rid: int) -> tuple[str, ...]:
        """SimSpark body part names of the robot, in :meth:`body_pose_array` order."""
        ...

    # --- motors and time ------------------------------------------------------------------
    def set_joint_velocity(self, rid: int, perceptor_name: str, speed_rad_s: float) -> None:
        """Command one hinge's motor speed, rad/s (clamped; applied at the next :meth:`step_cycle`)."""
        ...

    def set_joint_velocities(self, rid: int, speeds_rad_s: Mapping[str, float]) -> None:
        """:meth:`set_joint_velocity` for every (name, speed), in order."""
        ...

    def step_cycle(self) -> None:
        """Advance one server cycle."""
        ...

    # --- sensors --------------------------------------------------------------------------
    def joint_angles_deg(self, rid: int) -> dict[str, float]:
        """Hinge angles, deg, by perceptor name."""
        ...

    def joint_angles_rad(self, rid: int) -> np.ndarray:
        """Hinge angles, rad, in :meth:`joint_names` order."""
        ...

    def gyro_deg_s(self, rid: int) -> np.ndarray:
        """Torso angular velocity, torso frame, deg/s (3,)."""
        ...

    def accel_m_s2(self, rid: int) -> np.ndarray:
        """Proper acceleration of the torso, torso frame, m/s^2 (3,)."""
        ...

    def foot_forces(self, rid: int) -> FootForces:
        """Force resistance per foot in contact (a foot without contact is absent)."""
        ...

    # --- poses ----------------------------------------------------------------------------
    def body_pose_array(self, rid: int) -> np.ndarray:
        """(n, 4, 4) world poses of the robot's body parts in :meth:`body_part_names` order."""
        ...

    def body_poses(self, rid: int) -> dict[str, np.ndarray]:
        """World 4x4 pose of each body part by name."""
        ...

    def torso_pos_m(self, rid: int) -> np.ndarray:
        """World position of the torso centre, m (3,)."""
        ...

    @property
    def ball_pos_m(self) -> np.ndarray:
        """World position of the ball centre, m (3,)."""
        ...

    def ball_pose(self) -> np.ndarray:
        """World 4x4 pose of the ball: its rotation (it rolls) and its centre, m."""
        ...

    # --- moving things (trainer commands, beams) ------------------------------------------
    def place_robot(self, rid: int, pos_m: Sequence[float], yaw_deg: float | None = None) -> None:
        """Move the robot rigidly (velocities zeroed); yaw None keeps its orientation."""
        ...

    def set_ball(self, pos_m: Sequence[float] | None = None, vel_m_s: Sequence[float] | None = None) -> None:
        """Trainer ``ball``: move the ball and/or set its velocity."""
        ...

    def stand_reset(self, rid: int, joint_angles_deg: Mapping[str, float], pos_xy_m: Sequence[float],
                    yaw_deg: float, settle_cycles: int = 50,
                    ball_pos_m: Sequence[float] | None = None) -> None:
        """The tfswalk canonical standing start (``tfswalkStandReset``)."""
        ...

    def save_state(self) -> bytes:
        """Exact snapshot of the world."""
        ...

    def restore_state(self, state: bytes) -> None:
        """Restore a :meth:`save_state` snapshot of this world (``ValueError`` otherwise)."""
        ...
