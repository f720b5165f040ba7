"""The generated MJCF matches the rcssserver3d NAO tables (docs/server-facts.md §5, §6, §10)."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from agent.robot_types import TOTAL_MASS_KG, TYPE_GEOMETRY, joints_for_type
from server_stub.physics import model as M


def _compile(robot_type: int) -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_string(M.build_robot_mjcf(robot_type))


@pytest.mark.parametrize("robot_type", range(5))
def test_total_mass_is_4_6071_kg_for_every_type(robot_type: int) -> None:
    m = _compile(robot_type)
    clock = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, M.CLOCK_NAME)
    mass = sum(m.body_mass[b] for b in range(1, m.nbody) if b != clock)
    assert mass == pytest.approx(TOTAL_MASS_KG, abs=1e-9)


@pytest.mark.parametrize("robot_type", range(5))
def test_joint_names_axes_ranges_and_anchors_equal_robot_types(robot_type: int) -> None:
    m = _compile(robot_type)
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    torso = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "torso")
    specs = joints_for_type(robot_type)
    hinge_names = [
        mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j)
        for j in range(m.njnt)
        if m.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE and m.jnt_bodyid[j] != 1
    ]
    assert hinge_names == [s.perceptor for s in specs]
    for s in specs:
        j = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, s.perceptor)
        np.testing.assert_allclose(d.xaxis[j], s.axis, atol=1e-4)
        np.testing.assert_allclose(m.jnt_range[j], (s.min_rad, s.max_rad), atol=1e-12)
        assert m.body(m.jnt_bodyid[j]).name == s.child
        assert m.body(m.body_parentid[m.jnt_bodyid[j]]).name == s.parent
        # anchors agree with the table up to a shift along the hinge axis (which does not matter)
        diff = d.xanchor[j] - d.xpos[torso] - np.array(s.anchor_m)
        axis = np.array(s.axis) / np.linalg.norm(s.axis)
        perp = diff - axis * (diff @ axis)
        assert np.linalg.norm(perp) < 1e-4, s.perceptor


@pytest.mark.parametrize("robot_type", range(5))
def test_sole_lies_standing_torso_height_below_the_torso_centre(robot_type: int) -> None:
    m = _compile(robot_type)
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    torso_z = d.xpos[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "torso")][2]
    lowest = min(
        d.geom_xpos[g][2] - m.geom_size[g][2]
        for g in range(m.ngeom)
        if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX
    )
    assert torso_z - lowest == pytest.approx(TYPE_GEOMETRY[robot_type].standing_torso_height_m, abs=1e-9)
    if robot_type == 0:
        assert torso_z - lowest == pytest.approx(0.385, abs=1e-9)


def test_type4_foot_and_toe_split_the_0_16_m_foot() -> None:
    parts = {p.name: p for p in M.robot_parts(4)}
    foot, toe = parts["lfoot"], parts["ltoe"]
    assert foot.size_m[1] + toe.size_m[1] == pytest.approx(0.16)
    assert toe.mass_kg == pytest.approx(0.0222, abs=1e-4)
    assert foot.mass_kg + toe.mass_kg == pytest.approx(0.2)
    assert foot.centre_m[1] + foot.size_m[1] / 2 == pytest.approx(toe.centre_m[1] - toe.size_m[1] / 2)
    assert "llj7" in [s.perceptor for s in joints_for_type(4)]


def test_type2_ankle_speeds_are_the_hetero_values() -> None:
    specs = {s.perceptor: s for s in joints_for_type(2)}
    assert specs["llj5"].max_speed_rad_s == pytest.approx(8.80667)
    assert specs["llj6"].max_speed_rad_s == pytest.approx(3.47234)


def test_only_boxes_neck_capsule_and_head_sphere_collide() -> None:
    m = _compile(0)
    colliding = {m.geom(g).name for g in range(m.ngeom) if m.geom_contype[g] or m.geom_conaffinity[g]}
    for p in M.robot_parts(0):
        assert (p.name in colliding) == p.collides
        if p.collides:
            assert p.shape == "box" or p.name in ("neck", "head")
        else:
            assert p.shape == "sphere" and p.size_m == (0.01,)


@pytest.mark.parametrize("part_name", ["torso", "neck", "head", "lthigh"])
def test_inertia_is_uniform_density_of_the_shape(part_name: str) -> None:
    part = {p.name: p for p in M.robot_parts(0)}[part_name]
    i = M.inertia_diag(part)
    if part.shape == "box":
        x, y, z = part.size_m
        assert i[0] == pytest.approx(part.mass_kg * (y * y + z * z) / 12)
    elif part.shape == "sphere":
        assert i[0] == pytest.approx(0.4 * part.mass_kg * part.size_m[0] ** 2)
    else:
        r, length = part.size_m
        # a capsule lies between the inscribed cylinder and the circumscribed (longer) cylinder
        assert i[2] < 0.5 * part.mass_kg * r * r
        assert i[0] > part.mass_kg * (3 * r * r + length**2) / 12


def test_robot_collision_bits_exclude_self_but_include_world_and_others() -> None:
    def collide(a: tuple[int, int], b: tuple[int, int]) -> bool:
        return bool((a[0] & b[1]) or (b[0] & a[1]))

    world = (M.WORLD_BIT, M.ALL_BITS)
    r0, r1 = M.robot_collision_bits(0), M.robot_collision_bits(1)
    assert not collide(r0, r0)
    assert collide(r0, r1)
    assert collide(r0, world) and collide(r1, world)
    with pytest.raises(ValueError):
        M.robot_collision_bits(M.MAX_ROBOT_SLOTS)


def test_field_has_walls_and_goal_back_walls_where_soccer_rsg_puts_them() -> None:
    m = mujoco.MjModel.from_xml_string(M.build_scene())
    g = {m.geom(i).name: i for i in range(m.ngeom)}
    assert m.geom_pos[g["wall_left"]][0] == pytest.approx(-24.99)
    assert m.geom_pos[g["wall_top"]][1] == pytest.approx(25.0)
    back = g["goal_left_back"]
    x0 = m.geom_pos[back][0] - m.geom_size[back][0]
    x1 = m.geom_pos[back][0] + m.geom_size[back][0]
    assert (x0, x1) == (pytest.approx(-15.6), pytest.approx(-15.56))
    assert m.geom_size[back][1] == pytest.approx(1.05)
    assert m.geom_pos[g["goal_right_back"]][0] == pytest.approx(15.58)
    assert m.geom_size[g["ball"]][0] == pytest.approx(0.042)
    assert m.body_mass[m.body("ball").id] == pytest.approx(0.026)


@pytest.mark.parametrize("name", sorted(M.generated_files()))
def test_committed_model_files_equal_the_generator_output(name: str) -> None:
    committed = (M.MODEL_DIR / name).read_text(encoding="ascii")
    assert committed == M.generated_files()[name], f"run `python -m server_stub.physics.model --write` ({name})"


def test_committed_scene_compiles_with_a_standing_robot() -> None:
    m = mujoco.MjModel.from_xml_path(str(M.MODEL_DIR / "scene.xml"))
    assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, "r0_llj3") >= 0
    assert math.isclose(m.opt.timestep, M.DEFAULT_TIMESTEP_S)
