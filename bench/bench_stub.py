"""Throughput of the stub server in sync mode with one walking robot: physics alone vs the whole
server over TCP vs two stubs side by side.

The robot walks the committed paper-run gait (``gaits/paper-ga.yaml``, about 0.72 m/s) with the
agent's own ``WalkBehaviour`` (TFS + PD), from the paper trial's start (-21, -21) heading 45 deg, so every figure is
for a robot that walks, not one that has fallen and flails on the ground (that costs about 1.5x
more physics: more contacts, more solver iterations). Prints simulated seconds per wall second for
1. physics alone: ``NaoWorld.step_cycle`` inside an in-process trial of the same walk (no sockets);
2. the whole stub (``python -m server_stub`` subprocess) with the agent in another process;
3. two stubs side by side, each with its own agent process;
4. the whole server in this process with the agent in another, and the physics' share of its
   cycle measured inside that same run (``StubServer.physics_wall_s``),
and the protocol overhead = 1 - physics time / cycle time. Each run reports how far the robot
walked and whether it fell, so a reader sees that it walked. Run:
``python bench/bench_stub.py [--cycles N]`` (N at most 3,000 = 60 s: further the walk meets the wall).
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import time
from dataclasses import dataclass
from pathlib import Path

from agent.behaviours.walk import WalkBehaviour
from agent.gait.gait_file import load_gait
from agent.loop import AgentConfig, AgentSession
from server_stub.config import CYCLE_S
from server_stub.launcher import StubProcess
from trainer.engines.monitor_client import MonitorClient
from trainer.engines.session import PLACE_Z_M
from trainer.trials.fitness import to_trial_frame
from trainer.trials.trial_spec import PAPER_TRIAL

GAIT = Path(__file__).resolve().parent.parent / "gaits" / "paper-ga.yaml"
#: cycles the robot stands after the beam before PlayOn (as a trial's settle time)
SETTLE_CYCLES = round(PAPER_TRIAL.settle_s / CYCLE_S)
MAX_CYCLES = 3000


@dataclass(frozen=True, slots=True)
class WalkRun:
    """One timed walk: wall seconds per cycle over the walking cycles, and what the robot did."""

    s_per_cycle: float
    distance_m: float
    fell: bool
    think_us: float = 0.0  # the agent's median think time per cycle (parse, behaviour, encode)


def bench_physics(cycles: int) -> tuple[WalkRun, float]:
    """The walk in one process (``InProcessTrial``): the run with wall s per cycle of ``step_cycle``
    alone, and wall s per whole in-process cycle (physics + behaviour), over the walking cycles."""
    from trainer.engines.inprocess import InProcessTrial

    sim = InProcessTrial(load_gait(GAIT), PAPER_TRIAL)
    world = sim.world
    step = world.step_cycle
    physics_s = 0.0

    def timed_step() -> None:
        nonlocal physics_s
        t0 = time.perf_counter()
        step()
        physics_s += time.perf_counter() - t0

    world.step_cycle = timed_step  # type: ignore[method-assign]
    sim.start()  # the stand reset and its settle (untimed)
    it = iter(sim.cycles(cycles * CYCLE_S))
    last = None
    physics_s = 0.0
    t0 = time.perf_counter()
    for state in it:
        last = state
    total_s = time.perf_counter() - t0
    assert last is not None
    return WalkRun(physics_s / cycles, last.distance_m, last.fallen), total_s / cycles


def run_walker(agent_port: int, monitor_port: int, cycles: int) -> WalkRun:
    """Agent process, as a trainer's worker: join, move to the trial start, settle, switch to PlayOn
    through the monitor port, then walk ``cycles`` lockstep cycles reading the monitor stream;
    returns wall s per walking cycle."""
    x, y = PAPER_TRIAL.start_xy_m
    walk = WalkBehaviour(load_gait(GAIT))
    session = AgentSession(AgentConfig(port=agent_port, team="Bench"), walk)
    session.connect()
    monitor = MonitorClient("127.0.0.1", monitor_port)
    try:
        while session.world.unum is None:
            session.step(timeout_s=30)
        unum = session.world.unum
        session.step(timeout_s=30, before_reply=lambda: monitor.move_agent_facing(
            unum, "Left", x, y, PLACE_Z_M, PAPER_TRIAL.heading_deg))
        for _ in range(SETTLE_CYCLES):
            session.step(timeout_s=30)
        monitor.poll(0.0)
        start = next(iter(monitor.latest.agents.values())).pos_m
        session.step(timeout_s=30, before_reply=lambda: monitor.set_play_mode("PlayOn"))
        t0 = time.perf_counter()
        for _ in range(cycles):
            session.step(timeout_s=30)
            monitor.poll(0.0)  # read the stream as a trainer does (and keep the server's buffer drained)
        wall = time.perf_counter() - t0
        for _ in range(4):  # the monitor stream runs a few cycles behind
            session.step(timeout_s=30)
            monitor.poll(0.05)
        end = next(iter(monitor.latest.agents.values())).pos_m
        distance, _ = to_trial_frame(end[:2], start[:2], PAPER_TRIAL.heading_deg)
        return WalkRun(wall / cycles, distance, walk.fallen, session.think_stats().median_us)
    finally:
        session.close()
        monitor.close()


def bench_servers(n: int, cycles: int) -> list[WalkRun]:
    """``n`` stub subprocesses side by side, each with one walking agent process."""
    stubs = [StubProcess.start(extra_args=["--no-vision-noise", "--log-level", "WARNING"], startup_timeout_s=60)
             for _ in range(n)]
    try:
        with mp.get_context("spawn").Pool(n) as pool:
            return pool.starmap(run_walker, [(s.agent_port, s.monitor_port, cycles) for s in stubs])
    finally:
        for s in stubs:
            s.stop()


def bench_in_process_server(cycles: int) -> tuple[float, float, WalkRun]:
    """The whole server in this process (its own thread) with a walking agent process: wall s per
    cycle and the physics' share of it, both measured inside the same server run."""
    from server_stub.config import StubConfig
    from server_stub.launcher import InProcessStub, find_free_port

    stub = InProcessStub(StubConfig(agent_port=0, monitor_port=find_free_port(), vision_noise=False))
    try:
        with mp.get_context("spawn").Pool(1) as pool:
            res = pool.apply_async(run_walker, (stub.agent_port, stub.monitor_port, cycles))
            srv = stub.server
            poll_s = 0.005  # the server runs in this process: poll its counters rarely (GIL)
            while srv.game.play_mode != "PlayOn" and not res.ready():
                time.sleep(poll_s)
            c0, p0, t0 = srv.cycle, srv.physics_wall_s, time.perf_counter()
            while srv.cycle < c0 + cycles - 10 and not res.ready():
                time.sleep(poll_s)
            c1, p1, t1 = srv.cycle, srv.physics_wall_s, time.perf_counter()
            run = res.get(timeout=300)
    finally:
        stub.stop()
    return (t1 - t0) / (c1 - c0), (p1 - p0) / (t1 - t0), run


def _walk_note(run: WalkRun) -> str:
    think = f", agent thinks {run.think_us:.0f} us/cycle" if run.think_us else ""
    return f"walked {run.distance_m:5.1f} m{', FELL' if run.fell else ''}{think}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cycles", type=int, default=MAX_CYCLES, help=f"walking cycles per run (at most {MAX_CYCLES})")
    args = ap.parse_args()
    if not 100 <= args.cycles <= MAX_CYCLES:
        ap.error(f"--cycles must be within 100..{MAX_CYCLES} (a longer walk from the trial start meets the wall)")
    phys_run, in_proc = bench_physics(args.cycles)
    phys = phys_run.s_per_cycle
    one = bench_servers(1, args.cycles)[0]
    two = bench_servers(2, args.cycles)
    two_total = sum(CYCLE_S / r.s_per_cycle for r in two)
    print(f"one robot walking {GAIT.name} for {args.cycles} cycles ({args.cycles * CYCLE_S:g} s) per run")
    print(f"{'':40s}{'us/cycle':>10s}{'sim s / wall s':>16s}")
    print(f"{'physics alone (step_cycle)':40s}{phys * 1e6:10.0f}{CYCLE_S / phys:16.1f}   {_walk_note(phys_run)}")
    print(f"{'in one process, physics + agent':40s}{in_proc * 1e6:10.0f}{CYCLE_S / in_proc:16.1f}")
    print(f"{'whole server + TCP agent':40s}{one.s_per_cycle * 1e6:10.0f}{CYCLE_S / one.s_per_cycle:16.1f}"
          f"   {_walk_note(one)}")
    for i, r in enumerate(two):
        label = f"two stubs side by side: stub {i + 1}"
        print(f"{label:40s}{r.s_per_cycle * 1e6:10.0f}{CYCLE_S / r.s_per_cycle:16.1f}   {_walk_note(r)}")
    print(f"{'two stubs together':40s}{'':10s}{two_total:16.1f}")
    print(f"protocol overhead 1 - physics/cycle: {1 - phys / one.s_per_cycle:.0%}")
    cyc, share, run = bench_in_process_server(args.cycles)
    print(f"the same measured inside one server run (in-process stub, agent process): {cyc * 1e6:.0f} us/cycle, "
          f"{CYCLE_S / cyc:.1f} sim s / wall s, physics {share:.0%} of the cycle, overhead {1 - share:.0%}"
          f"; {_walk_note(run)}")
    print(f"two stubs / one stub: {two_total / (CYCLE_S / one.s_per_cycle):.2f}x")


if __name__ == "__main__":
    main()
