"""The NAO hetero type (0-4) wherever a robot is walked: gait files record it, every command takes
``--robot-type`` (the agent ``--type``), a gait of another type is refused with one line unless
``--allow-other-type``, and the agent walks its type's shipped gait by default."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest
import yaml
from click.testing import CliRunner, Result

from agent.cli import _build_behaviour, main
from agent.gait.gait_file import (
    GaitFileError,
    dumps_gait,
    load_gait,
    loads_gait,
    other_type_problem,
    shipped_gait_path,
)
from agent.robot_types import ROBOT_TYPES, place_height_m
from server_stub.physics.world import NaoWorld

REPO = Path(__file__).resolve().parents[2]
PAPER_GA = REPO / "gaits" / "paper-ga.yaml"


def _repo_gait(robot_type: int) -> Path:
    return PAPER_GA if robot_type == 0 else REPO / "gaits" / f"type{robot_type}.yaml"


def _error_line(res: Result, exit_code: int, *needles: str) -> str:
    assert res.exit_code == exit_code, res.output
    assert "Traceback" not in res.output
    errors = [line for line in res.output.splitlines() if line.startswith("Error:")]
    assert len(errors) == 1, res.output
    for needle in needles:
        assert needle in errors[0], errors[0]
    return errors[0]


def _gait_of_type(tmp_path: Path, robot_type: int) -> Path:
    text = PAPER_GA.read_text(encoding="utf-8").replace("robot_type: 0\n", f"robot_type: {robot_type}\n")
    path = tmp_path / f"gait{robot_type}.yaml"
    path.write_text(text, encoding="utf-8")
    return path


# --------------------------------------------------------------------------- gait files
def test_a_gait_file_records_its_robot_type_and_one_without_the_key_is_type_0() -> None:
    text = PAPER_GA.read_text(encoding="utf-8")
    assert load_gait(PAPER_GA).robot_type == 0
    old = loads_gait(text.replace("robot_type: 0\n", ""))
    assert old.robot_type == 0
    three = loads_gait(text.replace("robot_type: 0\n", "robot_type: 3\n"))
    assert three.robot_type == 3 and loads_gait(dumps_gait(three)) == three
    assert yaml.safe_load(dumps_gait(three))["robot_type"] == 3


@pytest.mark.parametrize("bad", ["5", "-1", "true", "'2'", "1.0"])
def test_a_robot_type_outside_0_to_4_is_refused_naming_the_key(bad: str) -> None:
    text = PAPER_GA.read_text(encoding="utf-8").replace("robot_type: 0\n", f"robot_type: {bad}\n")
    with pytest.raises(GaitFileError, match="robot_type must be one of 0, 1, 2, 3, 4"):
        loads_gait(text, "x.yaml")


@pytest.mark.parametrize("robot_type", ROBOT_TYPES)
def test_every_type_ships_a_gait_made_for_it_and_the_repository_holds_the_same_file(robot_type: int) -> None:
    shipped = shipped_gait_path(robot_type)
    assert shipped.read_text(encoding="utf-8") == _repo_gait(robot_type).read_text(encoding="utf-8")
    assert load_gait(shipped).robot_type == robot_type


def test_the_problem_of_another_types_gait_names_both_types() -> None:
    gait = load_gait(PAPER_GA)
    assert other_type_problem(gait, 0, "g.yaml") is None
    problem = other_type_problem(gait, 2, "g.yaml")
    assert problem is not None and "g.yaml" in problem and "type 0" in problem and "type 2" in problem


# --------------------------------------------------------------------------- the agent
@pytest.mark.parametrize("robot_type", ROBOT_TYPES)
def test_the_agent_walks_its_types_shipped_gait_without_gait(robot_type: int) -> None:
    walk = _build_behaviour("walk", robot_type, None, None, 30.0, 4.0)
    assert walk.robot_type == robot_type
    assert walk.gait == load_gait(shipped_gait_path(robot_type))


def test_the_agent_refuses_a_gait_of_another_type_in_one_line(tmp_path: Path) -> None:
    gait = _gait_of_type(tmp_path, 2)
    res = CliRunner().invoke(main, ["agent", "--type", "0", "--behaviour", "walk", "--gait", str(gait)])
    _error_line(res, 2, "robot type 2", "not type 0", "--allow-other-type")


def test_the_agent_walks_another_types_gait_when_told() -> None:
    walk = _build_behaviour("walk", 3, str(PAPER_GA), None, 30.0, 4.0, allow_other_type=True)
    assert walk.robot_type == 3 and walk.gait.robot_type == 0


def test_allow_other_type_needs_the_walk() -> None:
    res = CliRunner().invoke(main, ["agent", "--behaviour", "stand", "--allow-other-type"])
    _error_line(res, 2, "--allow-other-type needs --behaviour walk")


# --------------------------------------------------------------------------- trainer commands on the stub
@pytest.mark.parametrize("robot_type", ROBOT_TYPES)
def test_evaluate_walks_the_given_type_on_the_stub(tmp_path: Path, robot_type: int) -> None:
    gait = _gait_of_type(tmp_path, robot_type)
    res = CliRunner().invoke(main, ["evaluate", str(gait), "--robot-type", str(robot_type), "--trial-duration",
                                    "0.5", "--repeats", "2"])
    assert res.exit_code == 0, res.output
    assert f"mean over 2 (robot type {robot_type})" in res.output


def test_evaluate_takes_the_gaits_own_type_by_default(tmp_path: Path) -> None:
    gait = _gait_of_type(tmp_path, 4)
    res = CliRunner().invoke(main, ["evaluate", str(gait), "--trial-duration", "0.5", "--repeats", "2"])
    assert res.exit_code == 0, res.output
    assert "(robot type 4)" in res.output


@pytest.mark.parametrize("command", ["evaluate", "render"])
def test_evaluate_and_render_refuse_a_gait_of_another_type_in_one_line(tmp_path: Path, command: str) -> None:
    extra = ["--out", str(tmp_path / "x.gif")] if command == "render" else []
    res = CliRunner().invoke(main, [command, str(PAPER_GA), "--robot-type", "2", *extra])
    _error_line(res, 2, "robot type 0", "not type 2", "--allow-other-type")


def test_render_walks_the_gaits_own_type(tmp_path: Path) -> None:
    from server_stub.render import RenderUnavailable, choose_gl_backend

    try:
        choose_gl_backend()
    except RenderUnavailable as exc:
        pytest.skip(f"no offscreen OpenGL backend: {exc}")
    gait = _gait_of_type(tmp_path, 4)
    res = CliRunner().invoke(main, ["render", str(gait), "--out", str(tmp_path / "t.png"), "--duration", "0.2",
                                    "--width", "32", "--height", "24"])
    assert res.exit_code == 0, res.output
    assert (tmp_path / "t.png").stat().st_size > 0


@pytest.mark.parametrize("engine", ["inprocess", "socket"])
def test_train_for_a_type_records_it_in_best_yaml_the_report_and_the_summary(tmp_path: Path, engine: str) -> None:
    out = tmp_path / "run"
    res = CliRunner().invoke(main, ["train", "--robot-type", "2", "--population", "2", "--generations", "1",
                                    "--trial-duration", "0.5", "--final-repeats", "1", "--final-candidates", "1",
                                    "--workers", "1", "--engine", engine, "--restarts", "1", "--out", str(out)])
    assert res.exit_code == 0, res.output
    assert load_gait(out / "best.yaml").robot_type == 2
    assert json.loads((out / "summary.json").read_text())["robot_type"] == 2
    assert "robot type: 2" in (out / "report.txt").read_text()
    assert yaml.safe_load((out / "config.yaml").read_text())["config"]["train"]["robot_type"] == 2


def test_compare_walks_the_given_type_on_both_servers(tmp_path: Path) -> None:
    gait = _gait_of_type(tmp_path, 1)
    res = CliRunner().invoke(main, ["compare", str(gait), "--a", "stub", "--b", "stub", "--robot-type", "1",
                                    "--trial-duration", "0.5", "--out", str(tmp_path / "cmp")])
    assert res.exit_code == 0, res.output
    data = json.loads(next((tmp_path / "cmp").glob("*.json")).read_text())
    assert data["a"]["robot_type"] == 1 and data["b"]["robot_type"] == 1
    assert "robot type 1" in res.output


def test_the_probes_run_a_robot_of_the_given_type(monkeypatch: pytest.MonkeyPatch) -> None:
    from trainer.instruments import probes
    from trainer.instruments.probe_rig import ProbeRig

    seen: list[int] = []

    def probe(rig: ProbeRig) -> dict[str, float]:
        seen.append(rig.robot_type)
        return {"joints": float(len(rig.world.joint_angles_deg))}

    monkeypatch.setitem(probes.PROBES, "count_joints", probe)
    out = probes.run_probes_on("stub", robot_type=4, names=("count_joints",))
    assert seen and set(seen) == {4}
    assert out["count_joints"]["joints"] == 24.0  # type 4: the 22 hinges of the others and two toes


# --------------------------------------------------------------------------- placing
@pytest.mark.parametrize("robot_type", ROBOT_TYPES)
def test_every_type_is_placed_with_its_soles_as_high_above_the_ground_as_type_0(robot_type: int) -> None:
    def gap_m(t: int) -> float:
        world = NaoWorld()
        rid = world.add_robot(t, (0.0, 0.0, 0.4))
        world.stand_reset(rid, {"llj3": 10.0, "rlj3": 10.0, "llj4": -20.0, "rlj4": -20.0}, (0.0, 0.0), 0.0,
                          settle_cycles=0)
        return place_height_m(t) - float(world.torso_pos_m(rid)[2])  # soles on the ground after the reset

    assert gap_m(robot_type) == pytest.approx(gap_m(0), abs=2e-3)
    assert place_height_m(0) == 0.4


def test_play_takes_a_robot_type() -> None:
    res = CliRunner().invoke(main, ["play", "--robot-type", "5"])
    assert res.exit_code == 2 and "--robot-type" in res.output


# --------------------------------------------------------------------------- the real server
def _has_rcssserver3d() -> bool:
    from trainer.engines.rcssserver3d import Rcssserver3dError, find_rcssserver3d

    try:
        inst = find_rcssserver3d()
    except Rcssserver3dError:
        return False
    return (inst.server_rb.parent / "naosoccersim.rb").exists()


@pytest.mark.skipif(not _has_rcssserver3d(), reason="no rcssserver3d installed ($RCSSSERVER3D or PATH)")
@pytest.mark.parametrize("robot_type", ROBOT_TYPES)
def test_evaluate_walks_every_type_on_a_real_server(tmp_path: Path, robot_type: int) -> None:
    gait = _gait_of_type(tmp_path, robot_type)
    res = CliRunner().invoke(main, ["evaluate", str(gait), "--real-server", "--trial-duration", "2", "--json"])
    assert res.exit_code == 0, res.output
    row = json.loads(res.output.strip().splitlines()[-1])
    assert math.isfinite(row["distance_m"]) and row["sim_time_s"] > 0


# --------------------------------------------------------------------------- Dask
@pytest.mark.slow
def test_training_on_dask_walks_the_configured_type_as_the_local_pool_does(tmp_path: Path) -> None:
    pytest.importorskip("distributed")
    import io

    from trainer.runs.config import TrainConfig
    from trainer.runs.training import run_training

    def evaluations(robot_type: int, backend: str) -> list[tuple[list[float], float]]:
        out = tmp_path / f"{backend}{robot_type}"
        cfg = TrainConfig(generations=1, population=3, seed=5, trial_duration_s=1.0, workers=1, final_repeats=1,
                          final_candidates=1, robot_type=robot_type)
        run_training(cfg, out, stream=io.StringIO(), backend=backend)
        rows = [json.loads(line) for line in (out / "evaluations.jsonl").read_text().splitlines() if line.strip()]
        assert load_gait(out / "best.yaml").robot_type == robot_type
        return sorted((r["genes"], r["fitness"]) for r in rows)

    dask = evaluations(3, "dask")
    assert dask == evaluations(3, "local")
    assert dask != evaluations(0, "local")  # the longer legs walk the same genes differently
