"""Bad input on the command line: one clear ``Error:`` line, a non-zero exit, never a traceback;
and the help texts, --version and the resume of finished or moved runs."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from click.testing import CliRunner, Result

from agent.cli import LAZY_COMMANDS, main
from agent.recording import COLUMNS
from trainer.runs.checkpoint import ResultsDir
from trainer.runs.config import TrainConfig
from trainer.workers.worker import ServerAddress

ROOT = Path(__file__).resolve().parents[2]
STARTER = ROOT / "gaits" / "starter.yaml"
TINY = ["--generations", "2", "--population", "2", "--trial-duration", "0.2", "--workers", "1",
        "--final-repeats", "1", "--restarts", "1"]


def _error_line(res: Result, exit_code: int, *needles: str) -> str:
    """The one ``Error:`` line of a refused command, after checking the exit code and that no traceback came."""
    assert res.exit_code == exit_code, res.output
    assert "Traceback" not in res.output
    assert res.exception is None or isinstance(res.exception, SystemExit), repr(res.exception)
    errors = [line for line in res.output.splitlines() if line.startswith("Error:")]
    assert len(errors) == 1, res.output
    for needle in needles:
        assert needle in errors[0], errors[0]
    return errors[0]


def _run(*args: str, cwd: Path | None = None, timeout: float = 120.0) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    return subprocess.run([sys.executable, "-m", "agent.cli", *args], cwd=cwd, env=env, capture_output=True,
                          text=True, timeout=timeout)


def _typo_template(folder: Path) -> Path:
    path = folder / "typo.yaml"
    path.write_text(STARTER.read_text(encoding="utf-8").replace("\nparams:", "\nparamz:", 1), encoding="utf-8")
    return path


# ------------------------------------------------------------------------------------ train


def test_train_refuses_a_template_with_a_typo_before_making_the_folder(tmp_path: Path) -> None:
    out = tmp_path / "run"
    res = CliRunner().invoke(main, ["train", "--template", str(_typo_template(tmp_path)), "--out", str(out)])
    _error_line(res, 2, "'--template'", "typo.yaml", "unknown key paramz")
    assert not out.exists()


def test_a_folder_left_by_a_bad_template_is_named_on_resume(tmp_path: Path) -> None:
    """A folder an older tfswalk left behind (config.yaml, no trial): resume says how to start it afresh."""
    half = tmp_path / "half"
    ResultsDir.create(half, {"train": TrainConfig(template=str(_typo_template(tmp_path))).to_dict()}).close()
    res = CliRunner().invoke(main, ["train", "--resume", str(half)])
    _error_line(res, 1, "cannot load the run's template", "never logged a trial", f"--out {half}")


def test_a_training_setting_out_of_range_in_a_config_file_is_named(tmp_path: Path) -> None:
    cfg = tmp_path / "c.yaml"
    cfg.write_text("generations: -3\n", encoding="utf-8")
    res = CliRunner().invoke(main, ["train", "--config", str(cfg), "--out", str(tmp_path / "run")])
    line = _error_line(res, 2, "'generations' must be >= 1, got -3")
    assert "population_size" not in line
    assert not (tmp_path / "run").exists()


@pytest.mark.parametrize("address", ["127.0.0.1:3100:3200:1", "host:31x0:3200", "[::1:3100:3200", "h:0:3200"])
def test_a_bad_server_address_is_refused_with_the_expected_form(tmp_path: Path, address: str) -> None:
    res = CliRunner().invoke(main, ["train", "--server", address, "--out", str(tmp_path / "run")])
    _error_line(res, 2, "--server", "HOST:AGENT_PORT:MONITOR_PORT")
    res = CliRunner().invoke(main, ["evaluate", str(STARTER), "--server", address])
    _error_line(res, 2, "--server", "HOST:AGENT_PORT:MONITOR_PORT")
    assert not (tmp_path / "run").exists()


def test_a_server_address_takes_a_bracketed_ipv6_host_and_round_trips() -> None:
    addr = ServerAddress.parse("[::1]:3100:3200")
    assert (addr.host, addr.agent_port, addr.monitor_port) == ("::1", 3100, 3200)
    assert ServerAddress.parse(str(addr)) == addr
    with pytest.raises(ValueError, match="4 ':'-separated fields"):
        ServerAddress.parse("127.0.0.1:3100:3200:1")
    with pytest.raises(ValueError, match="not an IPv6 address"):
        ServerAddress.parse("[127.0.0.1]:3100:3200")


@pytest.fixture(scope="module")
def finished_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A tiny finished run, started into a folder a bad template had left behind, with a relative --template."""
    base = tmp_path_factory.mktemp("finished")
    shutil.copy(STARTER, base / "starter.yaml")
    out = base / "run"
    ResultsDir.create(out, {"train": TrainConfig(template=str(_typo_template(base))).to_dict()}).close()
    res = _run("train", "--out", "run", "--template", "starter.yaml", *TINY, cwd=base)
    assert res.returncode == 0, res.stderr
    assert (out / "report.txt").is_file() and (out / "template.yaml").is_file()
    return out


def test_a_folder_that_never_logged_a_trial_is_reused_and_stores_an_absolute_template(finished_run: Path) -> None:
    stored = ResultsDir.read_config(finished_run)["train"]["template"]
    assert Path(stored).is_absolute() and Path(stored).name == "starter.yaml"


def test_resuming_a_finished_run_prints_its_report_without_walking_again(finished_run: Path,
                                                                         tmp_path: Path) -> None:
    lines_before = (finished_run / "evaluations.jsonl").read_text().count("\n")
    res = _run("train", "--resume", str(finished_run), cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    assert "is finished (2 generations)" in res.stderr
    assert "ignored" not in res.stderr and "WARNING" not in res.stderr  # nothing typed differs
    assert "tfswalk training report" in res.stdout and "wall time: 0.0 s" not in res.stdout
    assert (finished_run / "evaluations.jsonl").read_text().count("\n") == lines_before


def test_resume_names_the_settings_typed_that_it_ignores(finished_run: Path, tmp_path: Path) -> None:
    res = _run("train", "--resume", str(finished_run), "--generations", "3", "--seed", "1", cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    warning = next(line for line in res.stderr.splitlines() if "ignored" in line)
    assert "generations 3 (the run has 2: a run cannot be extended" in warning
    assert "seed" not in warning and "population" not in warning  # same as stored / not typed


def test_a_resume_from_another_folder_walks_the_runs_own_template(finished_run: Path, tmp_path: Path) -> None:
    """config.yaml of older runs holds --template as typed (relative): the run folder's copy is used."""
    run = tmp_path / "copy"
    shutil.copytree(finished_run, run)
    config_path = run / "config.yaml"
    data = yaml.safe_load(config_path.read_text())
    data["config"]["train"]["template"] = "starter.yaml"
    config_path.write_text(yaml.safe_dump(data, sort_keys=False))
    (run / "report.txt").unlink()  # killed during the final trials: they are walked again
    res = _run("train", "--resume", str(run), cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    assert "Traceback" not in res.stderr and "tfswalk training report" in res.stdout
    assert "wall time: 0.0 s" not in res.stdout  # the time of the generations walked before the resume counts


def test_the_best_gait_is_named_by_the_generation_the_progress_line_showed(finished_run: Path) -> None:
    best_index = json.loads((finished_run / "checkpoint.json").read_text())["best"]["generation"]  # 0-based
    name = yaml.safe_load((finished_run / "best.yaml").read_text())["name"]
    assert name.endswith(f"-gen{best_index + 1}")  # 'gen 1/2' is the first generation


# ------------------------------------------------------------------------ output files


def test_render_checks_the_output_folder_before_rendering(tmp_path: Path) -> None:
    res = CliRunner().invoke(main, ["render", str(STARTER), "--out", str(tmp_path / "nonexist" / "w.gif")])
    _error_line(res, 2, "'--out'", "does not exist")


def test_evaluate_checks_the_record_folder_before_walking(tmp_path: Path) -> None:
    res = CliRunner().invoke(main, ["evaluate", str(STARTER), "--record", str(tmp_path / "nonexist" / "t.csv")])
    _error_line(res, 2, "'--record'", "does not exist")


def test_plot_trajectory_refuses_a_recording_without_samples(tmp_path: Path) -> None:
    header_only = tmp_path / "h.csv"
    header_only.write_text(",".join(COLUMNS) + "\n")
    res = CliRunner().invoke(main, ["plot-trajectory", str(header_only), "--out", str(tmp_path / "f.png")])
    _error_line(res, 1, "holds no samples (only the header)")
    assert not (tmp_path / "f.png").exists()


def test_plot_trajectory_blames_a_missing_output_folder_not_the_input(tmp_path: Path) -> None:
    rec = tmp_path / "h.csv"
    rec.write_text(",".join(COLUMNS) + "\n")
    res = CliRunner().invoke(main, ["plot-trajectory", str(rec), "--out", str(tmp_path / "nonexist" / "f.png")])
    line = _error_line(res, 2, "'--out'", str(tmp_path / "nonexist"), "does not exist")
    assert "h.csv" not in line
    res = CliRunner().invoke(main, ["plot-trajectory", str(rec), "--out", str(tmp_path / "f.png"), "--from", "2",
                                    "--to", "1"])
    _error_line(res, 2, "--to 1 must be after --from 2")


# ------------------------------------------------------------------------------ stub, agent, play


@pytest.mark.parametrize("step", ["0.003", "0.006"])
def test_stub_names_the_timestep_option_and_the_steps_it_takes(step: str) -> None:
    res = CliRunner().invoke(main, ["stub", "--timestep", step])
    line = _error_line(res, 2, "--timestep", "0.02 s / N", "0.0025", "0.005", f"got {step}")
    assert "substep_s" not in line and "0.002, 0.004" not in line


def test_agent_refuses_a_gait_without_the_walk_behaviour() -> None:
    res = CliRunner().invoke(main, ["agent", "--gait", str(STARTER)])
    _error_line(res, 2, "--gait needs --behaviour walk")


def test_play_says_when_no_server_listens() -> None:
    from server_stub.launcher import find_free_port

    res = CliRunner().invoke(main, ["play", "--monitor-port", str(find_free_port()), "--timeout", "0.2"])
    line = _error_line(res, 1, "cannot connect to the rcssserver3d monitor port", "--monitor-port")
    assert "--server-port" not in line


@pytest.mark.parametrize(("place", "needle"), [(["12", "Left", "0", "0", "0"], "unum must be an int in 1..11"),
                                               (["1", "Middle", "0", "0", "0"], "team must be Left or Right")])
def test_play_refuses_a_bad_placement_before_connecting(place: list[str], needle: str) -> None:
    res = CliRunner().invoke(main, ["play", "--place", *place])
    _error_line(res, 2, "'--place'", needle)


# ------------------------------------------------------------------------------------ help


def test_the_top_help_lists_every_command_and_there_is_a_version() -> None:
    res = CliRunner().invoke(main, ["--help"])
    assert res.exit_code == 0
    commands = res.output.split("Commands:")[1]
    for name in LAZY_COMMANDS | {"agent": "", "plot-trajectory": ""}:
        assert f"\n  {name} " in commands, name
    assert "..." not in commands  # whole first sentences, not cut
    res = CliRunner().invoke(main, ["--version"])
    assert res.exit_code == 0 and res.output.startswith("tfswalk ")


@pytest.mark.parametrize(("command", "needles"), [
    ("train", ["[default: 28", "[default: 100", "[default: paper]", "[default: the trial's own: 77 s paper",
               "Logging level"]),
    ("stub", ["[default: none: a fresh seed", "[default: 4194304", "Noise on the See perceptor", "Logging level"]),
    ("evaluate", ["Logging level"]),
    ("render", ["Logging level"]),
])
def test_help_shows_every_default(command: str, needles: list[str]) -> None:
    res = CliRunner(env={"COLUMNS": "200"}).invoke(main, [command, "--help"], terminal_width=200)
    assert res.exit_code == 0, res.output
    text = " ".join(res.output.split())
    for needle in needles:
        assert needle in text, needle
