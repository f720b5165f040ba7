"""The instrument's controllers (trainer/instruments/controllers.py): named agent settings a gait set is walked
with, so the stub is checked against the real server for more than one agent."""

from __future__ import annotations

import pytest
from click.testing import CliRunner

from agent.behaviours.walk import pd_for_gait
from agent.gait.gait_file import gait_from_dict
from trainer.commands.compare import compare
from trainer.instruments.compare import SideSpec, run_side
from trainer.instruments.controllers import CONTROLLERS, controller_template
from trainer.instruments.gait_set import GaitSet, NamedGenes

GAIT = NamedGenes("starter", (18.0, -43.5, 13.3, -10.4, -19.0, 0.48))


@pytest.mark.parametrize("name", list(CONTROLLERS))
def test_every_controller_is_a_valid_gait_template(name: str) -> None:
    gait = gait_from_dict(controller_template(name))
    assert gait.name == name


def test_the_controllers_differ_where_their_names_say() -> None:
    nolead, lead1 = (gait_from_dict(controller_template(n)) for n in ("p-nolead", "p-lead1"))
    assert (nolead.pd.lead_cycles, nolead.pd.predict_cycles) == (0.0, 0.0)
    assert (lead1.pd.lead_cycles, lead1.pd.predict_cycles) == (1.0, 1.0)
    assert pd_for_gait(nolead, 0).delay_s == 0.0 and pd_for_gait(lead1, 0).delay_s == pytest.approx(0.02)
    assert gait_from_dict(controller_template("own-pose")).stand_pose is None  # stands at (ch, ck)
    assert gait_from_dict(controller_template("heading-hold")).extras.heading_gain_per_deg > 0
    assert gait_from_dict(controller_template("open-loop")).extras.heading_gain_per_deg == 0


def test_an_unknown_controller_is_named_with_the_choices() -> None:
    with pytest.raises(ValueError, match="own-pose"):
        controller_template("pid")


def test_the_same_gait_walks_differently_under_two_controllers() -> None:
    gs = GaitSet("one", (GAIT,))
    outs = [run_side(SideSpec(server="stub", trial_duration_s=3.0, template=controller_template(c), workers=1), gs)
            for c in ("open-loop", "p-nolead")]
    assert outs[0][0].fitness != outs[1][0].fitness


def test_compare_reports_each_controller_apart(tmp_path) -> None:  # noqa: ANN001
    set_file = tmp_path / "one.yaml"
    GaitSet("one", (GAIT,)).save(set_file)
    res = CliRunner().invoke(compare, [str(set_file), "--a", "stub", "--b", "stub", "--trial-duration", "1",
                                       "--controller", "p-lead1", "--controller", "own-pose",
                                       "--out", str(tmp_path / "out")])
    assert res.exit_code == 0, res.output
    assert "controller p-lead1" in res.output and "controller own-pose" in res.output
    assert (tmp_path / "out" / "one-p-lead1.json").exists() and (tmp_path / "out" / "one-own-pose.json").exists()
