"""The whole optimisation on stub servers: a small GA run end to end, resume after a kill,
and a worker lost mid-run. Trials are short (1 s) so this stays a CI test."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from agent.gait.gait_file import gait_to_dict, load_gait
from server_stub.config import StubSettings
from trainer.runs.config import TrainConfig
from trainer.runs.training import run_training
from trainer.trials.fitness import TrialResult
from trainer.trials.trial_spec import PAPER_TRIAL
from trainer.workers.answer import TaskAnswer
from trainer.workers.pool import WorkerPool
from trainer.workers.worker import EvalTask, WorkerSpec

SMALL = dict(population=6, generations=3, trial_duration_s=1.0, workers=2, final_repeats=2, seed=7)


def _fitness_table(folder: Path) -> dict[tuple[int, int, int], float]:
    rows = [json.loads(line) for line in (folder / "evaluations.jsonl").read_text().splitlines() if line.strip()]
    return {(r["generation"], r["individual"], r["repeat"]): r["fitness"] for r in rows}


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("run") / "full"
    run_training(TrainConfig(**SMALL), out, stream=open(os.devnull, "w"))
    return out


def test_a_small_run_writes_every_result_a_person_wants(uninterrupted: Path) -> None:
    for name in ("config.yaml", "evaluations.jsonl", "checkpoint.json", "best.yaml", "report.txt",
                 "summary.json", "fitness.png", "final_candidates.json"):
        assert (uninterrupted / name).is_file(), name
    table = _fitness_table(uninterrupted)
    assert len(table) == 3 * 6
    checkpoint = json.loads((uninterrupted / "checkpoint.json").read_text())
    assert checkpoint["ga"]["generation"] == 3
    best = load_gait(uninterrupted / "best.yaml")
    candidates = json.loads((uninterrupted / "final_candidates.json").read_text())
    assert candidates[0]["genes"] == checkpoint["best"]["genes"]  # the optimiser's best is always walked
    kept = [c for c in candidates if c["kept"]]
    assert len(kept) == 1 and list(best.genes) == kept[0]["genes"]
    means = [sum(c["fitness"]) / len(c["fitness"]) for c in candidates]
    assert sum(kept[0]["fitness"]) / len(kept[0]["fitness"]) == max(means)
    assert all(len(c["fitness"]) == SMALL["final_repeats"] for c in candidates)
    summary = json.loads((uninterrupted / "summary.json").read_text())
    assert summary["best_genes"] == kept[0]["genes"] and summary["optimizer_best_genes"] == checkpoint["best"]["genes"]
    # without --template the genes fill the starter gait: the paper's open-loop gait, no heading hold
    assert best.extras.heading_gain_per_deg == 0.0 and best.extras.heading_integral_gain_per_deg_s == 0.0


def _record(generation: int, individual: int, genes: tuple[float, ...], fitness: float):  # type: ignore[no-untyped-def]
    from trainer.runs.checkpoint import EvaluationRecord

    return EvaluationRecord(generation=generation, individual=individual, repeat=0, genes=genes,
                            result=TrialResult(fitness=fitness, distance_m=0.0, deviation_m=0.0, fell=False,
                                               fall_time_s=None, sim_time_s=1.0))


def test_the_final_candidates_are_the_optimisers_best_then_the_last_generation_by_mean_fitness() -> None:
    from trainer.runs.final_pick import final_candidates

    a, b, c, d = (1.0,) * 6, (2.0,) * 6, (3.0,) * 6, (4.0,) * 6
    records = [_record(0, 0, d, 99.0),  # an earlier generation: not a candidate (unless the best)
               _record(1, 0, a, 5.0), _record(1, 1, b, 9.0), _record(1, 2, c, 7.0), _record(1, 3, b, 9.0)]
    assert final_candidates(d, records, 10) == [d, b, c, a]
    assert final_candidates(b, records, 2) == [b, c]
    assert final_candidates(b, records, 1) == [b]


def _walked(fitness: float, fell: bool = False) -> TaskAnswer:
    return TaskAnswer(TrialResult(fitness=fitness, distance_m=fitness, deviation_m=0.0, fell=fell,
                                  fall_time_s=1.0 if fell else None, sim_time_s=77.0), attempts=1)


LOST = TaskAnswer.failed("worker lost", attempts=3)


def test_the_final_pick_is_the_best_mean_not_the_luckiest_trial() -> None:
    from trainer.runs.final_pick import pick_final

    lucky = [_walked(40.0), _walked(2.0), _walked(3.0)]
    steady = [_walked(30.0), _walked(31.0), _walked(29.0)]
    broken = [LOST] * 3
    assert pick_final([lucky, steady, broken]) == 1
    assert pick_final([steady, [_walked(30.0), _walked(31.0), _walked(29.0)]]) == 0  # ties: the first


def test_the_final_pick_prefers_a_gait_that_never_fell_to_a_better_mean_that_sometimes_did() -> None:
    from trainer.runs.final_pick import pick_final

    fast_but_falls = [_walked(52.0), _walked(50.0), _walked(20.0, fell=True)]
    slower_never = [_walked(40.0)] * 3
    falls_twice = [_walked(45.0, fell=True)] * 2 + [_walked(45.0)]
    assert pick_final([fast_but_falls, slower_never, falls_twice]) == 1
    assert pick_final([falls_twice, fast_but_falls]) == 1  # fewer falls first, however the means compare
    assert pick_final([[LOST] * 3, falls_twice]) == 1  # no walk at all is never better


def test_the_best_gait_never_gets_worse_from_generation_to_generation(uninterrupted: Path) -> None:
    history = json.loads((uninterrupted / "checkpoint.json").read_text())["ga"]["history"]
    best = [h["best_fitness"] for h in history]
    assert best == sorted(best)  # elitism on deterministic trials


def test_a_killed_run_resumed_gives_the_results_of_an_uninterrupted_one(uninterrupted: Path, tmp_path: Path) -> None:
    out = tmp_path / "killed"
    args = [sys.executable, "-m", "agent.cli", "train", "--out", str(out), "--population", "6", "--generations",
            "3", "--trial-duration", "1", "--workers", "2", "--final-repeats", "2", "--seed", "7", "--restarts", "1"]
    proc = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and proc.poll() is None:
            ck = out / "checkpoint.json"
            if ck.exists() and json.loads(ck.read_text())["ga"]["generation"] >= 1:
                break
            time.sleep(0.05)
        assert proc.poll() is None, "the run ended before it could be killed"
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(10)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    run_training(TrainConfig(**SMALL), out, resume=True, stream=open(os.devnull, "w"))
    assert _fitness_table(out) == _fitness_table(uninterrupted)
    assert load_gait(out / "best.yaml").genes == load_gait(uninterrupted / "best.yaml").genes


def test_a_worker_killed_mid_run_loses_no_evaluation() -> None:
    starter = load_gait("gaits/starter.yaml")
    spec = WorkerSpec(trial=PAPER_TRIAL.with_duration(1.0), gait_template=gait_to_dict(starter),
                      stub=StubSettings(vision=True))
    tasks = [EvalTask(i, 0, i, 0, tuple(starter.genes), (0.0, 0.0, 0.1 * i)) for i in range(8)]
    results: dict[int, dict] = {}
    with WorkerPool([spec, spec]) as pool:
        for n, (task, payload) in enumerate(pool.evaluate(tasks)):
            results.setdefault(task.task_id, payload)
            if n == 1:
                pool.kill_worker(0)
        assert pool.stats.worker_restarts >= 1
    assert sorted(results) == list(range(8))
    assert all(r.error is None for r in results.values())


def test_genes_walked_before_from_the_same_start_are_not_walked_again(uninterrupted: Path) -> None:
    rows = [json.loads(line) for line in (uninterrupted / "evaluations.jsonl").read_text().splitlines() if line]
    first: dict[tuple[float, ...], dict] = {}
    repeats = 0
    for r in rows:
        key = tuple(r["genes"])
        if key in first:
            assert r["worker"] == "repeat" and r["wall_time_s"] == 0.0
            assert r["fitness"] == first[key]["fitness"]  # the stub's trials are deterministic
            repeats += 1
        else:
            assert r["worker"] != "repeat"
            first[key] = r
    assert repeats >= 2  # the 2 elites of every later generation at least


#: The paper GA's evaluations of a small run (population 4, 2 generations, 1 s trials, seed 3, 2 workers) before the
#: optimiser interface: sha256 of its sorted evaluations.jsonl rows without wall_time_s and worker, and
#: their fitness. Physics numbers: recorded with MuJoCo 4.1.0 on x86_64 (skipped on another MuJoCo or machine).
# Re-recorded when the agent's joint rates became angle steps over whole server cycles (the real server's
# 32-bit clock, agent.protocol.timing.cycles_between), the stop rule got its 3-degree allowance and impratio 0.15;
# again when the contacts got their damping ratio 1.1 and impratio 0.12 (the contact timing of a walk) and
# the training template its heading hold (agent/gait/train-template.yaml); again when training went back to the
# open-loop starter template on ODE's friction rows (contact_law=fds, named here since the default became
# contact_law=ode).
PAPER_GA_BEFORE_SHA256 = "f833c7d14bcd5700dc036af50405430c081fc314cf0936af47d681cbb9218d26"
PAPER_GA_BEFORE_FITNESS = [0.32558731739734437, 0.28966629291306983, 0.16252849365572977, -0.005409366876078299,
                           0.32558731739734437, 0.28966629291306983, 0.31911729034948755, 0.28966629291306983]


def test_the_paper_ga_gives_the_evaluations_it_gave_before_the_optimiser_interface(tmp_path: Path) -> None:
    import hashlib
    import platform

    import mujoco

    if (mujoco.__version__, platform.machine()) != ("4.1.0", "x86_64"):
        pytest.skip(f"recorded with MuJoCo 4.1.0 on x86_64, this is {mujoco.__version__} on {platform.machine()}")
    run_training(TrainConfig(population=4, generations=2, trial_duration_s=1.0, workers=2, final_repeats=1, seed=3,
                             stub_physics=["contact_law=fds"]),  # the physics it was recorded with
                 tmp_path / "r", stream=open(os.devnull, "w"))
    rows = [json.loads(line) for line in (tmp_path / "r" / "evaluations.jsonl").read_text().splitlines() if line]
    for row in rows:
        del row["wall_time_s"], row["worker"]
    rows.sort(key=lambda r: (r["generation"], r["individual"], r["repeat"]))
    assert [r["fitness"] for r in rows] == PAPER_GA_BEFORE_FITNESS
    assert hashlib.sha256(json.dumps(rows, sort_keys=True).encode()).hexdigest() == PAPER_GA_BEFORE_SHA256
