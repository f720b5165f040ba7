"""EndCycle: each agent's perception of the new state, assembled from the world, the game and vision.

The text itself is written by :mod:`agent.protocol.perception_text` (per robot type template);
here the values are gathered per agent: ``time`` (the new sim time), ``GS`` (with unum and side
once after a successful init), ``hear``, gyro, accelerometer, joint angles (deg), ``See`` on
every :data:`VISION_EVERY_PERCEPTIONS`-th perception, foot forces. Each frame is stored as the
connection's ``next_frame``; the SenseAgent phase of the next cycle sends it.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from typing import Any, Protocol

import numpy as np

from agent.protocol.framing import encode_frame
from agent.protocol.perception_text import format_gs, template_for_type
from agent.protocol.timing import VISION_EVERY_PERCEPTIONS
from server_stub.network.agent_port import AgentConnection
from server_stub.rules.game_state import StubGameState
from server_stub.world_protocol import World

__all__ = ["SeeSensor", "assemble_perceptions", "joint_angles_deg"]


class SeeSensor(Protocol):
    """The ``See`` perceptor (:class:`server_stub.perception.vision.VisionSensor`)."""

    def see(self, server: Any, rec: Any) -> str:
        """The ``(See ...)`` text for agent ``rec`` of ``server`` ('' if it has no robot)."""
        ...


def joint_angles_deg(world: World, rid: int, names: Sequence[str]) -> list[float]:
    """Hinge angles (deg) of robot ``rid`` in the order ``names``."""
    if world.joint_names(rid) == names:
        return np.degrees(world.joint_angles_rad(rid)).tolist()
    angles = world.joint_angles_deg(rid)
    return [angles[n] for n in names]


def assemble_perceptions(conns: Iterable[AgentConnection], game: StubGameState, world: World,
                         vision: SeeSensor | None, server: Any, now_s: float,
                         hears: Mapping[int, Sequence[str]]) -> None:
    """Compute every connection's ``next_frame`` for the state at ``now_s`` (and clear its synced flag).

    ``server``: passed on to ``vision.see`` (it reads the agents and the cycle);
    ``hears``: hear predicates by agent id (:func:`server_stub.perception.hearing.hears_for`).
    """
    gs_plain = format_gs(game.score_left, game.score_right, game.game_time_s, game.play_mode)
    for conn in conns:
        rec = conn.record
        rid = rec.robot_id
        conn.synced = False
        conn.perceptor_cycles += 1
        if rid is None:
            continue
        if conn.robot_just_built:
            conn.robot_just_built = False
            continue
        if conn.report_team:
            gs = format_gs(game.score_left, game.score_right, game.game_time_s, game.play_mode,
                           rec.unum, rec.team_side)
            conn.report_team = False
        else:
            gs = gs_plain
        tpl = template_for_type(rec.robot_type)
        angles = joint_angles_deg(world, rid, tpl.joint_names)
        see = ""
        if conn.perceptor_cycles % VISION_EVERY_PERCEPTIONS == 0 and vision is not None:
            see = vision.see(server, rec)
        text = tpl.frame(now_s, gs, hears.get(rec.agent_id, ()), np.asarray(world.gyro_deg_s(rid)).tolist(),
                         np.asarray(world.accel_m_s2(rid)).tolist(), angles, see, world.foot_forces(rid))
        conn.next_frame = encode_frame(text)
