"""The real server's clock, as every part of tfswalk sees it (docs/server-facts.md §7.1).

One cycle is one physics step of simulated time and one perception per agent; the monitor
stream and the trainer commands run every 2nd cycle; ``See`` comes with every 3rd perception.
"""

from __future__ import annotations

import math

__all__ = ["CYCLE_S", "MONITOR_EVERY_CYCLES", "VISION_EVERY_PERCEPTIONS", "cycles_between"]

#: One server cycle = one physics step of simulated time, s.
CYCLE_S = 0.02
#: Monitor I/O (trainer commands in, scene updates out) runs every 2nd cycle (``$monitorStep`` 0.04).
MONITOR_EVERY_CYCLES = 2
#: ``See`` is reported every 3rd perception, starting with the first (``setInterval 3``).
VISION_EVERY_PERCEPTIONS = 3


def cycles_between(earlier_s: float, later_s: float, cycle_s: float = CYCLE_S) -> int:
    """Whole server cycles between two perception time stamps (``time now``, s), at least 1.

    The real server keeps its clock in a 32-bit float (``SimulationServer::mSimTime +=
    0.02f``) and prints it with 2 decimals, so after about 100 s of server time a printed step
    is sometimes 0.01 or 0.03 s instead of 0.02 (first at 101.39 s, then 148.96, 195.79, ...:
    ``server_stub.rules.clock``). A step counts as ``floor(dt / cycle + 1/4)`` cycles (0.01 and 0.03
    are one, 0.04 two), never as half a cycle: clocks and rates built on cycles do not jitter
    where the printed times do.
    """
    return max(1, math.floor((later_s - earlier_s) / cycle_s + 0.25))
