"""Effector commands: formats, clamping per robot type, validation."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from agent.protocol.effectors import (
    SYN,
    beam_command,
    compact_fixed,
    hinge_commands,
    init_command,
    is_valid_say_message,
    joint_speed_limits,
    say_command,
    scene_command,
)
from agent.protocol.errors import EffectorError
from agent.protocol.sexp import parse
from agent.robot_types import DEFAULT_MAX_SPEED_RAD_S


def test_scene_and_init_and_syn() -> None:
    assert scene_command(0) == "(scene rsg/agent/nao/nao_hetero.rsg 0)"
    assert scene_command(4) == "(scene rsg/agent/nao/nao_hetero.rsg 4)"
    assert init_command(1, "Probe") == "(init (unum 1)(teamname Probe))"
    assert init_command(0, "a_b-1") == "(init (unum 0)(teamname a_b-1))"
    assert SYN == "(syn)"


@pytest.mark.parametrize("unum,team", [(12, "T"), (-1, "T"), (1, ""), (1, "two words"), (1, "a(b"), (1, "é")])
def test_init_rejects_bad_values(unum: int, team: str) -> None:
    with pytest.raises(EffectorError):
        init_command(unum, team)


def test_scene_rejects_unknown_type() -> None:
    with pytest.raises(EffectorError):
        scene_command(5)


def test_hinge_commands_accept_perceptor_and_effector_names() -> None:
    assert hinge_commands(0, {"hj1": 0.5, "rle3": -0.25, "llj4": 0.0}) == "(he1 0.5)(rle3 -0.25)(lle4 0)"


def test_hinge_speeds_are_clamped_per_type() -> None:
    out = parse(hinge_commands(0, {"rlj5": 100.0, "rlj6": -100.0}))
    assert [float(e[1]) for e in out] == [6.1395, -6.1395]
    out2 = parse(hinge_commands(2, {"rlj5": 100.0, "rlj6": -100.0, "hj1": math.inf}))
    values = [float(e[1]) for e in out2]
    assert values[0] == pytest.approx(8.80667, abs=1e-4) and values[0] <= 8.80667
    assert values[1] == pytest.approx(-3.47234, abs=1e-4) and values[1] >= -3.47234
    assert values[2] <= DEFAULT_MAX_SPEED_RAD_S
    limits = joint_speed_limits(2)
    assert limits["llj5"] == 8.80667 and limits["llj6"] == 3.47234


def test_toe_joints_only_on_type_4() -> None:
    assert hinge_commands(4, {"rlj7": 1.0}) == "(rle7 1)"
    with pytest.raises(EffectorError):
        hinge_commands(0, {"rlj7": 1.0})


def test_unknown_joint_and_nan_are_errors() -> None:
    with pytest.raises(EffectorError):
        hinge_commands(0, {"knee": 1.0})
    with pytest.raises(EffectorError):
        hinge_commands(0, {"hj1": math.nan})


@given(st.floats(allow_nan=False, min_value=-1e6, max_value=1e6))
def test_hinge_text_is_fixed_point_and_within_limits(speed: float) -> None:
    text = hinge_commands(0, {"hj1": speed})
    value = text[len("(he1 "):-1]
    assert "e" not in value and "E" not in value
    assert abs(float(value)) <= DEFAULT_MAX_SPEED_RAD_S
    assert abs(float(value) - max(-6.1395, min(6.1395, speed))) <= 0.5e-4 + 1e-12


def test_beam_is_compact_fixed_point() -> None:
    assert beam_command(-3, 1, 30) == "(beam -3 1 30)"
    assert beam_command(-2.5, 0.00001, 1e-9) == "(beam -2.5 0 0)"
    with pytest.raises(EffectorError):
        beam_command(math.nan, 0, 0)


def test_compact_fixed() -> None:
    assert compact_fixed(0.1) == "0.1"
    assert compact_fixed(-0.00001) == "0"
    assert compact_fixed(1e-5, 6) == "0.00001"


def test_say_validation() -> None:
    assert say_command("hello!") == "(say hello!)"
    assert say_command("x" * 20) == f"(say {'x' * 20})"
    for bad in ("", "x" * 21, "two words", "a(b", "a)b", "tab\t", "caf\u00e9"):
        with pytest.raises(EffectorError):
            say_command(bad)


@pytest.mark.parametrize(("msg", "ok"), [("hello", True), ("a" * 20, True), ("a" * 21, False), ("a b", False),
                                         ("a(b", False), ("", False), ("caf\u00e9", False), ("~!'*", True)])
def test_one_say_rule_for_the_agent_and_the_server(msg: str, ok: bool) -> None:
    """The agent refuses to build what the stub's agent port drops: both use is_valid_say_message."""
    assert is_valid_say_message(msg) is ok
    if ok:
        assert say_command(msg) == f"(say {msg})"
    else:
        with pytest.raises(EffectorError):
            say_command(msg)
