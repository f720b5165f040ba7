"""Gait YAML files (agent/gait/gait_file.py): loading, validation errors, exact round trip."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from agent.gait.gait_file import (
    GENE_NAMES,
    PAPER_BOUNDS,
    Gait,
    GaitFileError,
    dumps_gait,
    gait_from_dict,
    load_gait,
    loads_gait,
    save_gait,
    starter_gait_path,
    train_template_path,
)

REPO = Path(__file__).resolve().parents[2]


def _doc() -> dict:
    return yaml.safe_load((REPO / "gaits" / "starter.yaml").read_text())


def _write(tmp_path: Path, doc: object) -> Path:
    p = tmp_path / "g.yaml"
    p.write_text(yaml.safe_dump(doc))
    return p


def test_starter_gait_loads_and_the_packaged_copy_is_identical() -> None:
    g = load_gait(REPO / "gaits" / "starter.yaml")
    assert g.name == "starter"
    assert starter_gait_path().read_text() == (REPO / "gaits" / "starter.yaml").read_text()
    assert load_gait(starter_gait_path()) == g


def test_the_training_template_is_the_starter_gait_with_the_heading_hold_on() -> None:
    import dataclasses

    starter, template = load_gait(starter_gait_path()), load_gait(train_template_path())
    assert (template.extras.heading_gain_per_deg, template.extras.heading_integral_gain_per_deg_s) == (0.01, 0.002)
    assert starter.extras.heading_gain_per_deg == 0.0  # the starter (and the paper's gait) stays open loop
    same = dataclasses.replace(template, name=starter.name, extras=starter.extras)
    assert same == starter


def test_paper_bounds_are_table_one() -> None:
    assert PAPER_BOUNDS == {
        "ch_deg": (-10.0, 30.0), "ck_deg": (-50.0, 0.0), "a_deg": (0.0, 45.0),
        "b_deg": (-45.0, 0.0), "c_deg": (-40.0, 0.0), "omega": (0.05, 1.0),
    }


def test_minimal_file_gets_the_documented_defaults(tmp_path: Path) -> None:
    doc = {"params": {"ch_deg": 5, "ck_deg": -10, "a_deg": 3, "b_deg": -3, "c_deg": -5, "omega": 0.2}}
    g = load_gait(_write(tmp_path, doc))
    assert g.omega_unit == "rad_per_cycle" and g.cycle_s == 0.02
    assert g.posture_deg == {"raj1": -90.0, "laj1": -90.0}
    assert g.pd.default.kp_per_s == 20.0 and g.pd.default.kd == 0.0
    assert g.extras.arm_swing_gain == 0.0 and g.extras.torso_lean_deg == 0.0
    assert g.omega_rad_s == pytest.approx(10.0)


def test_missing_gene_names_path_and_key(tmp_path: Path) -> None:
    doc = _doc()
    del doc["params"]["c_deg"]
    p = _write(tmp_path, doc)
    with pytest.raises(GaitFileError, match=r"g\.yaml: missing key params\.c_deg"):
        load_gait(p)


def test_missing_params_section(tmp_path: Path) -> None:
    doc = _doc()
    del doc["params"]
    with pytest.raises(GaitFileError, match="missing key params"):
        load_gait(_write(tmp_path, doc))


def test_wrong_type_names_the_key(tmp_path: Path) -> None:
    doc = _doc()
    doc["params"]["omega"] = "fast"
    with pytest.raises(GaitFileError, match=r"params\.omega must be a number"):
        load_gait(_write(tmp_path, doc))
    doc = _doc()
    doc["params"]["a_deg"] = True
    with pytest.raises(GaitFileError, match=r"params\.a_deg must be a number"):
        load_gait(_write(tmp_path, doc))
    doc = _doc()
    doc["pd"] = [1, 2]
    with pytest.raises(GaitFileError, match="pd must be a mapping"):
        load_gait(_write(tmp_path, doc))


@pytest.mark.parametrize(
    ("section", "key", "expected"),
    [
        (None, "speed", "unknown key speed"),
        ("params", "d_deg", r"unknown key params\.d_deg"),
        ("time_base", "tick", r"unknown key time_base\.tick"),
        ("pd", "ki", r"unknown key pd\.ki"),
        ("extras", "hop", r"unknown key extras\.hop"),
        ("posture", "xxj9", r"unknown key posture\.xxj9"),
    ],
)
def test_unknown_keys_are_rejected(tmp_path: Path, section: str | None, key: str, expected: str) -> None:
    doc = _doc()
    (doc if section is None else doc[section])[key] = 1.0
    with pytest.raises(GaitFileError, match=expected):
        load_gait(_write(tmp_path, doc))


def test_unknown_pd_group_is_rejected(tmp_path: Path) -> None:
    doc = _doc()
    doc["pd"]["groups"] = {"tail": {"kp_per_s": 3.0}}
    with pytest.raises(GaitFileError, match=r"unknown key pd\.groups\.tail"):
        load_gait(_write(tmp_path, doc))


def test_posture_cannot_set_a_gait_joint_or_leave_the_joint_range(tmp_path: Path) -> None:
    doc = _doc()
    doc["posture"]["llj4"] = -10.0
    with pytest.raises(GaitFileError, match=r"posture\.llj4 is driven by the gait"):
        load_gait(_write(tmp_path, doc))
    doc = _doc()
    doc["posture"]["raj2"] = 30.0  # raj2 range is -95..1
    with pytest.raises(GaitFileError, match=r"posture\.raj2 = 30.0 is outside"):
        load_gait(_write(tmp_path, doc))


@pytest.mark.parametrize("gene", GENE_NAMES)
def test_values_outside_the_papers_bounds_are_rejected_unless_allowed(tmp_path: Path, gene: str) -> None:
    doc = _doc()
    lo, hi = PAPER_BOUNDS[gene]
    doc["params"][gene] = hi + 1.0
    with pytest.raises(GaitFileError, match=rf"params\.{gene} = .* outside the paper's bounds"):
        load_gait(_write(tmp_path, doc))
    doc["allow_out_of_bounds"] = True
    assert getattr(load_gait(_write(tmp_path, doc)).params, gene) == hi + 1.0


def test_omega_bounds_apply_per_cycle_whatever_the_time_base(tmp_path: Path) -> None:
    doc = _doc()
    doc["time_base"]["omega_unit"] = "rad_per_s"
    doc["params"]["omega"] = 15.0  # = 0.3 rad per cycle: inside
    g = load_gait(_write(tmp_path, doc))
    assert g.omega_rad_per_cycle == pytest.approx(0.3)
    doc["params"]["omega"] = 0.3  # = 0.006 rad per cycle: outside
    with pytest.raises(GaitFileError, match="rad per 0.02 s cycle"):
        load_gait(_write(tmp_path, doc))


def test_bad_time_base_unit_and_bad_yaml(tmp_path: Path) -> None:
    doc = _doc()
    doc["time_base"]["omega_unit"] = "hz"
    with pytest.raises(GaitFileError, match=r"time_base\.omega_unit must be one of"):
        load_gait(_write(tmp_path, doc))
    p = tmp_path / "bad.yaml"
    p.write_text("params: [unclosed\n")
    with pytest.raises(GaitFileError, match="bad.yaml: not valid YAML"):
        load_gait(p)
    with pytest.raises(GaitFileError, match="cannot read gait file"):
        load_gait(tmp_path / "missing.yaml")
    with pytest.raises(GaitFileError, match="the document must be a mapping"):
        loads_gait("- 1\n- 2\n", "list.yaml")


def test_genes_round_trip_through_from_genes() -> None:
    template = load_gait(starter_gait_path())
    genes = (1.5, -12.25, 20.0, -5.0, -33.0, 0.4)
    g = Gait.from_genes(genes, template)
    assert g.genes == genes
    assert g.posture_deg == template.posture_deg and g.pd == template.pd
    with pytest.raises(GaitFileError, match="expected 6 genes"):
        Gait.from_genes(genes[:5], template)
    with pytest.raises(GaitFileError, match=r"params\.a_deg .* outside"):
        Gait.from_genes((1.5, -12.25, 50.0, -5.0, -33.0, 0.4), template)




@given(st.tuples(*[st.floats(lo, hi) for lo, hi in PAPER_BOUNDS.values()]))
@settings(max_examples=100, deadline=None)
def test_save_and_load_preserve_every_bit(genes: tuple[float, ...]) -> None:
    template = loads_gait(starter_gait_path().read_text())
    g = Gait.from_genes(genes, template)
    back = loads_gait(dumps_gait(g))
    assert back == g
    assert all(a.hex() == b.hex() for a, b in zip(back.genes, genes, strict=True))


def test_save_gait_writes_a_loadable_file_with_tiny_floats(tmp_path: Path) -> None:
    template = load_gait(starter_gait_path())
    g = Gait.from_genes((1e-7, -3e-12, 0.1 + 0.2, -1e-300, -0.0, 0.05000000000000001), template)
    p = tmp_path / "out.yaml"
    save_gait(g, p)
    back = load_gait(p)
    assert back.genes == g.genes
    assert math.copysign(1.0, back.params.c_deg) == -1.0


def test_stand_pose_can_follow_the_offsets() -> None:
    doc = _doc()
    doc["stand_pose"] = "offsets"
    g = gait_from_dict(doc)
    assert g.stand_pose is None
    assert g.stand_hip_knee_deg == (g.params.ch_deg, g.params.ck_deg)
    assert loads_gait(dumps_gait(g)) == g
