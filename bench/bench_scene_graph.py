"""Time the monitor scene-graph model on the captured 0.7.3 stream (prints its numbers).

Run: python bench/bench_scene_graph.py
A ~40 KB full state is made from the captured full state 10 by appending copies of its
agent (as if more robots were connected); the delta is the captured partial frame 12 (one
robot, every body part moved).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path

from agent.protocol.scene_graph.reader import SceneGraph
from agent.protocol.sexp import parse

FIXTURE = Path(__file__).resolve().parent.parent / "tests" / "fixtures" / "monitor_stream.txt"


def _frames() -> dict[int, str]:
    out = {}
    for line in FIXTURE.read_text().splitlines():
        idx, frame = line.split("\t", 1)
        out[int(idx)] = frame
    return out


def _best_of(fn: Callable[[], object], repeats: int) -> float:
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def main() -> None:
    frames = _frames()
    full = frames[10]
    head, nodes = full.split("(RSG 0 1)", 1)
    body = nodes[1:-1]  # strip the outer list parentheses
    agent_start = body.index("(nd TRF (SLT 1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1)(nd TRF", body.index("soccerball"))
    agent = body[agent_start:]
    copies = 1
    while len(head) + len(body) + len(agent) * copies < 40_000:
        copies += 1
    big = head + "(RSG 0 1)(" + body + agent * copies + ")"
    delta = frames[12]  # the largest captured delta: every body part of the robot moved

    sg = SceneGraph()
    t_parse_full = _best_of(lambda: parse(big), 50)
    t_full = _best_of(lambda: sg.apply_frame(big), 50)
    sg.apply_frame(full)
    t_parse_delta = _best_of(lambda: parse(delta), 500)
    t_delta = _best_of(lambda: sg.apply_frame(delta), 500)
    t_snap = _best_of(lambda: sg.snapshot(), 500)
    print(f"full state {len(big)} bytes ({copies + 1} robots): "
          f"parse {t_parse_full * 1e3:.2f} ms, parse+apply {t_full * 1e3:.2f} ms")
    print(f"delta {len(delta)} bytes: parse {t_parse_delta * 1e3:.3f} ms, parse+apply {t_delta * 1e3:.3f} ms")
    print(f"snapshot (1 agent + ball): {t_snap * 1e6:.1f} us")


if __name__ == "__main__":
    main()
