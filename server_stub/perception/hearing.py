"""Who hears which ``say`` in a cycle: the ``hear`` predicates of rcssserver3d 0.7.3 (approximated).

Each listener hears its own message, and at most one teammate's and one opponent's message
within :data:`HEAR_DISTANCE_M`. Capacity: a credit per class ('team', 'opp') that gains 1 per
cycle up to 2 and costs 2 per message heard, so at most one message of each class every 2
cycles; the first speaker in connection order wins. Direction: atan2 of (speaker - listener) in
the listener's team frame (right team: x and y negated), degrees. Positions: torso centres,
world frame, m.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

from agent.protocol.perception_text import format_hear
from server_stub.network.agent_port import AgentConnection

__all__ = ["HEAR_DISTANCE_M", "hears_for"]

#: Distance within which a ``say`` is heard, m.
HEAR_DISTANCE_M = 50.0


def hears_for(conns: Sequence[AgentConnection], says: Sequence[tuple[AgentConnection, str]], game_time_s: float,
              torso_pos: Callable[[int], tuple[float, float, float]]) -> dict[int, list[str]]:
    """Hear predicates per listening agent id; updates each listener's ``hear_credit``.

    ``conns``: every connection in connection order (those with a robot listen); ``says``:
    (speaker, message) of this cycle in connection order; ``torso_pos(robot id)``: world, m.
    """
    out: dict[int, list[str]] = {}
    listeners = [c for c in conns if c.record.robot_id is not None]
    for c in listeners:
        for k in c.hear_credit:
            c.hear_credit[k] = min(2, c.hear_credit[k] + 1)
    if not says:
        return out
    pos = {c.record.agent_id: torso_pos(c.record.robot_id) for c in listeners}  # type: ignore[arg-type]
    for lis in listeners:
        lrec = lis.record
        heard: list[str] = []
        got = {"team": False, "opp": False}
        for spk, msg in says:
            srec = spk.record
            if srec.robot_id is None or srec.team_name is None:
                continue
            if spk is lis:
                heard.insert(0, format_hear(srec.team_name, game_time_s, None, msg))
                continue
            cls = "team" if srec.team_side == lrec.team_side else "opp"
            if got[cls] or lis.hear_credit[cls] < 2:
                continue
            sp, lp = pos[srec.agent_id], pos[lrec.agent_id]
            dx, dy = sp[0] - lp[0], sp[1] - lp[1]
            if math.hypot(dx, dy, sp[2] - lp[2]) > HEAR_DISTANCE_M:
                continue
            if lrec.team_side == "right":
                dx, dy = -dx, -dy
            got[cls] = True
            lis.hear_credit[cls] -= 2
            heard.append(format_hear(srec.team_name, game_time_s, math.degrees(math.atan2(dy, dx)), msg))
        if heard:
            out[lrec.agent_id] = heard
    return out
