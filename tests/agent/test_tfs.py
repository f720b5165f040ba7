"""Shape of the TFS gait generator (agent/gait/tfs.py)."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from agent.gait.tfs import (
    TfsParams,
    gait_rates,
    gait_targets,
    gait_targets_and_rates_deg,
    hip_deg,
    knee_deg,
    leg_rates,
    leg_targets,
    wrap_phase,
)

P = TfsParams(ch_deg=12.0, ck_deg=-25.0, a_deg=18.0, b_deg=-14.0, c_deg=-30.0, omega=0.155)

params_st = st.builds(
    TfsParams,
    st.floats(-10, 30), st.floats(-50, 0), st.floats(0, 45), st.floats(-45, 0), st.floats(-40, 0),
    st.floats(0.05, 1.0),
)


def _sample(p: TfsParams, n: int = 4000) -> list[float]:
    return [i * p.period / n for i in range(n)]


def test_period_is_two_pi_over_omega_cycles() -> None:
    assert P.period == pytest.approx(2 * math.pi / 0.155)
    for t in (0.0, 3.3, 17.1, 29.9):
        a, b = gait_targets(P, t), gait_targets(P, t + P.period)
        for k in a:
            assert a[k] == pytest.approx(b[k], abs=1e-9)


def test_paper_omega_gives_the_papers_step_period() -> None:
    # omega in rad per 20 ms cycle: a step is half a gait period
    step_s = P.period * 0.02 / 2
    assert step_s == pytest.approx(0.405, abs=0.001)


def test_hip_maximum_is_a_above_ch_at_quarter_period_and_minimum_b_below_at_three_quarters() -> None:
    vals = [hip_deg(P, P.omega * t) for t in _sample(P)]
    assert max(vals) == pytest.approx(P.ch_deg + P.a_deg, abs=1e-3)
    assert min(vals) == pytest.approx(P.ch_deg + P.b_deg, abs=1e-3)
    assert hip_deg(P, math.pi / 2) == pytest.approx(P.ch_deg + P.a_deg)
    assert hip_deg(P, 1.5 * math.pi) == pytest.approx(P.ch_deg + P.b_deg)


def test_negative_b_moves_the_thigh_behind_ch_in_the_lower_portion() -> None:
    # the sign trap: the lower portion must be behind ch for B < 0, never forward
    for i in range(1, 100):
        phi = math.pi + i * math.pi / 100
        assert hip_deg(P, phi) < P.ch_deg
    for i in range(1, 100):
        phi = i * math.pi / 100
        assert hip_deg(P, phi) > P.ch_deg


def test_knee_is_locked_at_ck_exactly_from_hip_maximum_to_hip_minimum() -> None:
    for i in range(0, 101):
        phi = math.pi / 2 + i * math.pi / 100
        assert knee_deg(P, phi) == P.ck_deg
    # and active (flexed by C) elsewhere, most flexed at phase 0
    for i in range(1, 100):
        phi = 1.5 * math.pi + i * math.pi / 100
        assert knee_deg(P, phi) < P.ck_deg
    assert knee_deg(P, 0.0) == pytest.approx(P.ck_deg + P.c_deg)


def test_knee_lock_starts_at_the_sampled_hip_maximum_and_ends_at_the_minimum() -> None:
    ts = _sample(P, 3600)
    hips = [hip_deg(P, P.omega * t) for t in ts]
    i_max, i_min = hips.index(max(hips)), hips.index(min(hips))
    locked = [knee_deg(P, P.omega * t) == P.ck_deg for t in ts]
    assert all(locked[i_max : i_min + 1])
    assert not locked[i_max - 2] and not locked[(i_min + 2) % len(ts)]


def test_legs_are_half_a_period_apart() -> None:
    for t in (0.0, 5.0, 11.7, 33.3):
        g = gait_targets(P, t)
        g_half = gait_targets(P, t + P.period / 2)
        for j in ("lj3", "lj4", "lj5"):
            assert g["r" + j] == pytest.approx(g_half["l" + j], abs=1e-9)
            assert g["l" + j] == pytest.approx(g_half["r" + j], abs=1e-9)


@given(params_st, st.floats(0, 200))
@settings(max_examples=200, deadline=None)
def test_foot_stays_parallel_to_the_torso(p: TfsParams, t: float) -> None:
    g = gait_targets(p, t)
    for s in ("l", "r"):
        assert g[s + "lj3"] + g[s + "lj4"] + g[s + "lj5"] == pytest.approx(0.0, abs=1e-9)


@given(params_st)
@settings(max_examples=100, deadline=None)
def test_targets_are_continuous_between_consecutive_cycles(p: TfsParams) -> None:
    # no jump beyond what omega * amplitude allows over one cycle (plus rounding)
    bound = {
        "lj3": p.omega * max(p.a_deg, -p.b_deg),
        "lj4": p.omega * -p.c_deg,
    }
    bound["lj5"] = bound["lj3"] + bound["lj4"]
    n = int(p.period) + 2
    prev = gait_targets(p, 0.0)
    for i in range(1, n + 1):
        cur = gait_targets(p, float(i))
        for k, v in cur.items():
            assert abs(v - prev[k]) <= bound[k[1:]] + 1e-9
        prev = cur


def test_portion_boundaries_have_no_jump() -> None:
    eps = 1e-9
    for phi in (0.0, math.pi / 2, math.pi, 1.5 * math.pi):
        for before, after in zip(leg_targets(P, phi - eps), leg_targets(P, phi + eps), strict=True):
            assert before == pytest.approx(after, abs=1e-6)


@given(params_st, st.floats(0, 2 * math.pi))
@settings(max_examples=200, deadline=None)
def test_analytic_rates_match_finite_differences(p: TfsParams, phi: float) -> None:
    h = 1e-6
    for b in (0.0, math.pi / 2, math.pi, 1.5 * math.pi, 2 * math.pi):
        if abs(phi - b) < 1e-4:
            return
    lo, hi = leg_targets(p, phi - h), leg_targets(p, phi + h)
    rates = leg_rates(p, phi)
    for a, b, r in zip(lo, hi, rates, strict=True):
        assert (b - a) / (2 * h / p.omega) == pytest.approx(r, rel=1e-4, abs=1e-4)


def test_time_rates_scale_with_the_time_base() -> None:
    t, r_cycle = gait_targets(P, 7.0), gait_rates(P, 7.0)
    t2, r_s = gait_targets_and_rates_deg(P, P.omega * 7.0, P.omega / 0.02)
    for k in t:
        assert t2[k] == pytest.approx(t[k])
        assert r_s[k] == pytest.approx(r_cycle[k] / 0.02)


def test_zero_amplitudes_give_the_offset_crouch() -> None:
    p = TfsParams(15.0, -30.0, 0.0, 0.0, 0.0, 0.3)
    for t in (0.0, 4.0, 9.0):
        g = gait_targets(p, t)
        assert (g["llj3"], g["llj4"], g["llj5"]) == (15.0, -30.0, 15.0)


def test_wrap_phase_stays_in_range() -> None:
    for x in (-1e-18, -2 * math.pi, 2 * math.pi, 7.5, -7.5, 1e6):
        assert 0.0 <= wrap_phase(x) < 2 * math.pi
