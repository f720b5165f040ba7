"""A batch of trials (trainer/workers/trial_batch.py) and the commands on it: the same results, bit for bit,
whatever the engine and however many workers walk them, in task order."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

from click.testing import CliRunner

from agent.cli import main
from agent.gait.gait_file import gait_to_dict, load_gait, starter_gait_path
from server_stub.config import StubSettings
from trainer.runs.config import jitter_for
from trainer.trials.fitness import TrialResult
from trainer.trials.trial_spec import PAPER_TRIAL
from trainer.workers.answer import TaskAnswer
from trainer.workers.trial_batch import batch_workers, walk_batch
from trainer.workers.worker import EvalTask, ServerAddress, WorkerSpec

STARTER = load_gait(starter_gait_path())
WILD = (0.0, -10.0, 40.0, -40.0, -30.0, 0.9)  # falls within a second or two
GAIT_FILE = str(Path(__file__).resolve().parents[2] / "gaits" / "starter.yaml")


def _spec(engine: str) -> WorkerSpec:
    return WorkerSpec(trial=PAPER_TRIAL.with_duration(2.0), gait_template=gait_to_dict(STARTER),
                      stub=StubSettings(), engine=engine)


def _scored(answer: TaskAnswer) -> TrialResult:
    assert answer.result is not None, answer.error
    return dataclasses.replace(answer.result, wall_time_s=0.0)


def test_a_batch_gives_each_task_its_own_result_in_task_order_whatever_the_engine_and_workers() -> None:
    tasks = [EvalTask(i, 0, 0, i, genes, jitter_for(1, 0, 0, i, 5.0, 0.5))
             for i, genes in enumerate((STARTER.genes, WILD, STARTER.genes))]
    seen: list[int] = []
    one = walk_batch(_spec("inprocess"), tasks, workers=1, on_result=lambda i, _: seen.append(i))
    two = walk_batch(_spec("inprocess"), tasks, workers=2)
    sockets = walk_batch(_spec("socket"), tasks, workers=1)
    assert seen == [0, 1, 2]
    assert [r.fell for r in one] == [False, True, False]
    assert [_scored(r) for r in two] == [_scored(r) for r in one] == [_scored(r) for r in sockets]


def test_a_given_server_walks_its_batch_alone_and_own_stubs_use_at_most_one_worker_per_trial() -> None:
    given = WorkerSpec(trial=PAPER_TRIAL, gait_template=gait_to_dict(STARTER),
                       server=ServerAddress.parse("127.0.0.1:3100:3200"))
    assert batch_workers(given, 10, workers=4) == 1
    assert batch_workers(_spec("inprocess"), 3, workers=8) == 3
    assert batch_workers(_spec("inprocess"), 10, workers=2) == 2


def test_evaluate_prints_the_same_trials_on_both_engines() -> None:
    args = ["evaluate", GAIT_FILE, "--trial-duration", "2", "--repeats", "3", "--json"]
    fast = CliRunner().invoke(main, [*args, "--workers", "2"])
    slow = CliRunner().invoke(main, [*args, "--engine", "socket", "--workers", "1"])
    assert fast.exit_code == 0 and slow.exit_code == 0, fast.output + slow.output

    def trials(output: str) -> list[dict]:
        rows = [json.loads(line) for line in output.splitlines() if line.startswith("{")]
        return [{k: v for k, v in row.items() if k != "wall_time_s"} for row in rows]

    assert len(trials(fast.output)) == 3
    assert trials(fast.output) == trials(slow.output)
