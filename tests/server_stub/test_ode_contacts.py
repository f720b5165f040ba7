"""ODE's contact law on MuJoCo's rows (server_stub/physics/ode_contacts.py): a touching point slides
at ``slip * force`` whatever its load (both laws), and rests ``ERP``-corrected with a ``CFM``
compliance (``ode``; ``fds`` keeps MuJoCo's normal rows), as rcssserver3d's dWorldStep gives a
NAO's sole on the field."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from server_stub.physics.ode_contacts import OdeContactLaw, OdeSurface
from server_stub.physics.params import PhysicsParams, parse_physics_overrides
from server_stub.physics.world import NaoWorld

BOX_XML = """
<mujoco>
  <option timestep="0.02" cone="elliptic" gravity="0 0 -9.81"/>
  <worldbody>
    <geom name="field" type="plane" size="5 5 0.1" friction="100 0 0"/>
    <body name="box" pos="0 0 0.0095">
      <freejoint/>
      <geom name="box" type="box" size="0.04 0.08 0.01" mass="{mass}" friction="100 0 0"/>
    </body>{other}
  </worldbody>
</mujoco>
"""


#: a second resting body far away: the world then has two constraint islands (as a NAO and the ball do)
OTHER_BODY_XML = """
    <body name="other" pos="2 0 0.0095">
      <freejoint/>
      <geom name="other" type="box" size="0.04 0.08 0.01" mass="0.2" friction="100 0 0"/>
    </body>"""


def _box_world(mass_kg: float, normal: bool = True,
               islands: int = 1) -> tuple[mujoco.MjModel, mujoco.MjData, OdeContactLaw]:
    other = OTHER_BODY_XML if islands == 2 else ""
    m = mujoco.MjModel.from_xml_string(BOX_XML.format(mass=mass_kg, other=other))
    d = mujoco.MjData(m)
    owner = np.full(m.ngeom, -1, dtype=np.intp)
    owner[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "box")] = 0
    law = OdeContactLaw(owner, mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "field"), OdeSurface(),
                        normal=normal)
    return m, d, law


@pytest.mark.parametrize("islands", [1, 2])
@pytest.mark.parametrize(("mass_kg", "normal"), [(0.2, True), (2.0, True), (0.2, False), (2.0, False)])
def test_a_pushed_sole_slides_at_slip_times_force_whatever_its_load(mass_kg: float, normal: bool,
                                                                    islands: int) -> None:
    m, d, law = _box_world(mass_kg, normal, islands)
    law.step(m, d, 25)  # settle on its four corners
    assert d.nisland == islands  # with two, the solver reads the islands' copies of D and R
    push_n = 0.5  # low and flat: no tipping, each corner keeps touching
    d.xfrc_applied[1, 0] = push_n
    law.step(m, d, 50)
    # four corner contacts share the push: each slides at slip * push / 4 (ODE's FDS, mu = inf)
    assert d.qvel[0] == pytest.approx(OdeSurface().slip * push_n / 4, rel=5e-3)  # to the solver tolerance


def test_a_resting_sole_sinks_the_surface_layer_plus_its_cfm_spring() -> None:
    mass_kg = 2.0
    m, d, law = _box_world(mass_kg)
    law.step(m, d, 100)
    s = OdeSurface()
    per_point_n = mass_kg * 9.81 / 4
    # at rest v' = 0: f = ERP * (depth - layer) / (h * CFM) per point
    expected_depth = s.surface_layer_m + per_point_n * 0.02 * s.cfm / s.erp
    assert -(d.qpos[2] - 0.01) == pytest.approx(expected_depth, rel=5e-3)  # to the solver tolerance


def test_the_fds_law_leaves_the_normal_rows_as_compiled() -> None:
    m, d, law = _box_world(2.0, normal=False)
    law.step(m, d, 100)
    m2 = mujoco.MjModel.from_xml_string(BOX_XML.format(mass=2.0, other=""))
    d2 = mujoco.MjData(m2)
    mujoco.mj_step(m2, d2, 100)
    assert d.qpos[2] == pytest.approx(d2.qpos[2], abs=1e-9)  # at rest no friction acts: the same sinking


def test_the_ode_law_is_a_physics_setting_and_checks_its_values() -> None:
    p = parse_physics_overrides(["contact_law=ode"])
    assert p.contact_law == "ode"
    assert parse_physics_overrides(["contact_law=fds"]).contact_law == "fds"
    with pytest.raises(ValueError, match="contact_law"):
        PhysicsParams(contact_law="bullet")
    for law in ("ode", "fds"):
        with pytest.raises(ValueError, match="elliptic"):
            PhysicsParams(contact_law=law, contact_cone="pyramidal")


def test_a_nao_stands_and_walks_reproducibly_under_the_ode_law() -> None:
    def torso_after(cycles: int) -> np.ndarray:
        w = NaoWorld(physics=PhysicsParams(contact_law="ode"))
        rid = w.add_robot(0, (-3.0, 2.0, 0.4))  # away from the ball at the centre
        for c in range(cycles):
            w.set_joint_velocity(rid, "llj3", 1.0 if (c // 10) % 2 else -1.0)
            w.step_cycle()
        return w.torso_pos_m(rid)

    a, b = torso_after(80), torso_after(80)
    assert 0.3 < a[2] < 0.4
    assert np.array_equal(a, b)
