"""Throughput of the stub server in sync mode: physics alone vs the whole server over TCP vs two stubs.

Prints simulated seconds per wall second for
1. ``NaoWorld.step_cycle`` alone (one robot, sinusoidal leg speeds set every cycle),
2. the whole stub (``python -m server_stub`` subprocess) with one agent in another process,
3. two stubs side by side, each with its own agent process,
and the protocol overhead = 1 - physics_time / cycle_time, both from separate runs and from
the physics time the server itself measures in one run (``StubServer.physics_wall_s``). Run:
``/tmp/venv/bin/python bench/bench_stub.py [--cycles N]``.
"""

from __future__ import annotations

import argparse
import math
import multiprocessing as mp
import socket
import time

from agent.protocol.framing import FramedConnection
from server_stub.config import CYCLE_S
from server_stub.launcher import StubProcess

LEG_EFFECTORS = ("lle3", "lle4", "lle5", "rle3", "rle4", "rle5")
LEG_JOINTS = ("llj3", "llj4", "llj5", "rlj3", "rlj4", "rlj5")


def speeds(k: int) -> list[float]:
    """Sinusoidal leg speeds (rad/s) for cycle ``k``: a stepping-like motion."""
    ph = 2 * math.pi * k * CYCLE_S  # 1 Hz
    a = 1.5
    return [a * math.cos(ph), -2 * a * math.cos(ph), a * math.cos(ph),
            -a * math.cos(ph), 2 * a * math.cos(ph), -a * math.cos(ph)]


def bench_physics(cycles: int) -> float:
    """Wall seconds per cycle of the physics alone."""
    from server_stub.physics.world import NaoWorld

    w = NaoWorld()
    rid = w.add_robot(0, (-5.0, 0.0, 0.4), -90.0)  # off the ball at the centre spot
    for _ in range(50):
        w.step_cycle()
    t0 = time.perf_counter()
    for k in range(cycles):
        for name, v in zip(LEG_JOINTS, speeds(k), strict=True):
            w.set_joint_velocity(rid, name, v)
        w.step_cycle()
    return (time.perf_counter() - t0) / cycles


def run_agent(port: int, cycles: int, warmup: int = 50) -> float:
    """Agent process: handshake, then ``cycles`` lockstep cycles; returns wall seconds per cycle."""
    with socket.create_connection(("127.0.0.1", port), timeout=30) as sock:
        conn = FramedConnection(sock)
        conn.send("(scene rsg/agent/nao/nao.rsg)")
        for _ in range(4):
            conn.recv_frame(30)
        conn.send("(init (unum 0)(teamname Bench))(syn)")
        t0 = 0.0
        for k in range(warmup + cycles):
            if k == warmup:
                t0 = time.perf_counter()
            conn.recv_frame(30)
            conn.send("".join(f"({e} {v:.3f})" for e, v in zip(LEG_EFFECTORS, speeds(k), strict=True)) + "(syn)")
        return (time.perf_counter() - t0) / cycles


def bench_servers(n: int, cycles: int) -> list[float]:
    stubs = [StubProcess.start(extra_args=["--no-vision-noise", "--log-level", "WARNING"], startup_timeout_s=60)
             for _ in range(n)]
    try:
        ctx = mp.get_context("spawn")
        with ctx.Pool(n) as pool:
            return pool.starmap(run_agent, [(s.agent_port, cycles) for s in stubs])
    finally:
        for s in stubs:
            s.stop()


def bench_in_process_server(cycles: int) -> tuple[float, float]:
    """The whole server in this process (its own thread) with an agent process: wall seconds per
    cycle and the physics' share of it, both measured inside the same server run."""
    from server_stub.config import StubConfig
    from server_stub.launcher import InProcessStub

    stub = InProcessStub(StubConfig(agent_port=0, monitor_port=0, vision_noise=False))
    try:
        ctx = mp.get_context("spawn")
        with ctx.Pool(1) as pool:
            res = pool.apply_async(run_agent, (stub.agent_port, cycles, 50))
            srv = stub.server
            poll_s = 0.005  # the server runs in this process: poll its counters rarely (GIL)
            while srv.cycle < 50 + 4:  # handshake and warm-up
                time.sleep(poll_s)
            c0, p0, t0 = srv.cycle, srv.physics_wall_s, time.perf_counter()
            while srv.cycle < c0 + cycles - 10 and not res.ready():
                time.sleep(poll_s)
            c1, p1, t1 = srv.cycle, srv.physics_wall_s, time.perf_counter()
            res.get(timeout=120)
    finally:
        stub.stop()
    n = c1 - c0
    return (t1 - t0) / n, (p1 - p0) / (t1 - t0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--cycles", type=int, default=3000)
    args = ap.parse_args()
    phys = bench_physics(args.cycles)
    one = bench_servers(1, args.cycles)[0]
    two = bench_servers(2, args.cycles)
    two_total = sum(CYCLE_S / t for t in two)
    print(f"cycles per run: {args.cycles}")
    print(f"{'':32s}{'us/cycle':>10s}{'sim s / wall s':>16s}")
    print(f"{'physics alone (step_cycle)':32s}{phys * 1e6:10.0f}{CYCLE_S / phys:16.1f}")
    print(f"{'whole server + TCP agent':32s}{one * 1e6:10.0f}{CYCLE_S / one:16.1f}")
    for i, t in enumerate(two):
        print(f"{f'two stubs side by side: stub {i + 1}':32s}{t * 1e6:10.0f}{CYCLE_S / t:16.1f}")
    print(f"{'two stubs together':32s}{'':10s}{two_total:16.1f}")
    print(f"protocol overhead 1 - physics/cycle: {1 - phys / one:.0%}")
    cyc, share = bench_in_process_server(args.cycles)
    print(f"the same measured inside one server run (in-process stub, agent process): {cyc * 1e6:.0f} us/cycle, "
          f"{CYCLE_S / cyc:.1f} sim s / wall s, physics {share:.0%} of the cycle, overhead {1 - share:.0%}")
    print(f"two stubs / one stub: {two_total / (CYCLE_S / one):.2f}x")


if __name__ == "__main__":
    main()
