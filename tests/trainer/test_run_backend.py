"""Where a run's trials walk: the back end stored with the run (own stubs, real servers with their
count and executable, given servers; workers, engine) and the final settings, kept by a resume;
a resume that names another back end refused, or moved with --override-backend and reported.

The pool is replaced by a fake that answers every trial at once (fitness from the genes), so these
tests run the whole optimisation without a server; the real-server runs are in test_rcssserver3d.py."""

from __future__ import annotations

import json
import os
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import Any

import pytest
import yaml
from click.testing import CliRunner

from agent.cli import main
from trainer.runs.checkpoint import ResultsDir, ResultsDirError
from trainer.runs.config import TrainConfig
from trainer.runs.final_pick import backends_report
from trainer.runs.training import run_training
from trainer.trials.fitness import TrialResult
from trainer.workers.answer import TaskAnswer
from trainer.workers.worker import EvalTask, WorkerSpec

TINY = dict(population=4, generations=2, trial_duration_s=1.0, final_candidates=2, final_repeats=3, seed=5)


def fake_install(tmp_path: Path) -> str:
    """A file tree that passes for an rcssserver3d install (nothing in it runs)."""
    exe = tmp_path / "inst" / "bin" / "rcssserver3d"
    exe.parent.mkdir(parents=True)
    exe.write_text("#!/bin/sh\nexit 1\n")
    exe.chmod(0o755)
    for rel in ("share/simspark/spark.rb", "share/rcssserver3d/rcssserver3d.rb"):
        (tmp_path / "inst" / rel).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / "inst" / rel).write_text("sparkSetupServer()\n")
    return str(exe.resolve())


class FakePool:
    """The pool interface; every trial is answered at once, its fitness the sum of the genes.
    ``stop_after``: raise KeyboardInterrupt (a Ctrl-C) once that many trials were answered in all."""

    made: list[list[WorkerSpec]] = []
    answered = 0
    stop_after: int | None = None

    def __init__(self, specs: list[WorkerSpec]) -> None:
        FakePool.made.append(specs)

    def __enter__(self) -> FakePool:
        return self

    def __exit__(self, *exc: object) -> None:
        pass

    def evaluate(self, tasks: Iterable[EvalTask]) -> Iterator[tuple[EvalTask, TaskAnswer]]:
        for task in tasks:
            if FakePool.stop_after is not None and FakePool.answered >= FakePool.stop_after:
                raise KeyboardInterrupt
            FakePool.answered += 1
            fitness = float(sum(task.genes))
            yield task, TaskAnswer(TrialResult(fitness=fitness, distance_m=fitness, deviation_m=0.0, fell=False,
                                               fall_time_s=None, sim_time_s=1.0, mean_speed_m_s=1.0),
                                   attempts=1, worker_pid=1)


@pytest.fixture()
def fake_pool(monkeypatch: pytest.MonkeyPatch) -> type[FakePool]:
    import trainer.workers.cluster

    FakePool.made, FakePool.answered, FakePool.stop_after = [], 0, None
    monkeypatch.setattr(trainer.workers.cluster, "make_pool",
                        lambda backend, specs, address, timeout_s: FakePool(specs))
    return FakePool


def _quiet() -> Any:
    return open(os.devnull, "w")


def _interrupted_run(out: Path, cfg: TrainConfig, pool: type[FakePool], after: int) -> None:
    pool.stop_after = after
    with pytest.raises(KeyboardInterrupt):
        run_training(cfg, out, stream=_quiet())
    pool.stop_after, pool.answered = None, 0


def test_a_resume_walks_on_the_runs_own_real_servers_with_its_final_settings(tmp_path: Path,
                                                                            fake_pool: type[FakePool]) -> None:
    exe = fake_install(tmp_path)
    out = tmp_path / "run"
    _interrupted_run(out, TrainConfig(real_servers=2, rcssserver3d=exe, robot_type=2, **TINY), fake_pool, after=6)
    stored = ResultsDir.read_config(out)["train"]
    assert (stored["real_servers"], stored["rcssserver3d"], stored["servers"], stored["robot_type"]) == (2, exe, [], 2)
    # the resume as the interrupt message prints it: no options (so the defaults: own stubs, 10 x 10 final, type 0)
    run_training(TrainConfig(), out, resume=True, given=set(), stream=_quiet())
    specs = fake_pool.made[-1]
    assert len(specs) == 2 and all(s.rcssserver3d == exe and s.server is None and s.robot_type == 2 for s in specs)
    candidates = json.loads((out / "final_candidates.json").read_text())
    assert len(candidates) == 2 and all(len(c["fitness"]) == 3 for c in candidates)
    assert "trials walked on: 2 real rcssserver3d servers" in (out / "report.txt").read_text()
    # real servers are not deterministic: every trial was walked (none copied as a repeat)
    rows = [json.loads(line) for line in (out / "evaluations.jsonl").read_text().splitlines()]
    assert all(r["worker"] != "repeat" for r in rows)


def test_a_resume_that_names_another_back_end_is_refused_naming_both(tmp_path: Path,
                                                                   fake_pool: type[FakePool]) -> None:
    exe = fake_install(tmp_path)
    out = tmp_path / "run"
    _interrupted_run(out, TrainConfig(workers=2, **TINY), fake_pool, after=6)
    with pytest.raises(ResultsDirError) as info:
        run_training(TrainConfig(real_servers=2, rcssserver3d=exe), out, resume=True,
                     given={"real_servers", "rcssserver3d"}, stream=_quiet())
    text = str(info.value)
    assert "\n" not in text
    assert "walks on own stubs (inprocess, 2 workers)" in text and "asks for 2 real rcssserver3d servers" in text
    assert "--override-backend" in text
    assert len(fake_pool.made) == 1  # nothing was walked


def test_the_same_back_end_typed_again_is_no_difference(tmp_path: Path, fake_pool: type[FakePool]) -> None:
    out = tmp_path / "run"
    _interrupted_run(out, TrainConfig(workers=2, **TINY), fake_pool, after=6)
    run_training(TrainConfig(workers=2), out, resume=True, given={"workers"}, stream=_quiet())
    assert (out / "report.txt").is_file()


def test_an_overridden_back_end_is_stored_and_the_report_says_where_each_generation_ran(
        tmp_path: Path, fake_pool: type[FakePool]) -> None:
    exe = fake_install(tmp_path)
    out = tmp_path / "run"
    # generation 1 and two trials of generation 2 on the real servers, then a Ctrl-C
    _interrupted_run(out, TrainConfig(real_servers=2, rcssserver3d=exe, **TINY), fake_pool, after=6)
    run_training(TrainConfig(workers=3), out, resume=True, given={"workers"}, override_backend=True,
                 stream=_quiet())
    assert ResultsDir.read_config(out)["train"]["real_servers"] == 0  # a later resume goes on on the stubs
    assert all(s.rcssserver3d is None and s.server is None for s in fake_pool.made[-1])
    assert len(fake_pool.made[-1]) == 3
    report = (out / "report.txt").read_text()
    assert "where each generation ran:" in report
    assert f"generation 1: 2 real rcssserver3d servers ({exe})" in report
    assert (f"generation 2: own stubs (inprocess, 3 workers) (2 trials logged before on 2 real rcssserver3d "
            f"servers ({exe}))") in report
    assert "final re-evaluation: own stubs (inprocess, 3 workers)" in report


def test_the_backends_lines_of_the_report() -> None:
    assert backends_report(["A", "A"], "A") == "trials walked on: A\n"
    assert backends_report(["A", "A", "B", "B", "B"], "B") == (
        "where each generation ran:\n  generations 1-2: A\n  generations 3-5: B\n  final re-evaluation: B\n")
    assert backends_report(["A", "B"], "B").splitlines()[1:3] == ["  generation 1: A", "  generation 2: B"]


def test_one_back_end_per_run() -> None:
    with pytest.raises(ValueError, match="real_servers starts its own servers"):
        TrainConfig.from_dict({"real_servers": 2, "rcssserver3d": "/x", "servers": ["127.0.0.1:3100:3200"]})
    with pytest.raises(ValueError, match="needs the rcssserver3d executable"):
        TrainConfig.from_dict({"real_servers": 2})


# ------------------------------------------------------------------------ the command line


def _stopped_run(tmp_path: Path, fake_pool: type[FakePool]) -> Path:
    out = tmp_path / "run"
    _interrupted_run(out, TrainConfig(**TINY), fake_pool, after=6)
    return out


def test_the_cli_refuses_another_back_end_on_resume_in_one_line(tmp_path: Path, fake_pool: type[FakePool],
                                                              monkeypatch: pytest.MonkeyPatch) -> None:
    out = _stopped_run(tmp_path, fake_pool)
    monkeypatch.setenv("RCSSSERVER3D", fake_install(tmp_path))
    res = CliRunner().invoke(main, ["train", "--resume", str(out), "--real-servers", "2"])
    assert res.exit_code == 1 and "Traceback" not in res.output
    lines = [line for line in res.output.splitlines() if line.strip()]
    assert len(lines) == 1 and "this resume asks for 2 real rcssserver3d servers" in lines[0]


def test_the_cli_moves_a_run_with_override_backend(tmp_path: Path, fake_pool: type[FakePool],
                                                   monkeypatch: pytest.MonkeyPatch) -> None:
    out = _stopped_run(tmp_path, fake_pool)
    monkeypatch.setenv("RCSSSERVER3D", fake_install(tmp_path))
    res = CliRunner().invoke(main, ["train", "--resume", str(out), "--real-servers", "2", "--override-backend"])
    assert res.exit_code == 0, res.output
    stored = yaml.safe_load((out / "config.yaml").read_text())["config"]["train"]
    assert stored["real_servers"] == 2 and "where each generation ran:" in (out / "report.txt").read_text()


def test_override_backend_needs_a_resume() -> None:
    res = CliRunner().invoke(main, ["train", "--override-backend"])
    assert res.exit_code == 2 and "needs --resume" in res.output


def test_a_stub_run_moved_to_other_stubs_still_skips_the_trials_it_walked(tmp_path: Path,
                                                                         fake_pool: type[FakePool]) -> None:
    """Stub trials are deterministic on any number of workers: moved from 2 to 3 workers, the elites'
    trials are still copied (``worker: "repeat"``), and the report names both."""
    out = tmp_path / "run"
    _interrupted_run(out, TrainConfig(workers=2, **TINY), fake_pool, after=2)
    run_training(TrainConfig(workers=3), out, resume=True, given={"workers"}, override_backend=True, stream=_quiet())
    rows = [json.loads(line) for line in (out / "evaluations.jsonl").read_text().splitlines()]
    assert any(r["worker"] == "repeat" for r in rows if r["generation"] == 1)
    report = (out / "report.txt").read_text()
    assert ("generation 1: own stubs (inprocess, 3 workers) (2 trials logged before on own stubs (inprocess, "
            "2 workers))") in report
