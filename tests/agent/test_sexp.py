"""S-expression parser/writer: real server frames, malformed input, round trips."""

from __future__ import annotations

import math

import pytest
from captures import FIXTURES, monitor_stream  # noqa: E402
from hypothesis import given, settings
from hypothesis import strategies as st

from agent.protocol.errors import ParseError, ProtocolError
from agent.protocol.sexp import (
    MAX_DEPTH,
    dumps,
    dumps_all,
    format_fixed,
    format_g,
    format_number,
    is_atom,
    parse,
    parse_reference,
)


def _agent_frames() -> list[str]:
    lines = (FIXTURES / "agent_perceptors.txt").read_text().splitlines()
    lines += (FIXTURES / "agent_perceptors_hetero4.txt").read_text().splitlines()
    return [ln for ln in lines if ln.startswith("(")]


def _monitor_frames() -> list[str]:
    return [frame for _, frame in monitor_stream()]


def test_fixtures_are_present() -> None:
    assert len(_agent_frames()) >= 80
    assert len(_monitor_frames()) >= 30


@pytest.mark.parametrize("frame", _agent_frames() + _monitor_frames())
def test_every_captured_frame_parses_identically_on_both_paths(frame: str) -> None:
    fast = parse(frame)
    assert fast == parse_reference(frame)
    assert parse(frame.encode("ascii")) == fast
    assert all(isinstance(e, list) for e in fast)


def test_first_agent_frame_values() -> None:
    exprs = parse(_agent_frames()[0])
    assert exprs[0] == ["time", ["now", "142.01"]]
    see = next(e for e in exprs if e[0] == "See")
    assert ["F1L", ["pol", "18.67", "53.99", "-5.03"]] in see


def test_monitor_frame_has_three_top_level_expressions_and_scientific_numbers() -> None:
    full = _monitor_frames()[0]
    exprs = parse(full)
    assert len(exprs) == 3
    assert exprs[1] == ["RSG", "0", "1"]
    assert "-4.37114e-08" in full
    slt = exprs[2][2][2]
    assert slt[0] == "SLT" and float(slt[6]) == pytest.approx(-4.37114e-08)


@pytest.mark.parametrize(
    "text,expected",
    [
        ("(a)", [["a"]]),
        ("(a b)(c)", [["a", "b"], ["c"]]),
        ("  ( a  ( b\tc )\n)  ", [["a", ["b", "c"]]]),
        ("()", [[]]),
        ("(())", [[[]]]),
        ("(x -0.00 nan -4.37114e-08)", [["x", "-0.00", "nan", "-4.37114e-08"]]),
        ("(load models/naobody0.obj)(rsg/agent/nao/nao_hetero.rsg a_b-c.d)",
         [["load", "models/naobody0.obj"], ["rsg/agent/nao/nao_hetero.rsg", "a_b-c.d"]]),
        ('(say "q\\x,[]")', [["say", '"q\\x,[]"']]),
        ("(rlj7 llj7)(F1L)", [["rlj7", "llj7"], ["F1L"]]),
    ],
)
def test_parse_accepts(text: str, expected: list) -> None:
    assert parse(text) == expected
    assert parse_reference(text) == expected


@pytest.mark.parametrize(
    "text,position",
    [
        ("", 0),
        ("   ", 0),
        ("(a", 2),
        ("(a))", 3),
        (")(", 0),
        ("abc(d)", 0),
        ("(d)abc", 3),
        ("(a)\x00", 3),
        ("(a\x01)", 2),
    ],
)
def test_parse_rejects_with_position(text: str, position: int) -> None:
    with pytest.raises(ParseError) as info:
        parse(text)
    assert info.value.position == position


def test_non_ascii_byte_is_rejected_with_its_position() -> None:
    with pytest.raises(ParseError) as info:
        parse(b"(ab\xffc)")
    assert info.value.position == 3
    with pytest.raises(ParseError):
        parse("(ab\u00e9)")


def test_deep_nesting_is_a_parse_error_not_a_recursion_error() -> None:
    ok = "(" * MAX_DEPTH + ")" * MAX_DEPTH
    assert parse(ok)
    for depth in (MAX_DEPTH + 1, 2000, 100_000):
        with pytest.raises(ParseError, match="nesting"):
            parse("(" * depth + ")" * depth)


def test_dumps_writes_server_style() -> None:
    assert dumps(["HJ", ["n", "hj1"], ["ax", "0.00"]]) == "(HJ (n hj1) (ax 0.00))"
    assert dumps_all([["he1", 0.5], ["syn"]]) == "(he1 0.5)(syn)"
    assert dumps(["a", 3, -0.0]) == "(a 3 -0)"
    for bad in ("", "a b", "a(", "é"):
        with pytest.raises(ValueError):
            dumps(["x", bad])


def test_format_number_compact_and_exact() -> None:
    assert format_number(3) == "3"
    assert format_number(2.0) == "2"
    assert format_number(-0.0) == "-0"
    assert format_number(0.1) == "0.1"
    assert format_number(1e-8) == "0.00000001"
    assert format_number(1.5e20) == "150000000000000000000"
    assert format_number(float("nan")) == "nan"
    assert format_number(0.123456, decimals=2) == "0.12"
    assert format_number(-0.001, decimals=2) == "-0.00"
    assert format_fixed(1.005, 3) == "1.005"


def test_format_g_matches_cpp_ostream() -> None:
    assert format_g(-4.37114e-08) == "-4.37114e-08"
    assert format_g(-0.0) == "-0"
    assert format_g(0.9983) == "0.9983"
    assert format_g(6.279991) == "6.27999"
    assert format_g(1e6) == "1e+06"
    assert format_g(30.0) == "30"


@given(st.floats(allow_nan=False) | st.integers(min_value=-(10**30), max_value=10**30))
def test_format_number_round_trips_without_exponent(x: float | int) -> None:
    text = format_number(x)
    assert "e" not in text and "E" not in text
    assert is_atom(text)
    back = float(text)
    if isinstance(x, float):
        assert back == x and math.copysign(1, back) == math.copysign(1, x)
    else:
        assert int(text) == x


_atoms = st.text(alphabet=st.characters(min_codepoint=0x21, max_codepoint=0x7E, exclude_characters="()"),
                 min_size=1, max_size=8)
_trees = st.recursive(_atoms, lambda children: st.lists(children, max_size=5), max_leaves=40)


@settings(max_examples=300)
@given(st.lists(st.lists(_trees, max_size=5), min_size=1, max_size=4))
def test_dumps_parse_round_trip(exprs: list) -> None:
    text = dumps_all(exprs)
    assert parse(text) == exprs
    assert parse(text.encode("ascii")) == exprs
    assert parse_reference(text) == exprs


@settings(max_examples=400)
@given(st.binary(max_size=200))
def test_random_bytes_raise_only_protocol_errors(data: bytes) -> None:
    try:
        result = parse(data)
    except ProtocolError:
        return
    assert all(isinstance(e, list) for e in result)


@settings(max_examples=200)
@given(st.sampled_from(_agent_frames() + _monitor_frames()[:5]), st.floats(min_value=0, max_value=1))
def test_truncated_frames_raise_only_parse_errors(frame: str, fraction: float) -> None:
    cut = frame[: int(len(frame) * fraction)]
    try:
        parse(cut)
    except ParseError:
        pass
