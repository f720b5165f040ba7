"""Move one joint along a slow sinusoid while holding the others (joint/protocol checks)."""

from __future__ import annotations

import math
from collections.abc import Mapping

from agent.behaviours.base import Action
from agent.behaviours.stand import DEFAULT_GAIN_PER_S, p_hold_speeds_rad_s, stand_pose_deg
from agent.protocol.timing import CYCLE_S
from agent.robot_types import joint_by_perceptor
from agent.world_model import WorldModel

__all__ = ["SweepBehaviour"]


class SweepBehaviour:
    """Joint ``joint`` follows ``centre + amplitude * sin(2 pi (t - t0) / period)`` (deg, t = sim time).

    The swept joint gets the feed-forward speed of the sinusoid plus a proportional correction;
    the other joints hold the stand pose. Speeds are clamped by the effector encoder.
    """

    #: it never reads See: the agent loop may parse vision lazily
    uses_vision = False

    def __init__(
        self,
        joint: str,
        amplitude_deg: float = 30.0,
        period_s: float = 4.0,
        robot_type: int = 0,
        centre_deg: float | None = None,
        hold_deg: Mapping[str, float] | None = None,
        gain_per_s: float = DEFAULT_GAIN_PER_S,
    ) -> None:
        joints = joint_by_perceptor(robot_type)
        if joint not in joints:
            raise ValueError(f"robot type {robot_type} has no joint {joint!r}; known: {', '.join(joints)}")
        if period_s <= 0:
            raise ValueError(f"period_s must be > 0, got {period_s}")
        self.joint = joint
        self.amplitude_deg = amplitude_deg
        self.period_s = period_s
        self.gain_per_s = gain_per_s
        self.hold_deg = dict(stand_pose_deg(robot_type))
        if hold_deg:
            self.hold_deg.update(hold_deg)
        self.centre_deg = self.hold_deg[joint] if centre_deg is None else centre_deg
        self._t0: float | None = None

    def target_deg(self, t_s: float) -> tuple[float, float]:
        """(target angle deg, target rate deg/s) at time ``t_s`` (whole server cycles times 0.02 s)."""
        t0 = t_s if self._t0 is None else self._t0
        w = 2.0 * math.pi / self.period_s
        ph = w * (t_s - t0)
        return self.centre_deg + self.amplitude_deg * math.sin(ph), self.amplitude_deg * w * math.cos(ph)

    def act(self, world: WorldModel) -> Action:
        t = world.server_cycle * CYCLE_S  # whole cycles: the real server's printed clock steps unevenly
        if self._t0 is None:
            self._t0 = t
        target, rate = self.target_deg(t)
        targets = dict(self.hold_deg)
        targets[self.joint] = target
        speeds = p_hold_speeds_rad_s(targets, world.joint_angles_deg, self.gain_per_s)
        speeds[self.joint] += math.radians(rate)
        return Action(joint_speeds_rad_s=speeds)
