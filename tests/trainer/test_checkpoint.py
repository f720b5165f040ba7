"""Results folder: evaluation log, atomic checkpoints, resume equivalence, clear errors."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from trainer.optimisers.ga import GAConfig, GeneticAlgorithm
from trainer.runs.checkpoint import CHECKPOINT_FILE, EvaluationRecord, ResultsDir, ResultsDirError
from trainer.trials.fitness import TrialResult

CONFIG = {"seed": 123, "trial": "paper", "ga": GAConfig(population_size=12, generations=4).to_dict()}


def _stub_trial(genes: np.ndarray) -> TrialResult:
    """Deterministic synthetic trial: distance grows with omega and A, falls when C is deep."""
    ch, ck, a, b, c, omega = (float(g) for g in genes)
    distance = omega * 20.0 + a * 0.1 - abs(ch - 10.0) * 0.05
    deviation = (b + 22.5) * 0.02
    fell = c < -35.0
    return TrialResult(fitness=distance - 0.5 * abs(deviation), distance_m=distance, deviation_m=deviation,
                       fell=fell, fall_time_s=3.0 if fell else None, sim_time_s=3.0 if fell else 77.0,
                       wall_time_s=0.0)


def _run_generations(results: ResultsDir, ga: GeneticAlgorithm, n: int) -> None:
    for _ in range(n):
        if ga.done:
            break
        pop = ga.ask()
        fitness = []
        for i, genes in enumerate(pop):
            res = _stub_trial(genes)
            results.log_evaluation(EvaluationRecord.from_trial(ga.generation, i, 0, genes, res, worker=0))
            fitness.append(res.fitness)
        ga.tell(fitness)
        results.write_checkpoint(ga)


def _new_ga() -> GeneticAlgorithm:
    return GeneticAlgorithm(GAConfig.from_dict(CONFIG["ga"]), np.random.default_rng(CONFIG["seed"]))


def test_resumed_run_equals_uninterrupted_run(tmp_path: Path) -> None:
    with ResultsDir.create(tmp_path / "full", CONFIG) as full:
        ga_full = _new_ga()
        _run_generations(full, ga_full, 4)
        full_log = [(r.generation, r.individual, r.genes, r.fitness) for r in full.evaluations()]

    part = ResultsDir.create(tmp_path / "part", CONFIG)
    ga_part = _new_ga()
    _run_generations(part, ga_part, 2)
    part.close()
    del part, ga_part  # "kill": nothing survives but the folder

    with ResultsDir.open_for_resume(tmp_path / "part", CONFIG) as resumed:
        assert resumed.optimizer is not None and resumed.optimizer.generation == 2
        _run_generations(resumed, resumed.optimizer, 2)
        assert resumed.optimizer.done
        np.testing.assert_array_equal(resumed.optimizer.population, ga_full.population)
        assert [h.to_dict() for h in resumed.optimizer.history] == [h.to_dict() for h in ga_full.history]
        assert resumed.optimizer.best_fitness == ga_full.best_fitness
        part_log = [(r.generation, r.individual, r.genes, r.fitness) for r in resumed.evaluations()]
    assert part_log == full_log


def test_evaluation_lines_hold_every_field_at_full_precision(tmp_path: Path) -> None:
    genes = np.array([0.1, -1 / 3, 2 / 7, -np.pi, -np.e, 0.123456789012345678])
    res = TrialResult(fitness=1.25, distance_m=2.0, deviation_m=-1.5, fell=True, fall_time_s=4.2,
                      sim_time_s=4.2, wall_time_s=0.7, extrapolated=False, mean_speed_m_s=0.47, end_reason="fell")
    with ResultsDir.create(tmp_path / "r", CONFIG) as rd:
        rd.log_evaluation(EvaluationRecord.from_trial(3, 7, 1, genes, res, worker="w2"))
        lines = (tmp_path / "r" / "evaluations.jsonl").read_text().splitlines()
        assert len(lines) == 1
        data = json.loads(lines[0])
        for key in ("generation", "individual", "genes", "fitness", "distance_m", "deviation_m", "fell",
                    "fall_time_s", "sim_time_s", "wall_time_s", "repeat", "worker"):
            assert key in data
        (rec,) = rd.evaluations()
        assert rec.genes == tuple(genes.tolist())
        assert (rec.generation, rec.individual, rec.repeat, rec.worker, rec.fell) == (3, 7, 1, "w2", True)


def test_checkpoint_is_replaced_atomically_without_leftover_temp_files(tmp_path: Path) -> None:
    with ResultsDir.create(tmp_path / "r", CONFIG) as rd:
        ga = _new_ga()
        _run_generations(rd, ga, 2)
        names = sorted(p.name for p in (tmp_path / "r").iterdir())
        assert names == ["checkpoint.json", "config.yaml", "evaluations.jsonl"]
        data = json.loads((tmp_path / "r" / CHECKPOINT_FILE).read_text())
        assert data["ga"]["generation"] == 2
        assert data["best"]["fitness"] == ga.best_fitness
        assert data["ga"]["rng_state"] == ga.rng.bit_generator.state


def test_logged_evaluations_of_the_generation_in_progress_can_be_reused(tmp_path: Path) -> None:
    rd = ResultsDir.create(tmp_path / "r", CONFIG)
    ga = _new_ga()
    _run_generations(rd, ga, 1)
    pop = ga.ask()  # generation 1 in progress: 5 of 12 trials done, then the run dies
    for i in range(5):
        rd.log_evaluation(EvaluationRecord.from_trial(1, i, 0, pop[i], _stub_trial(pop[i])))
    with open(tmp_path / "r" / "evaluations.jsonl", "a") as fh:
        fh.write('{"generation": 1, "individ')  # a line cut off by the kill
    rd.close()
    with ResultsDir.open_for_resume(tmp_path / "r") as resumed:
        assert resumed.optimizer is not None
        reusable = resumed.reusable_evaluations(1, resumed.optimizer.ask())
        assert sorted(reusable) == [(i, 0) for i in range(5)]
        assert all(reusable[(i, 0)].fitness == _stub_trial(pop[i]).fitness for i in range(5))


def test_resume_rejects_a_folder_that_is_not_a_results_folder(tmp_path: Path) -> None:
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "notes.txt").write_text("hello")
    with pytest.raises(ResultsDirError, match="not a tfswalk results folder"):
        ResultsDir.open_for_resume(tmp_path / "other")
    with pytest.raises(ResultsDirError, match="not a tfswalk results folder"):
        ResultsDir.open_for_resume(tmp_path / "missing")


def test_resume_rejects_a_different_config_naming_the_difference(tmp_path: Path) -> None:
    ResultsDir.create(tmp_path / "r", CONFIG).close()
    other = dict(CONFIG, seed=124)
    with pytest.raises(ResultsDirError, match=r"seed: 123 != 124"):
        ResultsDir.open_for_resume(tmp_path / "r", other)


def test_create_refuses_a_non_empty_folder(tmp_path: Path) -> None:
    with ResultsDir.create(tmp_path / "r", CONFIG) as results:
        genes = np.zeros(6)
        results.log_evaluation(EvaluationRecord.from_trial(0, 0, 0, genes, _stub_trial(genes), worker=0))
    with pytest.raises(ResultsDirError, match="resume"):
        ResultsDir.create(tmp_path / "r", CONFIG)
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "notes.txt").write_text("hello")
    with pytest.raises(ResultsDirError, match="not empty"):
        ResultsDir.create(tmp_path / "other", CONFIG)


def test_a_results_folder_without_a_trial_or_checkpoint_can_be_started_afresh(tmp_path: Path) -> None:
    ResultsDir.create(tmp_path / "r", CONFIG).close()  # e.g. stopped by a bad template before its first trial
    (tmp_path / "r" / "stub-1.log").write_text("")
    assert not ResultsDir.holds_results(tmp_path / "r")
    ResultsDir.create(tmp_path / "r", dict(CONFIG, seed=5)).close()
    assert ResultsDir.read_config(tmp_path / "r")["seed"] == 5


def test_damaged_checkpoint_gives_a_clear_error(tmp_path: Path) -> None:
    ResultsDir.create(tmp_path / "r", CONFIG).close()
    (tmp_path / "r" / CHECKPOINT_FILE).write_text("{not json")
    with pytest.raises(ResultsDirError, match="damaged"):
        ResultsDir.open_for_resume(tmp_path / "r")
