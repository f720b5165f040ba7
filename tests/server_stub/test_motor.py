"""The ODE-like motor: velocity targets reached exactly under 10 N*m, clamped speeds, 0.7.3 stop rule."""

from __future__ import annotations

import math

import numpy as np
import pytest

from agent.robot_types import DEFAULT_MAX_SPEED_RAD_S, MOTOR_MAX_TORQUE_NM
from server_stub.physics.motor import clamp_speeds, resolve_commands
from server_stub.physics.world import NaoWorld


def _joint_rate(world: NaoWorld, rid: int, name: str) -> float:
    m, d = world.model, world.data
    j = m.joint(f"r{rid}_{name}").id
    return float(d.qvel[m.jnt_dofadr[j]])


def test_resolve_commands_accepts_new_commands_only_strictly_inside_the_limits() -> None:
    lo, hi = np.array([-1.0, -1.0, -1.0, -1.0]), np.array([1.0, 1.0, 1.0, 1.0])
    angles = np.array([0.0, 1.0, 1.2, -1.0])
    new = resolve_commands(np.array([2.0, -2.0, -2.0, np.nan]), np.array([5.0, 5.0, 5.0, 5.0]), angles, lo, hi)
    np.testing.assert_array_equal(new, [2.0, 5.0, 5.0, 5.0])


def test_clamp_speeds_limits_both_directions() -> None:
    np.testing.assert_array_equal(clamp_speeds(np.array([20.0, -20.0, 1.0]), np.array([6.0, 6.0, 6.0])), [6, -6, 1])


@pytest.fixture
def airborne() -> tuple[NaoWorld, int]:
    """A robot high above the field: free fall, no contacts, so every joint is a pure motor test."""
    w = NaoWorld()
    return w, w.add_robot(0, (0.0, -5.0, 30.0))


def test_lle3_0_5_held_for_one_second_moves_llj3_by_28_6_deg(airborne: tuple[NaoWorld, int]) -> None:
    """The real server's unit check: (lle3 0.5) turns llj3 by 28.6 deg/s (rad/s in, degrees out)."""
    w, rid = airborne
    w.set_joint_velocity(rid, "llj3", 0.5)
    start = w.joint_angles_deg(rid)["llj3"]
    for _ in range(50):
        w.step_cycle()
    assert w.joint_angles_deg(rid)["llj3"] - start == pytest.approx(math.degrees(0.5), abs=0.05)


def test_lle3_minus_0_5_for_half_a_second_moves_llj3_by_minus_14_3_deg(airborne: tuple[NaoWorld, int]) -> None:
    """(-28.6 deg over a whole second would pass llj3's -25 deg stop.)"""
    w, rid = airborne
    w.set_joint_velocity(rid, "llj3", -0.5)
    for _ in range(25):
        w.step_cycle()
    assert w.joint_angles_deg(rid)["llj3"] == pytest.approx(-math.degrees(0.25), abs=0.05)


def test_a_commanded_20_rad_s_runs_at_the_speed_clamp(airborne: tuple[NaoWorld, int]) -> None:
    w, rid = airborne
    w.set_joint_velocity(rid, "hj1", 20.0)
    for _ in range(3):
        w.step_cycle()
    assert w.joint_velocity_commands(rid)["hj1"] == pytest.approx(DEFAULT_MAX_SPEED_RAD_S)
    assert _joint_rate(w, rid, "hj1") == pytest.approx(DEFAULT_MAX_SPEED_RAD_S, rel=1e-3)


def test_type2_ankle_speeds_clamp_at_their_own_limits() -> None:
    w = NaoWorld()
    rid = w.add_robot(2, (0.0, -5.0, 30.0))
    w.set_joint_velocities(rid, {"llj5": 20.0, "llj6": -20.0})
    cmd = {k: v for k, v in w.joint_velocity_commands(rid).items() if k in ("llj5", "llj6")}
    assert cmd == {"llj5": 0.0, "llj6": 0.0}  # applied only at the next cycle
    w.step_cycle()
    assert w.joint_velocity_commands(rid)["llj5"] == pytest.approx(8.80667)
    assert w.joint_velocity_commands(rid)["llj6"] == pytest.approx(-3.47234)


def test_the_velocity_persists_until_a_new_command(airborne: tuple[NaoWorld, int]) -> None:
    w, rid = airborne
    w.set_joint_velocity(rid, "raj1", 1.0)
    for _ in range(5):
        w.step_cycle()
    assert _joint_rate(w, rid, "raj1") == pytest.approx(1.0, rel=1e-3)
    w.set_joint_velocity(rid, "raj1", 0.0)
    w.step_cycle()
    assert abs(_joint_rate(w, rid, "raj1")) < 1e-3


def test_tracking_under_load_is_within_2_percent_when_the_torque_suffices() -> None:
    """Standing robot lifts its right leg forward and back: hip and knee carry the leg against gravity."""
    w = NaoWorld()
    rid = w.add_robot(0, (0.0, -5.0, 0.385))
    for _ in range(10):
        w.step_cycle()
    checked = 0
    for k in range(40):
        v3 = 1.5 if k < 20 else -1.5
        v4 = -2.0 if k < 20 else 2.0
        w.set_joint_velocities(rid, {"rlj3": v3, "rlj4": v4, "llj3": 0.0})
        w.step_cycle()
        tq = w.motor_torques_nm(rid)
        for name, v in (("rlj3", v3), ("rlj4", v4)):
            if abs(tq[name]) < MOTOR_MAX_TORQUE_NM - 0.1 and k % 20 != 0:
                assert _joint_rate(w, rid, name) == pytest.approx(v, rel=0.02), (k, name)
                checked += 1
            assert abs(tq[name]) <= MOTOR_MAX_TORQUE_NM + 1e-6
    assert checked > 50


def test_a_joint_needing_more_than_10_nm_does_not_reach_its_velocity() -> None:
    """Both hips rolling outward with both feet planted must slide the feet or lift the robot: > 10 N*m."""
    w = NaoWorld()
    rid = w.add_robot(0, (0.0, -5.0, 0.385))
    for _ in range(10):
        w.step_cycle()
    for _ in range(3):
        w.set_joint_velocities(rid, {"llj2": 6.0, "rlj2": -6.0})
        w.step_cycle()
        tq = w.motor_torques_nm(rid)
        assert _joint_rate(w, rid, "llj2") < 0.5 * 6.0
        assert abs(tq["llj2"]) == pytest.approx(MOTOR_MAX_TORQUE_NM, abs=1e-3)
        assert abs(tq["rlj2"]) <= MOTOR_MAX_TORQUE_NM + 1e-6


def test_well_past_its_stop_a_joint_ignores_new_commands_until_it_is_back(airborne: tuple[NaoWorld, int]) -> None:
    w, rid = airborne
    m, d = w.model, w.data
    qadr = m.jnt_qposadr[m.joint(f"r{rid}_hj1").id]
    allowance = w.physics.stop_rule_allowance_deg
    w.set_joint_velocity(rid, "hj1", 2.0)
    w.step_cycle()
    d.qpos[qadr] = math.radians(120.0 + allowance + 2.0)  # pushed well over the +120 deg stop
    w.set_joint_velocity(rid, "hj1", -3.0)
    w.step_cycle()
    assert w.joint_velocity_commands(rid)["hj1"] == 2.0  # ignored: the previous velocity stays
    accepted_after = None
    for k in range(10):
        w.set_joint_velocity(rid, "hj1", -3.0)
        inside = w.joint_angles_deg(rid)["hj1"] < 120.0 + allowance
        w.step_cycle()
        if w.joint_velocity_commands(rid)["hj1"] == -3.0:
            assert inside
            accepted_after = k
            break
    assert accepted_after is not None, "the joint never came back from past its limit"


def test_a_joint_driven_slowly_into_its_stop_takes_the_command_that_brings_it_back(
        airborne: tuple[NaoWorld, int]) -> None:
    """The real server's hard stop (bounce 1) keeps putting a pushed joint back inside its limits, so
    the 0.7.3 stop rule never locks it there: laj2 pushed at -0.5 rad/s into its -1 deg stop for 0.8 s,
    then commanded +1 rad/s for 0.5 s, comes back +25.8 deg on rcssserver3d 0.7.3 (probe
    ``stop_release``). A soft stop holds the joint a degree or two past the limit; without the
    stop rule's allowance every later command would be ignored and the arm would stay stuck."""
    w, rid = airborne
    for _ in range(40):
        w.set_joint_velocity(rid, "laj2", -0.5)
        w.step_cycle()
    pressed = w.joint_angles_deg(rid)["laj2"]
    assert pressed < -1.0  # resting past the stop
    for _ in range(25):
        w.set_joint_velocity(rid, "laj2", 1.0)
        w.step_cycle()
    assert w.joint_angles_deg(rid)["laj2"] - pressed > 20.0


def test_driving_into_a_stop_overshoots_a_little_and_bounces_back(airborne: tuple[NaoWorld, int]) -> None:
    w, rid = airborne
    peak = 0.0
    back_inside = False
    for _ in range(30):
        w.set_joint_velocity(rid, "hj1", 6.0)
        w.step_cycle()
        a = w.joint_angles_deg(rid)["hj1"]
        peak = max(peak, a)
        back_inside = back_inside or (peak > 120.0 and a < 120.0)
    assert 120.0 < peak < 127.0  # the real server overshoots by up to ~6 deg at 6 rad/s
    assert back_inside
