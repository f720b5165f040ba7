"""round_decimals (agent/protocol/decimals.py) is Python's round(x, n) for many floats, to the last bit."""

from __future__ import annotations

import math

import numpy as np
import pytest

from agent.protocol.decimals import round_decimals


def _bits(xs: list[float]) -> list[str]:
    return [x.hex() if math.isfinite(x) else repr(x) for x in xs]


@pytest.mark.parametrize("decimals", [2, 4])
def test_random_angles_speeds_and_exact_halves_round_as_python_does(decimals: int) -> None:
    rng = np.random.default_rng(3)
    scale = 10.0**decimals
    values = np.concatenate([
        rng.uniform(-180.0, 180.0, 20000),                      # joint angles, deg
        rng.uniform(-8.0, 8.0, 20000),                          # hinge speeds, rad/s
        rng.uniform(-1.0, 1.0, 20000) * 10.0 ** rng.integers(-4, 7, 20000),
        (rng.integers(-20000, 20000, 5000) + 0.5) / scale,      # decimal halves (near the rounding edge)
        np.array([0.125, -0.125, 0.375, 2.675, -2.675, 1.005, 0.0, -0.0, -0.001, 1e-300, 5e15, -7e20]),
    ]).tolist()
    assert _bits(round_decimals(values, decimals)) == _bits([round(v, decimals) for v in values])


def test_non_finite_values_come_back_as_round_gives_them() -> None:
    got = round_decimals([math.nan, math.inf, -math.inf], 2)
    assert math.isnan(got[0]) and got[1:] == [math.inf, -math.inf]


def test_a_zero_keeps_the_sign_of_the_value_as_round_does() -> None:
    assert [math.copysign(1.0, z) for z in round_decimals([-0.001, 0.001, -0.0, 0.0], 2)] == [-1.0, 1.0, -1.0, 1.0]


@pytest.mark.parametrize("decimals", [2, 4])
def test_unsigned_zeros_are_round_plus_zero_to_the_last_bit(decimals: int) -> None:
    rng = np.random.default_rng(5)
    scale = 10.0**decimals
    values = np.concatenate([
        rng.uniform(-8.0, 8.0, 20000),
        rng.uniform(-1.0, 1.0, 20000) * 10.0 ** rng.integers(-8, 7, 20000),
        (rng.integers(-20000, 20000, 5000) + 0.5) / scale,
        np.array([-0.0, 0.0, -0.001, -0.00004, -0.00005, -1e-300, -2.675, 5e15, -7e20]),
    ]).tolist() + [math.inf, -math.inf]
    want = [round(v, decimals) + 0.0 for v in values]
    assert _bits(round_decimals(values, decimals, signed_zero=False)) == _bits(want)
    assert math.isnan(round_decimals([math.nan], decimals, signed_zero=False)[0])


def test_clamp_round_is_the_clamp_then_the_unsigned_round() -> None:
    from agent.protocol.decimals import clamp_round_decimals

    rng = np.random.default_rng(7)
    values = np.concatenate([rng.uniform(-9.0, 9.0, 20000), rng.normal(0.0, 1e-4, 5000),
                             (rng.integers(-70000, 70000, 5000) + 0.5) / 1e4,
                             np.array([6.1395, -6.1395, 6.13954, -6.13956, 0.0, -0.0, 1e300, -1e300])]).tolist()
    values += [math.inf, -math.inf]
    limits = [6.1395 if k % 3 else 8.8066 for k in range(len(values))]
    clamped = [lim if v > lim else -lim if v < -lim else v for v, lim in zip(values, limits, strict=True)]
    assert _bits(clamp_round_decimals(values, limits, 4)) == _bits(round_decimals(clamped, 4, signed_zero=False))
    assert _bits(clamp_round_decimals([math.inf, -math.inf, 3.0], [math.inf, math.inf, 1.0], 4)) == _bits(
        [math.inf, -math.inf, 1.0])
    assert math.isnan(clamp_round_decimals([math.nan], [1.0], 4)[0])
