"""The in-process trial engine of the trainer's own stubs (``tfswalk train --engine inprocess``, the
default): the same trials, bit for bit, as over sockets on the trainer's own stub, for walking and
falling gaits, under physics variants, and for whole training runs."""

from __future__ import annotations

import dataclasses
import json
import os
from pathlib import Path

import pytest

from agent.gait.gait_file import gait_to_dict, load_gait
from server_stub.config import StubSettings
from server_stub.physics.model import DEFAULT_TIMESTEP_S
from trainer.engines.inprocess_session import InProcessSession
from trainer.engines.session import TrialSession
from trainer.runs.config import TrainConfig
from trainer.runs.training import run_training
from trainer.trials.trial_spec import PAPER_TRIAL
from trainer.workers.worker import ServerAddress, WorkerSpec, make_session

STARTER = load_gait("gaits/starter.yaml")
PAPER_GA = load_gait("gaits/paper-ga.yaml")
WILD = (0.0, -10.0, 40.0, -40.0, -30.0, 0.9)  # falls within a second or two
RANDOM = (22.1, -12.3, 31.0, -20.5, -8.8, 0.31)


def _spec(engine: str, duration_s: float = 4.0) -> WorkerSpec:
    return WorkerSpec(trial=PAPER_TRIAL.with_duration(duration_s), gait_template=gait_to_dict(STARTER),
                      stub=StubSettings(), engine=engine)


def test_stub_settings_are_the_stub_options_both_ways_and_other_options_are_named() -> None:
    assert StubSettings().substep_s == DEFAULT_TIMESTEP_S and StubSettings().args() == ("--no-vision-noise",
                                                                                        "--no-vision")
    read = StubSettings.from_args(("--timestep", "0.01", "--physics", "impratio=0.1", "--physics=contact_friction=2"))
    assert read == StubSettings(timestep_s=0.01, physics=("impratio=0.1", "contact_friction=2"))
    assert StubSettings.from_args(read.args()) == read
    assert StubSettings.from_args(("--vision",)).args() == ("--no-vision-noise",)
    with pytest.raises(ValueError, match="not a trial setting"):
        StubSettings.from_args(("--referee",))
    with pytest.raises(ValueError, match="whole steps"):
        StubSettings.from_args(("--timestep", "0.003"))


def test_the_in_process_engine_refuses_stub_options_it_cannot_follow() -> None:
    spec = dataclasses.replace(_spec("inprocess"), stub=StubSettings(extra_args=("--referee",)))
    with pytest.raises(ValueError, match="no in-process equivalent"):
        InProcessSession(spec)


def test_a_worker_gets_the_engine_its_spec_names() -> None:
    assert isinstance(make_session(_spec("inprocess")), InProcessSession)
    assert isinstance(make_session(_spec("socket")), TrialSession)
    given = dataclasses.replace(_spec("inprocess"), server=ServerAddress("127.0.0.1", 3100, 3200))
    assert isinstance(make_session(given), TrialSession)  # a given server is always walked over sockets


@pytest.mark.slow
def test_in_process_trials_are_the_socket_trials_bit_for_bit() -> None:
    sock, ours = TrialSession(_spec("socket")), InProcessSession(_spec("inprocess"))
    try:
        for variant in ("", "contact_friction=1; contact_solref=0.04 3"):
            sock.use_physics(variant)
            ours.use_physics(variant)
            for genes, jitter in ((STARTER.genes, (0.0, 0.0, 0.0)), (PAPER_GA.genes, (0.003, -0.004, 0.4)),
                                  (WILD, (-0.001, 0.002, -0.2)), (RANDOM, (0.0, 0.0, 0.0))):
                a, b = sock.evaluate(genes, jitter), ours.evaluate(genes, jitter)
                assert dataclasses.replace(a, wall_time_s=0.0) == b, (variant, genes)
    finally:
        sock.close()
        ours.close()


def _evaluations(out: Path) -> list[dict]:
    rows = [json.loads(line) for line in (out / "evaluations.jsonl").read_text().splitlines() if line.strip()]
    for r in rows:
        r.pop("wall_time_s")
        r.pop("worker")
    return sorted(rows, key=lambda r: (r["generation"], r["individual"], r["repeat"]))


@pytest.mark.slow
def test_a_training_run_gives_the_same_evaluations_in_process_and_over_sockets(tmp_path: Path) -> None:
    small = {"population": 6, "generations": 2, "trial_duration_s": 2.0, "workers": 2, "final_repeats": 2, "seed": 4}
    for engine in ("inprocess", "socket"):
        run_training(TrainConfig(**small, engine=engine), tmp_path / engine, stream=open(os.devnull, "w"))
    assert _evaluations(tmp_path / "inprocess") == _evaluations(tmp_path / "socket")
    assert (tmp_path / "inprocess" / "best.yaml").read_text() == (tmp_path / "socket" / "best.yaml").read_text()
