"""The committed paper run's trials walked again by one training worker: the same fitness, bit for
bit, and the CPU time they take, extrapolated to the whole run.

Walks every ``--every``-th of the trials the committed run walked (``docs/paper-ga-calibrated/
evaluations.jsonl.gz``; the GA's repeats of known gaits are not walked again, as in training) with
a worker's in-process session (``trainer.workers.worker.make_session``, the run's template and its
start jitter), checks each fitness against the log, and prints the CPU seconds per walked
simulated second. The estimate of the whole run on ``--workers`` uncontended cores: all of its
walked trials (their logged ``sim_time_s``, plus each trial's settle) and the final
re-evaluation (10 candidates x 10 starts of 77 s) at that rate, split over the workers. CPU time
of this process, not wall time: on a shared machine it is the figure that moves least.

    python bench/bench_paper_run.py [--every 10] [--workers 2]
"""

from __future__ import annotations

import argparse
import gzip
import json
import os
import time
from pathlib import Path

from agent.gait.gait_file import gait_to_dict, load_gait
from server_stub.config import StubSettings
from trainer.runs.config import TrainConfig, jitter_for
from trainer.trials.trial_spec import PAPER_TRIAL
from trainer.workers.worker import WorkerSpec, make_session

RUN = Path(__file__).resolve().parent.parent / "docs" / "paper-ga-calibrated"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--every", type=int, default=10, help="walk every N-th walked trial of the run")
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    with gzip.open(RUN / "evaluations.jsonl.gz", "rt", encoding="utf-8") as fh:
        rows = [json.loads(line) for line in fh]
    walked = [r for r in rows if r.get("worker") != "repeat" and r["generation"] >= 0]
    summary = json.loads((RUN / "summary.json").read_text(encoding="utf-8"))
    cfg = TrainConfig()
    spec = WorkerSpec(trial=PAPER_TRIAL, gait_template=gait_to_dict(load_gait(RUN / "template.yaml")),
                      stub=StubSettings(), engine="inprocess")
    session = make_session(spec)
    sample = walked[:: args.every]
    session.evaluate(sample[0]["genes"])  # build the world before timing
    same = 0
    sim = 0.0
    c0, t0 = time.process_time(), time.perf_counter()
    for r in sample:
        j = jitter_for(cfg.seed, r["generation"], r["individual"], r["repeat"], cfg.jitter_xy_mm,
                       cfg.jitter_heading_deg)
        res = session.evaluate(r["genes"], j)
        same += res.fitness == r["fitness"]
        sim += res.sim_time_s + PAPER_TRIAL.settle_s
    cpu, wall = time.process_time() - c0, time.perf_counter() - t0
    rate = sim / cpu
    run_sim = sum(r["sim_time_s"] + PAPER_TRIAL.settle_s for r in walked) + 100 * (77.0 + PAPER_TRIAL.settle_s)
    print(f"load average {os.getloadavg()[0]:.2f}; {len(sample)} of the run's {len(walked)} walked trials "
          f"(every {args.every}th): {same} of {len(sample)} give the logged fitness bit for bit")
    print(f"  {sim:.0f} sim s (walks and settles) in {cpu:.1f} CPU s ({wall:.1f} s wall): {rate:.1f} sim s per CPU s")
    print(f"  the whole run ({run_sim:.0f} sim s with the final re-evaluation) on {args.workers} uncontended cores: "
          f"~{run_sim / rate / args.workers / 60:.1f} min of trials (the committed run: "
          f"{summary['train_wall_s']:.0f} s of training, then its final re-evaluation)")


if __name__ == "__main__":
    main()
