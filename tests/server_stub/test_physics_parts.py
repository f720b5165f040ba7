"""The parts behind NaoWorld, each on its own (compile, motors, sensors, contacts, blow-ups, snapshots)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from server_stub.physics.blowup import MAX_SANE_ROBOT_SPEED, BlowUpGuard
from server_stub.physics.compile import compile_world
from server_stub.physics.contacts import touched_robots
from server_stub.physics.motor_bank import MotorBank
from server_stub.physics.params import DEFAULT_PHYSICS
from server_stub.physics.sensors import GRAVITY_M_S2
from server_stub.physics.snapshots import decode_snapshot
from server_stub.physics.world import NaoWorld


def _world_with(*types: int) -> tuple[NaoWorld, list[int]]:
    w = NaoWorld()
    rids = [w.add_robot(t, (2.0 * k, 0.0, 0.385), -90.0) for k, t in enumerate(types)]
    return w, rids


def test_a_compile_gives_every_hinge_a_motor_row_and_keeps_robot_slices_in_order() -> None:
    w, (a, b) = _world_with(0, 4)
    c = compile_world(w._robots, w.substep_s, DEFAULT_PHYSICS, None, w._motors.cmd, w._motors.pending)
    ra, rb = w._robots[a], w._robots[b]
    assert (ra.sl.start, ra.sl.stop, rb.sl.start) == (0, len(ra.names), len(ra.names))
    n = len(ra.names) + len(rb.names)
    assert c.hinge_qadr.shape == c.wrap_idx.shape == c.vmax.shape == (n,)
    assert np.all(np.isnan(c.pending)) and not c.cmd.any()  # a fresh world: nothing pending or in force
    assert np.all(c.model.wrap_prm[c.wrap_idx] == 0.0)


def test_batched_commands_pend_the_same_as_one_by_one() -> None:
    w, (rid,) = _world_with(0)
    r = w._robots[rid]
    one, many = MotorBank(DEFAULT_PHYSICS), MotorBank(DEFAULT_PHYSICS)
    for bank in (one, many):
        bank.cmd, bank.pending = np.zeros(len(r.names)), np.full(len(r.names), np.nan)
        bank.vmax_list = list(w._motors.vmax_list)
    speeds = {"hj1": 100.0, "raj1": -0.5, "hj2": math.nan, "rlj3": 1.0}
    for name, v in speeds.items():
        one.set_one(r, name, v)
    many.set_many(r, speeds)
    assert np.array_equal(one.pending, many.pending, equal_nan=True)
    assert one.pending[r.name_index["hj1"]] == w._motors.vmax_list[r.name_index["hj1"]]  # clamped


def test_gravity_points_down_and_a_resting_robot_feels_it_upwards() -> None:
    assert GRAVITY_M_S2.tolist() == [0.0, 0.0, -9.81]
    w, (rid,) = _world_with(0)
    w.stand_reset(rid, {}, (0.0, 0.0), -90.0, settle_cycles=30)
    assert w.accel_m_s2(rid) == pytest.approx([0.0, 0.0, 9.81], abs=0.3)


def test_a_ball_touching_a_robot_counts_as_a_touch() -> None:
    w, (rid,) = _world_with(0)
    w.stand_reset(rid, {}, (3.0, 3.0), -90.0, settle_cycles=5)  # away from the ball at the centre
    assert touched_robots(w.data, w._geom_robot, w._ball_geom) == set()
    foot = w.body_poses(rid)["rfoot"][:3, 3]
    w.set_ball(pos_m=(foot[0], foot[1] + 0.1, 0.042))
    for _ in range(3):
        w.step_cycle()
    assert touched_robots(w.data, w._geom_robot, w._ball_geom) == {rid}


def test_the_guard_sees_a_nan_or_an_insane_speed_as_a_blow_up() -> None:
    w, (rid,) = _world_with(0)
    guard = BlowUpGuard()
    assert not guard.unstable(w.data, w._robot_dofs)
    w.data.qvel[w._robots[rid].dof_adrs[7]] = np.nan
    assert guard.unstable(w.data, w._robot_dofs)
    for fast in (MAX_SANE_ROBOT_SPEED * 1.01, -MAX_SANE_ROBOT_SPEED * 1.01, np.inf, -np.inf):
        w.data.qvel[w._robots[rid].dof_adrs[7]] = fast
        assert guard.unstable(w.data, w._robot_dofs)
    w.data.qvel[w._robots[rid].dof_adrs[7]] = -MAX_SANE_ROBOT_SPEED  # at the limit: sane
    assert not guard.unstable(w.data, w._robot_dofs)


def test_a_snapshot_only_restores_into_a_world_with_the_same_robots() -> None:
    w, _ = _world_with(0)
    other, _ = _world_with(4)
    state = w.save_state()
    with pytest.raises(ValueError, match="different robots"):
        decode_snapshot(state, other.model, list(other._robots.values()), other._motors.cmd.shape)
    with pytest.raises(ValueError, match="not a NaoWorld state"):
        decode_snapshot(b"junk", w.model, list(w._robots.values()), w._motors.cmd.shape)
