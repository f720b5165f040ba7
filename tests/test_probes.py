"""The low-level probes on the trainer's own stub, against what rcssserver3d 0.7.3 gave (trainer/probes.py).

The real server's figures (``tfswalk compare SET --a real --b stub --probes``): a joint pushed into its
stop comes back +25.8 deg at once; a hip yaw swing twists the planted feet and yaws the torso over
13-15 deg; ``(lle3 -0.5)`` for 1 s turns the standing robot's hip -29.1 deg."""

from __future__ import annotations

import pytest

from server_stub.launcher import StubProcess
from trainer.probes import run_probes
from trainer.training import stub_args


@pytest.fixture(scope="module")
def probes() -> dict[str, dict[str, float]]:
    with StubProcess.start(extra_args=stub_args()) as stub:
        return run_probes(stub.host, stub.agent_port, stub.monitor_port,
                          ("stop_release", "hip_twist", "hip_pitch_hold"))


def test_a_joint_pushed_into_its_stop_takes_the_command_that_brings_it_back(probes: dict) -> None:
    assert probes["stop_release"]["laj2_change_deg"] == pytest.approx(25.8, abs=3.0)


def test_a_hip_yaw_swing_twists_the_planted_feet(probes: dict) -> None:
    r = probes["hip_twist"]
    assert r["llj1_range_deg"] == pytest.approx(17.2, abs=1.5)  # the motor keeps up
    assert r["torso_yaw_range_deg"] > 8.0  # the feet twist (the stub held them before: 1.6 deg)


def test_the_hip_moves_within_3_deg_of_its_command_under_load(probes: dict) -> None:
    assert probes["hip_pitch_hold"]["llj3_change_deg"] == pytest.approx(-28.65, abs=3.0)
