"""The ``World`` protocol: the MuJoCo world and the test fake both implement all of it, alike."""

from __future__ import annotations

import inspect

import numpy as np
import pytest
from stub_fake_world import FakeWorld

from server_stub.physics.world import NaoWorld
from server_stub.world_protocol import World

_MEMBERS = sorted(name for name in vars(World) if not name.startswith("_"))


def test_the_protocol_lists_what_the_server_monitor_and_vision_use() -> None:
    assert {"body_pose_array", "body_part_names", "joint_angles_rad", "joint_names", "ball_pose",
            "set_joint_velocities", "stand_reset", "save_state", "restore_state"} <= set(_MEMBERS)


@pytest.mark.parametrize("cls", [NaoWorld, FakeWorld])
def test_both_worlds_are_worlds(cls: type) -> None:
    assert isinstance(cls(), World)


@pytest.mark.parametrize("cls", [NaoWorld, FakeWorld])
@pytest.mark.parametrize("name", _MEMBERS)
def test_each_member_has_the_protocols_kind_and_parameters(cls: type, name: str) -> None:
    want = inspect.getattr_static(World, name)
    got = inspect.getattr_static(cls, name)
    if isinstance(want, property):
        assert isinstance(got, property), f"{cls.__name__}.{name} must be a property"
        return
    want_params = list(inspect.signature(want).parameters.values())
    got_params = list(inspect.signature(got).parameters.values())
    assert [(p.name, p.default) for p in got_params] == [(p.name, p.default) for p in want_params]


@pytest.mark.parametrize("cls", [NaoWorld, FakeWorld])
def test_the_ball_pose_is_its_centre_with_a_rotation(cls: type) -> None:
    world = cls()
    world.set_ball(pos_m=(1.0, -2.0, 0.042))
    pose = world.ball_pose()
    assert pose.shape == (4, 4)
    assert np.array_equal(pose[:3, 3], world.ball_pos_m)
    assert np.allclose(pose[:3, :3] @ pose[:3, :3].T, np.eye(3))
    assert np.array_equal(pose[3], [0.0, 0.0, 0.0, 1.0])


def test_the_mujoco_balls_pose_turns_as_it_rolls() -> None:
    world = NaoWorld()
    world.set_ball(pos_m=(0.0, 0.0, 0.042), vel_m_s=(1.0, 0.0, 0.0))
    for _ in range(25):
        world.step_cycle()
    rot = world.ball_pose()[:3, :3]
    assert not np.allclose(rot, np.eye(3), atol=1e-3)  # rolling along +x turns it about +y
    assert abs(rot[1, 1]) == pytest.approx(1.0, abs=1e-6)


@pytest.mark.parametrize("cls", [NaoWorld, FakeWorld])
def test_pose_arrays_follow_the_part_names_and_agree_with_the_pose_dicts(cls: type) -> None:
    world = cls()
    rid = world.add_robot(4, (1.0, 0.5, 0.4), 30.0)
    names = world.body_part_names(rid)
    poses = world.body_poses(rid)
    assert tuple(poses) == names
    assert np.array_equal(world.body_pose_array(rid), np.array([poses[n] for n in names]))
    assert np.array_equal(np.degrees(world.joint_angles_rad(rid)),
                          np.array([world.joint_angles_deg(rid)[n] for n in world.joint_names(rid)]))
