"""Teams and uniform numbers: where ``init`` puts a robot, which unum it gets, when a side is free again.

Rules of rcssserver3d 0.7.3 (docs/server-facts.md §2.2): a team side is claimed by the first agent that
inits with a team name (:meth:`StubGameState.team_side_for`); unum 0 asks for the lowest free
number; a taken or out-of-range number fails the init. A side is released when its last agent
leaves it. Positions: world frame, m.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import TYPE_CHECKING

from agent.field import FIELD_HALF_LENGTH_M, FIELD_HALF_WIDTH_M
from agent.robot_types import AGENT_RADIUS_M
from server_stub.rules.game_state import StubGameState

if TYPE_CHECKING:
    from server_stub.network.agent_record import AgentRecord

__all__ = ["MAX_UNUM", "claim_unum", "init_position", "release_team"]

#: Uniform numbers per team.
MAX_UNUM = 11


def init_position(side: str, slot: int) -> tuple[float, float, float]:
    """Init position of the ``slot``-th robot (0-based) of ``side`` (docs/server-facts.md §2.2), world frame, m.

    Left team: (-14.2, 9.2, 0.4), each further robot 1.2 m lower in y; below y = -10 the next
    column, 1.2 m further towards the centre. Right team: mirrored in x.
    """
    step = 3 * AGENT_RADIUS_M
    x0 = -FIELD_HALF_LENGTH_M + 2 * AGENT_RADIUS_M
    y0 = FIELD_HALF_WIDTH_M - 2 * AGENT_RADIUS_M
    per_column = int((y0 + FIELD_HALF_WIDTH_M) // step) + 1
    col, row = divmod(slot, per_column)
    x = x0 + col * step
    y = y0 - row * step
    return (x if side == "left" else -x, y, AGENT_RADIUS_M)


def claim_unum(agents: Iterable[AgentRecord], side: str, wanted: int) -> int | None:
    """The unum an agent of ``side`` gets for ``wanted`` (0 = the lowest free one), None if none."""
    taken = {r.unum for r in agents if r.team_side == side and r.unum is not None}
    if wanted == 0:
        free = [n for n in range(1, MAX_UNUM + 1) if n not in taken]
        return free[0] if free else None
    if 1 <= wanted <= MAX_UNUM and wanted not in taken:
        return wanted
    return None


def release_team(rec: AgentRecord, agents: Iterable[AgentRecord], game: StubGameState) -> None:
    """``rec`` leaves its team (no side, no unum); the side is free again if no other agent is on it."""
    side = rec.team_side
    rec.team_side = None
    rec.unum = None
    if side is not None and not any(r.team_side == side for r in agents if r is not rec):
        game.release_team(side)
