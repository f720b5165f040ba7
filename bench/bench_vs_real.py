"""Training throughput: the trainer's own stubs against real rcssserver3d 0.7.3 servers, side by side.

    python bench/bench_vs_real.py [--workers 2] [--rounds 2]

One fixed gait set (gaits that walk and gaits that fall: the starter, the committed paper-run
gait, the omega sweep of the starter's posture and 8 random Table I gaits), walked in trials of
20 s and of 77 s by the trainer's worker pool, in alternating rounds in this one run, on
``--workers`` workers each:

* ``inprocess``: the trainer's own stubs with the in-process engine (``tfswalk train``'s default);
* ``socket``: the trainer's own stubs as stub server processes over TCP (``--engine socket``);
* ``real``: local real rcssserver3d servers (``trainer.engines.rcssserver3d``: ``$RCSSSERVER3D`` or PATH).

Prints simulated seconds walked per wall second for each and the ratios against the real
servers. Without an rcssserver3d the real half is skipped.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from agent.gait.gait_file import gait_to_dict, load_gait  # noqa: E402
from server_stub.config import StubSettings  # noqa: E402
from trainer.instruments.gait_set import load_gait_set, random_table1  # noqa: E402
from trainer.trials.trial_spec import PAPER_TRIAL  # noqa: E402
from trainer.workers.pool import WorkerPool  # noqa: E402
from trainer.workers.worker import EvalTask, ServerAddress, WorkerSpec  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent


def gait_set() -> list[tuple[float, ...]]:
    genes = [tuple(load_gait(ROOT / "gaits" / n).genes) for n in ("starter.yaml", "paper-ga.yaml")]
    genes += [g.genes for g in load_gait_set(ROOT / "gaits" / "sets" / "omega-starter.yaml").gaits]
    genes += [g.genes for g in random_table1(8, 11).gaits]
    return genes


def walk(specs: list[WorkerSpec], genes: list[tuple[float, ...]], durations: tuple[float, ...]
         ) -> tuple[float, float, int]:
    """(simulated s walked, wall s, falls) of every gait at every duration on a pool of ``specs``."""
    tasks = []
    for d in durations:
        for i, g in enumerate(genes):
            tasks.append(EvalTask(task_id=len(tasks), generation=int(d), individual=i, repeat=0, genes=g,
                                  extra={"duration": d}))
    sim = 0.0
    falls = 0
    t0 = time.perf_counter()
    by_duration: dict[float, list[EvalTask]] = {}
    for t in tasks:
        by_duration.setdefault(t.extra["duration"], []).append(t)
    for d, batch in by_duration.items():
        dspecs = [WorkerSpec(**{**{f: getattr(s, f) for f in s.__dataclass_fields__},
                                "trial": PAPER_TRIAL.with_duration(d)}) for s in specs]
        with WorkerPool(dspecs) as pool:
            for _task, answer in pool.evaluate(batch):
                if answer.result is not None:
                    sim += answer.result.sim_time_s
                falls += answer.fell
    return sim, time.perf_counter() - t0, falls


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--durations", type=float, nargs="+", default=[20.0, 77.0])
    a = ap.parse_args()
    template = gait_to_dict(load_gait(ROOT / "gaits" / "starter.yaml"))
    genes = gait_set()
    durations = tuple(a.durations)
    engines = {e: [WorkerSpec(trial=PAPER_TRIAL, gait_template=template, stub=StubSettings(), engine=e)
                   for _ in range(a.workers)] for e in ("inprocess", "socket")}
    try:
        from trainer.engines.rcssserver3d import RealServerGroup, find_rcssserver3d

        install = find_rcssserver3d()
    except Exception as exc:  # noqa: BLE001 - any reason: no real half
        install = None
        print(f"(no rcssserver3d: {exc}; stub half only)")
    print(f"{len(genes)} gaits x {len(durations)} durations {durations} s, {a.workers} workers, {a.rounds} rounds")
    rates: dict[str, list[float]] = {"inprocess": [], "socket": [], "real": []}
    for r in range(a.rounds):
        for engine, specs in engines.items():
            sim, wall, falls = walk(specs, genes, durations)
            rates[engine].append(sim / wall)
            print(f"round {r + 1} {engine}: {sim:.0f} simulated s in {wall:.1f} s = {sim / wall:.1f} sim s per "
                  f"wall s ({falls} falls)", flush=True)
        if install is not None:
            with RealServerGroup(a.workers, install) as group:
                real_specs = [WorkerSpec(trial=PAPER_TRIAL, gait_template=template, server=ServerAddress.parse(x))
                              for x in group.addresses]
                sim, wall, falls = walk(real_specs, genes, durations)
            rates["real"].append(sim / wall)
            print(f"round {r + 1} real: {sim:.0f} simulated s in {wall:.1f} s = {sim / wall:.1f} sim s per wall s "
                  f"({falls} falls)", flush=True)
    print()
    for name, values in rates.items():
        if values:
            print(f"{name}: median {statistics.median(values):.1f} sim s per wall s")
    if rates["real"]:
        real = statistics.median(rates["real"])
        for engine in engines:
            per_round = ", ".join(f"{s / q:.2f}" for s, q in zip(rates[engine], rates["real"], strict=True))
            print(f"ratio {engine} / real: {statistics.median(rates[engine]) / real:.2f}x (per round: {per_round})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
