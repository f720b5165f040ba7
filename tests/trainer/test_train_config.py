"""Training settings: what a config.yaml may hold, the own stubs' MuJoCo step, and the CLI's answers
to bad settings (a clear message, exit 2, nothing started)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from click.testing import CliRunner

from server_stub.config import StubSettings
from trainer.commands.train_evaluate import evaluate, train
from trainer.runs.config import TRAINING_STUB_PHYSICS, TrainConfig, load_template, stub_settings, worker_specs

GAIT = str(Path(__file__).resolve().parents[2] / "gaits" / "paper-ga.yaml")


def test_a_config_takes_each_setting_with_its_own_type() -> None:
    cfg = TrainConfig.from_dict({"generations": 3, "trial_duration_s": 20, "workers": None, "template": None,
                                 "servers": ["127.0.0.1:3100:3200"], "mutation_rate": 0.1, "stub_timestep_s": None})
    assert (cfg.generations, cfg.trial_duration_s, cfg.workers, cfg.servers) == (3, 20, None, ["127.0.0.1:3100:3200"])


@pytest.mark.parametrize(("settings", "message"), [
    ({"generations": 2.5}, "'generations' must be an integer"),
    ({"generations": True}, "'generations' must be an integer"),
    ({"trial_duration_s": "long"}, "'trial_duration_s' must be a number or None"),
    ({"mutation_rate": None}, "'mutation_rate' must be a number"),
    ({"servers": [3100]}, "'servers' must be a list of strings"),
    ({"template": 7}, "'template' must be a string or None"),
    ({"populaton": 10}, "unknown training settings: populaton"),
    ({"generations": -3}, "'generations' must be >= 1, got -3"),
    ({"population": 1}, "'population' must be >= 2"),
    ({"workers": 0}, "'workers' must be >= 1"),
    ({"mutation_rate": 1.5}, "'mutation_rate' must be in"),
    ({"trial": "sprint"}, "'trial' must be one of paper, run"),
])
def test_a_setting_of_the_wrong_type_or_name_is_refused_by_name(settings: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        TrainConfig.from_dict(settings)


def test_the_own_stubs_get_the_mujoco_step_asked_for() -> None:
    template = load_template(TrainConfig())
    ode = ("contact_law=ode",)  # the training default: ODE's contact law on MuJoCo's rows
    assert all(s.stub == StubSettings(physics=ode) for s in worker_specs(TrainConfig(workers=2), template))
    specs = worker_specs(TrainConfig(workers=2, stub_timestep_s=0.004), template)
    assert [s.stub for s in specs] == [StubSettings(timestep_s=0.004, physics=ode)] * 2
    own = ("--no-vision-noise", "--no-vision")  # a stub process of the trainer: no See
    assert specs[0].stub.args() == (*own, "--timestep", "0.004", "--physics", "contact_law=ode")
    assert stub_settings(0.005).args() == (*own, "--timestep", "0.005")


def test_the_own_stubs_get_the_physics_settings_asked_for_and_a_bad_one_is_named() -> None:
    template = load_template(TrainConfig())
    specs = worker_specs(TrainConfig(workers=1, stub_physics=["contact_law=fds", "impratio=0.2"]), template)
    assert specs[0].stub.physics == ("contact_law=fds", "impratio=0.2")
    # settings given replace the default; none at all is the calibrated model alone
    assert worker_specs(TrainConfig(workers=1, stub_physics=[]), template)[0].stub == StubSettings()
    assert TrainConfig().own_stub_physics == list(TRAINING_STUB_PHYSICS) == ["contact_law=ode"]
    with pytest.raises(ValueError, match="unknown physics setting 'frcition'"):
        TrainConfig.from_dict({"stub_physics": ["frcition=1"]})
    with pytest.raises(ValueError, match="stub_physics sets the trainer's own stubs"):
        TrainConfig.from_dict({"stub_physics": ["contact_law=fds"], "servers": ["127.0.0.1:3100:3200"]})


@pytest.mark.parametrize("step", [0.003, 0.0, -0.002, 0.04, float("nan")])
def test_a_stub_step_that_does_not_divide_the_cycle_is_refused(step: float) -> None:
    with pytest.raises(ValueError, match="must divide the 0.02 s cycle"):
        TrainConfig.from_dict({"stub_timestep_s": step})


def test_a_stub_step_cannot_go_with_real_servers() -> None:
    with pytest.raises(ValueError, match="cannot go with servers"):
        TrainConfig.from_dict({"stub_timestep_s": 0.004, "servers": ["127.0.0.1:3100:3200"]})


def test_the_cli_answers_a_bad_stub_step_with_a_usage_error(tmp_path: Path) -> None:
    res = CliRunner().invoke(train, ["--out", str(tmp_path / "run"), "--stub-timestep", "0.003"])
    assert res.exit_code == 2 and "must divide the 0.02 s cycle" in res.output
    assert not (tmp_path / "run").exists()
    res = CliRunner().invoke(evaluate, [GAIT, "--stub-timestep", "0.004", "--server", "127.0.0.1:3100:3200"])
    assert res.exit_code == 2 and "--stub-timestep" in res.output and "cannot go with servers" in res.output


def test_evaluate_walks_on_a_stub_with_the_step_asked_for() -> None:
    """The option reaches the stub: 1 s of the same gait from the same start ends elsewhere at 4 ms."""
    runs = {}
    for step in ("0.002", "0.004"):
        res = CliRunner().invoke(evaluate, [GAIT, "--trial-duration", "1", "--json", "--stub-timestep", step])
        assert res.exit_code == 0, res.output
        runs[step] = json.loads(res.output.splitlines()[0])
    assert not runs["0.002"]["fell"] and not runs["0.004"]["fell"]
    assert runs["0.002"]["distance_m"] != runs["0.004"]["distance_m"]


def test_the_engines_have_one_list_and_one_default_everywhere() -> None:
    from trainer.instruments.compare import SideSpec
    from trainer.trials.trial_spec import PAPER_TRIAL
    from trainer.workers.worker_spec import DEFAULT_ENGINE, ENGINES, WorkerSpec

    assert DEFAULT_ENGINE in ENGINES
    assert TrainConfig().engine == SideSpec(server="stub").engine == DEFAULT_ENGINE
    assert WorkerSpec(trial=PAPER_TRIAL, gait_template={}).engine == DEFAULT_ENGINE


def test_three_runs_of_the_optimiser_on_the_own_stubs_and_one_on_servers_unless_told() -> None:
    assert TrainConfig().run_count == 3
    assert TrainConfig(servers=["127.0.0.1:3100:3200"]).run_count == 1
    assert TrainConfig(real_servers=2, rcssserver3d="/x/rcssserver3d").run_count == 1
    assert TrainConfig(restarts=1).run_count == 1 and TrainConfig(restarts=5, servers=["h:1:2"]).run_count == 5
    with pytest.raises(ValueError, match="'restarts' must be >= 1"):
        TrainConfig.from_dict({"restarts": 0})
