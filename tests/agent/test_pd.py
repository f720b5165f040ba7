"""PD control (agent/control/pd.py): law, clamping, stop avoidance, delay compensation."""

from __future__ import annotations

import math

import numpy as np
import pytest

from agent.control.pd import (
    PdController,
    clamp_target_deg,
    limit_speed_rad_s,
    pd_speed_rad_s,
    predict_angle_deg,
)
from agent.robot_types import DEFAULT_MAX_SPEED_RAD_S, joint_by_perceptor


def test_proportional_law_is_in_rad_per_s_from_degrees() -> None:
    v = pd_speed_rad_s(10.0, 0.0, 0.0, 0.0, 20.0, 0.0)
    assert v == pytest.approx(20.0 * math.radians(10.0))
    v = pd_speed_rad_s(0.0, 30.0, 0.0, 10.0, 0.0, 0.5)
    assert v == pytest.approx(0.5 * math.radians(20.0))


def test_speed_is_clamped_to_the_joints_max_speed() -> None:
    pd = PdController(robot_type=0, stop_guard_deg=None)
    assert pd.speed("llj3", 90.0, 0.0, 0.0, 0.0) == pytest.approx(DEFAULT_MAX_SPEED_RAD_S)
    assert pd.speed("llj3", -20.0, 0.0, 60.0, 0.0) == pytest.approx(-DEFAULT_MAX_SPEED_RAD_S)
    pd2 = PdController(robot_type=2, stop_guard_deg=None)
    ankle_roll = joint_by_perceptor(2)["llj6"].max_speed_rad_s
    assert pd2.speed("llj6", 20.0, 0.0, -20.0, 0.0) == pytest.approx(ankle_roll)


def test_targets_are_clamped_inside_the_range_with_a_margin() -> None:
    assert clamp_target_deg(10.0, -130.0, 1.0, 1.0) == 0.0
    assert clamp_target_deg(-200.0, -130.0, 1.0, 1.0) == -129.0
    assert clamp_target_deg(-50.0, -130.0, 1.0, 1.0) == -50.0
    pd = PdController()
    # a target above the knee's 1 deg stop aims at 0 deg, so a knee at 0 gets no command
    assert pd.speed("llj4", 20.0, 0.0, 0.0, 0.0) == 0.0


def test_never_pushes_a_joint_at_or_over_its_stop_further() -> None:
    for guard in (None, 0.5):
        v = limit_speed_rad_s(3.0, 1.0, 1.0, -130.0, 1.0, 6.0, 0.02, guard)
        assert v <= 0.0
        v = limit_speed_rad_s(3.0, 7.0, 7.0, -130.0, 1.0, 6.0, 0.02, guard)  # overshoot past the stop
        assert v <= 0.0
        v = limit_speed_rad_s(-3.0, -131.0, -131.0, -130.0, 1.0, 6.0, 0.02, guard)
        assert v >= 0.0
    # pulling away from a stop is allowed
    assert limit_speed_rad_s(-3.0, 1.0, 1.0, -130.0, 1.0, 6.0, 0.02, None) == -3.0


def test_speed_is_limited_so_the_step_does_not_reach_the_stop() -> None:
    # 5 deg below the max, a full-speed command would cross it within one 0.02 s step
    v = limit_speed_rad_s(6.0, 95.0, 95.0, -25.0, 100.0, 6.1395, 0.02, 0.5)
    end = 95.0 + math.degrees(v) * 0.02
    assert end == pytest.approx(99.5)
    assert end < 100.0


def test_prediction_uses_the_command_in_flight() -> None:
    assert predict_angle_deg(10.0, 50.0, 0.02) == pytest.approx(11.0)
    pd = PdController()
    # the previous command (in flight for the next step) will already carry the joint to the target
    in_flight = math.radians(50.0)
    v = pd.speed("llj3", 11.0, 0.0, 10.0, 0.0, in_flight_rad_s=in_flight)
    assert v == pytest.approx(0.0, abs=1e-12)
    # without it, the measured rate is used
    assert pd.speed("llj3", 11.0, 0.0, 10.0, 50.0) == pytest.approx(0.0, abs=1e-12)
    assert pd.speed("llj3", 11.0, 0.0, 10.0, 0.0) > 0.0


def _simulate(delay_compensated: bool, kp: float, steps: int = 300) -> float:
    """Velocity-motor joint with the server's one-cycle pipeline delay tracking a sinusoid."""
    dt = 0.02
    w = 0.4 / dt  # rad/s
    pd = PdController(default_gains=(kp, 0.0), stop_guard_deg=None)
    angle = 10.0
    applied = 0.0  # command acting in the current step
    in_flight = 0.0  # reply to the previous perception, acts in the next step
    errs = []
    for j in range(steps):
        t = j * dt
        lead = 2 if delay_compensated else 0
        target = 30.0 + 10.0 * math.sin(w * (t + lead * dt))
        cmd = pd.speed("llj3", target, 0.0, angle, 0.0, in_flight if delay_compensated else None)
        # physics step j+1 uses the command in flight; ours acts one step later
        applied, in_flight = in_flight, cmd
        angle += math.degrees(applied) * dt
        if j > 100:
            errs.append(angle - (30.0 + 10.0 * math.sin(w * (t + dt))))
    return math.sqrt(sum(e * e for e in errs) / len(errs))


def test_delay_compensation_tracks_better_and_stays_stable_at_high_gain() -> None:
    assert _simulate(True, 20.0) < _simulate(False, 20.0)
    # the deadbeat gain 1/dt tracks exactly with compensation, not without
    assert _simulate(True, 50.0) < 1e-6
    assert _simulate(False, 50.0) > 1.0


def test_controller_skips_joints_the_perception_lacks_and_unknown_names() -> None:
    pd = PdController()
    out = pd.speeds({"llj3": 10.0, "llj7": 5.0, "xx": 1.0}, {}, {"llj3": 0.0}, {})
    assert set(out) == {"llj3"}


def test_group_gains_override_the_default() -> None:
    pd = PdController(default_gains=(20.0, 0.0), gains={"knee": (5.0, 0.0)})
    assert pd.speed("llj4", -10.0, 0.0, 0.0, 0.0) == pytest.approx(5.0 * math.radians(-10.0))
    assert pd.speed("llj3", 10.0, 0.0, 0.0, 0.0) == pytest.approx(20.0 * math.radians(10.0))


def test_the_batched_loop_gives_what_the_per_joint_law_gives() -> None:
    rng = np.random.default_rng(3)
    joints = joint_by_perceptor(0)
    names = ["llj3", "llj4", "llj5", "rlj2", "raj1"]
    lo = np.array([joints[n].min_deg for n in names])
    hi = np.array([joints[n].max_deg for n in names])
    pd = PdController(default_gains=(20.0, 0.1), gains={"arm": (8.0, 0.05)})
    for k in range(200):
        tgt = dict(zip(names, rng.uniform(lo - 20, hi + 20).tolist(), strict=True))
        ang = dict(zip(names, rng.uniform(lo - 5, hi + 5).tolist(), strict=True))
        rate = dict(zip(names, rng.uniform(-300, 300, len(names)).tolist(), strict=True))
        trate = dict(zip(names, rng.uniform(-300, 300, len(names)).tolist(), strict=True))
        in_flight = None if k % 2 else dict(zip(names, rng.uniform(-6, 6, len(names)).tolist(), strict=True))
        batch = pd.speeds(tgt, trate, ang, rate, in_flight)
        assert list(batch) == names
        for n in names:
            one = pd.speed(n, tgt[n], trate[n], ang[n], rate[n], None if in_flight is None else in_flight[n])
            assert batch[n] == one
