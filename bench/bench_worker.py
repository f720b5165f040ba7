"""A training worker's trial rate against the physics-only rate, side by side in one process.

Alternates, ``--rounds`` times, two timed blocks on the same core:

* **physics only** — ``bench/bench_physics.py``'s stepping figure (one NAO in a ``NaoWorld`` at
  the training step, 0.02 s, driven through its sinusoidal stepping gait with a plain PD and the
  server's one-cycle delay): simulated seconds per wall second;
* **worker** — what a ``tfswalk train`` worker does for each task (``trainer.workers.worker.make_session``
  with the in-process engine, ``evaluate`` of each gait from a jittered start: stand reset,
  settle, agent, world model, PD, judge): walked simulated seconds (the results' ``sim_time_s``)
  per wall second.

Prints each round, then the medians and the ratio worker / physics (the machine may be shared:
the ratio of blocks timed side by side is the figure to compare). ``--profile FILE`` writes a
cProfile of the worker blocks instead of timing rounds.

    python bench/bench_worker.py [--rounds 3] [--trials 4] [--duration 20] [--gait gaits/paper-ga.yaml]
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

from bench_physics import run_gait  # this folder (run as a script)

from agent.gait.gait_file import gait_to_dict, load_gait
from server_stub.config import StubSettings
from server_stub.physics.world import NaoWorld
from trainer.runs.config import jitter_for
from trainer.trials.trial_spec import PAPER_TRIAL
from trainer.workers.worker import WorkerSpec, make_session


def physics_rate(seconds: float) -> tuple[float, float]:
    """bench_physics's stepping figure: simulated s per wall s (and per CPU s of this process) of
    one NAO stepping (substep 0.02 s)."""
    world = NaoWorld(substep_s=0.02)
    rid = world.add_robot(0, (-5.0, 0.0, 0.385), yaw_deg=-90.0)
    t0, c0 = time.perf_counter(), time.process_time()
    run_gait(world, rid, seconds)
    sim = world.cycle * world.cycle_s
    return sim / (time.perf_counter() - t0), sim / (time.process_time() - c0)


def worker_rate(session: object, genes: tuple[float, ...], jitters: list[tuple[float, float, float]]
                ) -> tuple[float, float]:
    """Walked simulated s per wall s (and per CPU s) of ``session.evaluate`` over ``jitters`` (one trial each)."""
    t0, c0 = time.perf_counter(), time.process_time()
    walked = sum(session.evaluate(genes, j).sim_time_s for j in jitters)  # type: ignore[attr-defined]
    return walked / (time.perf_counter() - t0), walked / (time.process_time() - c0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--trials", type=int, default=4, help="trials per worker block")
    ap.add_argument("--duration", type=float, default=20.0, help="trial length (s)")
    ap.add_argument("--gait", default="gaits/paper-ga.yaml")
    ap.add_argument("--profile", default=None, help="write a cProfile of one worker block here")
    args = ap.parse_args()

    template = load_gait("agent/gait/train-template.yaml")
    genes = tuple(float(g) for g in load_gait(args.gait).genes)
    spec = WorkerSpec(trial=PAPER_TRIAL.with_duration(args.duration), gait_template=gait_to_dict(template),
                      stub=StubSettings(vision_noise=True), engine="inprocess")
    session = make_session(spec)
    jitters = [jitter_for(1, 0, 0, i, 5.0, 0.5) for i in range(args.trials)]  # the trainer's default starts
    session.evaluate(genes, jitters[0])  # build the world before timing
    if args.profile:
        import cProfile

        cProfile.runctx("worker_rate(session, genes, jitters)", globals(), locals(), args.profile)
        print(f"profile of {args.trials} trials written to {args.profile}")
        return
    print(f"load average {os.getloadavg()[0]:.2f}; {args.trials} trials of {args.gait} per worker block, "
          f"{args.duration:g} s trials; physics only: bench_physics stepping, {args.duration:g} s")
    phys: list[tuple[float, float]] = []
    work: list[tuple[float, float]] = []
    for k in range(args.rounds):
        phys.append(physics_rate(args.duration))
        work.append(worker_rate(session, genes, jitters))
        print(f"  round {k + 1}: physics only {phys[-1][0]:.1f} sim s/wall s ({phys[-1][1]:.1f} per CPU s), "
              f"worker {work[-1][0]:.1f} ({work[-1][1]:.1f}): {100 * work[-1][0] / phys[-1][0]:.0f} % "
              f"({100 * work[-1][1] / phys[-1][1]:.0f} % of CPU rates)")
    for i, what in ((0, "wall s"), (1, "CPU s")):
        p, w = statistics.median(r[i] for r in phys), statistics.median(r[i] for r in work)
        print(f"median per {what}: physics only {p:.1f} sim s, worker {w:.1f} sim s, ratio {100 * w / p:.0f} %")


if __name__ == "__main__":
    main()
