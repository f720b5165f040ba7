"""What a monitor client reads out of the stream: the game state, the agents' poses, one frame's snapshot.

The values :class:`agent.protocol.scene_graph.reader.SceneGraph` produces (docs/server-facts.md §8),
kept apart from the model that computes them so that a trainer can pass them around and test with them
without a scene graph.

Frames and units: world/field frame (x towards the right goal, y to the top touch line, z up),
metres and degrees; times in seconds. A 4x4 pose has the column vectors right (local x), forward
(local y), up (local z) and position. ``yaw_deg`` = heading of the forward axis in the world xy
plane, ``atan2(fy, fx)``: 0 = facing world +x, +90 = facing +y, range (-180, 180]. Teams are
``Left`` / ``Right`` (the monitor's spelling), None before the server has recoloured a robot after
``init``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from agent.protocol.play_modes import PLAY_MODES

__all__ = [
    "MONITOR_FRAME_S",
    "AgentPose",
    "Foul",
    "MonitorGameState",
    "MonitorSnapshot",
    "yaw_deg_from_matrix",
]

#: Simulated time between two monitor frames (every 2nd 0.02 s cycle), s.
MONITOR_FRAME_S = 0.04


@dataclass(frozen=True, slots=True)
class Foul:
    """``(foul INDEX TYPE TEAM UNUM)``: TYPE 0 crowding … 7 self-collision (docs/server-facts.md §8.2)."""

    index: int
    foul_type: int
    team: str | None
    unum: int


@dataclass(slots=True)
class MonitorGameState:
    """The game-state predicates of the monitor stream as last received (mutable; the model updates it in place).

    ``play_modes``: the stream's own ``play_modes`` list once it sent one, 0.7.3's until then.
    """

    play_modes: tuple[str, ...] = PLAY_MODES
    play_mode_index: int | None = None
    game_time_s: float = 0.0
    half: int = 1
    score_left: int = 0
    score_right: int = 0
    team_left: str | None = None
    team_right: str | None = None
    field_params: dict[str, float] = field(default_factory=dict)
    fouls: list[Foul] = field(default_factory=list)
    pass_mode_wait_s: dict[str, float] = field(default_factory=dict)

    @property
    def play_mode(self) -> str | None:
        """Play-mode name (``unknown`` for an index outside the list, None before any)."""
        idx = self.play_mode_index
        if idx is None:
            return None
        if 0 <= idx < len(self.play_modes):
            return self.play_modes[idx]
        return "unknown"


@dataclass(frozen=True, slots=True)
class AgentPose:
    """World pose of one agent's torso (world frame, metres/degrees).

    ``yaw_deg``: heading of the torso's forward axis, 0 = world +x, counter-clockwise.
    ``up``: the torso's z axis in world coordinates (``up[2]`` = 1 upright).
    ``matrix``: full 4x4 world pose (column vectors: right, forward, up, position).
    ``team`` / ``unum`` are None until the server has recoloured the robot after ``init``.
    """

    team: str | None
    unum: int | None
    robot_type: int
    pos_m: tuple[float, float, float]
    yaw_deg: float
    up: tuple[float, float, float]
    matrix: np.ndarray = field(compare=False, repr=False)
    top_index: int = -1

    @property
    def up_z(self) -> float:
        return self.up[2]

    @property
    def forward(self) -> tuple[float, float, float]:
        m = self.matrix
        return (float(m[0, 1]), float(m[1, 1]), float(m[2, 1]))


@dataclass(frozen=True, slots=True)
class MonitorSnapshot:
    """Everything a trainer needs from one monitor frame.

    ``frame_index``: 0-based count of frames received since connecting (the monitor has no
    sim-time field; frames are :data:`MONITOR_FRAME_S` apart). ``agents`` is keyed by
    ``(team, unum)`` with team ``Left``/``Right``; robots not yet initialised are in
    ``unassigned_agents``. ``stale``: the scene is waiting for a full state after a
    structure mismatch (poses are those of the last good frame).
    """

    frame_index: int
    game_time_s: float
    play_mode: str | None
    ball_pos_m: tuple[float, float, float] | None
    agents: dict[tuple[str, int], AgentPose]
    half: int = 1
    score_left: int = 0
    score_right: int = 0
    full_state: bool = False
    stale: bool = False
    unassigned_agents: tuple[AgentPose, ...] = ()

    def agent(self, team: str, unum: int) -> AgentPose | None:
        return self.agents.get((team, unum))


def yaw_deg_from_matrix(matrix: np.ndarray) -> float:
    """Heading of the local +y (forward) axis of a 4x4 world pose: atan2(m5, m4) in degrees, 0 = +x."""
    return math.degrees(math.atan2(float(matrix[1, 1]), float(matrix[0, 1])))
