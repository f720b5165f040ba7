"""rcssserver3d's simulation clock: a 32-bit float that each cycle adds 0.02 to.

SimSpark keeps the simulation time in ``float SimulationServer::mSimTime`` and advances it with
``mSimTime += 0.02f`` (spark/lib/oxygen/simulationserver/simulationserver.{h,cpp}); the agent
reads it in ``(time (now T))`` with 2 decimals. The rounding error of the 32-bit sums grows with
the time, and the printed steps are uneven from about 100 s on: 101.36, 101.38, **101.39**
(0.01 after the step before), ..., then 148.96 (0.03), 195.79 (0.03), 242.60 (0.03), 261.21 (0.01)
and every 18 s from there (:func:`uneven_steps`). An agent that times itself by differences of
those stamps sees its clock stall and skip; the stub prints the same stamps so that it does too.
"""

from __future__ import annotations

import numpy as np

__all__ = ["ServerClock", "uneven_steps"]

_STEP_F32 = np.float32(0.02)


class ServerClock:
    """The 32-bit simulation time (s) after ``cycles`` cycles of 0.02 s (starts at 0)."""

    __slots__ = ("_t", "cycles")

    def __init__(self) -> None:
        self._t = np.float32(0.0)
        self.cycles = 0

    @property
    def now_s(self) -> float:
        """The time as the server holds it (a float32, widened exactly)."""
        return float(self._t)

    def advance(self) -> float:
        """One cycle on; the new time (s)."""
        self._t = np.float32(self._t + _STEP_F32)
        self.cycles += 1
        return float(self._t)


def uneven_steps(cycles: int) -> list[tuple[int, float, float]]:
    """(cycle, printed time, printed step) of every printed (2-decimal) step other than 0.02 s in
    the first ``cycles`` cycles of a :class:`ServerClock`."""
    clock, out = ServerClock(), []
    prev = round(clock.now_s, 2)
    for _ in range(cycles):
        printed = round(clock.advance(), 2)
        step = round(printed - prev, 2)
        if step != 0.02:
            out.append((clock.cycles, printed, step))
        prev = printed
    return out
