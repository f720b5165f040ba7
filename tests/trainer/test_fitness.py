"""Scoring rules: paper fitness in the trial frame, fall rule, early stop, run challenge."""

from __future__ import annotations

import math

import pytest

from trainer.trials.fitness import (
    Arena,
    PaperTrialJudge,
    TrackSample,
    TrialResult,
    clearance_m,
    extrapolated_fitness,
    feet_off_ground_fraction,
    is_fallen,
    paper_fitness,
    run_challenge_score,
    to_trial_frame,
)


def test_trial_frame_is_identity_for_a_start_at_origin_heading_plus_x() -> None:
    assert to_trial_frame((3.0, -1.0), (0.0, 0.0), 0.0) == pytest.approx((3.0, -1.0))


def test_trial_frame_rotates_displacement_into_the_start_heading() -> None:
    # start at (-21, -21) facing 45 deg: walking along the diagonal is pure distance
    d = 10.0 / math.sqrt(2.0)
    assert to_trial_frame((-21.0 + d, -21.0 + d), (-21.0, -21.0), 45.0) == pytest.approx((10.0, 0.0), abs=1e-12)
    # a step to the robot's left (world +y when facing +x; world -x when facing +y) is +deviation
    assert to_trial_frame((0.0, 2.0), (0.0, 0.0), 0.0)[1] == pytest.approx(2.0)
    assert to_trial_frame((-2.0, 0.0), (0.0, 0.0), 90.0) == pytest.approx((0.0, 2.0), abs=1e-12)


def test_paper_fitness_penalises_the_magnitude_of_the_deviation() -> None:
    assert paper_fitness(10.0, 2.0) == pytest.approx(9.0)
    assert paper_fitness(10.0, -2.0) == pytest.approx(9.0)
    assert paper_fitness(-1.0, 0.0) == pytest.approx(-1.0)


def test_fall_rule_is_up_z_below_0_6_or_torso_below_0_25() -> None:
    assert not is_fallen(1.0, 0.38)
    assert not is_fallen(0.61, 0.26)
    assert is_fallen(0.59, 0.38)
    assert is_fallen(1.0, 0.24)
    assert is_fallen(math.nan, 0.38)


def test_extrapolated_fitness_scales_the_rates_to_the_full_duration() -> None:
    # 20 m and 1 m sideways in 40 s -> rates 0.5 and 0.025 m/s -> 38.5 - 0.5 * 1.925
    assert extrapolated_fitness(20.0, -1.0, 40.0, 77.0) == pytest.approx(0.5 * 77 - 0.5 * 0.025 * 77)


def test_clearance_measures_walls_and_goal_obstacles() -> None:
    arena = Arena()
    assert clearance_m((0.0, 0.0), arena) == pytest.approx(15.0)  # the goal mouth at x = 15
    assert clearance_m((20.0, 5.0), arena) == pytest.approx(24.49 - 20.0)
    assert clearance_m((15.3, 0.0), arena) < 0  # inside the goal box


def _walk(judge: PaperTrialJudge, speed_m_s: float, heading_deg: float, until_s: float,
          dt_s: float = 0.04, fall_at_s: float | None = None) -> None:
    h = math.radians(heading_deg)
    t = 0.0
    while t <= until_s + 1e-9:
        d = speed_m_s * t
        x = judge.start_xy[0] + d * math.cos(h)
        y = judge.start_xy[1] + d * math.sin(h)
        fallen = fall_at_s is not None and t >= fall_at_s
        if judge.update(t, (x, y, 0.1 if fallen else 0.38), 0.2 if fallen else 1.0):
            return
        t += dt_s


def test_judge_full_duration_scores_distance_along_heading() -> None:
    judge = PaperTrialJudge(start_xy=(-21.0, -21.0), start_heading_deg=45.0, duration_s=10.0)
    _walk(judge, 0.5, 45.0, 20.0)
    res = judge.result(wall_time_s=1.5)
    assert judge.end_reason == "time" and not res.fell and not res.extrapolated
    assert res.distance_m == pytest.approx(5.0, abs=0.03)
    assert res.deviation_m == pytest.approx(0.0, abs=1e-9)
    assert res.fitness == pytest.approx(res.distance_m)
    assert res.mean_speed_m_s == pytest.approx(0.5, abs=0.01)
    assert res.wall_time_s == 1.5


def test_judge_scores_a_fall_at_the_fall_position_without_extrapolation() -> None:
    judge = PaperTrialJudge(start_xy=(0.0, 0.0), start_heading_deg=0.0, duration_s=77.0)
    _walk(judge, 0.4, 0.0, 77.0, fall_at_s=10.0)
    res = judge.result()
    assert res.fell and res.end_reason == "fell" and not res.extrapolated
    assert res.fall_time_s == pytest.approx(10.0, abs=0.05)
    assert res.distance_m == pytest.approx(4.0, abs=0.05)


def test_judge_stops_near_a_wall_and_extrapolates_the_rate() -> None:
    # start 10 m from the wall's inner face: with a 1.5 m margin it stops after 8.5 m = 17 s
    judge = PaperTrialJudge(start_xy=(14.49, 10.0), start_heading_deg=0.0, duration_s=77.0)
    _walk(judge, 0.5, 0.0, 77.0)
    res = judge.result()
    assert res.end_reason == "limit" and res.extrapolated and not res.fell
    assert res.sim_time_s == pytest.approx(17.0, abs=0.1)
    assert res.fitness == pytest.approx(0.5 * 77.0, rel=0.01)


def test_trial_result_round_trips_through_dict() -> None:
    res = TrialResult(fitness=1.0, distance_m=2.0, deviation_m=-2.0, fell=True, fall_time_s=3.0,
                      sim_time_s=3.0, wall_time_s=0.5, extrapolated=False, mean_speed_m_s=0.66)
    assert TrialResult.from_dict(res.as_dict()) == res


def _run_track(speed_m_s: float, duration_s: float, fall_at_s: float | None = None,
               delay_s: float = 0.0) -> list[TrackSample]:
    track = []
    t = 0.0
    while t <= duration_s + 1e-9:
        x = -13.5 + speed_m_s * max(0.0, t - delay_s)
        fallen = fall_at_s is not None and t >= fall_at_s
        track.append(TrackSample(t, x, 0.0, 0.1 if fallen else 0.38, 0.1 if fallen else 1.0))
        t += 0.04
    return track


def test_run_challenge_speed_from_start_line_over_run_time_plus_off_ground() -> None:
    res = run_challenge_score(_run_track(1.0, 30.0), off_ground_fraction=0.25)
    assert res.started and res.complete and not res.fell
    # clock starts when x passes -13.0 (t = 0.5 s); after 20 s the robot is ~20 m further
    assert res.run_time_s == pytest.approx(20.0, abs=0.05)
    assert res.speed_m_s == pytest.approx(1.0, abs=0.01)
    assert res.score == pytest.approx(res.speed_m_s + 0.25)


def test_run_challenge_clock_starts_after_4_s_if_the_line_is_not_crossed() -> None:
    res = run_challenge_score(_run_track(0.0, 30.0), off_ground_fraction=0.0)
    assert res.started and res.speed_m_s == 0.0


def test_run_challenge_fall_costs_2_m_and_keeps_the_nominal_run_time() -> None:
    res = run_challenge_score(_run_track(1.0, 30.0, fall_at_s=10.5), off_ground_fraction=0.0)
    assert res.fell
    assert res.run_time_s == 20.0
    # fell at x = -13.5 + 10.5 = -3.0 -> scored x = -5.0 -> (−5 − (−13)) / 20
    assert res.speed_m_s == pytest.approx(8.0 / 20.0, abs=0.01)


def test_run_challenge_stops_at_the_finish_line() -> None:
    res = run_challenge_score(_run_track(2.0, 30.0), off_ground_fraction=0.0)
    assert res.reached_finish
    assert res.run_time_s == pytest.approx((14.5 + 13.0) / 2.0, abs=0.05)
    assert res.speed_m_s == pytest.approx(2.0, abs=0.02)


def test_feet_off_fraction_counts_cycles_with_both_forces_below_threshold() -> None:
    samples = [(0.0, 0.0), (None, None), (5.0, 0.0), (0.005, 0.009)]
    assert feet_off_ground_fraction(samples) == pytest.approx(3 / 4)
    assert feet_off_ground_fraction([]) == 0.0
