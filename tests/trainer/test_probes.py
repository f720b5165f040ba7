"""The low-level probes on the trainer's own stub, against what rcssserver3d 0.7.3 gave (trainer/instruments/probes.py
and the probe modules it registers: probes_standing.py, probes_walking.py, probes_ball.py).

The real server's figures (``tfswalk compare SET --a real --b stub --probes``): a joint pushed into its
stop comes back +25.8 deg at once; a hip yaw swing twists the planted feet and yaws the torso over
13-15 deg; ``(lle3 -0.5)`` for 1 s turns the standing robot's hip -29.1 deg."""

from __future__ import annotations

import math

import pytest

from server_stub.config import StubSettings
from server_stub.launcher import StubProcess
from trainer.instruments.probes import run_probes
from trainer.instruments.probes_walking import SteeredWalk, contact_runs, yaw_rate_deg_s


@pytest.fixture(scope="module")
def probes() -> dict[str, dict[str, float]]:
    with StubProcess.start(extra_args=StubSettings().args()) as stub:
        return run_probes(stub.host, stub.agent_port, stub.monitor_port,
                          ("stop_release", "hip_twist", "hip_pitch_hold", "step_contact_quick", "ball_roll",
                           "ball_bounce"))


def test_a_joint_pushed_into_its_stop_takes_the_command_that_brings_it_back(probes: dict) -> None:
    assert probes["stop_release"]["laj2_change_deg"] == pytest.approx(25.8, abs=3.0)


def test_a_hip_yaw_swing_twists_the_planted_feet(probes: dict) -> None:
    r = probes["hip_twist"]
    assert r["llj1_range_deg"] == pytest.approx(17.2, abs=1.5)  # the motor keeps up
    assert r["torso_yaw_range_deg"] > 8.0  # the feet twist (the stub held them before: 1.6 deg)


def test_the_hip_moves_within_3_deg_of_its_command_under_load(probes: dict) -> None:
    assert probes["hip_pitch_hold"]["llj3_change_deg"] == pytest.approx(-28.65, abs=3.0)


def test_a_quick_shuffle_lets_each_foot_go_as_soon_as_the_real_server_does(probes: dict) -> None:
    # rcssserver3d 0.7.3 (3 runs): both feet touch in 8-11 % of the cycles, a foot's contact lasts
    # 3.44-3.52 cycles; the over-soft contacts of the model before (solref damping 1.5) kept the
    # lifting foot touching: 19.5 % and 3.82 cycles
    r = probes["step_contact_quick"]
    assert r["fell"] == 0.0
    assert 0.05 <= r["both_feet_frac"] <= 0.15
    assert r["contact_run_cycles"] == pytest.approx(3.5, abs=0.2)


def test_a_rolled_ball_slows_and_stops_as_on_the_real_server(probes: dict) -> None:
    # rcssserver3d 0.7.3: rolled at 1 m/s it is 0.27 m on after 0.5 s, 0.60 m after 2 s and stops
    # at 0.68 m; at 3 m/s: 0.81 / 1.79 / 2.03 m (SimSpark's ball drag). Without the drag the stub's
    # ball rolled 4.2 and 12.6 m.
    r = probes["ball_roll"]
    for key, real in (("v1_travel_0_5s_m", 0.27), ("v1_travel_2s_m", 0.60), ("v1_rest_m", 0.68),
                      ("v3_travel_0_5s_m", 0.81), ("v3_travel_2s_m", 1.79), ("v3_rest_m", 2.03)):
        assert r[key] == pytest.approx(real, rel=0.2), key


def test_a_dropped_ball_bounces_as_on_the_real_server(probes: dict) -> None:
    # rcssserver3d 0.7.3: dropped from 1 m the ball comes back up 0.345 m (ODE bounce 0.8 with its
    # soft contact); the resting contact of the model before gave 0.014 m
    assert probes["ball_bounce"]["first_rebound_top_m"] == pytest.approx(0.345, abs=0.07)


def test_contact_runs_counts_only_the_runs_seen_from_start_to_end() -> None:
    T, F = True, False
    assert contact_runs([T, T, F, T, T, T, F, F, T, F, T]) == [3, 1]  # the first and the last are cut off
    assert contact_runs([F, T, T, F]) == [2]
    assert contact_runs([T, T, T]) == []
    assert contact_runs([]) == []


def test_a_yaw_rate_is_fitted_through_the_wrap_at_180_deg() -> None:
    # turning left at 2 deg/s through +180 -> -180: one straight line, not a jump of -360
    samples = [(t * 0.04, ((170.0 + 2.0 * t * 0.04 + 180.0) % 360.0) - 180.0) for t in range(200)]
    assert yaw_rate_deg_s(samples) == pytest.approx(2.0, rel=1e-9)
    assert math.isnan(yaw_rate_deg_s(samples[:5]))  # too few samples


@pytest.mark.parametrize("asymmetry", [0.3, -0.3])
def test_the_steer_probes_walk_with_a_constant_stride_asymmetry_whatever_the_gyro(asymmetry: float) -> None:
    from agent.behaviours.walk import heading_correction
    from agent.gait.gait_file import load_gait, starter_gait_path

    walk = SteeredWalk(load_gait(starter_gait_path()), 0, asymmetry)
    walk._integrate_heading(None)  # what the walk does each cycle in play: the gyro is not read
    assert heading_correction(walk._gait, walk.heading_deg, walk.heading_integral_deg_s) == pytest.approx(asymmetry)
