"""Physics settings (``PhysicsParams``) and the emulation of ODE's auto-disable."""

from __future__ import annotations

import mujoco
import pytest

from agent.behaviours.stand import stand_pose_deg
from server_stub.physics.model import build_scene
from server_stub.physics.params import DEFAULT_PHYSICS, parse_physics_overrides
from server_stub.physics.world import NaoWorld


def test_overrides_are_typed_and_typos_named() -> None:
    p = parse_physics_overrides(["impratio=0.5", "contact_solref=0.03 1", "auto_disable=off"])
    assert p.impratio == 0.5 and p.contact_solref == (0.03, 1.0) and p.auto_disable is False
    assert p.differences() == {"impratio": 0.5, "contact_solref": (0.03, 1.0), "auto_disable": False}
    with pytest.raises(ValueError, match="unknown physics setting 'impratoi'.*impratio"):
        parse_physics_overrides(["impratoi=1"])
    with pytest.raises(ValueError, match="2 numbers"):
        parse_physics_overrides(["contact_solref=0.02"])
    with pytest.raises(ValueError, match="positive"):
        parse_physics_overrides(["impratio=0"])


def test_the_settings_reach_the_compiled_model() -> None:
    m = mujoco.MjModel.from_xml_string(build_scene((), physics=DEFAULT_PHYSICS.replace(impratio=0.25,
                                                                                           noslip_iterations=3)))
    assert m.opt.impratio == pytest.approx(0.25) and m.opt.noslip_iterations == 3


def _standing_world(**physics: object) -> tuple[NaoWorld, int]:
    w = NaoWorld(physics=DEFAULT_PHYSICS.replace(**physics))
    rid = w.add_robot(0, (0.0, 0.0, 0.4), -90.0)
    w.stand_reset(rid, stand_pose_deg(0), (0.0, 0.0), -90.0, settle_cycles=150)
    return w, rid


def test_a_robot_at_rest_falls_asleep_and_hangs_where_a_move_puts_it() -> None:
    w, rid = _standing_world()
    assert w.is_asleep(rid)
    w.place_robot(rid, (1.0, 2.0, 0.6), -90.0)
    for _ in range(50):
        w.step_cycle()
    assert w.torso_pos_m(rid)[2] == pytest.approx(0.6, abs=1e-9)
    w.set_joint_velocity(rid, "hj1", 0.1)  # any non-zero command wakes it (ODE's hinge effector)
    for _ in range(50):
        w.step_cycle()
    assert not w.is_asleep(rid) or w.torso_pos_m(rid)[2] < 0.45
    assert w.torso_pos_m(rid)[2] < 0.45


def test_zero_commands_do_not_wake_a_sleeping_robot_and_sleep_survives_save_restore() -> None:
    w, rid = _standing_world()
    w.place_robot(rid, (0.0, 0.0, 0.5), -90.0)
    state = w.save_state()
    w.set_joint_velocities(rid, {"hj1": 0.0, "llj3": 0.0})
    w.step_cycle()
    assert w.is_asleep(rid) and w.torso_pos_m(rid)[2] == pytest.approx(0.5)
    w.set_joint_velocity(rid, "hj1", 1.0)
    w.step_cycle()
    assert not w.is_asleep(rid)
    w.restore_state(state)
    assert w.is_asleep(rid)


def test_without_auto_disable_a_placed_robot_drops() -> None:
    w, rid = _standing_world(auto_disable=False)
    assert not w.is_asleep(rid)
    w.place_robot(rid, (0.0, 0.0, 0.6), -90.0)
    for _ in range(50):
        w.step_cycle()
    assert w.torso_pos_m(rid)[2] < 0.45


def test_the_stop_rule_allowance_lets_a_joint_resting_just_past_its_stop_take_commands() -> None:
    import math

    for allowance, taken in ((0.0, False), (5.0, True)):
        w = NaoWorld(physics=DEFAULT_PHYSICS.replace(stop_rule_allowance_deg=allowance))
        rid = w.add_robot(0, (0.0, 0.0, 1.0))
        qadr = w.model.jnt_qposadr[w.model.joint(f"r{rid}_hj1").id]
        w.data.qpos[qadr] = math.radians(122.0)  # 2 deg past the +120 stop
        w.set_joint_velocity(rid, "hj1", -1.0)
        w.step_cycle()
        assert (w.joint_velocity_commands(rid)["hj1"] == -1.0) is taken
