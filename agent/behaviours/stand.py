"""Hold a standing pose with a proportional (or, when available, the PD) joint controller."""

from __future__ import annotations

import math
from collections.abc import Mapping

from agent.behaviours.base import Action
from agent.robot_types import joints_for_type
from agent.world_model import WorldModel

__all__ = ["DEFAULT_CROUCH_DEG", "StandBehaviour", "p_hold_speeds_rad_s", "stand_pose_deg"]

#: Hip-pitch angle a of the default slight crouch: lj3 = +a, lj4 = -2a, lj5 = +a (deg).
DEFAULT_CROUCH_DEG = 15.0
#: Proportional gain, (rad/s) per rad of error.
DEFAULT_GAIN_PER_S = 10.0


def stand_pose_deg(robot_type: int = 0, crouch_deg: float = DEFAULT_CROUCH_DEG) -> dict[str, float]:
    """Initial pose (deg, perceptor names): arms down (raj1 = laj1 = -90), all else 0, legs crouched."""
    pose = {j.perceptor: 0.0 for j in joints_for_type(robot_type)}
    pose["raj1"] = pose["laj1"] = -90.0
    for side in "rl":
        pose[f"{side}lj3"] = crouch_deg
        pose[f"{side}lj4"] = -2.0 * crouch_deg
        pose[f"{side}lj5"] = crouch_deg
    return pose


def p_hold_speeds_rad_s(
    targets_deg: Mapping[str, float], angles_deg: Mapping[str, float], gain_per_s: float = DEFAULT_GAIN_PER_S
) -> dict[str, float]:
    """v = k * (target - angle) in rad/s for every target joint (missing angle -> treated as on target)."""
    k = gain_per_s * math.pi / 180.0
    return {n: k * (t - angles_deg.get(n, t)) for n, t in targets_deg.items()}


class StandBehaviour:
    """Drive every joint towards ``targets_deg`` (default :func:`stand_pose_deg`) with v = k * error."""

    #: it never reads See: the agent loop may parse vision lazily
    uses_vision = False

    def __init__(
        self,
        robot_type: int = 0,
        targets_deg: Mapping[str, float] | None = None,
        gain_per_s: float = DEFAULT_GAIN_PER_S,
        beam: tuple[float, float, float] | None = None,
    ) -> None:
        pose = stand_pose_deg(robot_type)
        if targets_deg is not None:
            known = set(pose)
            unknown = set(targets_deg) - known
            if unknown:
                raise ValueError(f"robot type {robot_type} has no joints {sorted(unknown)}")
            pose.update(targets_deg)
        self.robot_type = robot_type
        self.targets_deg = pose
        self.gain_per_s = gain_per_s
        self._beam = beam

    def act(self, world: WorldModel) -> Action:
        speeds = p_hold_speeds_rad_s(self.targets_deg, world.joint_angles_deg, self.gain_per_s)
        beam, self._beam = self._beam, None
        return Action(joint_speeds_rad_s=speeds, beam=beam)
