"""Where the server puts a robot: when it is built, after ``init`` and on ``beam`` (rcssserver3d 0.7.3).

World frame, m; yaw = torso rotation Rz(yaw_deg), 0 faces world +y, -90 faces +x. A ``beam``
gives a heading (0 = facing the opponent goal) in the agent's team frame: the right team's frame
is the world turned by 180 deg.
"""

from __future__ import annotations

import numpy as np

from agent.field import FIELD_HALF_LENGTH_M, FIELD_HALF_WIDTH_M, heading_to_yaw_deg
from agent.robot_types import AGENT_RADIUS_M
from server_stub.config import StubConfig
from server_stub.network.agent_port import BeamRequest

__all__ = ["BUILD_POS_M", "FAILED_INIT_POS_M", "beam_pose", "init_yaw_deg"]

#: Torso position where a new robot is built (``nao_hetero.rsg``), m (docs/server-facts.md §6.1).
BUILD_POS_M = (0.0, -1.0, 1.5)
#: Where a failed init puts the robot (``RequestInitPosition(TI_NONE)``).
FAILED_INIT_POS_M = (0.0, 0.0, 10.0)


def init_yaw_deg(side: str) -> float:
    """Torso yaw after a successful init: facing the opponent goal (left +x, right -x)."""
    return -90.0 if side == "left" else 90.0


def beam_pose(req: BeamRequest, team_side: str | None, config: StubConfig,
              rng: np.random.Generator) -> tuple[tuple[float, float, float], float]:
    """Torso position (world, m; at ``AGENT_RADIUS_M``) and yaw (deg) for a beam.

    Optional noise (``config.beam_noise``: x, y, then rot, uniform), the position clamped to
    the own half unless ``config.start_any_field_position``, then turned into the world frame.
    """
    x, y, rot = req.x_m, req.y_m, req.rot_deg
    if config.beam_noise:
        x += config.beam_noise_xy_m * rng.uniform(-1.0, 1.0)
        y += config.beam_noise_xy_m * rng.uniform(-1.0, 1.0)
        rot += config.beam_noise_deg * rng.uniform(-1.0, 1.0)
    if not config.start_any_field_position:
        x = min(max(x, -FIELD_HALF_LENGTH_M), 0.0)
        y = min(max(y, -FIELD_HALF_WIDTH_M), FIELD_HALF_WIDTH_M)
    if team_side == "right":
        x, y, yaw = -x, -y, rot + 90.0  # the right team's frame is turned by 180 deg
    else:
        yaw = heading_to_yaw_deg(rot)
    return (x, y, AGENT_RADIUS_M), yaw
