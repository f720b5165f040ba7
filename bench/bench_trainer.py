"""Trainer throughput on this machine, side by side with the physics-only limit.

Prints, for one batch of random Table-I gaits (the paper's generation 0) walked on stub
servers by the trainer's worker pool:
  * trials per second and simulated seconds per wall second of the whole trainer;
  * the physics-only limit: the same simulated time stepped by NaoWorld alone, one process
    per worker, with a sinusoidal stepping motion;
  * where the time goes (per-trial overhead, fall rate, mean trial length);
  * an estimate of the paper's full run (2,800 trials) from the measured rate and the mean
    trial length of the batch (a fully trained population walks longer, so the estimate for
    late generations is also printed with every trial at 77 s).

    python bench/bench_trainer.py [--trials 40] [--workers 2] [--duration 77]
"""

from __future__ import annotations

import argparse
import math
import multiprocessing as mp
import statistics
import time

import numpy as np

from agent.gait.gait_file import gait_to_dict, load_gait
from server_stub.config import StubSettings
from trainer.optimisers.ga import GAConfig, initial_population
from trainer.trials.trial_spec import PAPER_TRIAL
from trainer.workers.pool import WorkerPool
from trainer.workers.worker import EvalTask, WorkerSpec


def physics_only(cycles: int) -> float:
    """Wall seconds NaoWorld needs for ``cycles`` cycles of a stepping robot (no protocol)."""
    from server_stub.physics.world import NaoWorld

    world = NaoWorld()
    rid = world.add_robot(0, (0.0, 0.0, 0.4), yaw_deg=-90.0)
    for _ in range(25):
        world.step_cycle()
    t0 = time.perf_counter()
    for c in range(cycles):
        s = math.sin(2 * math.pi * c * 0.02 / 0.8)
        world.set_joint_velocities(rid, {"llj3": 2.0 * s, "rlj3": -2.0 * s, "llj4": -1.5 * s, "rlj4": 1.5 * s})
        world.step_cycle()
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--trials", type=int, default=40)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--duration", type=float, default=77.0)
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()

    template = load_gait("gaits/starter.yaml")
    spec = WorkerSpec(trial=PAPER_TRIAL.with_duration(args.duration), gait_template=gait_to_dict(template),
                      stub=StubSettings(vision=True))
    genes = initial_population(GAConfig(population_size=args.trials), np.random.default_rng(args.seed))
    tasks = [EvalTask(i, 0, i, 0, tuple(float(g) for g in row)) for i, row in enumerate(genes)]
    warm = [EvalTask(10_000 + i, 0, 0, 0, tuple(template.genes)) for i in range(args.workers)]
    with WorkerPool([spec] * args.workers) as pool:
        list(pool.evaluate(warm))  # start the stubs and connect before timing
        t0 = time.perf_counter()
        results = [answer.result for _, answer in pool.evaluate(tasks) if answer.result is not None]
        wall = time.perf_counter() - t0
    sim = [r.sim_time_s for r in results]
    per_trial_wall = [r.wall_time_s for r in results]
    fell = sum(1 for r in results if r.fell)
    total_sim = sum(sim)
    rate = total_sim / wall
    print(f"trainer, {args.workers} workers, {len(results)} random Table-I gaits, trials up to {args.duration:g} s:")
    print(f"  {len(results) / wall:.2f} trials/s, {rate:.1f} simulated s per wall s ({wall:.1f} s wall)")
    print(f"  fell: {fell}/{len(results)}, mean trial {statistics.mean(sim):.1f} s sim, "
          f"median wall per trial {statistics.median(per_trial_wall):.3f} s")

    cycles = int(min(total_sim, 60.0 * args.workers) / 0.02 / args.workers)
    with mp.get_context("spawn").Pool(args.workers) as p:
        t0 = time.perf_counter()
        p.map(physics_only, [cycles] * args.workers)
        phys_wall = time.perf_counter() - t0
    phys_rate = cycles * 0.02 * args.workers / phys_wall
    print(f"physics only, {args.workers} processes side by side: {phys_rate:.1f} simulated s per wall s")
    print(f"  the trainer reaches {100 * rate / phys_rate:.0f} % of the physics-only limit")

    paper_trials = 2800
    est_like_gen0 = paper_trials * statistics.mean(sim) / rate
    est_all_full = paper_trials * args.duration / rate
    print(f"paper run (2,800 trials): ~{est_like_gen0 / 60:.1f} min if trials last like these random ones, "
          f"~{est_all_full / 60:.1f} min if every trial walked the full {args.duration:g} s")


if __name__ == "__main__":
    main()
