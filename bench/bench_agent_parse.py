"""Parse and agent-cycle throughput on the captured frames (prints numbers, asserts nothing).

Run: python bench/bench_agent_parse.py
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable
from pathlib import Path

from agent.behaviours.stand import StandBehaviour
from agent.protocol.effectors import SYN, hinge_commands
from agent.protocol.perceptors import parse_perception, parse_perception_generic
from agent.protocol.sexp import parse
from agent.world_model import WorldModel

FIXTURES = Path(__file__).resolve().parent.parent / "tests" / "fixtures"


def _median_us(fn: Callable[[], object], repeats: int = 2000) -> float:
    samples = []
    for _ in range(repeats):
        t0 = time.perf_counter_ns()
        fn()
        samples.append(time.perf_counter_ns() - t0)
    return statistics.median(samples) / 1000.0


def _report(name: str, size: int, us: float) -> None:
    print(f"{name:<44} {size:>7} B  median {us:8.1f} us  {1e6 / us:10.0f} frames/s")


def main() -> None:
    frames = (FIXTURES / "agent_perceptors.txt").read_text().splitlines()
    vision, plain = frames[3], frames[4]  # post-init vision frame, then a non-vision one
    monitor = [ln.split("\t", 1)[1] for ln in (FIXTURES / "monitor_stream.txt").read_text().splitlines()
               if "\t" in ln]
    full = max((m for m in monitor if "(RSG" in m), key=len)
    delta = max((m for m in monitor if "(RDS" in m), key=len)

    _report("perception, vision frame (parse_perception)", len(vision), _median_us(lambda: parse_perception(vision)))
    _report("perception, non-vision frame", len(plain), _median_us(lambda: parse_perception(plain)))
    _report("perception, vision frame, generic path", len(vision),
            _median_us(lambda: parse_perception_generic(vision)))
    _report("perception, non-vision frame, generic path", len(plain),
            _median_us(lambda: parse_perception_generic(plain)))
    _report("sexp.parse, monitor full state (RSG)", len(full), _median_us(lambda: parse(full), 200))
    _report("sexp.parse, monitor delta (RDS)", len(delta), _median_us(lambda: parse(delta), 200))

    world = WorldModel(0)
    stand = StandBehaviour(0)
    cycle = {"i": 0}

    def one_cycle() -> str:
        i = cycle["i"] = cycle["i"] + 1
        p = parse_perception(frames[i % len(frames)])
        world.update(p)
        action = stand.act(world)
        return hinge_commands(0, action.joint_speeds_rad_s) + SYN

    cycle_us = _median_us(one_cycle, 3000)
    print(f"{'agent cycle (parse+update+stand+encode)':<44} {'':>7}    median {cycle_us:8.1f} us "
          "(all 80 captured frames in turn)")

    lazy_us = _median_us(lambda: parse_perception(vision, vision=False), 3000)
    print(f"{'perception, vision frame, See kept as text':<44} {len(vision):>5} B  median {lazy_us:8.1f} us "
          "(parse_perception(..., vision=False): what the walk/stand agent does)")
    world_lazy = WorldModel(0)
    it2 = iter(range(10**9))

    def one_lazy_cycle() -> str:
        p = parse_perception(frames[next(it2) % len(frames)], vision=False)
        world_lazy.update(p)
        action = stand.act(world_lazy)
        return hinge_commands(0, action.joint_speeds_rad_s) + SYN

    lazy_cycle_us = _median_us(one_lazy_cycle, 3000)
    print(f"{'agent cycle, See parsed on demand':<44} {'':>7}    median {lazy_cycle_us:8.1f} us")


if __name__ == "__main__":
    main()
