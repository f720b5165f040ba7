"""Several runs of the optimiser and the best of them (trainer.runs.restarts): each run is the single
run of its seed bit for bit, the kept one is the stub's own final pick across runs, a killed set of
runs resumes to the same result, and one restart is the plain run."""

from __future__ import annotations

import io
import json
import math
import shutil
from pathlib import Path
from typing import Any

import pytest

from trainer.runs.checkpoint import ResultsDirError
from trainer.runs.config import TrainConfig
from trainer.runs.restarts import RESTARTS_FILE, is_restarts_folder, pick_restart, train
from trainer.runs.training import run_training

SMALL: dict[str, Any] = {"generations": 2, "population": 4, "trial_duration_s": 2.0, "final_repeats": 1,
                         "final_candidates": 1, "workers": 2}


def _fitness(folder: Path) -> dict[tuple[int, int, int], float]:
    """Each logged trial's fitness by (generation, individual, repeat) (the log is in completion order)."""
    rows = [json.loads(line) for line in (folder / "evaluations.jsonl").read_text().splitlines() if line.strip()]
    return {(r["generation"], r["individual"], r["repeat"]): r["fitness"] for r in rows}


def test_the_kept_run_fell_least_then_has_the_best_mean_and_a_nan_is_the_worst() -> None:
    assert pick_restart([{"fitness": 40.0, "final_falls": 1}, {"fitness": 30.0, "final_falls": 0}]) == 1
    assert pick_restart([{"fitness": 30.0, "final_falls": 0}, {"fitness": 35.0, "final_falls": 0}]) == 1
    assert pick_restart([{"fitness": math.nan, "final_falls": 0}, {"fitness": -5.0, "final_falls": 0}]) == 1
    assert pick_restart([{"fitness": 30.0, "final_falls": 0}, {"fitness": 30.0, "final_falls": 0}]) == 0


@pytest.fixture(scope="module")
def two_runs(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("restarts") / "run"
    train(TrainConfig(restarts=2, **SMALL), out, stream=io.StringIO())
    return out


@pytest.mark.slow
def test_each_run_is_the_single_run_of_its_seed_and_the_kept_gait_is_copied(two_runs: Path, tmp_path: Path) -> None:
    assert is_restarts_folder(two_runs)
    alone = tmp_path / "seed2"
    run_training(TrainConfig(seed=2, **SMALL), alone, stream=io.StringIO())
    assert _fitness(two_runs / "seed-2") == _fitness(alone)
    summary = json.loads((two_runs / "summary.json").read_text())
    assert [r["seed"] for r in summary["restarts"]] == [1, 2]
    kept = pick_restart([json.loads((two_runs / f"seed-{s}" / "summary.json").read_text()) for s in (1, 2)])
    assert summary["kept_seed"] == kept + 1
    assert (two_runs / "best.yaml").read_text() == (two_runs / f"seed-{kept + 1}" / "best.yaml").read_text()
    assert "2 runs of the optimiser (seeds 1-2)" in (two_runs / "report.txt").read_text()


@pytest.mark.slow
def test_a_killed_set_of_runs_resumes_to_the_same_result(two_runs: Path, tmp_path: Path) -> None:
    killed = tmp_path / "killed"
    shutil.copytree(two_runs, killed)
    shutil.rmtree(killed / "seed-2")  # killed before its second run began
    for name in ("best.yaml", "summary.json", "report.txt"):
        (killed / name).unlink()
    summary = train(TrainConfig(), killed, resume=True, stream=io.StringIO(), given=set())
    assert _fitness(killed / "seed-2") == _fitness(two_runs / "seed-2")
    assert (killed / "best.yaml").read_text() == (two_runs / "best.yaml").read_text()
    def scores(runs: list[dict[str, Any]]) -> list[tuple[Any, ...]]:
        return [(r["seed"], r["fitness"], r["final_falls"]) for r in runs]

    assert scores(summary["restarts"]) == scores(json.loads((two_runs / "summary.json").read_text())["restarts"])


def test_one_restart_is_the_plain_run_in_the_folder_itself(tmp_path: Path) -> None:
    out = tmp_path / "one"
    train(TrainConfig(restarts=1, **{**SMALL, "generations": 1}), out, stream=io.StringIO())
    assert not (out / RESTARTS_FILE).exists() and (out / "evaluations.jsonl").exists()


def test_a_folder_that_is_not_empty_is_refused(tmp_path: Path) -> None:
    (tmp_path / "x").mkdir()
    (tmp_path / "x" / "notes.txt").write_text("mine")
    with pytest.raises(ResultsDirError, match="not empty"):
        train(TrainConfig(restarts=2, **SMALL), tmp_path / "x", stream=io.StringIO())
