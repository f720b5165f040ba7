"""The agent from agent/ on the stub from server_stub/, over real sockets."""

from __future__ import annotations

import math

import pytest

from agent.behaviours.stand import StandBehaviour
from agent.behaviours.walk import WalkBehaviour
from agent.gait.gait_file import load_gait
from agent.loop import AgentConfig, AgentSession
from server_stub.launcher import StubProcess
from trainer.monitor_client import MonitorClient


@pytest.fixture()
def stub():
    with StubProcess.start(extra_args=("--no-vision-noise",)) as s:
        yield s


def _connect(stub: StubProcess, behaviour) -> AgentSession:
    session = AgentSession(AgentConfig(host=stub.host, port=stub.agent_port, team="tfswalk", beam=(-5.0, 0.0, 0.0)),
                           behaviour)
    session.connect()
    return session


def test_the_agent_holds_a_stable_standing_pose_for_60_s(stub: StubProcess) -> None:
    agent = _connect(stub, StandBehaviour(0))
    monitor = MonitorClient(stub.host, stub.monitor_port)
    try:
        heights = []
        for cycle in range(3000):  # 60 s of sim time
            assert agent.step(timeout_s=10)
            monitor.poll(0.0)
            if cycle > 100 and cycle % 50 == 0:
                pose = next(iter(monitor.latest.agents.values()))
                heights.append(pose.pos_m[2])
                assert pose.up_z > 0.95, f"tilted at {cycle * 0.02:.1f} s"
        assert min(heights) > 0.33 and max(heights) - min(heights) < 0.01
        assert agent.parse_errors == 0
    finally:
        agent.close()
        monitor.close()


def test_the_starter_gait_walks_more_than_1_m_in_20_s_without_falling(stub: StubProcess) -> None:
    walk = WalkBehaviour(load_gait("gaits/starter.yaml"))
    agent = _connect(stub, walk)
    monitor = MonitorClient(stub.host, stub.monitor_port)
    try:
        for _ in range(60):  # land and settle after the beam
            agent.step(timeout_s=10)
            monitor.poll(0.0)
        start = next(iter(monitor.latest.agents.values())).pos_m
        monitor.set_play_mode("PlayOn")
        monitor.set_ball(pos=(0.0, 8.0, 0.042))  # off the path: the gait reaches the centre spot in ~11 s
        for _ in range(1000):  # 20 s
            agent.step(timeout_s=10)
            monitor.poll(0.0)
            pose = next(iter(monitor.latest.agents.values()))
            assert pose.up_z > 0.6 and pose.pos_m[2] > 0.25, "fell"
        end = pose.pos_m
        assert end[0] - start[0] > 1.0  # beam rot 0 faces +x for the left team
        assert not walk.fallen
        assert math.isfinite(end[1])
    finally:
        agent.close()
        monitor.close()
