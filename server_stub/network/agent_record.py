"""``AgentRecord``: the public state of one agent-port client of the stub server.

Its own module so that the server's parts (the agent port, team bookkeeping) can name it without
importing the server that holds them.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["AgentRecord"]


@dataclass
class AgentRecord:
    """Public state of one agent-port client (connection order kept in ``StubServer.agents``).

    ``robot_id``: the NaoWorld robot, None before the scene command is realised and after a
    kill. ``team_side``: 'left', 'right' or None (no init yet, or a failed init).
    """

    agent_id: int
    robot_id: int | None
    robot_type: int
    unum: int | None
    team_side: str | None
    team_name: str | None
    killed: bool
    connected_order: int
