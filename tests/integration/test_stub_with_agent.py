"""The agent from agent/ on the stub from server_stub/, over real sockets."""

from __future__ import annotations

import logging
import math

import pytest

from agent.behaviours.stand import StandBehaviour
from agent.behaviours.walk import WalkBehaviour
from agent.gait.gait_file import load_gait
from agent.loop import AgentConfig, AgentSession
from server_stub.launcher import StubProcess
from trainer.engines.monitor_client import MonitorClient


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


def test_tfswalk_play_starts_the_walk_an_agent_waits_for(stub: StubProcess, caplog: pytest.LogCaptureFixture) -> None:
    """The README's stub workflow: stub, walking agent (stands in BeforeKickOff, says so), `tfswalk play`."""
    import threading

    from click.testing import CliRunner

    from agent.cli import main
    from agent.loop import run_agent

    caplog.set_level(logging.INFO)
    walk = WalkBehaviour(load_gait("gaits/starter.yaml"))
    config = AgentConfig(host=stub.host, port=stub.agent_port, team="tfswalk", beam=(-5.0, 0.0, 0.0))
    stop = threading.Event()
    steps: list[bool] = []

    def on_cycle(world) -> None:
        steps.append(walk.walking)

    agent = threading.Thread(target=run_agent, args=(config, walk),
                             kwargs={"stop_event": stop, "on_cycle": on_cycle, "max_cycles": 5000}, daemon=True)
    agent.start()
    try:
        res = CliRunner().invoke(main, ["play", "--host", stub.host, "--monitor-port", str(stub.monitor_port),
                                        "--place", "1", "Left", "-3", "1", "0", "--settle", "0.5"])
        assert res.exit_code == 0, res.output
        assert "placed Left 1 at (-3.00, 1.00) m heading 0 deg" in res.output and "play mode PlayOn" in res.output
        monitor = MonitorClient(stub.host, stub.monitor_port)
        try:
            start = monitor.wait_agent(1, "Left").pos_m
            assert abs(start[0] + 3.0) < 0.1 and abs(start[1] - 1.0) < 0.1
            for _ in range(100):  # 4 s of sim time
                monitor.wait_frame()
            end = monitor.latest.agents[("Left", 1)].pos_m
        finally:
            monitor.close()
        assert walk.walking and end[0] - start[0] > 0.2
    finally:
        stop.set()
        agent.join(10)
    waiting = [r.getMessage() for r in caplog.records if r.getMessage().startswith("waiting for PlayOn")]
    assert waiting == ["waiting for PlayOn (play mode BeforeKickOff): standing"]  # once, not once per cycle
    assert any(r.getMessage().startswith("PlayOn: walking") for r in caplog.records)


def test_an_agent_without_sync_on_a_sync_server_says_why_it_stalls(stub: StubProcess,
                                                                   caplog: pytest.LogCaptureFixture) -> None:
    import threading

    from agent.loop import run_agent

    stop = threading.Event()
    timer = threading.Timer(4.5, stop.set)  # two perceptions come without (syn), 1 s apart after 2 s
    timer.start()
    try:
        config = AgentConfig(host=stub.host, port=stub.agent_port, sync=False, no_sync_stall_warn_s=0.5)
        with caplog.at_level(logging.WARNING, logger="agent.loop"):
            result = run_agent(config, StandBehaviour(0), stop_event=stop)
    finally:
        timer.cancel()
    assert result.cycles < 10
    warnings = [r.getMessage() for r in caplog.records if r.levelno == logging.WARNING]
    assert len(warnings) == 1 and "without (syn)" in warnings[0] and "--sync" in warnings[0]
