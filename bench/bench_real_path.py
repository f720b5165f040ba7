"""The trainer on a real rcssserver3d against the server's own rate, and where a trial's time goes.

On one local rcssserver3d (sync mode, real time off; ``$RCSSSERVER3D`` or ``--rcssserver3d``):

* **raw** — one agent (the trainer's, walking the gait in PlayOn) answering every perception at
  once, the monitor stream read and dropped as a trainer reads it: simulated s per wall s. This
  is the most a trial can walk per wall second on this server.
* **trainer** — ``TrialSession.evaluate`` of ``--trials`` trials of the gait from jittered starts
  (``trainer/engines/session.py``: placement by ``move`` with a read-back check, the settle, PlayOn, the
  walk, the return to BeforeKickOff): walked simulated s (the results' ``sim_time_s``) per wall s,
  and per trial the cycles and wall time of each phase and the placement attempts.

The two alternate on the same server, ``--rounds`` times; the median of the rounds' ratios trainer / raw is
the figure.

    RCSSSERVER3D=/path/to/rcssserver3d python bench/bench_real_path.py [--rounds 4] [--trials 2] [--duration 20]
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from collections import defaultdict
from typing import Any

from agent.gait.gait_file import gait_to_dict, load_gait
from trainer.engines.rcssserver3d import RealServer, find_rcssserver3d
from trainer.engines.session import TrialSession
from trainer.runs.config import jitter_for
from trainer.trials.trial_spec import PAPER_TRIAL
from trainer.workers.worker import ServerAddress, WorkerSpec


class PhaseClock:
    """Wraps a TrialSession's phases (placement, settle, walk) and its cycles to count cycles and
    wall time per phase; what is left of a trial is the PlayOn / BeforeKickOff hand-overs."""

    def __init__(self, session: TrialSession) -> None:
        self.session = session
        self.phase = "other"
        self.cycles: dict[str, int] = defaultdict(int)
        self.wall_s: dict[str, float] = defaultdict(float)
        self.moves = 0
        cycle, send = session._cycle, session._send

        def counted_cycle() -> int:
            self.cycles[self.phase] += 1
            return cycle()

        def counted_send(*commands: str) -> None:
            self.moves += sum(1 for c in commands if "(move " in c)
            send(*commands)

        session._cycle = counted_cycle  # type: ignore[method-assign]
        session._send = counted_send  # type: ignore[method-assign]
        for name in ("_place", "_settle", "_walk"):
            self._wrap(name)

    def _wrap(self, name: str) -> None:
        inner = getattr(self.session, name)
        label = name.strip("_")

        def timed(*args: Any, **kwargs: Any) -> Any:
            outer, self.phase = self.phase, label
            t0 = time.perf_counter()
            try:
                return inner(*args, **kwargs)
            finally:
                self.wall_s[label] += time.perf_counter() - t0
                self.phase = outer

        setattr(self.session, name, timed)

    def reset(self) -> None:
        self.cycles.clear()
        self.wall_s.clear()
        self.moves = 0


def raw_rate(session: TrialSession, cycles: int, genes: tuple[float, ...]) -> float:
    """Simulated s per wall s of ``cycles`` cycles of the session's agent walking ``genes`` in PlayOn
    from a trial's start (placed and settled as a trial is; its monitor stream read and dropped each
    cycle, as a trainer's), without a judge."""
    from agent.gait.gait_file import Gait
    from agent.protocol.trainer_commands import ball_command, play_mode_command, time_command

    agent, monitor = session._agent, session._monitor
    assert agent is not None and monitor is not None
    world = agent.world
    session.behaviour.set_gait(Gait.from_genes(list(genes), session.template))
    session._prepare_start((0.0, 0.0, 0.0))
    session._send(time_command(0.0), play_mode_command("PlayOn"),
                  ball_command(session.spec.trial.ball_park_m, (0, 0, 0)))
    session._run_until(lambda: world.play_mode == "PlayOn", max_cycles=20, what="PlayOn")
    t_sim0, t0 = world.sim_time_s or 0.0, time.perf_counter()
    for _ in range(cycles):
        session._cycle()
        monitor.pop_snapshots()
    rate = ((world.sim_time_s or 0.0) - t_sim0) / (time.perf_counter() - t0)
    if not session.behaviour.walking:
        print("  (the raw walk fell: its rate is that of a robot lying still)")
    session._send(play_mode_command("BeforeKickOff"))
    session._run_until(lambda: world.play_mode != "PlayOn", max_cycles=20, what="the end of PlayOn")
    return rate


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=4, help="raw and trainer blocks, alternating")
    ap.add_argument("--trials", type=int, default=2, help="trials per trainer block")
    ap.add_argument("--duration", type=float, default=20.0, help="trial length (s)")
    ap.add_argument("--gait", default="gaits/paper-ga.yaml")
    ap.add_argument("--rcssserver3d", default=None)
    args = ap.parse_args()

    gait = load_gait(args.gait)
    server = RealServer.start(find_rcssserver3d(args.rcssserver3d))
    try:
        spec = WorkerSpec(trial=PAPER_TRIAL.with_duration(args.duration), gait_template=gait_to_dict(gait),
                          server=ServerAddress.parse(server.address))
        session = TrialSession(spec)
        session.open()
        clock = PhaseClock(session)
        print(f"load average {os.getloadavg()[0]:.2f}; rcssserver3d at {server.address}; "
              f"{args.rounds} x {args.trials} trials of {args.gait}, {args.duration:g} s, "
              f"settle {spec.trial.settle_s:g} s")
        session.evaluate(gait.genes, jitter_for(1, 0, 0, 0, 5.0, 0.5))  # the first trial on a new server: warm
        clock.reset()
        walked, wall, per_trial, raws, ratios = 0.0, 0.0, [], [], []
        for k in range(args.rounds):  # raw and trainer blocks alternate: a shared machine drifts
            cycles, wall_s = dict(clock.cycles), dict(clock.wall_s)
            raws.append(raw_rate(session, 500, tuple(gait.genes)))
            clock.cycles.clear()
            clock.cycles.update(cycles)
            clock.wall_s.clear()
            clock.wall_s.update(wall_s)
            block_sim, block_wall = 0.0, 0.0
            for i in range(args.trials):
                moves0 = clock.moves
                t0 = time.perf_counter()
                res = session.evaluate(gait.genes, jitter_for(1, 0, 0, 1 + k * args.trials + i, 5.0, 0.5))
                dt = time.perf_counter() - t0
                block_sim += res.sim_time_s
                block_wall += dt
                per_trial.append((dt, clock.moves - moves0, res))
            walked += block_sim
            wall += block_wall
            ratios.append(block_sim / block_wall / raws[-1])
            print(f"  round {k + 1}: raw {raws[-1]:.1f}, trainer {block_sim / block_wall:.1f} sim s/wall s "
                  f"({100 * ratios[-1]:.0f} %)")
        cycles, wall_s = dict(clock.cycles), dict(clock.wall_s)
        session.close()
    finally:
        server.stop()
    rate = walked / wall
    n = len(per_trial)
    print(f"raw (one agent walking, monitor read): median {statistics.median(raws):.1f} sim s/wall s")
    print(f"trainer: {walked:.1f} sim s walked in {wall:.1f} s wall: {rate:.1f} sim s/wall s; median of the rounds' "
          f"ratios {100 * statistics.median(ratios):.0f} % of raw")
    total_cycles = sum(cycles.values())
    for phase in ("place", "settle", "walk", "other"):
        c, w = cycles.get(phase, 0), wall_s.get(phase, wall - sum(wall_s.values()))
        print(f"  {phase:7s} {c / n:7.1f} cycles/trial ({100 * c / max(1, total_cycles):4.1f} %), "
              f"{w / n:6.3f} s wall/trial")
    attempts = [m for _, m, _ in per_trial]
    print(f"  placement attempts per trial: {attempts} ({sum(a > 1 for a in attempts)} of {n} needed more than one)")
    print("  trials: " + ", ".join(f"{r.sim_time_s:.1f} s {'fell' if r.fell else 'ok'}" for _, _, r in per_trial))


if __name__ == "__main__":
    main()
