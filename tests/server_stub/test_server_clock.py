"""The real server's 32-bit clock (server_stub.rules.clock) and how the agent counts cycles on it."""

from __future__ import annotations

import pytest
from stub_client import printed_clock_after

from agent.protocol.timing import cycles_between
from server_stub.launcher import StubProcess
from server_stub.rules.clock import ServerClock, uneven_steps


def test_the_clock_prints_the_uneven_steps_rcssserver3d_prints() -> None:
    """Measured on rcssserver3d 0.7.3: the perceptions read ... 101.36, 101.38, 101.39 ... (a step of
    0.01 s after 5070 cycles); the 32-bit sum of 0.02 gives the same, and the next ones later."""
    steps = uneven_steps(10_000)
    assert steps[:3] == [(5070, 101.39, 0.01), (7448, 148.96, 0.03), (9789, 195.79, 0.03)]


def test_the_clock_starts_at_zero_and_counts_cycles() -> None:
    clock = ServerClock()
    assert clock.now_s == 0.0 and clock.cycles == 0
    assert clock.advance() == pytest.approx(0.02)
    assert clock.cycles == 1


@pytest.mark.parametrize(("earlier", "later", "cycles"), [
    (1.00, 1.02, 1), (101.38, 101.39, 1), (148.94, 148.97, 1), (1.00, 1.04, 2), (1.00, 1.06, 3), (1.00, 1.01, 1),
])
def test_cycles_between_printed_stamps_are_whole_cycles(earlier: float, later: float, cycles: int) -> None:
    assert cycles_between(earlier, later) == cycles


def test_the_stubs_agent_port_prints_the_32_bit_clock(quiet_stub: StubProcess) -> None:
    """An agent on the stub reads the real server's stamps (test_rcssserver3d checks those on
    rcssserver3d 0.7.3): 101.36, 101.38, 101.39 after 5070 cycles."""
    seen = printed_clock_after(quiet_stub.host, quiet_stub.agent_port, 101.45)
    assert [101.36, 101.38, 101.39, 101.41] == [t for t in seen if 101.355 < t < 101.415]
    steps = {round(b - a, 2) for a, b in zip(seen, seen[1:], strict=False) if a >= 100.0}
    assert steps == {0.01, 0.02}
