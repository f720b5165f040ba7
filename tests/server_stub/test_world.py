"""NaoWorld: standing, sensors, robots in and out, state save/restore, field geometry."""

from __future__ import annotations

import math

import numpy as np
import pytest

from agent.robot_types import TOTAL_MASS_KG, TYPE_GEOMETRY, joints_for_type
from server_stub.physics.world import NaoWorld

WEIGHT_N = TOTAL_MASS_KG * 9.81
PARTS_TYPE0 = [
    "torso", "neck", "head", "rshoulder", "rupperarm", "relbow", "rlowerarm", "lshoulder", "lupperarm", "lelbow",
    "llowerarm", "rhip1", "rhip2", "rthigh", "rshank", "rankle", "rfoot", "lhip1", "lhip2", "lthigh", "lshank",
    "lankle", "lfoot",
]


def _settle(w: NaoWorld, cycles: int) -> None:
    for _ in range(cycles):
        w.step_cycle()


def test_type0_settles_near_0_383_m_after_a_drop_from_0_4_m() -> None:
    w = NaoWorld()
    rid = w.add_robot(0, (0.0, -5.0, 0.4))
    _settle(w, 100)
    assert w.torso_pos_m(rid)[2] == pytest.approx(0.3829, abs=0.002)  # real server: 0.3829


@pytest.mark.parametrize("robot_type", range(5))
def test_each_type_stands_at_its_zero_pose_height(robot_type: int) -> None:
    h = TYPE_GEOMETRY[robot_type].standing_torso_height_m
    w = NaoWorld()
    rid = w.add_robot(robot_type, (0.0, -5.0, h))
    _settle(w, 50)
    z = w.torso_pos_m(rid)[2]
    assert h - 0.005 < z < h  # sinks a few mm into the soft contact, like ODE's surface layer + CFM


def test_robot_stands_5_s_with_zero_commands_with_little_creep() -> None:
    w = NaoWorld()
    rid = w.add_robot(0, (0.0, -5.0, 0.385))
    _settle(w, 250)
    angles = w.joint_angles_deg(rid)
    assert max(abs(a) for a in angles.values()) < 0.5
    assert w.body_poses(rid)["torso"][2, 2] > 0.999  # upright


def test_foot_forces_sum_to_the_weight_when_standing() -> None:
    w = NaoWorld()
    rid = w.add_robot(0, (0.0, -5.0, 0.385))
    _settle(w, 50)
    ff = w.foot_forces(rid)
    assert set(ff) == {"lf", "rf"}
    total = sum(f for _, f in ff.values())
    assert total[2] == pytest.approx(WEIGHT_N, rel=0.01)
    assert abs(total[0]) < 0.5 and abs(total[1]) < 0.5
    for centre, _ in ff.values():
        assert abs(centre[0]) < 0.04 and abs(centre[1]) < 0.08  # inside the 0.08 x 0.16 sole
        assert centre[2] == pytest.approx(-0.01, abs=0.003)  # on the sole


def test_type4_reports_toe_forces_lf1_rf1() -> None:
    w = NaoWorld()
    rid = w.add_robot(4, (0.0, -5.0, 0.385))
    _settle(w, 50)
    ff = w.foot_forces(rid)
    assert set(ff) == {"lf", "rf", "lf1", "rf1"}
    assert sum(f[2] for _, f in ff.values()) == pytest.approx(WEIGHT_N, rel=0.01)


def test_feet_in_the_air_report_no_force() -> None:
    w = NaoWorld()
    rid = w.add_robot(0, (0.0, -5.0, 3.0))
    _settle(w, 3)
    assert w.foot_forces(rid) == {}


def test_accelerometer_reads_plus_g_at_rest_and_zero_in_free_fall() -> None:
    w = NaoWorld()
    rest = w.add_robot(0, (0.0, -5.0, 0.385))
    fall = w.add_robot(0, (3.0, -5.0, 20.0))
    _settle(w, 50)
    np.testing.assert_allclose(w.accel_m_s2(rest), [0.0, 0.0, 9.81], atol=0.05)
    np.testing.assert_allclose(w.accel_m_s2(fall), [0.0, 0.0, 0.0], atol=1e-6)


def test_accelerometer_lags_one_cycle_like_the_pre_physics_sample() -> None:
    w = NaoWorld()
    rid = w.add_robot(0, (0.0, -5.0, 20.0))
    w.step_cycle()
    # first sample was taken before any motion: velocity 0 -> 0, so it reads +g although falling
    np.testing.assert_allclose(w.accel_m_s2(rid), [0.0, 0.0, 9.81], atol=1e-9)
    w.step_cycle()
    np.testing.assert_allclose(w.accel_m_s2(rid), [0.0, 0.0, 0.0], atol=1e-6)


def test_gyro_is_zero_at_rest_and_in_the_torso_frame() -> None:
    w = NaoWorld()
    rid = w.add_robot(0, (0.0, -5.0, 20.0), yaw_deg=-90.0)
    d, m = w.data, w.model
    root = m.jnt_dofadr[m.joint(f"r{rid}_root").id]
    np.testing.assert_allclose(w.gyro_deg_s(rid), 0.0, atol=1e-9)
    d.qvel[root + 3 : root + 6] = [0.0, 0.0, 1.0]  # yaw rate 1 rad/s about the torso z axis
    np.testing.assert_allclose(w.gyro_deg_s(rid), [0.0, 0.0, math.degrees(1.0)], atol=1e-9)


def test_body_poses_list_every_simspark_part_at_the_zero_pose_layout() -> None:
    w = NaoWorld()
    rid = w.add_robot(0, (1.0, 2.0, 0.385), yaw_deg=-90.0)
    poses = w.body_poses(rid)
    assert list(poses) == PARTS_TYPE0
    torso = poses["torso"]
    np.testing.assert_allclose(torso[:3, 3], [1.0, 2.0, 0.385], atol=1e-9)
    np.testing.assert_allclose(torso[:3, 1], [1.0, 0.0, 0.0], atol=1e-9)  # yaw -90: robot's forward = +x
    # right foot: 0.055 m to the robot's right (-y in the world after yaw -90), 0.375 m down
    np.testing.assert_allclose(poses["rfoot"][:3, 3], [1.0 + 0.025, 2.0 - 0.055, 0.385 - 0.375], atol=1e-9)
    assert "rtoe" in w.body_poses(w.add_robot(4, (5.0, 5.0, 0.385)))


def test_joint_names_and_type_per_robot() -> None:
    w = NaoWorld()
    a, b = w.add_robot(0, (0, -5, 0.385)), w.add_robot(4, (2, -5, 0.385))
    assert w.joint_names(a) == tuple(j.perceptor for j in joints_for_type(0))
    assert w.joint_names(b)[-1] == "llj7"
    assert (w.robot_type(a), w.robot_type(b)) == (0, 4)
    with pytest.raises(KeyError):
        w.set_joint_velocity(a, "llj7", 1.0)
    with pytest.raises(KeyError):
        w.joint_names(99)


def test_place_robot_moves_rigidly_keeps_joint_angles_and_zeroes_velocities() -> None:
    w = NaoWorld()
    rid = w.add_robot(0, (0.0, -5.0, 0.385))
    w.set_joint_velocity(rid, "raj1", -3.0)
    _settle(w, 5)
    before = w.joint_angles_deg(rid)
    quat_before = w.torso_quat_wxyz(rid)
    w.place_robot(rid, (4.0, 3.0, 0.5))
    np.testing.assert_allclose(w.torso_pos_m(rid), [4.0, 3.0, 0.5])
    np.testing.assert_allclose(w.torso_quat_wxyz(rid), quat_before)
    assert w.joint_angles_deg(rid) == before
    dofs = w._robot(rid).dof_adrs  # noqa: SLF001 - white-box check of the velocities
    assert not np.any(w.data.qvel[dofs])
    w.place_robot(rid, (4.0, 3.0, 0.5), yaw_deg=90.0)
    np.testing.assert_allclose(w.body_poses(rid)["torso"][:3, 1], [-1.0, 0.0, 0.0], atol=1e-9)


def test_two_robots_share_a_world_and_collide_with_each_other_not_themselves() -> None:
    w = NaoWorld()
    a = w.add_robot(0, (0.0, -5.0, 0.385))
    b = w.add_robot(0, (0.0, -5.0, 1.0))  # b drops onto a's head
    m, d = w.model, w.data
    pair_seen = False
    for _ in range(30):
        w.step_cycle()
        for k in range(d.ncon):
            b1 = m.body(m.geom_bodyid[d.contact.geom1[k]]).name
            b2 = m.body(m.geom_bodyid[d.contact.geom2[k]]).name
            p1, p2 = b1.split("_")[0], b2.split("_")[0]
            if b1 != "world" and b2 != "world" and b1 != "ball" and b2 != "ball":
                assert p1 != p2, (b1, b2)  # no self-collision
                pair_seen = True
    assert pair_seen
    assert w.torso_pos_m(b)[2] > 0.5  # b rests on a instead of passing through
    assert w.robot_ids == (a, b)


def test_a_full_game_of_22_robots_fits_in_one_world_and_stands() -> None:
    w = NaoWorld()
    rids = [w.add_robot(0, (-10.0 + (i % 11) * 2.0, -6.0 + (i // 11) * 12.0, 0.385)) for i in range(22)]
    _settle(w, 25)
    assert len(w.robot_ids) == 22
    heights = [float(w.torso_pos_m(r)[2]) for r in rids]
    assert min(heights) == pytest.approx(0.3829, abs=0.003)
    assert max(heights) == pytest.approx(0.3829, abs=0.003)


def test_no_self_collision_when_a_knee_folds_fully() -> None:
    w = NaoWorld()
    rid = w.add_robot(0, (0.0, -5.0, 5.0))
    m, d = w.model, w.data
    lowest = 0.0
    for _ in range(30):
        w.set_joint_velocities(rid, {"rlj4": -6.0, "raj2": 6.0, "raj1": -6.0})
        w.step_cycle()
        lowest = min(lowest, w.joint_angles_deg(rid)["rlj4"])
        assert d.ncon == 0 or all(
            "r0_" not in m.geom(int(g)).name for g in np.concatenate([d.contact.geom1, d.contact.geom2])
        )
    assert lowest < -125.0  # folded to the -130 deg stop: the shank passed through the thigh


def test_remove_robot_keeps_the_other_robots_state() -> None:
    w = NaoWorld()
    a = w.add_robot(0, (0.0, -5.0, 0.385))
    b = w.add_robot(2, (3.0, -5.0, 0.385))
    w.set_joint_velocity(b, "laj1", -1.0)
    _settle(w, 10)
    angles, pos, quat = w.joint_angles_deg(b), w.torso_pos_m(b), w.torso_quat_wxyz(b)
    cmd, acc, t = w.joint_velocity_commands(b), w.accel_m_s2(b), w.sim_time_s
    w.remove_robot(a)
    assert w.robot_ids == (b,)
    assert w.joint_angles_deg(b) == angles
    np.testing.assert_array_equal(w.torso_pos_m(b), pos)
    np.testing.assert_array_equal(w.torso_quat_wxyz(b), quat)
    assert w.joint_velocity_commands(b) == cmd
    np.testing.assert_array_equal(w.accel_m_s2(b), acc)
    assert w.sim_time_s == t
    w.step_cycle()
    assert w.joint_angles_deg(b)["laj1"] == pytest.approx(angles["laj1"] - math.degrees(0.02), abs=0.01)
    with pytest.raises(KeyError):
        w.remove_robot(a)


def _trajectory(w: NaoWorld, rid: int, cycles: int) -> np.ndarray:
    out = []
    for k in range(cycles):
        w.set_joint_velocities(rid, {"rlj3": 2.0 * math.sin(0.3 * k), "llj3": -2.0 * math.sin(0.3 * k), "hj1": 1.0})
        w.step_cycle()
        out.append(np.concatenate([w.data.qpos, w.data.qvel, w.accel_m_s2(rid)]))
    return np.array(out)


def test_save_and_restore_replay_the_identical_trajectory() -> None:
    w = NaoWorld()
    rid = w.add_robot(0, (0.0, -5.0, 0.4))
    _trajectory(w, rid, 20)
    state = w.save_state()
    t0 = w.sim_time_s
    first = _trajectory(w, rid, 40)
    w.restore_state(state)
    assert w.sim_time_s == t0
    second = _trajectory(w, rid, 40)
    np.testing.assert_array_equal(first, second)


def _one_cycle(w: NaoWorld, rid: int, state: bytes, speeds: dict[str, float], predict: bool, tol: float) -> np.ndarray:
    w.restore_state(state)
    w.predict_warm_start = predict
    w.model.opt.tolerance = tol
    w.model.opt.iterations = 50 if tol >= 1e-8 else 1000
    w.set_joint_velocities(rid, speeds)
    w.step_cycle()
    return w.data.qvel.copy()


def test_the_warm_start_from_new_commands_reaches_the_converged_solution() -> None:
    # It only changes where the solver starts: each cycle, with the prediction on, ends where a
    # solve to a 1e-15 tolerance ends (within the default tolerance's reach).
    w = NaoWorld()
    rid = w.add_robot(0, (0.0, -5.0, 0.385))
    worst = 0.0
    for k in range(60):
        state = w.save_state()
        speeds = {"rlj3": 3.0 * math.sin(0.4 * k), "llj3": -3.0 * math.sin(0.4 * k),
                  "rlj4": -2.0 * math.cos(0.4 * k), "llj4": 2.0 * math.cos(0.4 * k), "raj1": 1.0}
        converged = _one_cycle(w, rid, state, speeds, predict=False, tol=1e-15)
        predicted = _one_cycle(w, rid, state, speeds, predict=True, tol=1e-8)
        worst = max(worst, float(np.max(np.abs(predicted - converged)) / np.max(np.abs(converged))))
    assert worst < 5e-3  # one 20 ms step per cycle: the tolerance-level difference is larger than at 2 ms


def test_restore_state_rejects_foreign_or_broken_states() -> None:
    w = NaoWorld()
    w.add_robot(0, (0.0, -5.0, 0.4))
    other = NaoWorld()
    with pytest.raises(ValueError):
        w.restore_state(other.save_state())
    with pytest.raises(ValueError):
        w.restore_state(b"not a state")


def test_ball_can_be_moved_and_pushed_and_the_goal_back_wall_stops_it() -> None:
    w = NaoWorld()
    w.set_ball(pos_m=(-14.0, 0.0, 0.042))
    np.testing.assert_allclose(w.ball_pos_m, [-14.0, 0.0, 0.042])
    w.set_ball(vel_m_s=(-4.0, 0.0, 0.0))
    min_x = 0.0
    for _ in range(100):
        w.step_cycle()
        min_x = min(min_x, w.ball_pos_m[0])
    assert min_x - 0.042 > -15.60  # stopped by the back wall (0.04 m thick, inner face x = -15.56)
    assert min_x < -15.4  # it did enter the goal
    assert w.ball_pos_m[0] > min_x  # and bounced back


def test_border_wall_stops_a_ball_at_x_24_49() -> None:
    w = NaoWorld()
    w.set_ball(pos_m=(23.0, 0.0, 0.042), vel_m_s=(5.0, 0.0, 0.0))
    max_x = 0.0
    for _ in range(100):
        w.step_cycle()
        max_x = max(max_x, w.ball_pos_m[0])
    # inner face of the 1 m wall at x = 24.99; at the 20 ms step a 5 m/s ball presses ~1 cm into it (as in ODE)
    assert 24.0 < max_x < 24.52


def test_cycle_must_be_a_multiple_of_the_substep() -> None:
    with pytest.raises(ValueError):
        NaoWorld(substep_s=0.003)
    assert NaoWorld(substep_s=0.002).sim_time_s == 0.0


def test_all_joints_swinging_at_6_rad_s_into_their_stops_stay_finite_without_recovery() -> None:
    """Formerly 'Nan, Inf or huge value in QACC' within 0.2 s (stops too stiff and underdamped for the substep)."""
    w = NaoWorld()
    rid = w.add_robot(0, (0.0, -5.0, 0.385))
    names = w.joint_names(rid)
    for k in range(75):
        w.set_joint_velocities(rid, {n: 6.0 * math.sin(math.pi * k * 0.02 + 0.7 * i) for i, n in enumerate(names)})
        w.step_cycle()
    assert np.all(np.isfinite(w.data.qpos)) and np.all(np.isfinite(w.data.qvel))
    assert w.recoveries == 0


def test_a_blown_up_robot_is_restored_with_zero_velocity_and_the_others_are_untouched() -> None:
    w = NaoWorld()
    bad = w.add_robot(0, (0.0, -5.0, 0.385))
    good = w.add_robot(0, (2.0, -5.0, 0.385))
    _settle(w, 10)
    before = w.torso_pos_m(bad)
    dof = w.model.jnt_dofadr[w.model.joint(f"r{bad}_rlj4").id]
    w.data.qvel[dof] = 1e12  # a numerical blow-up in the making
    w.step_cycle()
    assert w.recoveries == 1
    assert np.all(np.isfinite(w.data.qpos)) and np.all(np.isfinite(w.data.qvel))
    np.testing.assert_allclose(w.torso_pos_m(bad), before, atol=1e-3)
    assert w.torso_pos_m(good)[2] == pytest.approx(0.3845, abs=0.002)
    _settle(w, 20)
    assert w.recoveries == 1 and w.body_poses(bad)["torso"][2, 2] > 0.99


def test_stand_reset_gives_the_same_state_after_a_blow_up_as_on_a_fresh_world() -> None:
    import mujoco

    def settled(world: NaoWorld, rid: int) -> bytes:
        world.stand_reset(rid, {"llj3": 10.0, "rlj3": 10.0, "llj4": -20.0, "rlj4": -20.0, "llj5": 10.0,
                                "rlj5": 10.0, "raj1": -90.0, "laj1": -90.0}, (-21.0, -21.0), -45.0, settle_cycles=10)
        for _ in range(20):
            world.step_cycle()
        return world.data.qpos.tobytes()

    fresh = NaoWorld()
    a = settled(fresh, fresh.add_robot(0, (0.0, 0.0, 0.4)))
    used = NaoWorld()
    rid = used.add_robot(0, (0.0, 0.0, 0.4))
    used.data.warning[mujoco.mjtWarning.mjWARN_BADQACC].number += 1  # as after a recovered blow-up
    used.step_cycle()  # the world notices and recovers once
    before = used.recoveries
    b = settled(used, rid)
    assert used.recoveries == before  # the reset does not look like a new blow-up
    assert a == b


def test_the_per_cycle_readers_give_the_numbers_of_the_array_readers() -> None:
    w = NaoWorld()
    rid = w.add_robot(0, (0.0, -5.0, 0.4))
    w.add_robot(2, (1.0, -5.0, 0.4))
    w.set_joint_velocities(rid, {"llj3": 1.0, "rlj4": -0.5})
    _settle(w, 7)
    assert w.joint_angles_deg_list(rid) == list(w.joint_angles_deg(rid).values())
    assert w.torso_pose_list(rid) == [*w.torso_pos_m(rid).tolist(), *w.torso_quat_wxyz(rid).tolist()]
    for k in range(len(w.body_part_names(rid))):
        assert w.body_part_pose_list(rid, k) == w.body_part_pose(rid, k).ravel().tolist()


def test_index_view_is_a_slice_only_for_evenly_spaced_increasing_runs() -> None:
    from server_stub.physics.robot import index_view

    a = np.arange(100.0)
    for idx in ([3, 4, 5, 6], [1, 3, 5], [7], [2, 3, 5], [5, 4, 3], [4, 4]):
        ix = np.array(idx, dtype=np.intp)
        view = index_view(ix)
        assert isinstance(view, slice) == (idx in ([3, 4, 5, 6], [1, 3, 5], [7]))
        assert a[view].tolist() == a[ix].tolist()
    assert index_view(np.zeros(0, dtype=np.intp)).size == 0
