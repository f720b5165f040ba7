"""The optimiser interface: the paper's GA behind it unchanged, CMA-ES from the ``cma``
package (normalised genes, bounds, seeds, exact state round trip), the factory by name, and
``tfswalk train --optimizer cmaes`` with resume on the trainer's own stubs."""

from __future__ import annotations

import dataclasses
import json
import math
import os
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from click.testing import CliRunner

from agent.cli import main
from trainer.optimisers.ga import TABLE_I_LOWER, TABLE_I_UPPER, GeneticAlgorithm
from trainer.optimisers.registry import (
    OPTIMIZER_NAMES,
    CMAESConfig,
    CMAESOptimizer,
    Optimizer,
    OptimizerStateError,
    make_optimizer,
    optimizer_class,
    optimizer_from_state,
)
from trainer.runs.checkpoint import CHECKPOINT_FILE, ResultsDir, ResultsDirError
from trainer.runs.config import TrainConfig
from trainer.runs.training import run_training
from trainer.trials.fitness import TrialResult
from trainer.workers.answer import TaskAnswer
from trainer.workers.worker import EvalTask

LOWER = np.asarray(TABLE_I_LOWER)
UPPER = np.asarray(TABLE_I_UPPER)


def _toy_fitness(pop: np.ndarray) -> np.ndarray:
    """Higher is better, maximal at 30 % of each gene's range (a smooth bowl in normalised space)."""
    z = (np.asarray(pop) - LOWER) / (UPPER - LOWER)
    return 1.0 - np.sum((z - 0.3) ** 2, axis=1)


def _json_round_trip(state: dict[str, Any]) -> dict[str, Any]:
    return json.loads(json.dumps(state))


def _cmaes(population: int = 8, generations: int = 20, seed: int = 1) -> CMAESOptimizer:
    return CMAESOptimizer(CMAESConfig(population_size=population, generations=generations, seed=seed))


# ------------------------------------------------------------------------------------ factory


def test_the_factory_builds_each_optimizer_by_name_and_refuses_an_unknown_one() -> None:
    assert OPTIMIZER_NAMES == ("ga", "cmaes")
    assert isinstance(make_optimizer(TrainConfig(population=6, generations=2)), GeneticAlgorithm)
    cmaes = make_optimizer(TrainConfig(population=6, generations=2, optimizer="cmaes"))
    assert isinstance(cmaes, CMAESOptimizer) and cmaes.ask().shape == (6, 6)
    assert optimizer_class("cmaes") is CMAESOptimizer
    with pytest.raises(OptimizerStateError, match="unknown optimizer 'pso'"):
        optimizer_class("pso")
    with pytest.raises(ValueError, match="setting 'optimizer' must be one of ga, cmaes"):
        TrainConfig.from_dict({"optimizer": "pso"})


def test_both_optimizers_have_the_members_of_the_interface() -> None:
    for opt in (make_optimizer(TrainConfig(population=4, generations=1)), _cmaes(4, 1)):
        checked: Optimizer = opt  # the type checker's view
        assert checked.name in OPTIMIZER_NAMES and checked.generation == 0 and not checked.done
        assert checked.best_genes is None and checked.best_fitness == -math.inf and checked.history == []
        json.dumps(checked.state())
        checked.tell(_toy_fitness(checked.ask()))
        assert checked.done and checked.best_genes is not None and len(checked.history) == 1


# ------------------------------------------------------------------------------------ the GA


@pytest.mark.parametrize("seed", [1, 3, 2024])
def test_the_ga_behind_the_interface_gives_the_populations_of_the_plain_driver(seed: int) -> None:
    cfg = TrainConfig(seed=seed)  # the paper: 28 generations of 100
    plain = GeneticAlgorithm(cfg.ga_config(), np.random.default_rng(cfg.seed))  # what run_training built before
    opt = make_optimizer(cfg)
    while not plain.done:
        pop = plain.ask()
        np.testing.assert_array_equal(opt.ask(), pop)
        fitness = _toy_fitness(pop)
        fitness[::17] = np.nan  # failed trials too
        assert opt.tell(fitness) == plain.tell(fitness)
    assert opt.done and opt.state() == plain.state()
    np.testing.assert_array_equal(opt.best_genes, plain.best_genes)


def test_the_ga_state_round_trips_through_json() -> None:
    cfg = TrainConfig(population=10, generations=6, seed=5)
    a, b = make_optimizer(cfg), make_optimizer(cfg)
    for _ in range(3):
        for opt in (a, b):
            opt.tell(_toy_fitness(opt.ask()))
    restored = optimizer_from_state("ga", _json_round_trip(a.state()))
    assert isinstance(restored, GeneticAlgorithm)
    while not b.done:
        np.testing.assert_array_equal(restored.ask(), b.ask())
        f = _toy_fitness(b.ask())
        assert restored.tell(f) == b.tell(f)


# ------------------------------------------------------------------------------------ CMA-ES


def test_cmaes_improves_a_toy_function_and_keeps_every_gene_within_table_i() -> None:
    opt = _cmaes(population=8, generations=40, seed=2)
    first = None
    while not opt.done:
        pop = opt.ask()
        assert pop.shape == (8, 6) and pop.dtype == np.float64
        assert np.all(pop >= LOWER) and np.all(pop <= UPPER)
        stats = opt.tell(_toy_fitness(pop))
        first = stats.best_fitness if first is None else first
    assert first is not None and first < 0.9
    assert opt.best_fitness > 0.999 > first  # the optimum is 1.0
    np.testing.assert_allclose((opt.best_genes - LOWER) / (UPPER - LOWER), 0.3, atol=0.03)
    assert [h.generation for h in opt.history] == list(range(40))


def test_cmaes_starts_at_the_centre_of_the_box_with_sigma_0_3() -> None:
    opt = _cmaes(population=400, generations=1)
    z = (opt.ask() - LOWER) / (UPPER - LOWER)
    np.testing.assert_allclose(z.mean(axis=0), 0.5, atol=0.05)
    assert 0.2 < float(z.std(axis=0).mean()) < 0.3  # sigma0 0.3, narrowed a little by the bounds


def _global_numpy_state() -> tuple[np.ndarray, int]:
    state = np.random.get_state(legacy=False)
    assert isinstance(state, dict)
    return np.array(state["state"]["key"]), int(state["state"]["pos"])


def test_cmaes_is_reproducible_from_its_seed_and_leaves_numpys_global_generator_alone() -> None:
    runs: dict[int, list[np.ndarray]] = {}
    for i, seed in enumerate((1, 1, 2)):
        np.random.seed(100 + i)  # a different global state each run
        key, pos = _global_numpy_state()
        opt = _cmaes(population=6, generations=5, seed=seed)
        pops = []
        while not opt.done:
            pops.append(opt.ask())
            opt.tell(_toy_fitness(pops[-1]))
        after_key, after_pos = _global_numpy_state()
        assert np.array_equal(after_key, key) and after_pos == pos  # cma drew nothing from np.random
        runs.setdefault(seed, []).append(np.stack(pops))
    np.testing.assert_array_equal(runs[1][0], runs[1][1])
    assert not np.array_equal(runs[1][0], runs[2][0])


def test_cmaes_asks_the_same_population_until_told() -> None:
    opt = _cmaes(population=6, generations=3)
    np.testing.assert_array_equal(opt.ask(), opt.ask())
    first = opt.ask()
    opt.tell(_toy_fitness(first))
    assert not np.array_equal(opt.ask(), first)


def test_cmaes_state_round_trip_continues_identically() -> None:
    a = _cmaes(population=7, generations=12, seed=9)
    b = _cmaes(population=7, generations=12, seed=9)
    for _ in range(4):
        for opt in (a, b):
            opt.tell(_toy_fitness(opt.ask()))
    state = _json_round_trip(a.state())
    assert state["generation"] == 4 and len(state["population"]) == 7
    restored = optimizer_from_state("cmaes", state)
    assert isinstance(restored, CMAESOptimizer)
    np.testing.assert_array_equal(restored.ask(), b.ask())  # the same next population
    assert restored.history == b.history and restored.best_fitness == b.best_fitness
    while not b.done:
        f = _toy_fitness(b.ask())
        np.testing.assert_array_equal(restored.ask(), b.ask())
        assert restored.tell(f) == b.tell(f)
    np.testing.assert_array_equal(restored.best_genes, b.best_genes)
    assert restored.done and optimizer_from_state("cmaes", _json_round_trip(restored.state())).done


def test_cmaes_takes_failed_evaluations_and_refuses_a_tell_that_does_not_fit() -> None:
    opt = _cmaes(population=6, generations=2)
    with pytest.raises(OptimizerStateError, match="expected 6 fitness values"):
        opt.tell([1.0, 2.0])
    f = _toy_fitness(opt.ask())
    f[[1, 4]] = np.nan
    stats = opt.tell(f)
    assert stats.best_fitness == np.nanmax(f) and math.isfinite(stats.mean_fitness)
    opt.tell(np.full(6, np.nan))  # all failed: still a generation
    assert opt.done and math.isnan(opt.history[-1].best_fitness)
    with pytest.raises(OptimizerStateError, match="finished"):
        opt.ask()
    with pytest.raises(OptimizerStateError, match="after the last generation"):
        opt.tell(f)


def test_a_damaged_cmaes_state_is_a_clear_error() -> None:
    state = _json_round_trip(_cmaes(population=4, generations=2).state())
    state["cma_pickle_b64"] = "bm90IGEgcGlja2xl"  # base64 of 'not a pickle'
    with pytest.raises(OptimizerStateError, match="bad CMA-ES state"):
        optimizer_from_state("cmaes", state)


# ------------------------------------------------------------------------------------ checkpoints


def test_the_checkpoint_names_the_optimizer_and_holds_its_state_under_that_name(tmp_path: Path) -> None:
    for name in OPTIMIZER_NAMES:
        opt = make_optimizer(TrainConfig(population=4, generations=3, optimizer=name))
        with ResultsDir.create(tmp_path / name, {"train": {}}) as results:
            opt.tell(_toy_fitness(opt.ask()))
            results.write_checkpoint(opt)
        data = json.loads((tmp_path / name / CHECKPOINT_FILE).read_text())
        assert data["optimizer"] == name and data[name]["generation"] == 1
        assert opt.best_genes is not None and data["best"]["genes"] == opt.best_genes.tolist()
        with ResultsDir.open_for_resume(tmp_path / name) as resumed:
            assert type(resumed.optimizer) is type(opt)
            np.testing.assert_array_equal(resumed.optimizer.ask(), opt.ask())


def test_a_checkpoint_from_before_the_optimizer_interface_still_resumes(tmp_path: Path) -> None:
    cfg = TrainConfig(population=6, generations=4, seed=11)
    plain = GeneticAlgorithm(cfg.ga_config(), np.random.default_rng(cfg.seed))
    plain.tell(_toy_fitness(plain.ask()))
    assert plain.best_genes is not None
    ResultsDir.create(tmp_path / "old", {"train": {}}).close()
    old = {"format": "tfswalk-results/1", "ga": plain.state(),  # the old layout: no 'optimizer' key
           "best": {"fitness": plain.best_fitness, "genes": plain.best_genes.tolist(),
                    "generation": plain.best_generation}, "extra": {"wall_time_s": 1.5}}
    (tmp_path / "old" / CHECKPOINT_FILE).write_text(json.dumps(old, indent=1))
    with ResultsDir.open_for_resume(tmp_path / "old") as resumed:
        assert isinstance(resumed.optimizer, GeneticAlgorithm) and resumed.optimizer.generation == 1
        np.testing.assert_array_equal(resumed.optimizer.ask(), plain.ask())


def test_a_checkpoint_naming_an_unknown_optimizer_is_damaged(tmp_path: Path) -> None:
    ResultsDir.create(tmp_path / "r", {"train": {}}).close()
    (tmp_path / "r" / CHECKPOINT_FILE).write_text(json.dumps({"format": "tfswalk-results/1", "optimizer": "pso",
                                                              "pso": {}}))
    with pytest.raises(ResultsDirError, match="damaged.*unknown optimizer 'pso'"):
        ResultsDir.open_for_resume(tmp_path / "r")


# ------------------------------------------------------------------------------------ run_training without stubs


class _FakePool:
    """Walks nothing: each trial's fitness is the toy function of its genes (the pool's interface)."""

    def __init__(self, *args: object, **kwargs: object) -> None:
        pass

    def __enter__(self) -> _FakePool:
        return self

    def __exit__(self, *exc: object) -> None:
        pass

    def evaluate(self, tasks: Sequence[EvalTask]) -> Iterator[tuple[EvalTask, TaskAnswer]]:
        for task in reversed(list(tasks)):  # out of order, like a real pool
            f = float(_toy_fitness(np.asarray([task.genes]))[0]) + 0.001 * task.jitter[2]
            yield task, TaskAnswer(TrialResult(fitness=f, distance_m=f, deviation_m=0.0, fell=False, fall_time_s=None,
                                               sim_time_s=1.0, mean_speed_m_s=f), attempts=1, worker_pid=1)


@pytest.mark.parametrize("repeats", [1, 2])
def test_run_training_asks_the_ga_what_the_old_driver_asked(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                             repeats: int) -> None:
    monkeypatch.setattr("trainer.workers.cluster.make_pool", _FakePool)
    cfg = TrainConfig(population=8, generations=4, seed=3, repeats=repeats, final_repeats=1)
    run_training(cfg, tmp_path / "run", stream=open(os.devnull, "w"))
    with ResultsDir.open_for_resume(tmp_path / "run") as results:
        logged = results.evaluations()
    plain = GeneticAlgorithm(cfg.ga_config(), np.random.default_rng(cfg.seed))
    while not plain.done:
        gen = plain.generation
        rows = sorted((r for r in logged if r.generation == gen), key=lambda r: (r.individual, r.repeat))
        assert [r.genes for r in rows] == [tuple(g) for g in plain.ask() for _ in range(repeats)]
        plain.tell([float(np.mean([r.fitness for r in rows if r.individual == i])) for i in range(cfg.population)])
    ck = json.loads((tmp_path / "run" / CHECKPOINT_FILE).read_text())
    assert ck["optimizer"] == "ga" and ck["ga"] == json.loads(json.dumps(plain.state()))


def test_run_training_with_cmaes_resumes_a_stopped_run_exactly(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr("trainer.workers.cluster.make_pool", _FakePool)
    cfg = TrainConfig(population=6, generations=4, seed=4, optimizer="cmaes", final_repeats=1)
    full = run_training(cfg, tmp_path / "full", stream=open(os.devnull, "w"))

    original = ResultsDir.log_evaluation
    logged = []

    def stop_in_generation_2(self: ResultsDir, record: Any) -> None:
        original(self, record)
        logged.append(record)
        if record.generation == 2 and len([r for r in logged if r.generation == 2]) == 3:
            raise KeyboardInterrupt  # "killed" halfway through generation 3 of 4

    monkeypatch.setattr(ResultsDir, "log_evaluation", stop_in_generation_2)
    with pytest.raises(KeyboardInterrupt):
        run_training(cfg, tmp_path / "part", stream=open(os.devnull, "w"))
    monkeypatch.setattr(ResultsDir, "log_evaluation", original)
    resumed = run_training(cfg, tmp_path / "part", resume=True, stream=open(os.devnull, "w"))

    def table(folder: Path) -> dict[tuple[int, int, int], tuple[tuple[float, ...], float]]:
        with ResultsDir.open_for_resume(folder) as results:
            return {(r.generation, r.individual, r.repeat): (r.genes, r.fitness) for r in results.evaluations()}

    assert table(tmp_path / "part") == table(tmp_path / "full")
    assert resumed["best_genes"] == full["best_genes"]
    a, b = (json.loads((tmp_path / d / CHECKPOINT_FILE).read_text()) for d in ("full", "part"))
    assert a["optimizer"] == b["optimizer"] == "cmaes"
    assert a["cmaes"]["history"] == b["cmaes"]["history"] and a["best"] == b["best"]


def test_a_run_stopped_before_the_optimizer_interface_resumes_to_the_uninterrupted_result(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr("trainer.workers.cluster.make_pool", _FakePool)
    cfg = TrainConfig(population=6, generations=3, seed=8, final_repeats=1)
    full = run_training(cfg, tmp_path / "full", stream=open(os.devnull, "w"))
    original = ResultsDir.write_checkpoint

    def stop_after_generation_1(self: ResultsDir, optimizer: Any, extra: Any = None) -> None:
        original(self, optimizer, extra)
        raise KeyboardInterrupt

    monkeypatch.setattr(ResultsDir, "write_checkpoint", stop_after_generation_1)
    with pytest.raises(KeyboardInterrupt):
        run_training(cfg, tmp_path / "old", stream=open(os.devnull, "w"))
    monkeypatch.setattr(ResultsDir, "write_checkpoint", original)
    # the folder as the trainer wrote it before optimisers had names: no 'optimizer' in either file
    ck_path = tmp_path / "old" / CHECKPOINT_FILE
    ck = json.loads(ck_path.read_text())
    del ck["optimizer"]
    ck_path.write_text(json.dumps(ck, indent=1))
    config_path = tmp_path / "old" / "config.yaml"
    config = yaml.safe_load(config_path.read_text())
    del config["config"]["train"]["optimizer"]
    config_path.write_text(yaml.safe_dump(config, sort_keys=False))
    resumed = run_training(cfg, tmp_path / "old", resume=True, stream=open(os.devnull, "w"))
    assert resumed["best_genes"] == full["best_genes"]
    with ResultsDir.open_for_resume(tmp_path / "old") as a, ResultsDir.open_for_resume(tmp_path / "full") as b:
        assert {(r.generation, r.individual): (r.genes, r.fitness) for r in a.evaluations()} == \
            {(r.generation, r.individual): (r.genes, r.fitness) for r in b.evaluations()}


def test_a_resume_refuses_another_optimizer(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr("trainer.workers.cluster.make_pool", _FakePool)
    run_training(TrainConfig(population=4, generations=1, optimizer="cmaes", final_repeats=1), tmp_path / "r",
                 stream=open(os.devnull, "w"))
    with pytest.raises(ResultsDirError, match="trains with --optimizer cmaes: it cannot resume with ga"):
        run_training(TrainConfig(optimizer="ga"), tmp_path / "r", resume=True, given={"optimizer"})


def test_run_training_drives_the_optimizer_it_is_given(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr("trainer.workers.cluster.make_pool", _FakePool)
    cfg = TrainConfig(population=6, generations=2, seed=3, optimizer="cmaes", final_repeats=1)
    given = CMAESOptimizer(CMAESConfig(population_size=6, generations=2, seed=99, sigma0=0.1))
    first = given.ask()
    run_training(cfg, tmp_path / "run", stream=open(os.devnull, "w"), optimizer=given)
    with ResultsDir.open_for_resume(tmp_path / "run") as results:
        logged = sorted((r for r in results.evaluations() if r.generation == 0), key=lambda r: r.individual)
        restored = results.optimizer
    assert [r.genes for r in logged] == [tuple(g) for g in first]
    assert not np.array_equal(first, make_optimizer(cfg).ask())  # not the one the config would build
    assert isinstance(restored, CMAESOptimizer) and restored.cfg.sigma0 == 0.1 and restored.done


def test_run_training_refuses_an_optimizer_that_does_not_fit_the_run(tmp_path: Path) -> None:
    cfg = TrainConfig(population=6, generations=2, optimizer="ga")
    with pytest.raises(ValueError, match="given is 'cmaes' but the run's setting 'optimizer' is 'ga'"):
        run_training(cfg, tmp_path / "a", optimizer=_cmaes(population=6, generations=2))
    with pytest.raises(ValueError, match="asks 8 rows of 6 genes, the run's population is 6"):
        run_training(dataclasses.replace(cfg, optimizer="cmaes"), tmp_path / "b",
                     optimizer=_cmaes(population=8, generations=2))
    told = _cmaes(population=6, generations=2)
    told.tell(_toy_fitness(told.ask()))
    with pytest.raises(ValueError, match="told 1 generations already"):
        run_training(dataclasses.replace(cfg, optimizer="cmaes"), tmp_path / "c", optimizer=told)
    assert not any((tmp_path / d).exists() for d in ("a", "b", "c"))  # refused before the folder is made


# ------------------------------------------------------------------------------------ the CLI, on stubs

CMAES_RUN = ["--optimizer", "cmaes", "--population", "6", "--generations", "2", "--trial-duration", "0.5",
             "--final-repeats", "1", "--workers", "2", "--seed", "5", "--restarts", "1"]


def _error_lines(output: str) -> list[str]:
    return [line for line in output.splitlines() if line.startswith("Error:")]


def _evaluations(folder: Path) -> list[tuple[int, int, int, tuple[float, ...], float, bool]]:
    rows = [json.loads(line) for line in (folder / "evaluations.jsonl").read_text().splitlines() if line.strip()]
    return sorted((r["generation"], r["individual"], r["repeat"], tuple(r["genes"]), r["fitness"], r["fell"])
                  for r in rows)


@pytest.mark.slow
def test_tfswalk_train_optimizer_cmaes_runs_and_resumes_to_the_result_of_an_uninterrupted_run(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    full = CliRunner().invoke(main, ["train", *CMAES_RUN, "--out", str(tmp_path / "full")])
    assert full.exit_code == 0, full.output
    assert "best gait:" in full.output
    ck = json.loads((tmp_path / "full" / CHECKPOINT_FILE).read_text())
    assert ck["optimizer"] == "cmaes" and ck["cmaes"]["generation"] == 2
    assert len(_evaluations(tmp_path / "full")) == 12
    assert "cmaes-best-paper-seed5" in (tmp_path / "full" / "best.yaml").read_text()

    original = ResultsDir.write_checkpoint

    def stop_after_generation_1(self: ResultsDir, optimizer: Any, extra: Any = None) -> None:
        original(self, optimizer, extra)
        raise KeyboardInterrupt  # as Ctrl-C right after the first generation's checkpoint

    monkeypatch.setattr(ResultsDir, "write_checkpoint", stop_after_generation_1)
    part = CliRunner().invoke(main, ["train", *CMAES_RUN, "--out", str(tmp_path / "part")])
    assert part.exit_code == 130 and "--resume" in part.output, part.output
    monkeypatch.setattr(ResultsDir, "write_checkpoint", original)
    assert json.loads((tmp_path / "part" / CHECKPOINT_FILE).read_text())["cmaes"]["generation"] == 1

    wrong = CliRunner().invoke(main, ["train", "--resume", str(tmp_path / "part"), "--optimizer", "ga"])
    assert wrong.exit_code == 1 and "Traceback" not in wrong.output
    (line,) = _error_lines(wrong.output)
    assert "--optimizer cmaes" in line and "cannot resume with ga" in line

    resumed = CliRunner().invoke(main, ["train", "--resume", str(tmp_path / "part"), "--workers", "2",
                                        "--final-repeats", "1"])
    assert resumed.exit_code == 0, resumed.output
    assert _evaluations(tmp_path / "part") == _evaluations(tmp_path / "full")
    assert (tmp_path / "part" / "best.yaml").read_text() == (tmp_path / "full" / "best.yaml").read_text()


def test_an_unknown_optimizer_is_a_one_line_usage_error(tmp_path: Path) -> None:
    res = CliRunner().invoke(main, ["train", "--optimizer", "pso", "--out", str(tmp_path / "r")])
    assert res.exit_code == 2 and "Traceback" not in res.output
    (line,) = _error_lines(res.output)
    assert "'--optimizer'" in line and "pso" in line and "cmaes" in line
    (tmp_path / "c.yaml").write_text("optimizer: pso\n")
    res = CliRunner().invoke(main, ["train", "--config", str(tmp_path / "c.yaml"), "--out", str(tmp_path / "r")])
    assert res.exit_code == 2
    (line,) = _error_lines(res.output)
    assert "setting 'optimizer' must be one of ga, cmaes, got 'pso'" in line
    assert not (tmp_path / "r").exists()


def test_the_optimizer_can_come_from_the_config_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr("trainer.workers.cluster.make_pool", _FakePool)
    (tmp_path / "c.yaml").write_text("optimizer: cmaes\npopulation: 4\ngenerations: 1\nfinal_repeats: 1\nrestarts: 1\n")
    res = CliRunner().invoke(main, ["train", "--config", str(tmp_path / "c.yaml"), "--out", str(tmp_path / "r")])
    assert res.exit_code == 0, res.output
    assert json.loads((tmp_path / "r" / CHECKPOINT_FILE).read_text())["optimizer"] == "cmaes"
    assert ResultsDir.read_config(tmp_path / "r")["train"]["optimizer"] == "cmaes"


_CMAES_SCRIPT = """
import json, sys
import numpy as np
from trainer.optimisers.registry import CMAESConfig, CMAESOptimizer

def fitness(genes):
    return -np.sum((genes - 5.0) ** 2, axis=1)

mode = sys.argv[1]
if mode == "stop":
    opt = CMAESOptimizer(CMAESConfig(population_size=6, generations=5, seed=3))
    for _ in range(2):
        opt.tell(fitness(opt.ask()))
    print(json.dumps(opt.state()))
else:
    opt = CMAESOptimizer.from_state(json.loads(sys.stdin.read())) if mode == "resume" else CMAESOptimizer(
        CMAESConfig(population_size=6, generations=5, seed=3))
    while not opt.done:
        opt.tell(fitness(opt.ask()))
    print(json.dumps(opt.best_genes.tolist()))
"""


def test_cmaes_resumed_in_another_process_continues_like_an_uninterrupted_run() -> None:
    """cma keys its sent solutions by bytes hashes, which Python salts per process: a checkpoint
    resumed by a new process (another hash seed) must still continue exactly."""
    import subprocess
    import sys

    def run(mode: str, seed: str, stdin: str = "") -> str:
        env = {**os.environ, "PYTHONHASHSEED": seed}
        return subprocess.run([sys.executable, "-c", _CMAES_SCRIPT, mode], input=stdin, capture_output=True,
                              text=True, env=env, check=True).stdout

    state = run("stop", "1")
    assert run("resume", "2", state) == run("full", "3")
