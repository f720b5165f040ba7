"""The real server's clock, as every part of tfswalk sees it (docs/server-facts.md §7.1).

One cycle is one physics step of simulated time and one perception per agent; the monitor
stream and the trainer commands run every 2nd cycle; ``See`` comes with every 3rd perception.
"""

from __future__ import annotations

__all__ = ["CYCLE_S", "MONITOR_EVERY_CYCLES", "VISION_EVERY_PERCEPTIONS"]

#: One server cycle = one physics step of simulated time, s.
CYCLE_S = 0.02
#: Monitor I/O (trainer commands in, scene updates out) runs every 2nd cycle (``$monitorStep`` 0.04).
MONITOR_EVERY_CYCLES = 2
#: ``See`` is reported every 3rd perception, starting with the first (``setInterval 3``).
VISION_EVERY_PERCEPTIONS = 3
