"""The one in-process trial loop (trainer/engines/inprocess.py): the stub's start, timing, perceptions and monitor
view, and the same results, bit for bit, as a trial over sockets on the trainer's own stub."""

from __future__ import annotations

import dataclasses
import gzip
import json
import math
import platform
from pathlib import Path

import mujoco
import numpy as np
import pytest

from agent.field import heading_to_yaw_deg
from agent.gait.gait_file import Gait, gait_to_dict, load_gait, starter_gait_path
from agent.protocol.effectors import hinge_commands, written_speed_limits
from agent.protocol.perception_text import format_gs, template_for_type
from agent.protocol.perceptors import parse_perception
from agent.protocol.sexp import parse
from agent.protocol.timing import CYCLE_S
from agent.robot_types import AGENT_RADIUS_M, ROBOT_TYPES, joint_by_perceptor, joints_for_type
from server_stub.config import StubSettings
from server_stub.physics.world import NaoWorld
from trainer.engines.inprocess import InProcessTrial, MonitorTorsoView, perception_of, wire_speeds
from trainer.trials.trial_spec import PAPER_TRIAL, RUN_TRIAL

STARTER = load_gait(starter_gait_path())
PAPER_RUN = Path(__file__).resolve().parents[2] / "docs" / "paper-ga-calibrated" / "evaluations.jsonl.gz"
WILD = (0.0, -10.0, 40.0, -40.0, -30.0, 0.9)  # falls within a second or two
NAMES = tuple(j.perceptor for j in joints_for_type(0))


def test_the_starter_gait_walks_forward_from_play_on() -> None:
    trial = InProcessTrial(STARTER, RUN_TRIAL.with_duration(3.0))
    trial.start()
    states = list(trial.cycles(3.0))
    assert states[0].game_time_s == pytest.approx(CYCLE_S) and states[-1].game_time_s == pytest.approx(3.0)
    last = states[-1]
    assert not last.fallen
    assert last.distance_m > 0.3  # about 0.28 m/s
    assert abs(last.deviation_m) < last.distance_m


def test_the_start_is_the_stubs_stand_reset_then_one_cycle_without_a_command() -> None:
    trial = InProcessTrial(STARTER, PAPER_TRIAL)
    trial.start(jitter=(0.01, -0.02, 1.5))
    stub = NaoWorld()
    rid = stub.add_robot(0, (0.0, 0.0, AGENT_RADIUS_M))
    x, y = PAPER_TRIAL.start_xy_m
    stub.stand_reset(rid, trial.behaviour.stand_pose_deg(), (x + 0.01, y - 0.02),
                     heading_to_yaw_deg(PAPER_TRIAL.heading_deg + 1.5),
                     settle_cycles=round(PAPER_TRIAL.settle_s / CYCLE_S), ball_pos_m=PAPER_TRIAL.ball_park_m)
    stub.step_cycle()
    np.testing.assert_array_equal(trial.world.torso_pos_m(trial.robot_id), stub.torso_pos_m(rid))
    assert trial.world.joint_angles_deg(trial.robot_id) == stub.joint_angles_deg(rid)
    assert trial.start_xy == (x + 0.01, y - 0.02) and trial.start_heading_deg == PAPER_TRIAL.heading_deg + 1.5
    assert trial.world_model.play_mode == "PlayOn" and trial.world_model.game_time_s == pytest.approx(CYCLE_S)


@pytest.mark.parametrize("walk_cycles", [0, 30])
def test_the_perception_holds_the_numbers_of_the_stubs_perception_text(walk_cycles: int) -> None:
    trial = InProcessTrial(STARTER, PAPER_TRIAL)
    trial.start()
    for _ in range(walk_cycles):
        trial.step(trial.act())
    w, rid = trial.world, trial.robot_id
    mine = perception_of(w, rid, NAMES, 12.34, 0.62, "PlayOn")
    angles = w.joint_angles_deg(rid)
    text = template_for_type(0).frame(12.34, format_gs(0, 0, 0.62, "PlayOn"), (), w.gyro_deg_s(rid).tolist(),
                                      w.accel_m_s2(rid).tolist(), [angles[n] for n in NAMES], "", w.foot_forces(rid))
    parsed = parse_perception(text)
    assert mine.sim_time_s == parsed.sim_time_s
    assert mine.game_state.game_time_s == parsed.game_state.game_time_s  # type: ignore[union-attr]
    assert mine.game_state.play_mode == parsed.game_state.play_mode  # type: ignore[union-attr]
    assert mine.gyro == parsed.gyro and mine.accel == parsed.accel
    assert list(mine.joint_angles_deg.items()) == list(parsed.joint_angles_deg.items())
    assert mine.foot_forces == parsed.foot_forces and mine.foot_forces
    if walk_cycles == 0:
        assert set(mine.foot_forces) == {"lf", "rf"}  # standing on both feet


@pytest.mark.parametrize("robot_type", ROBOT_TYPES)
def test_commands_reach_the_physics_as_the_server_reads_the_agents_effectors(robot_type: int) -> None:
    limits = written_speed_limits(robot_type)
    speeds = {"llj3": 0.123456789, "rlj4": -100.0, "hj1": -0.00001, "laj1": 1.23455,
              "llj5": 1e9, "rlj5": -8.80669, "llj6": 3.47239, "rlj6": -math.inf}
    if robot_type == 4:
        speeds |= {"llj7": 6.13955, "rlj7": -7.0}
    for name in speeds:  # every saturated speed lies past its joint's exact limit
        exact = joint_by_perceptor(robot_type)[name].max_speed_rad_s
        assert limits[name] <= exact < limits[name] + 1e-4
    text = hinge_commands(robot_type, speeds)
    by_effector = {str(e[0]): float(e[1]) for e in parse(text)}
    ours = wire_speeds(limits, speeds)
    assert [ours[n] for n in speeds] == [by_effector[e] for e in by_effector]
    assert ours["hj1"] == 0.0 and str(ours["hj1"]) == "0.0"
    assert ours["llj5"] == limits["llj5"] and ours["rlj6"] == -limits["rlj6"]


def test_a_command_acts_in_the_step_after_the_next() -> None:
    def angle_after(first: dict[str, float]) -> list[float]:
        trial = InProcessTrial(STARTER, PAPER_TRIAL)
        trial.start()
        out = []
        for cmd in (first, {}, {}):
            trial.step(cmd)
            out.append(trial.world_model.joint_angles_deg["hj1"])
        return out

    still, moved = angle_after({}), angle_after({"hj1": 2.0})
    assert still[0] == moved[0]  # the step after the command still runs the previous one
    assert moved[1] > still[1] + 1.0


def test_a_trial_does_not_depend_on_the_trials_before_it() -> None:
    trial = InProcessTrial(STARTER, PAPER_TRIAL.with_duration(2.0))
    first = trial.evaluate(STARTER.genes)
    wild = trial.evaluate(WILD)
    again = trial.evaluate(STARTER.genes)
    assert wild.fell and wild.end_reason == "fell"
    assert again.fitness == pytest.approx(first.fitness, abs=1e-9) and again.end_reason == first.end_reason


@pytest.mark.parametrize("trial_spec", [PAPER_TRIAL.with_duration(3.0), RUN_TRIAL.with_duration(3.0)],
                         ids=["paper", "run"])
def test_leaving_the_feet_out_of_perceptions_no_judge_reads_changes_no_result(trial_spec) -> None:  # type: ignore[no-untyped-def]
    with_feet = InProcessTrial(STARTER, trial_spec)
    lean = InProcessTrial(STARTER, trial_spec, perceive_feet=False)
    for genes in (STARTER.genes, WILD):
        assert lean.evaluate(genes, (0.002, -0.001, 0.3)) == with_feet.evaluate(genes, (0.002, -0.001, 0.3))
    # the run challenge scores the feet: its perceptions keep them; the paper trial's do not
    assert bool(lean.world_model.foot_forces) == lean.judge.reads_foot_forces
    assert with_feet.world_model.foot_forces


@pytest.mark.parametrize("trial_spec", [PAPER_TRIAL.with_duration(3.0), RUN_TRIAL.with_duration(3.0)],
                         ids=["paper", "run"])
def test_in_process_and_socket_trials_are_the_same_on_the_trainers_own_stub(trial_spec) -> None:  # type: ignore[no-untyped-def]
    """Bit for bit (measured: 20 of 20 trials, 10 random Table I gaits and the starter, paper-ga and a
    falling gait, 8 s paper and 6 s run trials, random start jitter)."""

    _assert_in_process_equals_socket(trial_spec, 0)


def test_the_monitor_view_resends_the_torso_only_when_it_moved_and_with_six_digits() -> None:
    view = MonitorTorsoView()
    pose = np.eye(4)
    pose[:3, 3] = (-21.123456789, -20.987654321, 0.3456789)
    assert view.frame(pose) == ((-21.1235, -20.9877, 0.345679), 1.0)  # the full state after a reset
    moved = pose.copy()
    moved[0, 3] += 0.004
    assert view.frame(moved)[0][0] == -21.1235  # not re-sent: no entry moved more than 5 mm
    moved[0, 3] += 0.002
    assert view.frame(moved)[0][0] == -21.1175
    view.full_state()
    assert view.frame(pose)[0][0] == -21.1235


@pytest.mark.skipif(mujoco.__version__ != "4.1.0" or platform.machine() != "x86_64",
                    reason="the committed run's numbers were produced with MuJoCo 4.1.0 on x86_64")
def test_the_in_process_loop_reproduces_the_committed_paper_run_bit_for_bit() -> None:
    """The trials of tests/integration/test_paper_run_reproduces.py (walked on stubs over sockets), in process."""
    with gzip.open(PAPER_RUN, "rt", encoding="utf-8") as fh:
        rows = [json.loads(line) for line in fh]
    walked = [r for r in rows if r.get("worker") != "repeat"]
    picks = [r for r in walked if r["generation"] == 0][:3] + [r for r in walked if r["generation"] == 5][:1]
    trial = InProcessTrial(load_gait(PAPER_RUN.parent / "template.yaml"), PAPER_TRIAL)
    assert [trial.evaluate(r["genes"]).fitness for r in picks] == [r["fitness"] for r in picks]


def _ankle_pitch_commands_rad_s(robot_type: int, genes: tuple[float, ...], duration_s: float) -> list[float]:
    """The ankle pitch speeds (rad/s) the walk of ``genes`` asks for, cycle by cycle, in process."""
    trial = InProcessTrial(STARTER, PAPER_TRIAL, robot_type=robot_type)
    trial.start(Gait.from_genes(genes, STARTER))
    out = []
    for _ in range(round(duration_s / CYCLE_S)):
        cmd = trial.act()
        out += [abs(cmd[n]) for n in ("llj5", "rlj5") if n in cmd]
        trial.step(cmd)
    return out


@pytest.mark.slow
@pytest.mark.parametrize("robot_type", ROBOT_TYPES)
def test_in_process_and_socket_trials_are_the_same_for_every_robot_type(robot_type: int) -> None:
    """Bit for bit, for every hetero type, with a walking and a falling gait; the falling gait asks
    type 2's faster ankle pitch motors for more than they take, so saturated commands are compared too."""

    spec = PAPER_TRIAL.with_duration(3.0)
    if robot_type == 2:
        limit = written_speed_limits(2)["llj5"]
        assert max(_ankle_pitch_commands_rad_s(2, WILD, 3.0)) > limit  # the walk asks past the limit
    _assert_in_process_equals_socket(spec, robot_type)


def _assert_in_process_equals_socket(trial_spec, robot_type: int) -> None:  # type: ignore[no-untyped-def]
    """The starter and the falling WILD gait, from one jittered start: the in-process trial equals
    the socket trial on a stub process bit for bit (but the wall time)."""
    from trainer.engines.session import TrialSession
    from trainer.workers.worker import WorkerSpec

    session = TrialSession(WorkerSpec(trial=trial_spec, gait_template=gait_to_dict(STARTER), robot_type=robot_type,
                                      stub=StubSettings()))
    in_process = InProcessTrial(STARTER, trial_spec, robot_type=robot_type)
    try:
        for genes in (STARTER.genes, WILD):
            sock = session.evaluate(genes, (0.002, -0.001, 0.3))
            ours = in_process.evaluate(genes, (0.002, -0.001, 0.3))
            assert ours == dataclasses.replace(sock, wall_time_s=0.0)
    finally:
        session.close()
