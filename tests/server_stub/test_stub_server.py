"""The stub server with the real MuJoCo NaoWorld, over loopback sockets."""

from __future__ import annotations

import math
from collections.abc import Iterator
from pathlib import Path

import pytest
from stub_client import Harness, hj, now_of, top_names

from server_stub.config import StubConfig
from server_stub.launcher import InProcessStub, find_free_port
from server_stub.server import init_position

FIXTURES = Path(__file__).parents[1] / "fixtures"


@pytest.fixture(scope="module")
def stub() -> Iterator[InProcessStub]:
    s = InProcessStub(StubConfig(agent_port=0, monitor_port=find_free_port(), seed=1))
    yield s
    s.stop()


@pytest.fixture
def harness(stub: InProcessStub) -> Iterator[Harness]:
    h = Harness(stub.agent_port)
    yield h
    h.close()


def test_init_positions_follow_the_reference_slots() -> None:
    assert init_position("left", 0) == pytest.approx((-14.2, 9.2, 0.4))
    assert init_position("left", 1) == pytest.approx((-14.2, 8.0, 0.4))
    assert init_position("right", 2) == pytest.approx((14.2, 6.8, 0.4))
    # wraps to the next column once y would leave the field
    col2 = init_position("left", 16)
    assert col2[0] == pytest.approx(-13.0) and col2[1] == pytest.approx(9.2)


def test_first_perception_is_free_fall_from_the_build_position_with_captured_order(harness: Harness) -> None:
    real = [line for line in (FIXTURES / "agent_perceptors.txt").read_text().splitlines() if line.startswith("(")]
    _, frames = harness.join()
    assert top_names(frames[0]) == top_names(real[0])
    assert "(FRP" not in frames[0]  # 1.5 m above the ground


def test_sync_mode_steps_exactly_0_02_s_per_syn(harness: Harness) -> None:
    _, frames = harness.join()
    frames += [harness.tick()[0] for _ in range(20)]
    times = [now_of(f) for f in frames]
    assert [round(b - a, 6) for a, b in zip(times, times[1:], strict=False)] == [0.02] * 20


def test_velocity_reply_to_t_shows_first_at_t_plus_0_04(harness: Harness) -> None:
    c, _ = harness.join()
    for _ in range(10):
        harness.tick()
    p_t = harness.tick({c: "(he1 2.0)"})[0]
    after = [harness.tick()[0] for _ in range(3)]
    assert abs(hj(after[0], "hj1") - hj(p_t, "hj1")) < 0.5
    assert hj(after[1], "hj1") - hj(p_t, "hj1") > 1.0
    assert round(now_of(after[1]) - now_of(p_t), 6) == 0.04


def test_lle3_half_rad_s_moves_llj3_28_6_deg_per_s(harness: Harness) -> None:
    c, _ = harness.join()
    for _ in range(10):
        harness.tick()
    start = harness.tick({c: "(lle3 0.5)"})[0]
    harness.tick()
    first = harness.tick()[0]
    frames = [harness.tick()[0] for _ in range(50)]
    rate = (hj(frames[-1], "llj3") - hj(first, "llj3")) / (now_of(frames[-1]) - now_of(first))
    # the real server: 28.6 +- 3 deg/s; the calibrated stub's feet creep a little less (docs/calibration.md)
    assert rate == pytest.approx(math.degrees(0.5), abs=3.0)
    assert hj(first, "llj3") >= hj(start, "llj3")


def test_a_20_rad_s_command_runs_at_the_speed_clamp(harness: Harness) -> None:
    c, _ = harness.join()
    for _ in range(10):
        harness.tick()
    harness.tick({c: "(he1 20)"})
    harness.tick()
    a = harness.tick()[0]
    b = [harness.tick()[0] for _ in range(5)][-1]
    rate_rad_s = math.radians(hj(b, "hj1") - hj(a, "hj1")) / (now_of(b) - now_of(a))
    assert rate_rad_s == pytest.approx(6.14, rel=0.05)
