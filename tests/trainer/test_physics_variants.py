"""Robust training under stub physics variants (``tfswalk train --physics-variant``).

An individual's trials: each start under the calibrated model and again under every variant;
a variant trial is the same trial as on a stub started with those ``--physics`` settings, and
switching back gives the calibrated model's result again.
"""

from __future__ import annotations

import pytest

from agent.gait.gait_file import gait_to_dict, load_gait
from server_stub.config import StubSettings
from server_stub.physics.params import physics_variant_items
from trainer.engines.session import TrialSession
from trainer.runs.config import TrainConfig
from trainer.trials.trial_spec import PAPER_TRIAL
from trainer.workers.worker import ServerAddress, WorkerSpec

STARTER = load_gait("gaits/starter.yaml")
LOW_FRICTION = "contact_friction=1; contact_solref=0.04 3"


def test_a_variant_is_split_into_physics_settings_and_checked() -> None:
    assert physics_variant_items(LOW_FRICTION) == ("contact_friction=1", "contact_solref=0.04 3")
    assert physics_variant_items("") == ()
    with pytest.raises(ValueError, match="unknown physics setting 'frictoin'"):
        physics_variant_items("frictoin=1")


def test_each_start_is_walked_under_the_model_and_every_variant() -> None:
    cfg = TrainConfig(repeats=2, physics_variants=["impratio=0.1", LOW_FRICTION])
    assert cfg.trials_per_individual == 6
    assert [cfg.trial_physics(t) for t in range(6)] == [
        (0, ""), (0, "impratio=0.1"), (0, LOW_FRICTION), (1, ""), (1, "impratio=0.1"), (1, LOW_FRICTION)]
    assert TrainConfig().trials_per_individual == 1 and TrainConfig().trial_physics(0) == (0, "")


def test_bad_variants_and_variants_with_servers_are_refused() -> None:
    with pytest.raises(ValueError, match="physics_variants.*unknown physics setting"):
        TrainConfig.from_dict({"physics_variants": ["nope=1"]})
    with pytest.raises(ValueError, match="cannot go with servers"):
        TrainConfig.from_dict({"physics_variants": ["impratio=0.1"], "servers": ["127.0.0.1:3100:3200"]})


def _spec(physics: tuple[str, ...] = ()) -> WorkerSpec:
    return WorkerSpec(trial=PAPER_TRIAL.with_duration(3.0), gait_template=gait_to_dict(STARTER),
                      stub=StubSettings(physics=physics), engine="socket")


@pytest.mark.slow
def test_a_variant_trial_is_the_trial_of_a_stub_started_with_that_physics() -> None:
    switching, fixed = TrialSession(_spec()), TrialSession(
        _spec(("contact_friction=1", "contact_solref=0.04 3")))
    try:
        nominal = switching.evaluate(STARTER.genes).as_dict() | {"wall_time_s": 0}
        switching.use_physics(LOW_FRICTION)
        varied = switching.evaluate(STARTER.genes).as_dict() | {"wall_time_s": 0}
        assert varied == fixed.evaluate(STARTER.genes).as_dict() | {"wall_time_s": 0}
        assert varied != nominal
        switching.use_physics("")
        assert switching.evaluate(STARTER.genes).as_dict() | {"wall_time_s": 0} == nominal
    finally:
        switching.close()
        fixed.close()


def test_a_given_server_takes_no_variant() -> None:
    session = TrialSession(WorkerSpec(trial=PAPER_TRIAL, gait_template=gait_to_dict(STARTER),
                                      server=ServerAddress("127.0.0.1", 3100, 3200)))
    session.use_physics("")  # the calibrated model: nothing to change
    with pytest.raises(ValueError, match="needs the trainer's own stubs"):
        session.use_physics("impratio=0.1")


@pytest.mark.slow
def test_a_robust_run_walks_every_individual_under_the_model_and_each_variant(tmp_path) -> None:
    import json
    import os

    from trainer.runs.training import run_training

    cfg = TrainConfig(population=3, generations=1, trial_duration_s=1.5, workers=2, final_repeats=1, seed=2,
                      physics_variants=[LOW_FRICTION])
    run_training(cfg, tmp_path / "run", stream=open(os.devnull, "w"))
    rows = [json.loads(line) for line in (tmp_path / "run" / "evaluations.jsonl").read_text().splitlines()]
    trials = [r for r in rows if r["generation"] == 0]
    assert sorted((r["individual"], r["repeat"]) for r in trials) == [(i, t) for i in range(3) for t in range(2)]
    by_ind = {i: [r["fitness"] for r in trials if r["individual"] == i] for i in range(3)}
    assert "contact_friction=1" in (tmp_path / "run" / "config.yaml").read_text()
    assert any(a != b for a, b in by_ind.values())  # the variant walks differently
