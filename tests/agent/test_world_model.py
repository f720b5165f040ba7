"""WorldModel: joint rates, remembered unum/team, cycle count, on the captured frames."""

from __future__ import annotations

from pathlib import Path

import pytest

from agent.protocol.perceptors import parse_perception
from agent.world_model import WorldModel

FRAMES = (Path(__file__).parents[1] / "fixtures" / "agent_perceptors.txt").read_text().splitlines()


def _frame(t: float, angle: float) -> str:
    return f"(time (now {t:.2f}))(GS (sl 0) (sr 0) (t 0.00) (pm PlayOn))(HJ (n hj1) (ax {angle:.2f}))"


def test_rates_are_finite_differences_over_sim_time() -> None:
    w = WorldModel()
    w.update(parse_perception(_frame(1.00, 10.0)))
    assert w.joint_rates_deg_s == {"hj1": 0.0}
    w.update(parse_perception(_frame(1.02, 11.0)))
    assert w.joint_rates_deg_s["hj1"] == pytest.approx(50.0)
    w.update(parse_perception(_frame(1.06, 9.0)))  # a dropped frame: dt = 0.04
    assert w.joint_rates_deg_s["hj1"] == pytest.approx(-50.0)


def test_the_real_servers_uneven_clock_steps_count_as_whole_cycles() -> None:
    """rcssserver3d's 32-bit clock prints 101.36, 101.38, 101.39 (a step of 0.01) where 101.40 is
    due; a joint turning 1 deg per cycle still turns at 50 deg/s, and the cycle count goes on by one."""
    from server_stub.rules.clock import ServerClock

    clock, w = ServerClock(), WorldModel()
    for _ in range(5060):
        clock.advance()
    angle, printed, steps, rates = 0.0, [], [], []
    for _ in range(20):
        frame = _frame(clock.advance(), angle)
        printed.append(float(frame.split()[2].split(")")[0]))
        before = w.server_cycle
        w.update(parse_perception(frame))
        steps.append(w.server_cycle - before)
        rates.append(w.joint_rates_deg_s["hj1"])
        angle += 1.0
    assert 0.01 in {round(b - a, 2) for a, b in zip(printed, printed[1:], strict=False)}  # the uneven step
    assert steps[1:] == [1] * 19
    assert rates[1:] == pytest.approx([50.0] * 19)


def test_rates_zero_after_reset_or_when_time_stands_still() -> None:
    w = WorldModel()
    w.update(parse_perception(_frame(1.00, 10.0)))
    w.reset_history()
    w.update(parse_perception(_frame(1.02, 20.0)))
    assert w.joint_rates_deg_s["hj1"] == 0.0
    w.update(parse_perception(_frame(1.02, 25.0)))  # stale repeated frame (e.g. after kill)
    assert w.joint_rates_deg_s["hj1"] == 0.0
    assert w.joint_angles_deg["hj1"] == 25.0


def test_replay_of_captured_frames() -> None:
    w = WorldModel(robot_type=0)
    for i, frame in enumerate(FRAMES):
        w.update(parse_perception(frame))
        assert w.cycle == i + 1
        if i >= 2:
            assert w.unum == 1 and w.team_side == "left"  # remembered from line 3 only
    assert w.unum == 1
    assert w.sim_time_s == pytest.approx(142.01 + 0.02 * 79)
    assert w.play_mode == "PlayOn"
    assert w.vision is not None and w.vision_time_s == pytest.approx(142.01 + 0.02 * 78)
    assert w.accel_m_s2[2] == pytest.approx(9.81, abs=0.5)
    assert set(w.foot_forces) == {"lf", "rf"}
    assert len(w.joint_rates_deg_s) == 22
    assert w.last is not None and w.last.sim_time_s == w.sim_time_s


def test_unum_unknown_before_the_gs_that_carries_it() -> None:
    w = WorldModel()
    w.update(parse_perception(FRAMES[0]))
    assert w.unum is None and w.team_side is None and w.play_mode == "BeforeKickOff"
