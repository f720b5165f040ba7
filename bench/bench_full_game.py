"""A full game on the stub: 22 agents (11 per team) in sync mode, wall time per cycle.

The stub runs as a subprocess (``python -m server_stub``, sync mode, vision noise off); this
process holds 22 minimal agents that answer every perception with ``(syn)`` (after their
``init``), so the robots stand in their init positions. Prints, once every agent has its
number: ms per cycle for the whole server (22 perceptions with vision every 3rd cycle, the
physics of 22 robots, the monitor stream to one reading monitor) and how that compares with
real time (20 ms per cycle); with ``--realtime`` the stub paces itself at 50 Hz and the figure is
the cycles per wall second it keeps. Run:
``python bench/bench_full_game.py [--cycles 500] [--agents 22] [--realtime]``.
"""

from __future__ import annotations

import argparse
import re
import select
import socket
import time
from pathlib import Path

from agent.behaviours.walk import WalkBehaviour
from agent.gait.gait_file import load_gait
from agent.protocol.effectors import SYN, hinge_commands
from agent.protocol.framing import FramedConnection
from agent.protocol.perceptors import parse_perception
from agent.world_model import WorldModel
from server_stub.config import CYCLE_S
from server_stub.launcher import StubProcess
from trainer.engines.monitor_client import MonitorClient

GS_NUMBER = re.compile(rb"\(unum \d+\)")
GAIT = Path(__file__).resolve().parent.parent / "gaits" / "paper-ga.yaml"
SETTLE_CYCLES = 100


class MinimalAgent:
    """Scene, then ``init`` after the first perception, then ``(syn)`` for every perception; with a
    ``walk`` behaviour it also parses each perception and answers with the walk's hinge commands."""

    def __init__(self, port: int, team: str, walk: WalkBehaviour | None = None) -> None:
        self.conn = FramedConnection(socket.create_connection(("127.0.0.1", port), timeout=30))
        self.team = team
        self.inited = False
        self.numbered = False
        self.perceptions = 0
        self.walk = walk
        self.world = WorldModel()
        self.conn.send("(scene rsg/agent/nao/nao.rsg)")

    def fileno(self) -> int:
        return self.conn.socket.fileno()

    def answer(self) -> None:
        for frame in self.conn.recv_available():
            self.perceptions += 1
            if GS_NUMBER.search(frame):
                self.numbered = True
            if not self.inited:
                self.inited = True
                self.conn.send(f"(init (unum 0)(teamname {self.team}))(syn)")
            elif self.walk is not None:
                self.world.update(parse_perception(frame, vision=False))
                speeds = self.walk.act(self.world).joint_speeds_rad_s
                self.conn.send(hinge_commands(0, speeds) + SYN)
            else:
                self.conn.send(SYN)


def _serve(agents: list[MinimalAgent], monitor: MonitorClient, when: str) -> None:
    """Answer every agent with a perception waiting (at most 30 s for one), then read the monitor."""
    ready, _, _ = select.select(agents, [], [], 30)
    if not ready:
        raise TimeoutError(f"no perception for 30 s {when}")
    for a in ready:
        a.answer()
    monitor.poll(0.0)


def run(cycles: int, n_agents: int, realtime: bool = False, walk: bool = False) -> None:
    mode = ["--realtime"] if realtime else []
    with StubProcess.start(extra_args=["--no-vision-noise", "--log-level", "WARNING", *mode],
                           startup_timeout_s=60) as stub:
        agents: list[MinimalAgent] = []
        monitor = MonitorClient(stub.host, stub.monitor_port)
        t_join = time.perf_counter()
        gait = load_gait(GAIT) if walk else None
        for k in range(n_agents):  # one at a time, each answering, as agents should join (docs/server-facts.md §15)
            behaviour = WalkBehaviour(gait) if gait is not None else None
            agents.append(MinimalAgent(stub.agent_port, "Alpha" if k % 2 == 0 else "Beta", behaviour))
            while not agents[-1].numbered:
                _serve(agents, monitor, "while joining")
        join_s = time.perf_counter() - t_join
        if walk:
            monitor.set_play_mode("PlayOn")
            for _ in range(SETTLE_CYCLES):  # the walks start and ramp up before timing
                _serve(agents, monitor, "while the walks start")
        start = [a.perceptions for a in agents]
        t0 = time.perf_counter()
        while min(a.perceptions - s for a, s in zip(agents, start, strict=True)) < cycles:
            _serve(agents, monitor, "while timing")
        wall = time.perf_counter() - t0
        done = min(a.perceptions - s for a, s in zip(agents, start, strict=True))
        monitor.poll(0.1)
        snap = monitor.latest
        robots = len(snap.agents) if snap is not None else 0
        upright = sum(1 for pose in snap.agents.values() if pose.pos_m[2] > 0.25) if snap is not None else 0
        for a in agents:
            a.conn.close()
        monitor.close()
    per_cycle = wall / done
    what = "walking" if walk else "standing"
    print(f"{n_agents} agents joined in {join_s:.1f} s; {robots} robots in the monitor stream, {upright} upright")
    if realtime:
        print(f"whole server, {n_agents} {what} robots, real-time mode: {1.0 / per_cycle:.1f} cycles per wall s "
              f"(real time: {1.0 / CYCLE_S:.0f})")
        return
    pace = "faster" if per_cycle < CYCLE_S else "slower"
    print(f"whole server, {n_agents} {what} robots, sync mode: {per_cycle * 1e3:.1f} ms per cycle, "
          f"{CYCLE_S / per_cycle:.2f} sim s per wall s ({pace} than real time)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cycles", type=int, default=500)
    ap.add_argument("--agents", type=int, default=22, help="1..22 (two teams of at most 11)")
    ap.add_argument("--realtime", action="store_true", help="run the stub in real-time mode: does it keep 50 Hz?")
    ap.add_argument("--walk", action="store_true", help="every agent walks gaits/paper-ga.yaml (PlayOn)")
    args = ap.parse_args()
    if not 1 <= args.agents <= 22:
        ap.error("--agents must be within 1..22")
    if args.cycles < 10:
        ap.error("--cycles must be at least 10")
    run(args.cycles, args.agents, args.realtime, args.walk)


if __name__ == "__main__":
    main()
