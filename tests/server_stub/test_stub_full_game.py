"""A full game on the real stub: 22 agents, 11 per team, each a MuJoCo NAO in one world."""

from __future__ import annotations

import re

from stub_client import Harness, now_of

from server_stub.config import StubConfig
from server_stub.launcher import InProcessStub, find_free_port

GS_NUMBER = re.compile(r"\(unum (\d+)\) \(team (left|right)\)")


def test_22_agents_join_two_teams_of_11_get_numbers_1_to_11_and_all_keep_stepping() -> None:
    cfg = StubConfig(agent_port=0, monitor_port=find_free_port(), seed=3, vision_noise=False)
    stub = InProcessStub(cfg)
    try:
        h = Harness(stub.agent_port)
        for k in range(22):
            h.join(team="Alpha" if k % 2 == 0 else "Beta")
        last = [h.tick() for _ in range(5)][-1]
        world = stub.server.world
        heights = [float(world.torso_pos_m(rid)[2]) for rid in world.robot_ids]
        histories = [c.history for c in h.clients]
        h.close()
    finally:
        stub.stop()
    assert len(heights) == 22
    assert all(0.3 < z < 0.45 for z in heights)  # near the 0.4 m init height: no failed init at (0, 0, 10)
    numbers = {(int(m.group(1)), m.group(2)) for frames in histories for f in frames if (m := GS_NUMBER.search(f))}
    assert numbers == {(n, side) for n in range(1, 12) for side in ("left", "right")}
    assert len({now_of(f) for f in last}) == 1  # every agent got the same cycle's perception
