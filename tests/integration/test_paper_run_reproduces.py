"""The trainer's own stubs reproduce the committed paper run (docs/paper-ga-calibrated/) bit for bit:
the same genes from the same start give the same fitness, to the last digit, on today's code.

This guards every change to the stub's physics and to what the trainer's stubs send (e.g. leaving
out See): such a change must either keep these numbers or come with a new committed run.
"""

from __future__ import annotations

import gzip
import json
import platform
from pathlib import Path

import mujoco
import pytest

from agent.gait.gait_file import gait_to_dict, load_gait
from server_stub.config import StubSettings
from trainer.engines.session import TrialSession
from trainer.trials.trial_spec import PAPER_TRIAL
from trainer.workers.worker import WorkerSpec

RUN = Path(__file__).resolve().parents[2] / "docs" / "paper-ga-calibrated" / "evaluations.jsonl.gz"
RUN_TEMPLATE = RUN.parent / "template.yaml"  # the template the run filled with its genes

pytestmark = pytest.mark.skipif(
    mujoco.__version__ != "4.1.0" or platform.machine() != "x86_64",
    reason="the committed run's numbers were produced with MuJoCo 4.1.0 on x86_64")


def _walked(generation: int, count: int) -> list[dict]:
    with gzip.open(RUN, "rt", encoding="utf-8") as fh:
        rows = [json.loads(line) for line in fh]
    return [r for r in rows if r["generation"] == generation and r.get("worker") != "repeat"][:count]


@pytest.mark.slow
def test_committed_paper_run_trials_give_the_same_fitness_today() -> None:
    picks = _walked(0, 3) + _walked(5, 1)  # three random gaits (they fall) and one that walks 77 s
    session = TrialSession(WorkerSpec(trial=PAPER_TRIAL, gait_template=gait_to_dict(load_gait(RUN_TEMPLATE)),
                                      stub=StubSettings()))
    try:
        got = [session.evaluate(r["genes"]).fitness for r in picks]
    finally:
        session.close()
    assert got == [r["fitness"] for r in picks]
