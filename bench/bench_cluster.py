"""Trials per second of the local worker pool vs a Dask LocalCluster, same workload, same worker count.

For each back end: start the pool (``--workers`` workers, each with its own stub), evaluate
one warm-up round (one trial per worker: starts the stubs and saves the trial start), then
time ``--trials`` trials of ``--trial-duration`` s of random GA individuals. Prints the start
time, the cold rate (start + warm-up + timed trials) and the warm rate (timed trials only).
The back ends alternate for ``--rounds`` rounds (the machine's other load then hits both
alike); the last line per back end is the median. Run:
``/tmp/venv/bin/python bench/bench_cluster.py [--workers 2] [--trials 16] [--trial-duration 2] [--rounds 3]``.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from trainer.optimisers.ga import GAConfig, GeneticAlgorithm
from trainer.runs.config import TrainConfig, load_template, worker_specs
from trainer.workers.cluster import make_pool
from trainer.workers.worker import EvalTask


def tasks_for(n: int, seed: int, first_id: int = 0) -> list[EvalTask]:
    pop = GeneticAlgorithm(GAConfig(population_size=n), np.random.default_rng(seed)).ask()
    return [EvalTask(first_id + i, 0, i, 0, tuple(float(g) for g in genes)) for i, genes in enumerate(pop)]


def bench(backend: str, workers: int, trials: int, trial_s: float) -> dict[str, float]:
    cfg = TrainConfig(workers=workers, trial_duration_s=trial_s)
    specs = worker_specs(cfg, load_template(cfg))
    t0 = time.perf_counter()
    with make_pool(backend, specs) as pool:
        t_started = time.perf_counter()
        warm = list(pool.evaluate(tasks_for(workers, seed=99)))
        t_warm = time.perf_counter()
        done = list(pool.evaluate(tasks_for(trials, seed=7, first_id=workers)))
        t_end = time.perf_counter()
    errors = sum(1 for _, r in warm + done if r.error is not None)
    return {"start_s": t_started - t0, "cold_trials_per_s": (trials + workers) / (t_end - t0),
            "warm_trials_per_s": trials / (t_end - t_warm), "errors": errors}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--trials", type=int, default=16)
    ap.add_argument("--trial-duration", type=float, default=2.0, help="simulated seconds per trial")
    ap.add_argument("--rounds", type=int, default=3, help="alternating rounds per back end")
    args = ap.parse_args()
    print(f"{args.trials} trials of {args.trial_duration:g} s on {args.workers} workers, {args.rounds} rounds")
    header = f"{'back end':<16}{'start s':>10}{'cold trials/s':>16}{'warm trials/s':>16}{'errors':>8}"
    print(header)
    rows: dict[str, list[dict[str, float]]] = {"local": [], "dask": []}
    for k in range(args.rounds):
        for backend in rows:
            r = bench(backend, args.workers, args.trials, args.trial_duration)
            rows[backend].append(r)
            print(_line(f"{backend} #{k + 1}", r))
    for backend, rs in rows.items():
        med = {key: statistics.median(r[key] for r in rs) for key in rs[0]}
        print(_line(f"{backend} median", med))


def _line(label: str, r: dict[str, float]) -> str:
    return (f"{label:<16}{r['start_s']:>10.2f}{r['cold_trials_per_s']:>16.2f}{r['warm_trials_per_s']:>16.2f}"
            f"{r['errors']:>8.0f}")

if __name__ == "__main__":  # the pools' worker processes are spawned: they re-import this file
    main()
